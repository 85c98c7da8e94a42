// The robust fit and the outlier rule (solver/internal/robust_fit.h,
// outliers.h): planted mis-touches flagged and left out; plain least squares
// flags them but keeps them, and owns up to their pull in its sigma.
//
// Bounds with noise are statistical (see solver_test_util.h): a TCP error
// e passes when e^T C^-1 e <= kChiSquare3Dof999, C the Cramer-Rao bound.
#include <cmath>
#include <iostream>
#include <vector>

#include "gtest/gtest.h"
#include "solver/calibration.h"
#include "tests/solver_test_util.h"

namespace tcpcal {
namespace {

using testing::ChiSquare;
using testing::kChiSquare3Dof999;
using testing::kExactMm;
using testing::LinearSolution;
using testing::Make;
using testing::SolveLinear;
using testing::SyntheticProblem;
using testing::SyntheticSpec;
using testing::WithLoss;

TEST(RobustLoss, FlagsPlantedOutliers) {
  SyntheticSpec spec;
  spec.poses_per_group = 40;
  spec.sigma_mm = 0.1;
  spec.outlier_fraction = 0.15;
  const SyntheticProblem s = Make(spec, 901);
  ASSERT_EQ(s.outliers.size(), 6u);

  struct Case {
    LossType loss;
    // Bound on e^T C^-1 e against the clean (inlier) Cramer-Rao bound.
    // Measured over 500 seeds of this spec, every loss is efficient once the
    // flagged poses are dropped (mean chi2 / 3: Cauchy 1.02, Tukey 1.08,
    // Huber 0.98, soft-L1 0.99; 0.2% of seeds above 16.27), so all are held
    // to the 99.9% point. (A solver that only down-weights, without
    // dropping the flagged poses, measured 1.42 / 1.62 / 1.89 for Tukey at
    // 3 sigma / Huber / soft-L1: linear losses keep pulling with a force
    // ~ the loss scale per mis-touch.)
    double chi2_bound;
  };
  for (const Case& c : {Case{LossType::kCauchy, kChiSquare3Dof999},
                        Case{LossType::kTukey, kChiSquare3Dof999},
                        Case{LossType::kHuber, kChiSquare3Dof999},
                        Case{LossType::kSoftL1, kChiSquare3Dof999}}) {
    SCOPED_TRACE(ToString(c.loss));
    const SolveResult result = Solve(s.problem, WithLoss(c.loss));
    ASSERT_EQ(result.status, SolveStatus::kOk) << result.message;
    ASSERT_EQ(result.is_outlier.size(), s.problem.poses.size());
    int false_flags = 0;
    for (size_t i = 0; i < s.problem.poses.size(); ++i) {
      if (!s.is_inlier[i]) {
        EXPECT_TRUE(result.is_outlier[i]) << "planted outlier " << i;
      } else if (result.is_outlier[i]) {
        ++false_flags;
      }
    }
    EXPECT_LE(false_flags, 2);
    std::vector<int> flagged;
    for (size_t i = 0; i < result.is_outlier.size(); ++i) {
      if (result.is_outlier[i]) flagged.push_back(static_cast<int>(i));
    }
    EXPECT_EQ(result.outliers, flagged);
    EXPECT_EQ(result.inlier_count,
              static_cast<int>(s.problem.poses.size() - flagged.size()));
    const double chi2 =
        ChiSquare(result.tcp_in_flange - s.tcp_in_flange, s.crlb_tcp_cov);
    std::cout << ToString(c.loss) << " with 15% outliers: error "
              << (result.tcp_in_flange - s.tcp_in_flange).norm()
              << " mm, clean crlb rms " << s.crlb_tcp_rms_mm << " mm, chi2 "
              << chi2 << ", false flags " << false_flags << ", sigma "
              << result.sigma_mm << "\n";
    EXPECT_LE(chi2, c.chi2_bound);
  }
}

TEST(LossNone, WithOutliersSigmaComesFromEveryPoseItUses) {
  // Least squares keeps the mis-touches in its estimate, so the noise behind
  // its covariance is estimated from every pose; the flags still use the
  // inliers' spread. (An inlier-only sigma made the covariance of this case
  // several times too small: tcpcal-bench sweep measured a calibration of
  // 6-9 at 5-30% outliers.)
  SyntheticSpec spec;
  spec.poses_per_group = 40;
  spec.sigma_mm = 0.1;
  spec.outlier_fraction = 0.15;
  const SyntheticProblem s = Make(spec, 901);
  const LinearSolution linear = SolveLinear(s.problem);
  const SolveResult result = Solve(s.problem, WithLoss(LossType::kNone));
  ASSERT_EQ(result.status, SolveStatus::kOk) << result.message;
  EXPECT_FALSE(result.outliers.empty());
  const int m = static_cast<int>(s.problem.poses.size());
  double sum2 = 0.0;
  for (int i = 0; i < m; ++i)
    sum2 += linear.residual_mm[i] * linear.residual_mm[i];
  const double all_pose_sigma = std::sqrt(sum2 / (3 * m - linear.unknowns));
  EXPECT_NEAR(result.sigma_mm, all_pose_sigma, 1e-9 * all_pose_sigma);
  EXPECT_GT(result.sigma_mm, 3.0 * spec.sigma_mm);
  // The covariance now covers the outliers' pull on the estimate.
  EXPECT_LE(ChiSquare(result.tcp_in_flange - s.tcp_in_flange,
                      result.tcp_covariance_mm2),
            kChiSquare3Dof999);
}

}  // namespace
}  // namespace tcpcal
