#include "solver/internal/summarise.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "solver/internal/observability.h"
#include "solver/internal/outliers.h"
#include "solver/internal/validation.h"

namespace tcpcal::internal {
namespace {

// Outliers and sigma at the final estimate.
void JudgeFinalEstimate(const SolveOptions& options, FitState* fit,
                        SolveResult* result) {
  // Plain least squares keeps every pose in its estimate, so its noise is
  // estimated from every pose too: an inlier-only sigma would understate
  // the spread of an estimate that flagged outliers still pull on.
  const std::vector<double> estimate_norms = fit->norms;
  FlagOutliers(options, fit);
  if (options.loss == LossType::kNone && !fit->sigma_given) {
    double sum = 0.0;
    for (double e : estimate_norms) sum += e * e;
    const int dof = 3 * fit->pose_count - fit->unknowns;
    if (dof > 0) fit->sigma = std::sqrt(sum / dof);
  }
  result->sigma_estimated = !fit->sigma_given;
}

// The TCP, the per-pose residuals and their statistics over the inliers.
void ReportResiduals(const FitState& fit, SolveResult* result) {
  const std::vector<double>& norms = fit.norms;
  result->tcp_in_flange = fit.estimate.tcp_in_flange;
  result->residual_mm = norms;
  result->is_outlier = fit.outlier;
  double sum_squared = 0.0, sum = 0.0;
  for (int i = 0; i < fit.pose_count; ++i) {
    if (fit.outlier[i]) {
      result->outliers.push_back(i);
      continue;
    }
    ++result->inlier_count;
    sum_squared += norms[i] * norms[i];
    sum += norms[i];
    result->max_residual_mm = std::max(result->max_residual_mm, norms[i]);
  }
  if (result->inlier_count > 0) {
    result->rms_residual_mm = std::sqrt(sum_squared / result->inlier_count);
    result->mean_residual_mm = sum / result->inlier_count;
  }
}

// The covariance of the TCP (when sigma is known) and the pins.
void ReportUncertainty(const FitState& fit, const ReducedSystem& weighted,
                       SolveResult* result) {
  const Model& model = *fit.model;
  if (fit.sigma >= 0.0) {
    result->sigma_mm = fit.sigma;
    result->has_covariance = true;
    result->tcp_covariance_mm2 = model.TcpCovariance(
        weighted, fit.weights, fit.sigma, fit.sigma_for_prior);
  } else {
    result->warnings.push_back(
        "no redundancy left to estimate the touch noise: the covariance is "
        "unknown; give sigma_mm (--sigma) to get one");
  }
  const ModelData& data = model.data();
  result->pins.reserve(data.pin_count);
  for (int g = 0; g < data.pin_count; ++g) {
    PinResult pin;
    pin.group = data.pin_group[g];
    pin.pin_in_world = fit.estimate.pins_in_world[g];
    if (result->has_covariance) {
      pin.covariance_mm2 = model.PinCovariance(
          weighted, g, result->tcp_covariance_mm2, fit.sigma);
    }
    result->pins.push_back(pin);
  }
}

}  // namespace

bool Summarise(const SolveOptions& options, FitState* fit,
               SolveResult* result) {
  JudgeFinalEstimate(options, fit, result);

  // Information of the final estimate, with the weights it was computed
  // with (0/1 for plain least squares on all poses).
  const Model& model = *fit->model;
  const ModelData& data = model.data();
  const ReducedSystem weighted = model.ReducedSystemAt(fit->weights);
  const Observability final_observability = Analyse(
      weighted.information +
          fit->sigma_for_prior * fit->sigma_for_prior * data.prior_information,
      model.InformationScale(fit->weights), options.rank_tolerance);
  if (!final_observability.unobservable.empty()) {
    ReportUnderdetermined(final_observability, fit->tool_poses, true, result);
    return false;
  }
  // The data's own information at the final weights (without the prior).
  const Observability data_observability =
      Analyse(weighted.information, 0.0, 1e-300);
  result->singular_values = data_observability.singular_values;
  result->condition_number = data_observability.condition_number;

  ReportResiduals(*fit, result);
  ReportUncertainty(*fit, weighted, result);

  if (result->max_orientation_spread_deg < options.min_orientation_spread_deg) {
    result->warnings.push_back(Printf(
        "the approach orientations differ by at most %.1f deg (below %.0f "
        "deg): the TCP is poorly determined; tilt the approaches more",
        result->max_orientation_spread_deg,
        options.min_orientation_spread_deg));
  }
  result->status = SolveStatus::kOk;
  result->message = Printf("TCP from %d poses in %d group(s)", fit->pose_count,
                           std::max(data.pin_count, 1));
  if (!result->outliers.empty()) {
    result->message += Printf(", %zu outlier(s)", result->outliers.size());
  }
  return true;
}

}  // namespace tcpcal::internal
