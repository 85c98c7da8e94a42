#include "solver/internal/rotation_manifold.h"

#include <Eigen/Geometry>
#include <cmath>

namespace tcpcal::internal {
namespace {

Eigen::Quaterniond Quat(const double* q) {
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]);
}

void Store(const Eigen::Quaterniond& q, double* out) {
  out[0] = q.w();
  out[1] = q.x();
  out[2] = q.y();
  out[3] = q.z();
}

Eigen::Quaterniond ExpQuaternion(const Eigen::Vector3d& d) {
  const double angle = d.norm();
  if (angle < 1e-12) {
    // First order; exact to rounding at this size.
    return Eigen::Quaterniond(1.0, 0.5 * d.x(), 0.5 * d.y(), 0.5 * d.z())
        .normalized();
  }
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, d / angle));
}

}  // namespace

bool RightQuaternionManifold::Plus(const double* x, const double* delta,
                                   double* x_plus_delta) const {
  const Eigen::Vector3d d(delta[0], delta[1], delta[2]);
  Store((Quat(x) * ExpQuaternion(d)).normalized(), x_plus_delta);
  return true;
}

bool RightQuaternionManifold::PlusJacobian(const double* x,
                                           double* jacobian) const {
  // q * (1, d / 2): the scalar part moves by -q_v . d / 2, the vector part
  // by (w I + [q_v]x) d / 2.
  const double w = x[0], a = x[1], b = x[2], c = x[3];
  const double j[12] = {-a, -b, -c,  //
                        w,  -c, b,   //
                        c,  w,  -a,  //
                        -b, a,  w};
  for (int k = 0; k < 12; ++k) jacobian[k] = 0.5 * j[k];
  return true;
}

bool RightQuaternionManifold::Minus(const double* y, const double* x,
                                    double* y_minus_x) const {
  Eigen::Quaterniond e = Quat(x).conjugate() * Quat(y);
  if (e.w() < 0.0) e.coeffs() = -e.coeffs();
  const Eigen::AngleAxisd aa(e.normalized());
  const Eigen::Vector3d v = aa.angle() * aa.axis();
  y_minus_x[0] = v.x();
  y_minus_x[1] = v.y();
  y_minus_x[2] = v.z();
  return true;
}

bool RightQuaternionManifold::MinusJacobian(const double* x,
                                            double* jacobian) const {
  // The left inverse of PlusJacobian (its columns are orthogonal, of norm
  // 1/2): 2 * (unscaled PlusJacobian)^T.
  const double w = x[0], a = x[1], b = x[2], c = x[3];
  const double j[12] = {-a, w,  c,  -b,  //
                        -b, -c, w,  a,   //
                        -c, b,  -a, w};
  for (int k = 0; k < 12; ++k) jacobian[k] = 2.0 * j[k];
  return true;
}

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return s;
}

Eigen::Matrix3d ExpSo3(const Eigen::Vector3d& v) {
  return ExpQuaternion(v).toRotationMatrix();
}

Eigen::Vector3d LogSo3(const Eigen::Matrix3d& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

Eigen::Matrix3d MinimalRotation(const Eigen::Vector3d& from,
                                const Eigen::Vector3d& to) {
  return Eigen::Quaterniond::FromTwoVectors(from, to).toRotationMatrix();
}

std::array<double, 4> QuaternionFromRotation(const Eigen::Matrix3d& r) {
  Eigen::Quaterniond q(r);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return {q.w(), q.x(), q.y(), q.z()};
}

Eigen::Matrix3d RotationFromQuaternion(const double* q) {
  return Quat(q).normalized().toRotationMatrix();
}

}  // namespace tcpcal::internal
