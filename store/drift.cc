#include "store/drift.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace tcpcal {
namespace {

bool LimitOn(double value) { return value > 0; }  // false for NaN too

constexpr double kRadToDeg = 180.0 / M_PI;

Eigen::Matrix3d RotationOf(const v1::ToolFrame& frame) {
  const v1::Quaternion& q = frame.rotation();
  return Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z())
      .normalized()
      .toRotationMatrix();
}

// The orientation's change: d = Log(R_prev^T R_next), about the previous
// frame's tool axes, and |d| over the combined standard deviation about
// d's axis (each record's rotation covariance is about its own tool axes,
// which differ from the previous ones by d only: negligible for a drift).
v1::RotationDrift ComputeRotationDrift(const v1::ToolFrame& previous,
                                       const v1::ToolFrame& next) {
  v1::RotationDrift drift;
  const Eigen::AngleAxisd turn(RotationOf(previous).transpose() *
                               RotationOf(next));
  const Eigen::Vector3d d = turn.angle() * turn.axis();
  drift.set_angle_deg(turn.angle() * kRadToDeg);
  drift.mutable_rotation_deg()->set_x(d.x() * kRadToDeg);
  drift.mutable_rotation_deg()->set_y(d.y() * kRadToDeg);
  drift.mutable_rotation_deg()->set_z(d.z() * kRadToDeg);
  Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
  for (const v1::ToolFrame* f : {&previous, &next}) {
    if (f->rotation_covariance_size() != 9) continue;
    for (int i = 0; i < 9; ++i) c(i / 3, i % 3) += f->rotation_covariance(i);
  }
  if (turn.angle() > 0.0) {
    const double variance = turn.axis().dot(c * turn.axis());
    if (variance > 0.0 && std::isfinite(variance)) {
      drift.set_sigmas(turn.angle() / std::sqrt(variance));
    }
  }
  return drift;
}

}  // namespace

v1::Drift ComputeDrift(const v1::ToolRecord& previous,
                       const v1::ToolRecord& next,
                       const DriftLimitValues& limit) {
  v1::Drift drift;
  drift.set_has_previous(true);
  drift.set_previous_revision(previous.revision());

  const double d[3] = {next.tcp().x() - previous.tcp().x(),
                       next.tcp().y() - previous.tcp().y(),
                       next.tcp().z() - previous.tcp().z()};
  drift.mutable_delta_mm()->set_x(d[0]);
  drift.mutable_delta_mm()->set_y(d[1]);
  drift.mutable_delta_mm()->set_z(d[2]);
  const double distance = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  drift.set_distance_mm(distance);

  // Combined covariance C_prev + C_next, an empty one counting as zero.
  double c[9] = {0};
  bool any_covariance = false;
  for (const v1::ToolRecord* r : {&previous, &next}) {
    if (r->tcp_covariance_size() != 9) continue;
    any_covariance = true;
    for (int i = 0; i < 9; ++i) c[i] += r->tcp_covariance(i);
  }
  double sigmas = 0;
  if (any_covariance && distance > 0) {
    const double u[3] = {d[0] / distance, d[1] / distance, d[2] / distance};
    double variance = 0;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) variance += u[i] * c[3 * i + j] * u[j];
    }
    if (variance > 0 && std::isfinite(variance)) {
      sigmas = distance / std::sqrt(variance);
    }
  }
  drift.set_sigmas(sigmas);

  const bool mm_on = LimitOn(limit.max_mm);
  const bool sigmas_on = LimitOn(limit.max_sigmas);
  drift.set_limit_mm(mm_on ? limit.max_mm : 0);
  drift.set_limit_sigmas(sigmas_on ? limit.max_sigmas : 0);
  drift.set_exceeds_limit((mm_on && distance > limit.max_mm) ||
                          (sigmas_on && sigmas > limit.max_sigmas));
  if (previous.tool_frame().has_rotation() &&
      next.tool_frame().has_rotation()) {
    *drift.mutable_rotation() =
        ComputeRotationDrift(previous.tool_frame(), next.tool_frame());
  }
  return drift;
}

}  // namespace tcpcal
