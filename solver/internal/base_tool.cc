#include "solver/internal/base_tool.h"

#include "solver/internal/validation.h"
#include "solver/limits.h"

namespace tcpcal::internal {

bool TakeReferenceTool(const Problem& problem, ModelData* data,
                       std::string* error) {
  if (!problem.reference_tcp) {
    *error = "the base-tool method needs the reference tool's TCP";
    return false;
  }
  if (!ValidateVector(problem.reference_tcp->tcp_in_flange, kMaxTcpCoordinateMm,
                      error)) {
    *error = "the reference TCP " + *error;
    return false;
  }
  if (!ValidateCovariance(problem.reference_tcp->covariance_mm2,
                          CovarianceUse::kPropagated, error)) {
    *error = "the reference TCP's covariance " + *error;
    return false;
  }
  data->reference_tcp = problem.reference_tcp->tcp_in_flange;
  data->reference_covariance = problem.reference_tcp->covariance_mm2;
  return true;
}

void AddReferenceTcpCovariance(const ModelData& data,
                               const ReducedSystem& system,
                               const Eigen::Matrix3d& h_inverse,
                               Eigen::Matrix3d* covariance) {
  Eigen::Matrix3d d = Eigen::Matrix3d::Zero();
  for (int g = 0; g < data.pin_count; ++g) {
    if (system.pin_weight[g] <= 0.0) continue;
    d.noalias() += system.pin_rotation_sum[g].transpose() *
                   system.pin_reference_rotation_sum[g] / system.pin_weight[g];
  }
  d = h_inverse * d;
  covariance->noalias() += d * data.reference_covariance * d.transpose();
}

}  // namespace tcpcal::internal
