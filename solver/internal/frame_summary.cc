#include "solver/internal/frame_summary.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "solver/internal/frame_information.h"
#include "solver/internal/frame_rows.h"
#include "solver/internal/observability.h"
#include "solver/internal/robust_fit.h"
#include "solver/internal/rotation_manifold.h"
#include "solver/internal/validation.h"

namespace tcpcal::internal {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
// A rotation eigenvalue below this fraction of the largest is no
// information at all (the spin of a 5D tool is exactly zero).
constexpr double kNullEigenvalueRatio = 1e-8;
constexpr char kAxisNames[] = "xyz";

// Per row: rho'(|r|^2) of its Ceres residual (jogs in touch units), 0 for
// a row left out; 1 everywhere without a loss.
std::vector<double> FinalWeights(const FitState& fit, double sigma) {
  const ModelData& data = fit.model->data();
  std::vector<double> w(fit.pose_count, 1.0);
  if (fit.loss == nullptr) return w;
  for (int i = 0; i < fit.pose_count; ++i) {
    if (fit.excluded[i]) {
      w[i] = 0.0;
      continue;
    }
    double r = fit.norms[i];
    if (!IsTouchingRow(data.rows[i].kind)) r *= sigma / fit.jog_sigma;
    w[i] = LossWeight(fit.loss.get(), r * r);
  }
  return w;
}

Eigen::Vector3d Canonical(Eigen::Vector3d v) {
  int big = 0;
  v.cwiseAbs().maxCoeff(&big);
  return v[big] < 0.0 ? -v : v;
}

// The spin of a 5D tool by the convention: the minimal rotation taking the
// flange's axis k onto the taught one; plane rows keep their points.
void SpinByConvention(const ModelData& data, int k0, Estimate* e) {
  const Eigen::Matrix3d old = e->tool_rotation;
  const Eigen::Vector3d k = SignedAxis(k0, 1);
  e->tool_rotation = MinimalRotation(k, (old * k).normalized());
  const Eigen::Matrix3d turn = e->tool_rotation.transpose() * old;
  for (const ModelRow& row : data.rows) {
    if (row.kind != RowKind::kPlane) continue;
    const Eigen::Vector3d a = SignedAxis(row.tool_axis, row.axis_sign);
    const Eigen::Vector3d b = SignedAxis(row.other_axis, 1);
    const Eigen::Vector3d m =
        turn * (e->offsets[row.offset] * a + e->offsets[row.offset + 1] * b);
    e->offsets[row.offset] = m.dot(a);
    e->offsets[row.offset + 1] = m.dot(b);
  }
}

// An inlier orientation row whose offset contradicts its role, or -1.
int RowAgainstItsRole(const FitState& fit, double* offset) {
  const ModelData& data = fit.model->data();
  for (int i = 0; i < fit.pose_count; ++i) {
    const ModelRow& row = data.rows[i];
    if (!IsOrientationRow(row.kind) || fit.outlier[i]) continue;
    *offset = fit.estimate.offsets[row.offset];
    if (!(*offset > 0.0)) return i;
  }
  return -1;
}

std::string RoleOf(const ModelRow& row) {
  const char sign = row.axis_sign > 0 ? '+' : '-';
  const char axis = kAxisNames[row.tool_axis];
  switch (row.kind) {
    case RowKind::kAxis:
      return Printf("axis%c%c", sign, axis);
    case RowKind::kJog:
      return Printf("jog%c%c", sign, axis);
    case RowKind::kPlane: {
      const int lo = std::min(row.tool_axis, row.other_axis);
      const int hi = std::max(row.tool_axis, row.other_axis);
      return Printf("%c%c%c%c", kAxisNames[lo], kAxisNames[hi], sign, axis);
    }
    default:
      return "tool";
  }
}

// The rotation's observability into *frame; true when the spin of the one
// taught axis is the only free rotation (exactly free).
bool AnalyseRotation(const Eigen::Matrix3d& information, double max_stddev_rad,
                     bool sigma_known, int single_axis, ToolFrameResult* frame,
                     bool* spin_only) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
  eigen.computeDirect(information);
  const double largest = std::max(eigen.eigenvalues()[2], 0.0);
  bool only_spin = true;
  int free = 0;
  for (int k = 0; k < 3; ++k) {
    const double lambda = eigen.eigenvalues()[k];
    const bool null = !(lambda > kNullEigenvalueRatio * largest);
    const bool poor =
        sigma_known && !null && 1.0 / std::sqrt(lambda) > max_stddev_rad;
    if (!null && !poor) continue;
    const Eigen::Vector3d v = Canonical(eigen.eigenvectors().col(k));
    ++free;
    const bool is_spin =
        null && single_axis >= 0 && std::abs(v[single_axis]) > 0.999;
    only_spin = only_spin && is_spin;
    frame->unobservable_axes_in_tool.push_back(
        is_spin ? SignedAxis(single_axis, 1) : v);
  }
  *spin_only = free == 1 && only_spin;
  return free == 0;
}

