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
  *response = *request;
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  reactor->Finish(grpc::Status::OK);
  return reactor;
}

grpc::ServerBidiReactor<v1::BatchRequestChunk, v1::BatchRequestChunk>*
EchoServiceImpl::EchoBatch(grpc::CallbackServerContext* /*context*/) {
  return new EchoBatchReactor();
}

}  // namespace tcpcal
