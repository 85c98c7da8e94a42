// The calibration service's metrics, in a metrics::Registry that /metrics
// renders. The RPC families use the names and labels of go-grpc-prometheus
// (grpc_server_started_total, grpc_server_handled_total,
// grpc_server_handling_seconds, with grpc_service, grpc_method, grpc_type and
// grpc_code), so that the usual gRPC dashboards and alerts work unchanged:
//
//   grpc_server_started_total{...}           calls admitted to their handler
//                                            or refused by Admit (Started)
//   grpc_server_handled_total{...,grpc_code} calls finished, by status code
//   grpc_server_handling_seconds{...}        their latency (a stream: its
//                                            whole life)
//   tcpcal_problems_solved_total{status}     problems solved, by the result's
//                                            status (Calibrate and each
//                                            problem of CalibrateBatch)
//
// Calls of the HTTP API go through the same RPCs (in process) and are
// counted with them. Each method's series are made at construction; a call
// costs a few relaxed atomic adds.
#ifndef TCPCAL_SERVER_SERVICE_METRICS_H_
#define TCPCAL_SERVER_SERVICE_METRICS_H_

#include <grpcpp/grpcpp.h>

#include <array>
#include <chrono>

#include "glog/logging.h"
#include "server/auth.h"
#include "server/metrics.h"
#include "tcpcal/v1/calibration.pb.h"

namespace tcpcal {

// The CalibrationService's RPCs (auth.h's Rpc, before the EchoService's,
// which are not counted).
inline constexpr int kRpcCount = static_cast<int>(Rpc::kDeleteRobotModel) + 1;

// CalibrateBatch is a bidirectional stream; every other RPC is unary.
inline bool IsStream(Rpc rpc) { return rpc == Rpc::kCalibrateBatch; }

class ServiceMetrics {
 public:
  // gRPC's status codes, 0 (OK) to 16 (UNAUTHENTICATED).
  static constexpr int kCodeCount = 17;

  // Registers the series in registry, which must outlive this.
  explicit ServiceMetrics(metrics::Registry* registry);

  // A call of rpc reached the service (every call passes Admit).
  void Started(Rpc rpc) { started_[Index(rpc)]->Increment(); }

  // A call of rpc finished with code, start being when it reached the
  // service.
  void Finished(Rpc rpc, grpc::StatusCode code,
                std::chrono::steady_clock::time_point start);

  // A problem was solved with a result of status.
  void Solved(v1::Status status);

 private:
  static int Index(Rpc rpc) {
    DCHECK_LT(static_cast<int>(rpc), kRpcCount) << RpcName(rpc);
    return static_cast<int>(rpc);
  }

  std::array<metrics::Counter*, kRpcCount> started_{};
  std::array<std::array<metrics::Counter*, kCodeCount>, kRpcCount> handled_{};
  std::array<metrics::Histogram*, kRpcCount> seconds_{};
  std::array<metrics::Counter*, v1::Status_ARRAYSIZE> solved_{};
};

// go-grpc-prometheus' spelling of a status code: "OK", "InvalidArgument",
// "NotFound", ... (Go's codes.Code.String()).
const char* GrpcCodeLabel(grpc::StatusCode code);

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_SERVICE_METRICS_H_
