// The controllers' orientation conventions, from a rotation matrix: the
// inverses of solver/rotation.h's conversions (which the imports use). Each
// picks, where a convention leaves a choice, the representative away from
// its singular or ambiguous range.
#ifndef TCPCAL_CONTROLLERS_CONVENTIONS_H_
#define TCPCAL_CONTROLLERS_CONVENTIONS_H_

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace tcpcal {
namespace controllers {

// Below this cos(Y) (Y the middle angle, within 6e-7 degree of +-90) the
// Z-Y-X angles are taken as singular: Z and X turn about the same axis, only
// their sum (Y = -90) or difference (Y = +90) is defined, X is set to 0 and
// Z carries the whole turn. Setting X to 0 there moves the rotation by at
// most cos(Y) rad; the general formulas lose about 1e-16 / cos(Y) rad; the
// threshold sqrt(1e-16) keeps both below 1e-8 rad (6e-7 degree).
inline constexpr double kEulerSingularCosine = 1e-8;

// Z-Y-X angles in degrees with R = Rz(z) Ry(y) Rx(x): KUKA's A, B, C is
// (z, y, x) and FANUC's W, P, R is (x, y, z). y in [-90, 90], z and x in
// (-180, 180]; at the singularity (above) x = 0.
struct EulerZyxDeg {
  double z = 0.0;
  double y = 0.0;
  double x = 0.0;
};
EulerZyxDeg EulerZyxDegFromRotation(const Eigen::Matrix3d& rotation);

// Unit quaternion with a non-negative scalar part (ABB's q1 >= 0).
Eigen::Quaterniond CanonicalQuaternion(const Eigen::Matrix3d& rotation);

// Rotation vector (axis * angle, radians, angle in [0, pi]): UR's rx, ry,
// rz. At an angle of pi both signs are the same rotation; the one given is
// Eigen's, from the quaternion (robust near pi).
Eigen::Vector3d RotationVectorFromRotation(const Eigen::Matrix3d& rotation);

}  // namespace controllers
}  // namespace tcpcal

#endif  // TCPCAL_CONTROLLERS_CONVENTIONS_H_
