#include "solver/internal/observability.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "solver/internal/validation.h"

namespace tcpcal::internal {
namespace {

// Above this many poses the orientation spread uses a farthest-point search.
constexpr int kExactSpreadMaxPoses = 256;

std::string UnobservableMessage(const std::vector<Eigen::Vector3d>& dirs,
                                int tool_poses, double spread_deg,
                                bool after_outliers) {
  std::string prefix =
      after_outliers ? "after down-weighting the outliers, " : "";
  if (dirs.size() >= 2) {
    return prefix +
           Printf(
               "the TCP is not determined: the %d tool poses hardly differ "
               "in orientation (largest angle %.2f deg), so they fix %s. "
               "Approach the pin from 3 or 4 directions tilted 15 degrees "
               "or more from each other.",
               tool_poses, spread_deg,
               dirs.size() == 3 ? "no direction of it" : "one direction only");
  }
  const Eigen::Vector3d& u = dirs.front();
  return prefix +
         Printf(
             "the TCP is not determined along (%.4f, %.4f, %.4f) in the "
             "flange frame: every rotation between the approaches turns "
             "about this one axis (two approaches alone, or spins about "
             "one axis). Add an approach tilted 15 degrees or more about "
             "an axis perpendicular to it, or give a CAD TCP with a sigma "
             "as a prior.",
             u.x(), u.y(), u.z());
}

}  // namespace

Observability Analyse(const Eigen::Matrix3d& information, double scale,
                      double rank_tolerance) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
  eigen.computeDirect(information);
  Observability o;
  const double largest = std::sqrt(std::max(eigen.eigenvalues()[2], 0.0));
  const double reference = std::max(largest, std::sqrt(std::max(scale, 0.0)));
  for (int k = 0; k < 3; ++k) {
    const double s = std::sqrt(std::max(eigen.eigenvalues()[2 - k], 0.0));
    o.singular_values[k] = s;
    if (reference == 0.0 || s < rank_tolerance * reference) {
      Eigen::Vector3d v = eigen.eigenvectors().col(2 - k).normalized();
      int big = 0;
      v.cwiseAbs().maxCoeff(&big);
      if (v[big] < 0.0) v = -v;
      o.unobservable.push_back(v);
    }
  }
  o.condition_number = o.singular_values[2] > 0.0
                           ? o.singular_values[0] / o.singular_values[2]
                           : INFINITY;
  return o;
}

double OrientationSpreadDeg(const std::vector<Eigen::Quaterniond>& q) {
  if (q.size() < 2) return 0.0;
  auto abs_dot = [&](size_t a, size_t b) {
    return std::abs(q[a].coeffs().dot(q[b].coeffs()));
  };
  double min_dot = 1.0;
  if (q.size() <= kExactSpreadMaxPoses) {
    for (size_t a = 0; a < q.size(); ++a) {
      for (size_t b = a + 1; b < q.size(); ++b) {
        min_dot = std::min(min_dot, abs_dot(a, b));
      }
    }
  } else {
    size_t from = 0;
    for (int round = 0; round < 4; ++round) {
      size_t farthest = from;
      double best = 2.0;
      for (size_t k = 0; k < q.size(); ++k) {
        const double d = abs_dot(from, k);
        if (d < best) {
          best = d;
          farthest = k;
        }
      }
      min_dot = std::min(min_dot, best);
      from = farthest;
    }
  }
  return 2.0 * std::acos(std::clamp(min_dot, 0.0, 1.0)) * 180.0 / M_PI;
}

bool CheckObservability(const SolveOptions& options, FitState* fit,
                        SolveResult* result) {
  const Model& model = *fit->model;
  model.BuildReducedSystem({}, &fit->unweighted);
  const Observability observability =
      Analyse(fit->unweighted.information, model.InformationScale({}),
              options.rank_tolerance);
  result->singular_values = observability.singular_values;
  result->condition_number = observability.condition_number;
  if (!observability.unobservable.empty() && !model.data().has_prior()) {
    ReportUnderdetermined(observability, fit->tool_poses, false, result);
    return false;
  }
  fit->unknowns = model.data().unknowns() -
                  static_cast<int>(observability.unobservable.size());
  return true;
}

void ReportUnderdetermined(const Observability& observability, int tool_poses,
                           bool after_outliers, SolveResult* result) {
  result->status = SolveStatus::kUnderdetermined;
  result->unobservable_directions_in_flange = observability.unobservable;
  result->message =
      UnobservableMessage(observability.unobservable, tool_poses,
                          result->max_orientation_spread_deg, after_outliers);
}

}  // namespace tcpcal::internal
