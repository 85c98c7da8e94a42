// Internal: a plane row (`xy+y`, `xz-x`, ...), KUKA ABC 2-Point's second
// point.
//
// A point in a plane of the tool frame through the TCP, on the plane's named
// side, touches the group's pin. With a = the named side's signed axis
// (`xy+y`: +e_y) and b the plane's other axis (e_x), the point is
// m = u a + v b (u > 0, v of either sign) in the tool frame:
//
//     e_i = R_i (t + R m) + p_i - q_g     (mm, world frame)
//
//     de/dt = R_i,  de/dq = -I,  de/dd = -R_i R [m]x,
//     de/du = R_i R a,  de/dv = R_i R b.
//
// Alone it does not give an axis; with one taught axis in its plane (and a
// named side other than that axis) it fixes the spin about it.
#ifndef TCPCAL_SOLVER_INTERNAL_PLANE_ROW_H_
#define TCPCAL_SOLVER_INTERNAL_PLANE_ROW_H_

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/Core>

#include "solver/internal/frame_rows.h"
#include "solver/internal/rotation_manifold.h"

namespace tcpcal::internal {

// Ceres residual of a plane row; parameters t (3), q (3), the rotation
// (quaternion w, x, y, z; 4) and (u, v) (2); 3 residuals, mm, world frame.
struct PlaneResidual {
  PlaneResidual(const Eigen::Matrix3d& world_from_flange_rotation,
                const Eigen::Vector3d& flange_in_world,
                const Eigen::Vector3d& side_in_tool,
                const Eigen::Vector3d& other_in_tool)
      : rotation(world_from_flange_rotation),
        position(flange_in_world),
        side(side_in_tool),
        other(other_in_tool) {}

  template <typename T>
  bool operator()(const T* tcp_in_flange, const T* pin_in_world,
                  const T* tool_rotation, const T* uv, T* residual) const {
    const T m[3] = {uv[0] * side[0] + uv[1] * other[0],
                    uv[0] * side[1] + uv[1] * other[1],
                    uv[0] * side[2] + uv[1] * other[2]};
    T m_in_flange[3];
    ceres::QuaternionRotatePoint(tool_rotation, m, m_in_flange);
    T point[3];
    for (int c = 0; c < 3; ++c) point[c] = tcp_in_flange[c] + m_in_flange[c];
    for (int r = 0; r < 3; ++r) {
      residual[r] = rotation(r, 0) * point[0] + rotation(r, 1) * point[1] +
                    rotation(r, 2) * point[2] + position[r] - pin_in_world[r];
    }
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Matrix3d& rotation,
                                     const Eigen::Vector3d& position,
                                     const Eigen::Vector3d& side_in_tool,
                                     const Eigen::Vector3d& other_in_tool) {
    return new ceres::AutoDiffCostFunction<PlaneResidual, 3, 3, 3, 4, 2>(
        new PlaneResidual(rotation, position, side_in_tool, other_in_tool));
  }

  const Eigen::Matrix3d rotation;
  const Eigen::Vector3d position;
  const Eigen::Vector3d side;
  const Eigen::Vector3d other;
};

inline void PlaneRowJacobian(const ModelRow& row, const Estimate& estimate,
                             RowJacobian* out) {
  const Eigen::Vector3d a = SignedAxis(row.tool_axis, row.axis_sign);
  const Eigen::Vector3d b = SignedAxis(row.other_axis, 1);
  const Eigen::Matrix3d& r = estimate.tool_rotation;
  const double u = estimate.offsets[row.offset];
  const double v = estimate.offsets[row.offset + 1];
  const Eigen::Vector3d m = u * a + v * b;
  out->residual = row.rotation * (estimate.tcp_in_flange + r * m) +
                  row.position - estimate.pins_in_world[row.pin];
  out->d_tcp = row.rotation;
  out->d_pin = -Eigen::Matrix3d::Identity();
  out->d_rotation = -row.rotation * r * Skew(m);
  out->d_offsets.col(0) = row.rotation * r * a;
  out->d_offsets.col(1) = row.rotation * r * b;
  out->offset_count = 2;
}

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_PLANE_ROW_H_
