#include "server/service_metrics.h"

#include <algorithm>
#include <string>
#include <vector>

#include "proto/result_util.h"

namespace tcpcal {
namespace {

constexpr char kService[] = "tcpcal.v1.CalibrationService";

metrics::Labels MethodLabels(Rpc rpc) {
  return {{"grpc_service", kService},
          {"grpc_method", RpcName(rpc)},
          {"grpc_type", IsStream(rpc) ? "bidi_stream" : "unary"}};
}

}  // namespace

const char* GrpcCodeLabel(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return "OK";
    case grpc::StatusCode::CANCELLED:
      return "Canceled";
    case grpc::StatusCode::UNKNOWN:
      return "Unknown";
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "InvalidArgument";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DeadlineExceeded";
    case grpc::StatusCode::NOT_FOUND:
      return "NotFound";
    case grpc::StatusCode::ALREADY_EXISTS:
      return "AlreadyExists";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "PermissionDenied";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "ResourceExhausted";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "FailedPrecondition";
    case grpc::StatusCode::ABORTED:
      return "Aborted";
    case grpc::StatusCode::OUT_OF_RANGE:
      return "OutOfRange";
    case grpc::StatusCode::UNIMPLEMENTED:
      return "Unimplemented";
    case grpc::StatusCode::INTERNAL:
      return "Internal";
    case grpc::StatusCode::UNAVAILABLE:
      return "Unavailable";
    case grpc::StatusCode::DATA_LOSS:
      return "DataLoss";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "Unauthenticated";
    default:
      return "Unknown";
  }
}

ServiceMetrics::ServiceMetrics(metrics::Registry* registry) {
  const std::vector<double> buckets = metrics::LatencyBucketsSeconds();
  for (int i = 0; i < kRpcCount; ++i) {
    const Rpc rpc = static_cast<Rpc>(i);
    started_[i] = registry->AddCounter(
        "grpc_server_started_total",
        "Calls of the service's RPCs started on the server (the HTTP API's "
        "included).",
        MethodLabels(rpc));
  }
  for (int i = 0; i < kRpcCount; ++i) {
    const Rpc rpc = static_cast<Rpc>(i);
    for (int code = 0; code < kCodeCount; ++code) {
      metrics::Labels labels = MethodLabels(rpc);
      labels.emplace_back("grpc_code",
                          GrpcCodeLabel(static_cast<grpc::StatusCode>(code)));
      // Every method's OK series from the start; the others once they occur.
      handled_[i][code] = registry->AddCounter(
          "grpc_server_handled_total",
          "Calls of the service's RPCs completed on the server, by status "
          "code.",
          labels, /*hide_when_zero=*/code != 0);
    }
  }
  for (int i = 0; i < kRpcCount; ++i) {
    const Rpc rpc = static_cast<Rpc>(i);
    seconds_[i] = registry->AddHistogram(
        "grpc_server_handling_seconds",
        "Time from a call's arrival to its status, seconds (a "
        "CalibrateBatch stream: its whole life).",
        MethodLabels(rpc), buckets);
  }
  for (int s = 0; s < v1::Status_ARRAYSIZE; ++s) {
    if (!v1::Status_IsValid(s) || s == v1::STATUS_UNSPECIFIED) continue;
    solved_[s] = registry->AddCounter(
        "tcpcal_problems_solved_total",
        "Problems solved (Calibrate, and each problem of CalibrateBatch), by "
        "the result's status.",
        {{"status", StatusName(static_cast<v1::Status>(s))}});
  }
}

void ServiceMetrics::Finished(Rpc rpc, grpc::StatusCode code,
                              std::chrono::steady_clock::time_point start) {
  const int c = std::clamp(static_cast<int>(code), 0, kCodeCount - 1);
  handled_[Index(rpc)][c]->Increment();
  seconds_[Index(rpc)]->Observe(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count());
}

void ServiceMetrics::Solved(v1::Status status) {
  const int s = static_cast<int>(status);
  if (s >= 0 && s < v1::Status_ARRAYSIZE && solved_[s] != nullptr) {
    solved_[s]->Increment();
  }
}

}  // namespace tcpcal
