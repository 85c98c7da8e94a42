#include "solver/kinematics.h"

#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <string>

#include "solver/limits.h"

namespace tcpcal {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
// Slack of the limit check: a limit given in degrees and a value logged in
// degrees may differ by rounding after the conversion to radians.
constexpr double kLimitSlackRad = 1e-9;
constexpr double kUnitTolerance = 1e-9;

std::string Format(const char* format, double a, double b = 0.0, double c = 0.0,
                   double d = 0.0) {
  char buffer[160];
  std::snprintf(buffer, sizeof(buffer), format, a, b, c, d);
  return buffer;
}

std::string JointLabel(const KinematicChain& chain, int i) {
  std::string label = "joint " + std::to_string(i + 1);
  if (!chain.joints[i].name.empty()) {
    label += " ('" + chain.joints[i].name + "')";
  }
  return label;
}

bool MotionIsValid(const RigidMotion& m, std::string* what) {
  if (!m.rotation.allFinite() || !m.translation_mm.allFinite()) {
    *what = "is not finite";
    return false;
  }
  if (!(m.translation_mm.cwiseAbs().maxCoeff() <= kMaxWorldCoordinateMm)) {
    *what =
        Format("translation (%.6g, %.6g, %.6g) mm", m.translation_mm.x(),
               m.translation_mm.y(), m.translation_mm.z()) +
        Format(" is beyond +-%.6g mm per coordinate", kMaxWorldCoordinateMm);
    return false;
  }
  // Entries beyond 1 could overflow R^T R into a NaN that passes the
  // comparisons below.
  if (!(m.rotation.cwiseAbs().maxCoeff() <= 1.0 + kUnitTolerance)) {
    *what = "rotation is not a rotation matrix";
    return false;
  }
  const double orthonormal =
      (m.rotation.transpose() * m.rotation - Eigen::Matrix3d::Identity())
          .cwiseAbs()
          .maxCoeff();
  if (!(orthonormal <= kUnitTolerance) ||
      !(std::abs(m.rotation.determinant() - 1.0) <= kUnitTolerance)) {
    *what = "rotation is not a rotation matrix";
    return false;
  }
  return true;
}

// R = R * Rot(u, angle) (Rodrigues), p unchanged.
inline void RotateAbout(const Eigen::Vector3d& u, double angle,
                        Eigen::Matrix3d* r) {
  const double s = std::sin(angle);
  const double c = std::cos(angle);
  const double v = 1.0 - c;
  const double x = u.x(), y = u.y(), z = u.z();
  Eigen::Matrix3d rot;
  rot << c + x * x * v, x * y * v - z * s, x * z * v + y * s,  //
      y * x * v + z * s, c + y * y * v, y * z * v - x * s,     //
      z * x * v - y * s, z * y * v + x * s, c + z * z * v;
  *r = (*r * rot).eval();
}

}  // namespace

bool KinematicChain::IsValid(std::string* error) const {
  if (joints.empty()) {
    *error = "the chain has no joints";
    return false;
  }
  std::string what;
  for (size_t i = 0; i < joints.size(); ++i) {
    const KinematicJoint& j = joints[i];
    const std::string label = JointLabel(*this, static_cast<int>(i));
    if (!MotionIsValid(j.parent_from_joint, &what)) {
      *error = label + ": parent_from_joint " + what;
      return false;
    }
    if (!j.axis.allFinite() ||
        !(std::abs(j.axis.norm() - 1.0) <= kUnitTolerance)) {
      *error = label + ": axis is not a unit vector";
      return false;
    }
    if (!std::isfinite(j.offset_rad)) {
      *error = label + ": offset is not finite";
      return false;
    }
    if (!WithinLimit(j.offset_rad, kMaxAngleRad)) {
      *error = label + Format(
                           ": offset %.6g rad is beyond +-%.0f rad (%.0f "
                           "turns)",
                           j.offset_rad, kMaxAngleRad, kMaxAngleTurns);
      return false;
    }
    if (j.has_limits &&
        (!std::isfinite(j.lower_rad) || !std::isfinite(j.upper_rad) ||
         j.lower_rad > j.upper_rad)) {
      *error = label + Format(": limits [%.6g, %.6g] rad are not an interval",
                              j.lower_rad, j.upper_rad);
      return false;
    }
  }
  if (!MotionIsValid(joint_from_flange, &what)) {
    *error = "joint_from_flange " + what;
    return false;
  }
  const int n = static_cast<int>(joints.size());
  for (const KinematicCoupling& c : couplings) {
    if (c.joint < 0 || c.joint >= n || c.source < 0 || c.source >= n) {
      *error = "coupling of joint " + std::to_string(c.joint + 1) +
               " with joint " + std::to_string(c.source + 1) +
               ": the chain has joints 1.." + std::to_string(n);
      return false;
    }
    if (c.joint == c.source) {
      *error =
          "coupling of joint " + std::to_string(c.joint + 1) + " with itself";
      return false;
    }
    if (!std::isfinite(c.factor)) {
      *error = "coupling of joint " + std::to_string(c.joint + 1) +
               ": factor is not finite";
      return false;
    }
  }
  return true;
}

