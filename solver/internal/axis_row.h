// Internal: an axis row (`axis+x` ... `axis-z`), KUKA ABC 2-Point's first
// point and ABB's elongator points.
//
// A point on the tool's half-axis k (k = +-e_x, e_y or e_z), at an unknown
// distance s > 0 from the TCP, touches the group's pin:
//
//     e_i = R_i (t + s_i R k) + p_i - q_g     (mm, world frame)
//
// with R the tool rotation (flange -> tool, so R k is the axis in the flange
// frame). It carries TCP information like a tool row, and the direction R k
// (d_i = R_i^T (q_g - p_i) - t is s_i R k). Under R Exp(d):
//
//     de/dt = R_i,  de/dq = -I,  de/dd = -s_i R_i R [k]x,  de/ds = R_i R k.
#ifndef TCPCAL_SOLVER_INTERNAL_AXIS_ROW_H_
#define TCPCAL_SOLVER_INTERNAL_AXIS_ROW_H_

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/Core>

#include "solver/internal/frame_rows.h"
#include "solver/internal/rotation_manifold.h"

namespace tcpcal::internal {

// Ceres residual of an axis row; parameters t (3), q (3), the rotation
// (quaternion w, x, y, z; 4) and s (1); 3 residuals, mm, world frame.
struct AxisResidual {
  AxisResidual(const Eigen::Matrix3d& world_from_flange_rotation,
               const Eigen::Vector3d& flange_in_world,
               const Eigen::Vector3d& axis_in_tool)
      : rotation(world_from_flange_rotation),
        position(flange_in_world),
        axis(axis_in_tool) {}

  template <typename T>
  bool operator()(const T* tcp_in_flange, const T* pin_in_world,
                  const T* tool_rotation, const T* distance,
                  T* residual) const {
    const T k[3] = {T(axis[0]), T(axis[1]), T(axis[2])};
    T axis_in_flange[3];
    ceres::QuaternionRotatePoint(tool_rotation, k, axis_in_flange);
    T point[3];
    for (int c = 0; c < 3; ++c) {
      point[c] = tcp_in_flange[c] + distance[0] * axis_in_flange[c];
    }
    for (int r = 0; r < 3; ++r) {
      residual[r] = rotation(r, 0) * point[0] + rotation(r, 1) * point[1] +
                    rotation(r, 2) * point[2] + position[r] - pin_in_world[r];
    }
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Matrix3d& rotation,
                                     const Eigen::Vector3d& position,
                                     const Eigen::Vector3d& axis_in_tool) {
    return new ceres::AutoDiffCostFunction<AxisResidual, 3, 3, 3, 4, 1>(
        new AxisResidual(rotation, position, axis_in_tool));
  }

  const Eigen::Matrix3d rotation;
  const Eigen::Vector3d position;
  const Eigen::Vector3d axis;
};

inline void AxisRowJacobian(const ModelRow& row, const Estimate& estimate,
                            RowJacobian* out) {
  const Eigen::Vector3d k = SignedAxis(row.tool_axis, row.axis_sign);
  const Eigen::Matrix3d& r = estimate.tool_rotation;
  const double s = estimate.offsets[row.offset];
  out->residual = row.rotation * (estimate.tcp_in_flange + s * r * k) +
                  row.position - estimate.pins_in_world[row.pin];
  out->d_tcp = row.rotation;
  out->d_pin = -Eigen::Matrix3d::Identity();
  out->d_rotation = -s * row.rotation * r * Skew(k);
  out->d_offsets.setZero();
  out->d_offsets.col(0) = row.rotation * r * k;
  out->offset_count = 1;
}

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_AXIS_ROW_H_
