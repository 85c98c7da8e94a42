// Internal: a jog row (`jog+x` ... `jog-z`), FANUC six-point's direction
// points.
//
// The robot moved from its group's origin pose (R_o, p_o) along the tool's
// half-axis k by an unknown distance L > 0, the orientation unchanged. Its
// flange position misses the straight line by
//
//     f_j = p_j - p_o - L_j R_o R k       (mm, world frame)
//
// with the robot's positioning noise (its repeatability, sigma_jog per
// axis), not the touch noise: the Ceres residual is f_j * sigma / sigma_jog
// so that the loss sees it in touch units. The origin's own noise is not
// put into f_j (it is a touch row of its own). Under R Exp(d):
//
//     df/dd = L_j R_o R [k]x,  df/dL = -R_o R k.
#ifndef TCPCAL_SOLVER_INTERNAL_JOG_ROW_H_
#define TCPCAL_SOLVER_INTERNAL_JOG_ROW_H_

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/Core>

#include "solver/internal/frame_rows.h"
#include "solver/internal/rotation_manifold.h"

namespace tcpcal::internal {

// Ceres residual of a jog row, scaled by weight; parameters the rotation
// (quaternion w, x, y, z; 4) and L (1); 3 residuals, world frame.
struct JogResidual {
  JogResidual(const Eigen::Matrix3d& origin_rotation,
              const Eigen::Vector3d& origin_position,
              const Eigen::Vector3d& jog_position,
              const Eigen::Vector3d& axis_in_tool, double weight)
      : origin_rotation(origin_rotation),
        travel(jog_position - origin_position),
        axis(axis_in_tool),
        weight(weight) {}

  template <typename T>
  bool operator()(const T* tool_rotation, const T* distance,
                  T* residual) const {
    const T k[3] = {T(axis[0]), T(axis[1]), T(axis[2])};
    T axis_in_flange[3];
    ceres::QuaternionRotatePoint(tool_rotation, k, axis_in_flange);
    for (int r = 0; r < 3; ++r) {
      const T moved = origin_rotation(r, 0) * axis_in_flange[0] +
                      origin_rotation(r, 1) * axis_in_flange[1] +
                      origin_rotation(r, 2) * axis_in_flange[2];
      residual[r] = weight * (travel[r] - distance[0] * moved);
    }
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Matrix3d& origin_rotation,
                                     const Eigen::Vector3d& origin_position,
                                     const Eigen::Vector3d& jog_position,
                                     const Eigen::Vector3d& axis_in_tool,
                                     double weight) {
    return new ceres::AutoDiffCostFunction<JogResidual, 3, 4, 1>(
        new JogResidual(origin_rotation, origin_position, jog_position,
                        axis_in_tool, weight));
  }

  const Eigen::Matrix3d origin_rotation;
  const Eigen::Vector3d travel;  // p_j - p_o
  const Eigen::Vector3d axis;
  const double weight;
};

inline void JogRowJacobian(const ModelRow& row, const ModelRow& origin,
                           const Estimate& estimate, RowJacobian* out) {
  const Eigen::Vector3d k = SignedAxis(row.tool_axis, row.axis_sign);
  const Eigen::Matrix3d& r = estimate.tool_rotation;
  const double l = estimate.offsets[row.offset];
  out->residual = row.position - origin.position - l * origin.rotation * r * k;
  out->d_tcp.setZero();
  out->d_pin.setZero();
  out->d_rotation = l * origin.rotation * r * Skew(k);
  out->d_offsets.setZero();
  out->d_offsets.col(0) = -origin.rotation * r * k;
  out->offset_count = 1;
}

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_JOG_ROW_H_
