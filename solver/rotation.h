// Conversions from the controllers' orientation conventions to rotation
// matrices, with the validation the approach-log format demands. Each
// function returns false and fills *error with a message a cell engineer can
// act on when the input is not a rotation.
#ifndef TCPCAL_SOLVER_ROTATION_H_
#define TCPCAL_SOLVER_ROTATION_H_

#include <Eigen/Core>
#include <string>

namespace tcpcal {

// A quaternion whose norm is off 1 by more than this is refused.
inline constexpr double kQuaternionNormTolerance = 1e-3;
// A matrix whose R^T R - I or det - 1 exceeds this (max-abs) is refused.
inline constexpr double kRotationMatrixTolerance = 1e-6;

// Hamilton quaternion, scalar first. Normalised after the norm check.
bool RotationFromQuaternion(double w, double x, double y, double z,
                            Eigen::Matrix3d* rotation, std::string* error);

// KUKA A,B,C in degrees: R = Rz(a) * Ry(b) * Rx(c).
bool RotationFromKukaAbc(double a_deg, double b_deg, double c_deg,
                         Eigen::Matrix3d* rotation, std::string* error);

// FANUC W,P,R in degrees: R = Rz(r) * Ry(p) * Rx(w).
bool RotationFromFanucWpr(double w_deg, double p_deg, double r_deg,
                          Eigen::Matrix3d* rotation, std::string* error);

// Rotation vector (axis * angle), radians.
bool RotationFromRotationVector(double rx, double ry, double rz,
                                Eigen::Matrix3d* rotation, std::string* error);

// Row-major 3x3 matrix; must be orthonormal with det +1 within
// kRotationMatrixTolerance. The result is re-orthonormalised.
bool RotationFromMatrix(const double row_major[9], Eigen::Matrix3d* rotation,
                        std::string* error);

// Angle of the relative rotation a^T b, degrees, in [0, 180].
double AngleBetweenDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

}  // namespace tcpcal

#endif  // TCPCAL_SOLVER_ROTATION_H_
