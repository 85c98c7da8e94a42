#include "server/echo_service.h"

namespace tcpcal {
namespace {

class EchoBatchReactor final
    : public grpc::ServerBidiReactor<v1::BatchRequestChunk,
                                     v1::BatchRequestChunk> {
 public:
  EchoBatchReactor() { StartRead(&chunk_); }
  void OnReadDone(bool ok) override {
    if (ok) {
      StartWrite(&chunk_);
    } else {
      Finish(grpc::Status::OK);
    }
  }
  void OnWriteDone(bool ok) override {
    if (ok) {
      StartRead(&chunk_);
    } else {
      Finish(grpc::Status(grpc::StatusCode::CANCELLED, "write failed"));
    }
  }
  void OnDone() override { delete this; }

 private:
  v1::BatchRequestChunk chunk_;
};

}  // namespace

grpc::ServerUnaryReactor* EchoServiceImpl::Echo(
    grpc::CallbackServerContext* context, const v1::CalibrateRequest* request,
    v1::CalibrateRequest* response) {
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  Caller caller;
  grpc::Status status = admission_->Admit(context, Rpc::kEcho, &caller);
  if (status.ok()) *response = *request;
  reactor->Finish(status);
  return reactor;
}

namespace {

class RefusedEcho final
    : public grpc::ServerBidiReactor<v1::BatchRequestChunk,
                                     v1::BatchRequestChunk> {
 public:
  explicit RefusedEcho(const grpc::Status& status) { Finish(status); }
  void OnDone() override { delete this; }
};

}  // namespace

grpc::ServerBidiReactor<v1::BatchRequestChunk, v1::BatchRequestChunk>*
EchoServiceImpl::EchoBatch(grpc::CallbackServerContext* context) {
  Caller caller;
  grpc::Status status = admission_->Admit(context, Rpc::kEchoBatch, &caller);
  if (!status.ok()) return new RefusedEcho(status);
  return new EchoBatchReactor();
}

}  // namespace tcpcal
