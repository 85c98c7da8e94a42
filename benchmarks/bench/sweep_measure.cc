// The measurement stage of `tcpcal-bench sweep` (sweep.h).
#include <Eigen/Core>
#include <cmath>
#include <random>

#include "benchmarks/bench/estimators.h"
#include "benchmarks/bench/report.h"
#include "benchmarks/bench/sweep.h"
#include "tests/support/synthetic.h"

namespace tcpcal::bench {

double PointStats::ErrorOverCrlb() const {
  return sum_crlb > 0 ? std::sqrt(sum_e2 / sum_crlb) : kNan;
}

double PointStats::Calibration() const {
  return sum_rep_trace > 0 ? sum_emp_trace / sum_rep_trace : kNan;
}

double PointStats::Coverage() const {
  return with_cov > 0 ? static_cast<double>(covered) / with_cov : kNan;
}

std::vector<SweepDef> SweepDefinitions(const SweepOptions& options) {
  const int outlier_poses = options.outlier_poses;
  return {
      {"noise", "touch noise sigma (mm per axis)", true, options.noise,
       [](double x, testing::SyntheticSpec* s) { s->sigma_mm = x; }},
      {"poses", "poses per problem", true, options.poses,
       [](double x, testing::SyntheticSpec* s) {
         s->poses_per_group = static_cast<int>(std::lround(x));
       }},
      {"tilt", "maximum tilt from straight down (deg)", false, options.tilt,
       [](double x, testing::SyntheticSpec* s) {
         s->tilt_min_deg = 0.4 * x;
         s->tilt_max_deg = x;
       }},
      {"outliers", "outlier fraction (mis-touches of 3-15 mm)", false,
       options.outliers,
       [outlier_poses](double x, testing::SyntheticSpec* s) {
         s->poses_per_group = outlier_poses;
         s->outlier_fraction = x;
       }},
      {"outlier_size", "mis-touch size X (mm; drawn in [0.3 X, X], 15%)", true,
       options.outlier_size,
       [outlier_poses](double x, testing::SyntheticSpec* s) {
         s->poses_per_group = outlier_poses;
         s->outlier_fraction = 0.15;
         s->outlier_min_mm = 0.3 * x;
         s->outlier_max_mm = x;
       }},
      {"repetitions", "repetitions (groups of 4 poses, own pin each)", false,
       options.repetitions,
       [](double x, testing::SyntheticSpec* s) {
         s->poses_per_group = 4;
         s->groups = static_cast<int>(std::lround(x));
       }},
  };
}

bool SelectSweeps(const SweepOptions& options, std::vector<SweepDef>* sweeps,
                  std::string* error) {
  const std::vector<SweepDef> all = SweepDefinitions(options);
  sweeps->clear();
  for (const std::string& wanted : options.sweeps) {
    bool found = false;
    for (const SweepDef& d : all) {
      if (d.name == wanted) {
        sweeps->push_back(d);
        found = true;
      }
    }
    if (!found) {
      std::string names;
      for (const SweepDef& d : all)
        names += (names.empty() ? "" : ", ") + d.name;
      *error = "unknown sweep '" + wanted + "' (" + names + ")";
      return false;
    }
  }
  return true;
}

SweepRun MeasureSweep(const SweepOptions& options,
                      const std::vector<SweepDef>& sweeps) {
  const std::vector<Estimator>& estimators = AllEstimators();
  const size_t ne = estimators.size();
  SweepRun run;
  run.base.poses_per_group = options.base_poses;
  run.base.sigma_mm = options.base_sigma_mm;
  long total = 0;
  for (const SweepDef& d : sweeps) total += static_cast<long>(d.values.size());
  total *= options.geometries;
  Progress progress("sweep", total);
  long done = 0;
  std::mt19937_64 rng(static_cast<uint64_t>(options.seed));
  for (const SweepDef& d : sweeps) {
    SweepResult result;
    result.def = d;
    result.stats.assign(d.values.size(), std::vector<PointStats>(ne));
    for (size_t xi = 0; xi < d.values.size(); ++xi) {
      testing::SyntheticSpec spec = run.base;
      d.apply(d.values[xi], &spec);
      for (int g = 0; g < options.geometries; ++g) {
        testing::SyntheticProblem sp = testing::MakeSynthetic(spec, rng);
        const bool observable = sp.unobservable_directions_in_flange.empty() &&
                                sp.crlb_tcp_cov.allFinite();
        Truth truth;
        truth.tcp = sp.tcp_in_flange;
        truth.crlb = sp.crlb_tcp_cov;
        truth.has_crlb = observable && sp.crlb_tcp_cov.trace() > 0;
        truth.expect_status = observable ? "OK" : "UNDERDETERMINED";
        truth.outliers = sp.outliers;
        std::vector<std::vector<Eigen::Vector3d>> estimates(ne);
        std::vector<double> rep_sum(ne, 0.0);
        std::vector<int> rep_n(ne, 0);
        for (int t = 0; t < options.trials; ++t) {
          if (t > 0) testing::RedrawTouchErrors(spec, rng, &sp);
          for (size_t k = 0; k < ne; ++k) {
            const Estimate e =
                RunEstimator(estimators[k].id, sp.problem, SolveOptions());
            const Judgement jd = Judge(e, truth);
            PointStats& s = result.stats[xi][k];
            ++s.draws;
            s.seconds += e.seconds;
            s.found += jd.outliers_found;
            s.missed += jd.outliers_missed;
            s.extra += jd.outliers_extra;
            if (e.status != SolveStatus::kOk || !std::isfinite(jd.error_mm)) {
              continue;
            }
            ++s.ok;
            s.sum_e2 += jd.error_mm * jd.error_mm;
            if (truth.has_crlb) s.sum_crlb += truth.crlb.trace();
            estimates[k].push_back(e.tcp);
            if (e.has_covariance) {
              rep_sum[k] += e.covariance.trace();
              ++rep_n[k];
              s.sum_rep += e.covariance.trace();
              ++s.rep_n;
              ++s.with_cov;
              s.covered += jd.covered;
            }
          }
        }
        // Calibration of this pose set: empirical covariance trace against
        // the mean reported trace (needs a few draws).
        for (size_t k = 0; k < ne; ++k) {
          const auto& v = estimates[k];
          if (v.size() < 3 || rep_n[k] == 0) continue;
          Eigen::Vector3d mean = Eigen::Vector3d::Zero();
          for (const auto& x : v) mean += x;
          mean /= static_cast<double>(v.size());
          double trace = 0;
          for (const auto& x : v) trace += (x - mean).squaredNorm();
          trace /= static_cast<double>(v.size() - 1);
          result.stats[xi][k].sum_emp_trace += trace;
          result.stats[xi][k].sum_rep_trace += rep_sum[k] / rep_n[k];
        }
        progress.Update(++done);
      }
    }
    run.sweeps.push_back(std::move(result));
  }
  progress.Finish();
  return run;
}

}  // namespace tcpcal::bench
