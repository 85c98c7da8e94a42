// Monte-Carlo checks of tcpcal::Solve's statistics.
//
// Each test fixes one pose set (fixed seed) and redraws only the touch errors
// per trial, so the Cramer-Rao bound C of the TCP is the same in every trial.
// With N trials of an efficient estimator the RMS error estimates
// sqrt(trace C) with a relative standard deviation of about
// sqrt(tr(C^2) / 2) / tr(C) / sqrt(N), between 1 / sqrt(6 N) (isotropic C)
// and 1 / sqrt(2 N): 0.9% to 1.6% at N = 2000, so the 10% bands are 6 to 11
// of those standard deviations wide and fail for an inefficient or biased
// solver, not by chance. The trace of an empirical covariance from N trials
// has a relative standard deviation of sqrt(2 tr(C^2) / N) / tr(C), 1.8% to
// 3.2%, against the [0.8, 1.25] band.
#include <Eigen/Cholesky>
#include <cmath>
#include <iostream>
#include <random>
#include <string>

#include "gtest/gtest.h"
#include "solver/calibration.h"
#include "tests/support/synthetic.h"

namespace tcpcal {
namespace {

using testing::MakeSynthetic;
using testing::RedrawTouchErrors;
using testing::SyntheticProblem;
using testing::SyntheticSpec;

constexpr int kTrials = 2000;

struct MonteCarloStats {
  int trials = 0;
  int not_ok = 0;
  int without_covariance = 0;
  // Trials where every planted outlier was flagged, and where more than two
  // clean poses were.
  int all_outliers_flagged = 0;
  int many_false_flags = 0;
  double crlb_rms_mm = 0.0;
  Eigen::Matrix3d crlb_tcp_cov = Eigen::Matrix3d::Zero();
  double rms_error_mm = 0.0;
  Eigen::Vector3d mean_error_mm = Eigen::Vector3d::Zero();
  Eigen::Matrix3d empirical_cov = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d mean_reported_cov = Eigen::Matrix3d::Zero();

