// Internal: the rows of the frame model at an estimate, with their
// derivatives: what the frame stages (frame_start.h, frame_fit.h,
// frame_summary.h) share. Each orientation row kind has its maths and its
// Ceres functor in its own file (axis_row.h, plane_row.h, jog_row.h); the
// touch rows' are pivot_model.h's and base_tool.h's.
//
// The unknowns, in the order of the dense information matrix (FrameLayout):
// t (3), the pins (3 each), the rotation error d (3, about the tool's own
// axes: R Exp(d)), the rows' offsets (1 per axis or jog row, 2 per plane
// row).
#ifndef TCPCAL_SOLVER_INTERNAL_FRAME_ROWS_H_
#define TCPCAL_SOLVER_INTERNAL_FRAME_ROWS_H_

#include <Eigen/Core>
#include <vector>

#include "solver/internal/fit_state.h"
#include "solver/internal/model.h"

namespace tcpcal::internal {

// One row's residual (3 numbers, mm, world frame) and its derivatives.
struct RowJacobian {
  Eigen::Vector3d residual = Eigen::Vector3d::Zero();
  Eigen::Matrix3d d_tcp = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d d_pin = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d d_rotation = Eigen::Matrix3d::Zero();
  Eigen::Matrix<double, 3, 2> d_offsets = Eigen::Matrix<double, 3, 2>::Zero();
  int offset_count = 0;
};

// The signed unit vector of a row's tool axis, tool frame.
inline Eigen::Vector3d SignedAxis(int axis, int sign) {
  Eigen::Vector3d k = Eigen::Vector3d::Zero();
  k[axis] = sign;
  return k;
}

// Row i at the estimate: residual and derivatives (every row kind).
void FrameRowJacobian(const ModelData& data, int row, const Estimate& estimate,
                      RowJacobian* out);

// |residual| per row into *norms.
void FrameNorms(const ModelData& data, const Estimate& estimate,
                std::vector<double>* norms);

// Where each unknown sits in the dense vector.
struct FrameLayout {
  int pins = 0;
  int offsets = 0;
  int pin(int g) const { return 3 + 3 * g; }
  int rotation() const { return 3 + 3 * pins; }
  int offset(int k) const { return 6 + 3 * pins + k; }
  int size() const { return 6 + 3 * pins + offsets; }
};

inline FrameLayout LayoutOf(const ModelData& data) {
  return FrameLayout{data.pin_count, data.offset_count};
}

// Row i's Jacobian as a 3 x layout.size() block into *j.
void DenseRowJacobian(const ModelData& data, const FrameLayout& layout, int row,
                      const RowJacobian& rj, Eigen::MatrixXd* j);

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_FRAME_ROWS_H_
