// Internal: the base-tool method, transfer from a calibrated reference tool.
//
// A reference tool with a known TCP t_ref (optionally with a covariance
// C_ref) touches each group's pin too. Its rows
//
//     e_j = R_j t_ref + p_j - q_g      (mm, world frame)
//
// fix the pins, and the new tool's rows (pivot_model.h) then give t. With one
// pose of each, q = A_1 r_1 and r_2 = A_2^-1 q: the seed's
// r_2 = A_2^-1 A_1 r_1.
//
// Closed form (pivot_model.h's elimination): a reference row adds to its
// pin's weight and offset only, W_g += w_j and c_g += w_j (R_j t_ref + p_j);
// it has no t in it. Its touch error moves q_g and through it the right-hand
// side by w_j (S_g / W_g)^T eps_j, so its noise sensitivity is
// K_j = S_g / W_g.
//
// The reference TCP's own uncertainty reaches t through the pins:
// dt/dt_ref = H^-1 sum_g S_g^T U_g / W_g with U_g = sum w_j R_j over the
// group's reference rows, and the covariance gains D C_ref D^T.
#ifndef TCPCAL_SOLVER_INTERNAL_BASE_TOOL_H_
#define TCPCAL_SOLVER_INTERNAL_BASE_TOOL_H_

#include <ceres/autodiff_cost_function.h>
#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <string>
#include <vector>

#include "solver/calibration.h"
#include "solver/internal/linear_model.h"
#include "solver/internal/model.h"

namespace tcpcal::internal {

// Ceres residual of a reference row: e = (R t_ref + p) - q, parameter q
// (pin_in_world); 3 residuals, mm, world frame.
struct ReferencePoseResidual {
  ReferencePoseResidual(const Eigen::Matrix3d& world_from_flange_rotation,
                        const Eigen::Vector3d& flange_in_world,
                        const Eigen::Vector3d& reference_tcp_in_flange)
      : rotation(world_from_flange_rotation),
        position(flange_in_world),
        reference_tcp(reference_tcp_in_flange) {}

  template <typename T>
  bool operator()(const T* pin_in_world, T* residual) const {
    const Eigen::Vector3d tip = rotation * reference_tcp + position;
    for (int r = 0; r < 3; ++r) residual[r] = T(tip[r]) - pin_in_world[r];
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Matrix3d& rotation,
                                     const Eigen::Vector3d& position,
                                     const Eigen::Vector3d& reference_tcp) {
    return new ceres::AutoDiffCostFunction<ReferencePoseResidual, 3, 3>(
        new ReferencePoseResidual(rotation, position, reference_tcp));
  }

  const Eigen::Matrix3d rotation;
  const Eigen::Vector3d position;
  const Eigen::Vector3d reference_tcp;
};

// Takes the reference TCP of a base-tool problem into *data. Returns false
// with *error when it is missing, not finite or beyond kMaxTcpCoordinateMm,
// or its covariance is not symmetric positive semi-definite (zero: exact).
bool TakeReferenceTool(const Problem& problem, ModelData* data,
                       std::string* error);

// A reference row's tip miss.
inline Eigen::Vector3d ReferenceRowResidual(
    const ModelRow& row, const Eigen::Vector3d& reference_tcp,
    const std::vector<Eigen::Vector3d>& pins) {
  return row.rotation * reference_tcp + row.position - pins[row.pin];
}

// A reference row's part of the reduced system: its pin only.
inline void AddReferenceRow(const ModelRow& row, double w,
                            const Eigen::Vector3d& reference_tcp,
                            ReducedSystem* system) {
  system->pin_weight[row.pin] += w;
  system->pin_offset_sum[row.pin] +=
      w * (row.rotation * reference_tcp + row.position);
  system->pin_reference_rotation_sum[row.pin] += w * row.rotation;
}

// A reference row's noise sensitivity K_j, given its group's mean rotation
// S_g / W_g.
inline const Eigen::Matrix3d& ReferenceRowSensitivity(
    const Eigen::Matrix3d& group_mean_rotation) {
  return group_mean_rotation;
}

// Adds D C_ref D^T, the reference TCP's covariance propagated to t, to
// *covariance (h_inverse: InverseTotalInformation of the same system).
void AddReferenceTcpCovariance(const ModelData& data,
                               const ReducedSystem& system,
                               const Eigen::Matrix3d& h_inverse,
                               Eigen::Matrix3d* covariance);

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_BASE_TOOL_H_
