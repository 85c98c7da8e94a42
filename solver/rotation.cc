#include "solver/rotation.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "solver/limits.h"

namespace tcpcal {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

std::string Format(const char* fmt, double value) {
  char buffer[128];
  std::snprintf(buffer, sizeof(buffer), fmt, value);
  return buffer;
}

bool AllFinite(std::initializer_list<double> values, std::string* error) {
  for (double v : values) {
    if (!std::isfinite(v)) {
      *error = "orientation is not a finite number";
      return false;
    }
  }
  return true;
}

// Euler angles named by names (e.g. "abc"): finite and within kMaxAngleDeg.
bool EulerAnglesUsable(const char* names, std::initializer_list<double> deg,
                       std::string* error) {
  if (!AllFinite(deg, error)) return false;
  int k = 0;
  for (double angle : deg) {
    if (!WithinLimit(angle, kMaxAngleDeg)) {
      char buffer[160];
      std::snprintf(buffer, sizeof(buffer),
                    "%c = %.6g deg is beyond +-%.0f deg (%.0f turns): not an "
                    "angle a controller logs",
                    names[k], angle, kMaxAngleDeg, kMaxAngleTurns);
      *error = buffer;
      return false;
    }
    ++k;
  }
  return true;
}

// R = Rz(z) * Ry(y) * Rx(x), angles in degrees.
Eigen::Matrix3d EulerZyxDeg(double z_deg, double y_deg, double x_deg) {
  return (Eigen::AngleAxisd(z_deg * kDegToRad, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(y_deg * kDegToRad, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(x_deg * kDegToRad, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

}  // namespace

bool RotationFromQuaternion(double w, double x, double y, double z,
                            Eigen::Matrix3d* rotation, std::string* error) {
  if (!AllFinite({w, x, y, z}, error)) return false;
  const double norm = std::sqrt(w * w + x * x + y * y + z * z);
  if (norm == 0.0) {
    *error = "quaternion norm 0: not a rotation";
    return false;
  }
  if (!(std::abs(norm - 1.0) <= kQuaternionNormTolerance)) {
    *error = Format("quaternion norm %.6g, expected 1", norm) +
             Format(" (within %g)", kQuaternionNormTolerance);
    return false;
  }
  *rotation = Eigen::Quaterniond(w, x, y, z).normalized().toRotationMatrix();
  return true;
}

bool RotationFromKukaAbc(double a_deg, double b_deg, double c_deg,
                         Eigen::Matrix3d* rotation, std::string* error) {
  if (!EulerAnglesUsable("abc", {a_deg, b_deg, c_deg}, error)) return false;
  *rotation = EulerZyxDeg(a_deg, b_deg, c_deg);
  return true;
}

bool RotationFromFanucWpr(double w_deg, double p_deg, double r_deg,
                          Eigen::Matrix3d* rotation, std::string* error) {
  if (!EulerAnglesUsable("wpr", {w_deg, p_deg, r_deg}, error)) return false;
  *rotation = EulerZyxDeg(r_deg, p_deg, w_deg);
  return true;
}

bool RotationFromRotationVector(double rx, double ry, double rz,
                                Eigen::Matrix3d* rotation, std::string* error) {
  if (!AllFinite({rx, ry, rz}, error)) return false;
  // Beyond the bound sin and cos are noise, and at 1e241 rad the norm
  // overflowed into a NaN rotation.
  const Eigen::Vector3d v(rx, ry, rz);
  // stableNorm: 1e241 rad would make the plain norm infinite.
  const double norm = v.stableNorm();
  if (!(norm <= kMaxAngleRad)) {
    *error =
        Format("rotation vector angle %.6g rad", norm) +
        Format(" is beyond %.0f rad", kMaxAngleRad) +
        Format(" (%.0f turns): not an angle a controller logs", kMaxAngleTurns);
    return false;
  }
  const double angle = v.norm();
  *rotation = angle == 0.0
                  ? Eigen::Matrix3d::Identity()
                  : Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
  return true;
}

bool RotationFromMatrix(const double row_major[9], Eigen::Matrix3d* rotation,
                        std::string* error) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(row_major[i])) {
      *error = "rotation matrix is not finite";
      return false;
    }
    m(i / 3, i % 3) = row_major[i];
  }
  const double orthonormality_error =
      (m.transpose() * m - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double det = m.determinant();
  // Negated comparisons: entries beyond ~1e154 overflow R^T R into a NaN,
  // which fails every comparison.
  if (!(orthonormality_error <= kRotationMatrixTolerance) ||
      !(std::abs(det - 1.0) <= kRotationMatrixTolerance)) {
    *error = Format("not a rotation matrix (determinant %.6g", det) +
             Format(", max |R^T R - I| %.3g", orthonormality_error) +
             Format("; tolerance %g)", kRotationMatrixTolerance);
    return false;
  }
  // Project onto SO(3) so that small rounding does not leak into the solve.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(
      m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  *rotation = svd.matrixU() * svd.matrixV().transpose();
  return true;
}

double AngleBetweenDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c =
      std::clamp(((a.transpose() * b).trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c) / kDegToRad;
}

}  // namespace tcpcal
