// Internal: the tool rotation on SO(3), perturbed on the right.
//
// The rotation R (flange -> tool) is kept as a unit quaternion q = (w, x, y,
// z), Hamilton, scalar first. An update is R Exp(d) with d about the tool's
// own axes (full angle, radians): q (+) d = q * Exp(d), Exp(d) = (cos(|d|/2),
// sin(|d|/2) d / |d|). Ceres' QuaternionManifold perturbs on the left and
// its tangent is not d; this one's tangent is exactly the rotation error the
// covariance and the truth files' Cramer-Rao bounds are about.
#ifndef TCPCAL_SOLVER_INTERNAL_ROTATION_MANIFOLD_H_
#define TCPCAL_SOLVER_INTERNAL_ROTATION_MANIFOLD_H_

#include <ceres/manifold.h>

#include <Eigen/Core>
#include <array>

namespace tcpcal::internal {

class RightQuaternionManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 4; }
  int TangentSize() const override { return 3; }
  // x_plus_delta = x * Exp(delta).
  bool Plus(const double* x, const double* delta,
            double* x_plus_delta) const override;
  // d Plus(x, delta) / d delta at delta = 0: 4x3, row-major.
  bool PlusJacobian(const double* x, double* jacobian) const override;
  // y_minus_x = Log(x^-1 * y), so that Plus(x, Minus(y, x)) = y.
  bool Minus(const double* y, const double* x,
             double* y_minus_x) const override;
  // d Minus(y, x) / d y at y = x: 3x4, row-major.
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

// [v]x, the cross-product matrix: Skew(a) b = a x b.
Eigen::Matrix3d Skew(const Eigen::Vector3d& v);

// The rotation matrix Exp(v) of a rotation vector (axis * angle, radians)
// and its inverse (angle in [0, pi]).
Eigen::Matrix3d ExpSo3(const Eigen::Vector3d& v);
Eigen::Vector3d LogSo3(const Eigen::Matrix3d& r);

// The smallest rotation taking the unit vector from onto the unit vector to
// (about their cross product; a half turn about an axis perpendicular to
// from when they are opposite).
Eigen::Matrix3d MinimalRotation(const Eigen::Vector3d& from,
                                const Eigen::Vector3d& to);

// R and its quaternion (w, x, y, z).
std::array<double, 4> QuaternionFromRotation(const Eigen::Matrix3d& r);
Eigen::Matrix3d RotationFromQuaternion(const double* q);

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_ROTATION_MANIFOLD_H_
