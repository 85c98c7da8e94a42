#include "server/admission.h"

#include <string>

#include "absl/strings/string_view.h"
#include "glog/logging.h"
#include "server/handler_util.h"

namespace tcpcal {
namespace {

// The verified client certificate's subject ("CN=cell4,O=plant"), empty
// without one.
std::string CertificateSubject(grpc::CallbackServerContext* context) {
  std::shared_ptr<const grpc::AuthContext> auth = context->auth_context();
  if (auth == nullptr || !auth->IsPeerAuthenticated()) return "";
  std::vector<grpc::string_ref> subject =
      auth->FindPropertyValues(GRPC_X509_SUBJECT_PROPERTY_NAME);
  if (subject.empty()) return "";
  return std::string(subject.front().data(), subject.front().size());
}

void LogDenial(grpc::CallbackServerContext* context, absl::string_view what,
               const absl::Status& why) {
  LOG(WARNING) << "denied " << what << " from " << LogText(context->peer())
               << ": " << absl::StatusCodeToString(why.code()) << ": "
               << LogText(why.message());
}

}  // namespace

grpc::Status Admission::Admit(grpc::CallbackServerContext* context, Rpc rpc,
                              Caller* caller) const {
  if ((auth_ == nullptr || !auth_->enabled()) && !client_certificates_) {
    caller->role = Role::kAdmin;
    return grpc::Status::OK;
  }
  absl::string_view authorization;
  const auto& metadata = context->client_metadata();
  if (auto it = metadata.find("authorization"); it != metadata.end()) {
    authorization = absl::string_view(it->second.data(), it->second.size());
  }
  const std::string subject =
      client_certificates_ ? CertificateSubject(context) : std::string();
  const Authenticator no_tokens;
  const Authenticator& auth = auth_ != nullptr ? *auth_ : no_tokens;
  const absl::Status status = auth.Check(
      authorization, subject, RequiredRole(rpc), RpcName(rpc), caller);
  if (!status.ok()) {
    LogDenial(context, RpcName(rpc), status);
    return ToGrpcStatus(status);
  }
  if (caller->name.empty()) caller->name = subject;
  return grpc::Status::OK;
}

grpc::Status Admission::Allow(grpc::CallbackServerContext* context,
                              const Caller& caller, Role needed,
                              absl::string_view what) {
  const absl::Status status = Authenticator::Allow(caller, needed, what);
  if (status.ok()) return grpc::Status::OK;
  LogDenial(context, what, status);
  return ToGrpcStatus(status);
}

}  // namespace tcpcal