bool ModelJointValues(const KinematicChain& chain, const double* logged,
                      int count, double* model, JointValueError* error) {
  const int n = static_cast<int>(chain.joints.size());
  if (count != n) {
    if (error != nullptr) {
      error->joint = -1;
      error->message = std::to_string(count) + " joint value" +
                       (count == 1 ? "" : "s") + ", the robot model" +
                       (chain.name.empty() ? "" : " '" + chain.name + "'") +
                       " has " + std::to_string(n) + " joints";
    }
    return false;
  }
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(logged[i])) {
      if (error != nullptr) {
        error->joint = i;
        error->message = "not a finite number";
      }
      return false;
    }
    model[i] = logged[i];
  }
  for (const KinematicCoupling& c : chain.couplings) {
    model[c.joint] += c.factor * logged[c.source];
  }
  for (int i = 0; i < n; ++i) {
    // Beyond it a value keeps too few digits of its fraction of a turn for
    // sin and cos to mean anything (solver/limits.h); NaN fails too.
    if (!WithinLimit(model[i], kMaxAngleRad)) {
      if (error != nullptr) {
        error->joint = i;
        error->message = Format("%.6g rad", model[i]) +
                         (model[i] != logged[i] ? " after couplings" : "") +
                         Format(" is beyond +-%.0f rad (%.0f turns) for ",
                                kMaxAngleRad, kMaxAngleTurns) +
                         JointLabel(chain, i);
      }
      return false;
    }
    const KinematicJoint& j = chain.joints[i];
    if (!j.has_limits) continue;
    if (model[i] < j.lower_rad - kLimitSlackRad ||
        model[i] > j.upper_rad + kLimitSlackRad) {
      if (error != nullptr) {
        error->joint = i;
        error->message =
            Format("%.6g deg (%.6g rad)", model[i] * kRadToDeg, model[i]) +
            (model[i] != logged[i] ? " after couplings" : "") +
            " is outside the limits " +
            Format("[%.6g, %.6g] deg", j.lower_rad * kRadToDeg,
                   j.upper_rad * kRadToDeg) +
            " of " + JointLabel(chain, i);
      }
      return false;
    }
  }
  return true;
}

void ForwardKinematics(const KinematicChain& chain, const double* q,
                       Eigen::Matrix3d* world_from_flange_rotation,
                       Eigen::Vector3d* flange_in_world_mm) {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  const size_t n = chain.joints.size();
  for (size_t i = 0; i < n; ++i) {
    const KinematicJoint& j = chain.joints[i];
    p += r * j.parent_from_joint.translation_mm;
    r = (r * j.parent_from_joint.rotation).eval();
    RotateAbout(j.axis, q[i] + j.offset_rad, &r);
  }
  *flange_in_world_mm = p + r * chain.joint_from_flange.translation_mm;
  *world_from_flange_rotation = r * chain.joint_from_flange.rotation;
}

}  // namespace tcpcal
