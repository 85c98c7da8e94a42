// What the service's handlers share: the pieces of their log lines, the
// absl -> gRPC status mapping, the errors a remote caller may see, a stream
// refused before it starts, the unary library calls (parsed by the service
// itself) and running their work on one of the server's pools.
#ifndef TCPCAL_SERVER_HANDLER_UTIL_H_
#define TCPCAL_SERVER_HANDLER_UTIL_H_

#include <grpcpp/grpcpp.h>
#include <grpcpp/impl/codegen/proto_utils.h>  // SerializationTraits of messages

#include <chrono>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/string_view.h"
#include "glog/logging.h"
#include "server/auth.h"
#include "server/service_metrics.h"
#include "server/work_pool.h"
#include "store/store.h"

namespace tcpcal {

using Clock = std::chrono::steady_clock;

inline double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start)
      .count();
}

// "OK", or "INVALID_ARGUMENT: message", for the request log (the message
// escaped as LogText does).
std::string Outcome(const grpc::Status& status);

// Text from a caller as it may go into a log line: C-escaped (a newline is
// "\n", a quote "\""), so that no name can forge a line; cut at 200 bytes.
std::string LogText(absl::string_view text);

// "robot/tool" escaped as LogText does, "-" for an empty name.
std::string ToolName(const std::string& robot, const std::string& tool);

// absl and gRPC share their code numbers.
grpc::Status ToGrpcStatus(const absl::Status& status);

// A fresh id for one error, to find its log line ("e-" and 12 hex digits).
std::string NewErrorId();

// The store's status as a remote caller may see it. NOT_FOUND,
// INVALID_ARGUMENT and ALREADY_EXISTS name only the caller's own names and
// pass as they are; every other error (a locked database, SQL, a path, a
// PostgreSQL host) is logged in full under a new error id, and the caller
// gets what went wrong in general with that id. what: the call, for the
// log ("SaveTool r1/gun").
absl::Status PublicStoreError(const absl::Status& status,
                              absl::string_view what);

// Limits on the names and texts a caller sends (the store's keys and the
// log lines they end up in).
inline constexpr size_t kMaxNameBytes = 128;
inline constexpr size_t kMaxNoteBytes = 4096;
inline constexpr size_t kMaxRequestIdBytes = 128;

// INVALID_ARGUMENT naming field for a name that is empty (when required),
// longer than kMaxNameBytes, or has a character that is not printable (a
// control character, DEL, or bytes that are not UTF-8); else OK.
absl::Status CheckName(absl::string_view field, absl::string_view name,
                       bool required = true);
// The same for a free text of at most max_bytes: control characters other
// than tab and newline are refused.
absl::Status CheckText(absl::string_view field, absl::string_view text,
                       size_t max_bytes);

// A CalibrateBatch stream answered with status before anything is read.
class RefusedStream final
    : public grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer> {
 public:
  explicit RefusedStream(const grpc::Status& status) { Finish(status); }
  void OnDone() override { delete this; }
};

// One unary call of the tool or robot-model library, registered raw so that
// a request that does not parse is INVALID_ARGUMENT with a message (gRPC's
// typed handlers answer it UNIMPLEMENTED with none). It owns the parsed
// request, the response and who is calling, and deletes itself when gRPC
// is done with it. With metrics, its end is counted there as a call of rpc
// (status code and the time since it was made).
template <typename Request, typename Response>
class LibraryCall final : public grpc::ServerUnaryReactor {
 public:
  LibraryCall(grpc::CallbackServerContext* context, grpc::ByteBuffer* out,
              ServiceMetrics* metrics = nullptr, Rpc rpc = Rpc::kGetTool)
      : context_(context), out_(out), metrics_(metrics), rpc_(rpc) {}

  // Parses bytes into the request; INVALID_ARGUMENT naming the message
  // type when they do not parse.
  grpc::Status Parse(const grpc::ByteBuffer* bytes) {
    grpc::ByteBuffer copy = *bytes;  // shares the slices
    if (grpc::SerializationTraits<Request>::Deserialize(&copy, &request_)
            .ok()) {
      return grpc::Status::OK;
    }
    return grpc::Status(
        grpc::StatusCode::INVALID_ARGUMENT,
        absl::StrCat("request: ", bytes->Length(),
                     " bytes that do not parse as a ",
                     Request::descriptor()->full_name(),
                     " (a client of another API version, or a corrupt "
                     "message?)"));
  }

  // Serializes the response when status is OK, and finishes the call.
  void Reply(const grpc::Status& status) {
    grpc::Status final_status = status;
    if (status.ok()) {
      bool own_buffer = false;
      final_status = grpc::SerializationTraits<Response>::Serialize(
          response_, out_, &own_buffer);
    }
    if (metrics_ != nullptr) {
      metrics_->Finished(rpc_, final_status.error_code(), start_);
    }
    Finish(final_status);
  }

  const Request& request() const { return request_; }
  Response* response() { return &response_; }
  Caller* caller() { return &caller_; }
  grpc::CallbackServerContext* context() const { return context_; }

  void OnDone() override { delete this; }

 private:
  grpc::CallbackServerContext* const context_;
  grpc::ByteBuffer* const out_;
  ServiceMetrics* const metrics_;
  const Rpc rpc_;
  const Clock::time_point start_ = Clock::now();
  Request request_;
  Response response_;
  Caller caller_;
};

// Runs fn(&what) on pool and replies to the call with the status it
// returns, logging "METHOD WHAT: OUTCOME (T ms)". RESOURCE_EXHAUSTED with
// busy at once when the pool is full; UNAVAILABLE, without running fn, when
// the call's deadline passed while it waited. fn runs under the call's
// deadline (ScopedStoreDeadline: a store's waits for locks end before it)
// and fills the call's response itself.
template <typename Call, typename Fn>
void RunOnPool(Call* call, WorkPool* pool, const char* method, const char* busy,
               Fn fn) {
  const Clock::time_point start = Clock::now();
  const bool queued = pool->TrySubmit([call, method, start, fn] {
    std::string what;
    const std::chrono::system_clock::time_point deadline =
        call->context()->deadline();
    grpc::Status status;
    // Too close to its deadline for the answer to get back in time.
    if (std::chrono::system_clock::now() + std::chrono::milliseconds(50) >=
        deadline) {
      status = grpc::Status(grpc::StatusCode::UNAVAILABLE,
                            "the tool library is busy: the call's deadline "
                            "passed while it waited for its turn; retry");
    } else {
      ScopedStoreDeadline store_deadline(deadline);
      status = fn(&what);
    }
    LOG(INFO) << absl::StrFormat("%s %s: %s (%.2f ms)", method, what,
                                 Outcome(status), MillisecondsSince(start));
    call->Reply(status);
  });
  if (!queued) {
    call->Reply(grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED, busy));
  }
}

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_HANDLER_UTIL_H_