void ReportResiduals(const FitState& fit, SolveResult* result) {
  const ModelData& data = fit.model->data();
  result->tcp_in_flange = fit.estimate.tcp_in_flange;
  result->residual_mm = fit.norms;
  result->is_outlier = fit.outlier;
  double sum_squared = 0.0, sum = 0.0;
  int touches = 0;
  for (int i = 0; i < fit.pose_count; ++i) {
    if (fit.outlier[i]) {
      result->outliers.push_back(i);
      continue;
    }
    ++result->inlier_count;
    if (!IsTouchingRow(data.rows[i].kind)) continue;
    ++touches;
    sum_squared += fit.norms[i] * fit.norms[i];
    sum += fit.norms[i];
    result->max_residual_mm = std::max(result->max_residual_mm, fit.norms[i]);
  }
  if (touches > 0) {
    result->rms_residual_mm = std::sqrt(sum_squared / touches);
    result->mean_residual_mm = sum / touches;
  }
}

std::string FrameMessage(const ToolFrameResult& frame, const FitState& fit,
                         bool spin_only) {
  if (frame.unobservable_axes_in_tool.empty()) {
    return "tool frame determined";
  }
  if (fit.sign_open) {
    const char k = kAxisNames[fit.single_axis];
    return Printf(
        "only the tool's %c axis is taught, and the plane rows name the side "
        "of that axis only: the other axes' sign is open (two frames half a "
        "turn about %c apart fit); name the side of another axis (a plane "
        "row such as %s) or teach a second axis",
        k, k, fit.single_axis == 2 ? "xz+x" : "xz+z");
  }
  if (spin_only) {
    const char k = kAxisNames[fit.single_axis];
    if (fit.model->data().free_spin) {
      return Printf(
          "5D tool (free spin): the %c axis is taught; the spin about it is "
          "the convention's (the rotation closest to the flange's)",
          k);
    }
    return Printf(
        "only the tool's %c axis is taught: the spin about it is not "
        "determined and is fixed by the convention (the minimal rotation "
        "taking the flange's %c axis onto it). Teach a second axis (an axis, "
        "jog or plane row), or say the tool is 5D on purpose (free spin)",
        k, k);
  }
  const Eigen::Vector3d& u = frame.unobservable_axes_in_tool.front();
  return Printf(
      "the rotation about (%.4f, %.4f, %.4f) in the tool frame is not "
      "determined (its standard deviation is above the limit): the taught "
      "axes are nearly parallel, or their points too close to the TCP; teach "
      "axes at right angles with points 50 mm or more from the TCP",
      u.x(), u.y(), u.z());
}

}  // namespace

