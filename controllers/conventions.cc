#include "controllers/conventions.h"

#include <cmath>

namespace tcpcal {
namespace controllers {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

// Maps an angle in degrees to (-180, 180], and -0 to 0.
double Wrap180(double deg) {
  double wrapped = std::remainder(deg, 360.0);  // [-180, 180]
  if (wrapped <= -180.0) wrapped += 360.0;
  return wrapped == 0.0 ? 0.0 : wrapped;
}

}  // namespace

EulerZyxDeg EulerZyxDegFromRotation(const Eigen::Matrix3d& r) {
  // R = Rz(z) Ry(y) Rx(x): first column (cz cy, sz cy, -sy), last row
  // (-sy, cy sx, cy cx). atan2 with cos(y) = hypot(...) >= 0 keeps y in
  // [-90, 90] (the other solution, 180 - y, is never chosen) and is
  // accurate near +-90 where asin is not.
  const double cos_y = std::hypot(r(0, 0), r(1, 0));
  EulerZyxDeg e;
  e.y = std::atan2(-r(2, 0), cos_y) * kRadToDeg;
  if (cos_y > kEulerSingularCosine) {
    e.z = std::atan2(r(1, 0), r(0, 0)) * kRadToDeg;
    e.x = std::atan2(r(2, 1), r(2, 2)) * kRadToDeg;
  } else {
    // y = +-90: R's second column is (sin(x -+ z)..., cos(x -+ z), 0) up to
    // sign; with x = 0 it is (-sin z, cos z, 0) in both cases.
    e.z = std::atan2(-r(0, 1), r(1, 1)) * kRadToDeg;
    e.x = 0.0;
  }
  e.z = Wrap180(e.z);
  e.x = Wrap180(e.x);
  if (e.y == 0.0) e.y = 0.0;  // no -0
  return e;
}

Eigen::Quaterniond CanonicalQuaternion(const Eigen::Matrix3d& rotation) {
  Eigen::Quaterniond q(rotation);
  q.normalize();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return q;
}

Eigen::Vector3d RotationVectorFromRotation(const Eigen::Matrix3d& rotation) {
  const Eigen::AngleAxisd aa(CanonicalQuaternion(rotation));
  return aa.axis() * aa.angle();
}

}  // namespace controllers
}  // namespace tcpcal
