// tcpcal.v1.EchoService: the payloads of Calibrate and CalibrateBatch
// returned unchanged, with no work, so that the benchmarks can put gRPC's
// own cost beside each call's.
#ifndef TCPCAL_SERVER_ECHO_SERVICE_H_
#define TCPCAL_SERVER_ECHO_SERVICE_H_

#include "tcpcal/v1/service.grpc.pb.h"

namespace tcpcal {

class EchoServiceImpl final : public v1::EchoService::CallbackService {
 public:
  grpc::ServerUnaryReactor* Echo(grpc::CallbackServerContext* context,
                                 const v1::CalibrateRequest* request,
                                 v1::CalibrateRequest* response) override;
  // Each message written back as it is read.
  grpc::ServerBidiReactor<v1::BatchRequestChunk, v1::BatchRequestChunk>*
  EchoBatch(grpc::CallbackServerContext* context) override;
};

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_ECHO_SERVICE_H_