bool SummariseFrame(const SolveOptions& options, FitState* fit,
                    SolveResult* result) {
  const ModelData& data = fit->model->data();
  Estimate& e = fit->estimate;
  const bool sigma_known = fit->sigma >= 0.0;
  const double sigma = sigma_known && fit->sigma > 0.0
                           ? fit->sigma
                           : std::max(fit->sigma_hat, 1e-6);
  const std::vector<double> weights = FinalWeights(*fit, sigma);
  result->sigma_estimated = !fit->sigma_given;

  std::optional<FrameLinearisation> lin;
  lin.emplace(data, e);
  Eigen::MatrixXd h = lin->Information(weights, 1, sigma, fit->jog_sigma);
  const FrameLayout layout = lin->layout();

  // The TCP, as for the TCP alone (in unit-weight terms).
  double scale = 0.0;
  for (int i = 0; i < fit->pose_count; ++i) {
    if (IsTouchingRow(data.rows[i].kind) &&
        data.rows[i].kind != RowKind::kReference) {
      scale += weights[i];
    }
  }
  const Observability tcp_observability = Analyse(
      MarginalInformation(h, 0) * sigma * sigma, scale, options.rank_tolerance);
  result->singular_values = tcp_observability.singular_values;
  result->condition_number = tcp_observability.condition_number;
  if (!tcp_observability.unobservable.empty()) {
    ReportUnderdetermined(tcp_observability, fit->tool_poses, true, result);
    return false;
  }

  // The rotation.
  ToolFrameResult frame;
  bool spin_only = false;
  const bool determined = AnalyseRotation(
      MarginalInformation(h, layout.rotation()),
      options.max_rotation_stddev_deg / kRadToDeg, sigma_known,
      fit->sign_open ? -1 : fit->single_axis, &frame, &spin_only);
  bool determined_now = determined;
  if (fit->sign_open) {
    // Locally determined, but a half turn about the taught axis fits too.
    if (frame.unobservable_axes_in_tool.empty()) {
      frame.unobservable_axes_in_tool.push_back(
          SignedAxis(fit->single_axis, 1));
    }
    determined_now = false;
  }
  if (spin_only) {
    SpinByConvention(data, fit->single_axis, &e);
    lin.emplace(data, e);
    h = lin->Information(weights, 1, sigma, fit->jog_sigma);
  }
  double offset = 0.0;
  const int against = RowAgainstItsRole(*fit, &offset);
  if (against >= 0) {
    const ModelRow& row = data.rows[against];
    Refuse(Printf("pose %d (%s) contradicts its role: at the fit its point "
                  "lies %.2f mm on the other side (%s); check the row's role "
                  "or re-record it",
                  against, RoleOf(row).c_str(), -offset,
                  row.kind == RowKind::kJog
                      ? "the robot moved against the named direction"
                      : "the named side is the opposite one"),
           result);
    return false;
  }
  frame.status =
      determined_now || (spin_only && data.free_spin && !fit->sign_open)
          ? SolveStatus::kOk
          : SolveStatus::kUnderdetermined;
  frame.message = FrameMessage(frame, *fit, spin_only);
  frame.tool_rotation = e.tool_rotation;
  for (const ModelRow& row : data.rows) {
    if (row.kind == RowKind::kJog) frame.jog_sigma_mm = fit->jog_sigma;
  }

  ReportResiduals(*fit, result);
  if (sigma_known) {
    const Eigen::MatrixXd h_inverse = PseudoInverse(h);
    const Eigen::MatrixXd b =
        lin->Information(weights, 2, sigma, fit->jog_sigma);
    Eigen::MatrixXd c = h_inverse * b * h_inverse;
    c = 0.5 * (c + c.transpose()).eval();
    const int r = layout.rotation();
    result->sigma_mm = fit->sigma;
    result->has_covariance = true;
    result->tcp_covariance_mm2 = c.block<3, 3>(0, 0);
    frame.has_covariance = true;
    frame.rotation_covariance_rad2 = c.block<3, 3>(r, r);
    frame.covariance.block<3, 3>(0, 0) = c.block<3, 3>(0, 0);
    frame.covariance.block<3, 3>(0, 3) = c.block<3, 3>(0, r);
    frame.covariance.block<3, 3>(3, 0) = c.block<3, 3>(r, 0);
    frame.covariance.block<3, 3>(3, 3) = c.block<3, 3>(r, r);
    for (int k = 0; k < 3; ++k) {
      frame.rotation_stddev_deg[k] =
          std::sqrt(std::max(c(r + k, r + k), 0.0)) * kRadToDeg;
    }
    for (int g = 0; g < data.pin_count; ++g) {
      PinResult pin;
      pin.group = data.pin_group[g];
      pin.pin_in_world = e.pins_in_world[g];
      pin.covariance_mm2 = c.block<3, 3>(layout.pin(g), layout.pin(g));
      result->pins.push_back(pin);
    }
  } else {
    result->warnings.push_back(
        "no redundancy left to estimate the touch noise: the covariance is "
        "unknown; give sigma_mm (--sigma) to get one");
    for (int g = 0; g < data.pin_count; ++g) {
      PinResult pin;
      pin.group = data.pin_group[g];
      pin.pin_in_world = e.pins_in_world[g];
      result->pins.push_back(pin);
    }
  }
  if (result->max_orientation_spread_deg < options.min_orientation_spread_deg) {
    result->warnings.push_back(Printf(
        "the approach orientations differ by at most %.1f deg (below %.0f "
        "deg): the TCP is poorly determined; tilt the approaches more",
        result->max_orientation_spread_deg,
        options.min_orientation_spread_deg));
  }
  int orientation_rows = 0;
  for (const ModelRow& row : data.rows) {
    orientation_rows += IsOrientationRow(row.kind);
  }
  result->status = SolveStatus::kOk;
  result->message = Printf(
      "TCP and tool frame from %d poses (%d orientation rows) in %d "
      "group(s)",
      fit->pose_count, orientation_rows, std::max(data.pin_count, 1));
  if (!result->outliers.empty()) {
    result->message += Printf(", %zu outlier(s)", result->outliers.size());
  }
  result->tool_frame = frame;
  return true;
}

void ReportCadFrame(const FramePrior& prior, SolveResult* result) {
  ToolFrameResult frame;
  frame.status = SolveStatus::kOk;
  frame.tool_rotation = prior.tool_rotation;
  frame.message = "CAD frame taken as given";
  if (prior.sigma_rad > 0.0) {
    const double v = prior.sigma_rad * prior.sigma_rad;
    frame.has_covariance = true;
    frame.rotation_covariance_rad2 = v * Eigen::Matrix3d::Identity();
    frame.covariance.block<3, 3>(0, 0) = result->tcp_covariance_mm2;
    frame.covariance.block<3, 3>(3, 3) = frame.rotation_covariance_rad2;
    frame.rotation_stddev_deg.setConstant(prior.sigma_rad * kRadToDeg);
  }
  result->tool_frame = frame;
}

}  // namespace tcpcal::internal
