// tcpcal.v1.EchoService: the payloads of Calibrate and CalibrateBatch
// returned unchanged, with no work, so that the benchmarks can put gRPC's
// own cost beside each call's. Off unless tcpcal-server is given --echo;
// its calls are admitted as the calibration service's are (role reader).
#ifndef TCPCAL_SERVER_ECHO_SERVICE_H_
#define TCPCAL_SERVER_ECHO_SERVICE_H_

#include "server/admission.h"
#include "tcpcal/v1/service.grpc.pb.h"

namespace tcpcal {

class EchoServiceImpl final : public v1::EchoService::CallbackService {
 public:
  // admission (not owned) decides who may call it, as for the real calls.
  explicit EchoServiceImpl(const Admission* admission)
      : admission_(admission) {}

  grpc::ServerUnaryReactor* Echo(grpc::CallbackServerContext* context,
                                 const v1::CalibrateRequest* request,
                                 v1::CalibrateRequest* response) override;
  // Each message written back as it is read.
  grpc::ServerBidiReactor<v1::BatchRequestChunk, v1::BatchRequestChunk>*
  EchoBatch(grpc::CallbackServerContext* context) override;

 private:
  const Admission* const admission_;
};

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_ECHO_SERVICE_H_
