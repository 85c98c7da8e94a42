#include "solver/internal/outliers.h"

#include <algorithm>
#include <cmath>

#include "solver/internal/statistics.h"

namespace tcpcal::internal {
namespace {

// Median of the distance |e| of a 3D isotropic Gaussian with unit sigma per
// axis: sqrt of the 3-dof chi-square median (2.365974).
constexpr double kMaxwellMedian = 1.5381722;

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + mid, values.end());
  double median = values[mid];
  if (values.size() % 2 == 0) {
    median = 0.5 *
             (median + *std::max_element(values.begin(), values.begin() + mid));
  }
  return median;
}

// Where the pins follow the inliers, re-centres them and the norms.
void RecentrePins(FitState* fit) {
  Estimate& e = fit->estimate;
  if (fit->model->PinsFromInliers(e.tcp_in_flange, fit->outlier,
                                  &e.pins_in_world)) {
    ResidualNorms(fit->model->data(), e.tcp_in_flange, e.pins_in_world,
                  &fit->norms);
  }
}

// Flags the poses beyond the threshold for the scale s.
void Flag(const SolveOptions& options, double s, FitState* fit) {
  const double threshold =
      fit->sigma_given ? options.outlier_threshold_sigma
                       : StudentizedThreshold(options.outlier_threshold_sigma,
                                              fit->sigma_dof);
  for (int i = 0; i < fit->pose_count; ++i) {
    fit->outlier[i] = fit->norms[i] > threshold * s;
  }
  RecentrePins(fit);
}

// sigma from the inliers, -1 without redundancy; sets fit->sigma_dof.
double InlierSigma(FitState* fit) {
  double sum = 0.0;
  int inliers = 0;
  for (int i = 0; i < fit->pose_count; ++i) {
    if (!fit->outlier[i]) {
      sum += fit->norms[i] * fit->norms[i];
      ++inliers;
    }
  }
  fit->sigma_dof = 3 * inliers - fit->unknowns;
  return fit->sigma_dof > 0 ? std::sqrt(sum / fit->sigma_dof) : -1.0;
}

}  // namespace

double RobustSigma(const std::vector<double>& norms, int unknowns) {
  const double components = 3.0 * norms.size();
  const double dof = components - unknowns;
  if (dof <= 0.0) return 0.0;
  return Median(norms) / kMaxwellMedian * std::sqrt(components / dof);
}

void FlagOutliers(const SolveOptions& options, FitState* fit) {
  std::fill(fit->outlier.begin(), fit->outlier.end(), false);
  RecentrePins(fit);
  if (fit->sigma_given) {
    Flag(options, fit->sigma, fit);
    return;
  }
  const double robust = RobustSigma(fit->norms, fit->unknowns);
  // Without redundancy nothing can be told an outlier.
  if (robust <= 0.0) {
    fit->sigma = InlierSigma(fit);
    return;
  }
  fit->sigma_dof = 3 * fit->pose_count - fit->unknowns;
  Flag(options, robust, fit);
  for (int pass = 0; pass < 2; ++pass) {
    fit->sigma = InlierSigma(fit);
    if (fit->sigma < 0.0) break;
    Flag(options, fit->sigma, fit);
  }
  fit->sigma = InlierSigma(fit);
}

}  // namespace tcpcal::internal