  double RmsRatio() const { return rms_error_mm / crlb_rms_mm; }
  double CovarianceTraceRatio() const {
    return mean_reported_cov.trace() / empirical_cov.trace();
  }
  // N mean^T C^-1 mean: chi-square(3) for an unbiased efficient estimator.
  double BiasChiSquare() const {
    return trials * mean_error_mm.dot(crlb_tcp_cov.ldlt().solve(mean_error_mm));
  }
};

MonteCarloStats RunTrials(const SyntheticSpec& spec, uint64_t seed,
                          const SolveOptions& options, int trials) {
  std::mt19937_64 rng(seed);
  SyntheticProblem s = MakeSynthetic(spec, rng);
  MonteCarloStats stats;
  stats.crlb_tcp_cov = s.crlb_tcp_cov;
  stats.crlb_rms_mm = s.crlb_tcp_rms_mm;
  std::vector<Eigen::Vector3d> errors;
  for (int k = 0; k < trials; ++k) {
    RedrawTouchErrors(spec, rng, &s);
    const SolveResult result = Solve(s.problem, options);
    ++stats.trials;
    if (result.status != SolveStatus::kOk) {
      ++stats.not_ok;
      continue;
    }
    errors.push_back(result.tcp_in_flange - s.tcp_in_flange);
    if (result.has_covariance) {
      stats.mean_reported_cov += result.tcp_covariance_mm2;
    } else {
      ++stats.without_covariance;
    }
    bool all_flagged = true;
    int false_flags = 0;
    for (size_t i = 0; i < s.is_inlier.size(); ++i) {
      if (!s.is_inlier[i] && !result.is_outlier[i]) all_flagged = false;
      if (s.is_inlier[i] && result.is_outlier[i]) ++false_flags;
    }
    stats.all_outliers_flagged += all_flagged;
    stats.many_false_flags += false_flags > 2;
  }
  const double n = static_cast<double>(errors.size());
  for (const Eigen::Vector3d& e : errors) {
    stats.rms_error_mm += e.squaredNorm() / n;
    stats.mean_error_mm += e / n;
  }
  stats.rms_error_mm = std::sqrt(stats.rms_error_mm);
  for (const Eigen::Vector3d& e : errors) {
    const Eigen::Vector3d d = e - stats.mean_error_mm;
    stats.empirical_cov += d * d.transpose() / (n - 1.0);
  }
  const int with_covariance =
      static_cast<int>(errors.size()) - stats.without_covariance;
  if (with_covariance > 0) stats.mean_reported_cov /= with_covariance;
  return stats;
}

void Report(const std::string& name, const MonteCarloStats& stats) {
  std::cout << name << ": " << stats.trials << " trials, rms error "
            << stats.rms_error_mm << " mm, crlb rms " << stats.crlb_rms_mm
            << " mm, ratio " << stats.RmsRatio()
            << ", reported/empirical cov trace " << stats.CovarianceTraceRatio()
            << ", bias chi2 " << stats.BiasChiSquare()
            << ", all outliers flagged in " << stats.all_outliers_flagged
            << ", >2 false flags in " << stats.many_false_flags << "\n";
  ::testing::Test::RecordProperty(name + "_rms_ratio",
                                  std::to_string(stats.RmsRatio()));
  ::testing::Test::RecordProperty(name + "_cov_trace_ratio",
                                  std::to_string(stats.CovarianceTraceRatio()));
}

SolveOptions WithLoss(LossType loss) {
  SolveOptions options;
  options.loss = loss;
  return options;
}

// (a) RMS error within 10% of the bound, (b) reported covariance vs the
// spread of the estimates, unbiasedness; for the default loss and kNone.
void ExpectEfficient(const std::string& name, const SyntheticSpec& spec,
                     uint64_t seed) {
  for (LossType loss : {LossType::kCauchy, LossType::kNone}) {
    SCOPED_TRACE(ToString(loss));
    SolveOptions options = WithLoss(loss);
    if (loss == LossType::kCauchy) options = SolveOptions();  // the default
    const MonteCarloStats stats = RunTrials(spec, seed, options, kTrials);
    Report(name + "_" + ToString(loss), stats);
    EXPECT_EQ(stats.not_ok, 0);
    EXPECT_EQ(stats.without_covariance, 0);
    EXPECT_GT(stats.RmsRatio(), 0.9);
    EXPECT_LT(stats.RmsRatio(), 1.1);
    EXPECT_GT(stats.CovarianceTraceRatio(), 0.8);
    EXPECT_LT(stats.CovarianceTraceRatio(), 1.25);
    EXPECT_LT(stats.BiasChiSquare(), 16.27);
  }
}

TEST(MonteCarlo, TwelveApproachesNearCramerRaoBound) {
  SyntheticSpec spec;
  spec.poses_per_group = 12;
  spec.sigma_mm = 0.1;
  ExpectEfficient("twelve", spec, 11);
}

TEST(MonteCarlo, FourPointNearCramerRaoBound) {
  SyntheticSpec spec;
  spec.poses_per_group = 4;
  spec.sigma_mm = 0.05;
  ExpectEfficient("four_point", spec, 12);
}

TEST(MonteCarlo, RepetitionsNearCramerRaoBound) {
  SyntheticSpec spec;
  spec.poses_per_group = 4;
  spec.groups = 3;
  spec.sigma_mm = 0.1;
  ExpectEfficient("repetitions", spec, 13);
}

TEST(MonteCarlo, BaseToolNearCramerRaoBound) {
  SyntheticSpec spec;
  spec.reference_poses_per_group = 3;
  spec.poses_per_group = 4;
  spec.sigma_mm = 0.1;
  ExpectEfficient("base_tool", spec, 14);
}

TEST(MonteCarlo, PairwiseNearCramerRaoBound) {
  SyntheticSpec spec;
  spec.poses_per_group = 8;
  spec.groups = 2;
  spec.sigma_mm = 0.1;
  SolveOptions options;
  options.formulation = Formulation::kPairwise;
  const MonteCarloStats stats = RunTrials(spec, 15, options, kTrials);
  Report("pairwise_cauchy", stats);
  EXPECT_EQ(stats.not_ok, 0);
  EXPECT_GT(stats.RmsRatio(), 0.9);
  EXPECT_LT(stats.RmsRatio(), 1.1);
  EXPECT_GT(stats.CovarianceTraceRatio(), 0.8);
  EXPECT_LT(stats.CovarianceTraceRatio(), 1.25);
}

// (c) Gross mis-touches: 6 of 40 poses off by 3-15 mm. The default robust
// loss must stay within 1.3x the clean bound (the bound of the 34 inliers,
// the best any estimator can do once the outliers are known).
TEST(MonteCarlo, RobustWithGrossMisTouches) {
  SyntheticSpec spec;
  spec.poses_per_group = 40;
  spec.sigma_mm = 0.1;
  spec.outlier_fraction = 0.15;
  const MonteCarloStats stats = RunTrials(spec, 16, SolveOptions(), kTrials);
  Report("outliers_cauchy", stats);
  EXPECT_EQ(stats.not_ok, 0);
  EXPECT_LT(stats.RmsRatio(), 1.3);
  // Every planted outlier flagged, and at most two clean poses, in all but
  // a few trials.
  EXPECT_GE(stats.all_outliers_flagged, stats.trials - 5);
  EXPECT_LE(stats.many_false_flags, 5);
}

}  // namespace
}  // namespace tcpcal
