// The pivot model (solver/internal/pivot_model.h) through Solve(): the TCP
// and one pin per group from the tool poses, e_i = R_i t + p_i - q_g; with
// no loss, the closed-form least squares itself.
//
// Bounds with noise are statistical (see solver_test_util.h): a TCP error
// e passes when e^T C^-1 e <= kChiSquare3Dof999, C the Cramer-Rao bound.
#include <algorithm>
#include <cmath>
#include <cstdint>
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

TEST(MultiApproach, ExactDataGivesExactTcpWithEveryLoss) {
  SyntheticSpec spec;
  spec.sigma_mm = 0.0;
  const SyntheticProblem s = Make(spec, 101);
  for (LossType loss : {LossType::kNone, LossType::kHuber, LossType::kCauchy,
                        LossType::kSoftL1, LossType::kTukey}) {
    SCOPED_TRACE(ToString(loss));
    const SolveResult result = Solve(s.problem, WithLoss(loss));
    ASSERT_EQ(result.status, SolveStatus::kOk) << result.message;
    EXPECT_LT((result.tcp_in_flange - s.tcp_in_flange).norm(), kExactMm);
    ASSERT_EQ(result.pins.size(), 1u);
    EXPECT_EQ(result.pins[0].group, 0);
    EXPECT_LT((result.pins[0].pin_in_world - s.pins_in_world[0]).norm(),
              kExactMm);
    EXPECT_LT(result.max_residual_mm, kExactMm);
  }
}

TEST(MultiApproach, ExactDataFlagsNoOutliers) {
  SyntheticSpec spec;
  spec.sigma_mm = 0.0;
  spec.poses_per_group = 6;
  const SyntheticProblem s = Make(spec, 102);
  const SolveResult result = Solve(s.problem, SolveOptions());
  ASSERT_EQ(result.status, SolveStatus::kOk) << result.message;
  EXPECT_TRUE(result.outliers.empty());
  EXPECT_EQ(result.inlier_count, 6);
  ASSERT_EQ(result.is_outlier.size(), 6u);
  for (bool flag : result.is_outlier) EXPECT_FALSE(flag);
}

TEST(MultiApproach, NoisyErrorWithinCramerRaoBound) {
  struct Case {
    int poses;
    double sigma_mm;
    uint64_t seed;
  };
  for (const Case& c : {Case{4, 0.05, 201}, Case{6, 0.1, 202},
                        Case{12, 0.2, 203}, Case{30, 0.05, 204}}) {
    SyntheticSpec spec;
    spec.poses_per_group = c.poses;
    spec.sigma_mm = c.sigma_mm;
    const SyntheticProblem s = Make(spec, c.seed);
    const SolveResult result = Solve(s.problem, SolveOptions());
    ASSERT_EQ(result.status, SolveStatus::kOk) << result.message;
    const double chi2 =
        ChiSquare(result.tcp_in_flange - s.tcp_in_flange, s.crlb_tcp_cov);
    std::cout << "pivot " << c.poses << " poses sigma " << c.sigma_mm
              << ": error " << (result.tcp_in_flange - s.tcp_in_flange).norm()
              << " mm, crlb rms " << s.crlb_tcp_rms_mm << " mm, chi2 " << chi2
              << "\n";
    EXPECT_LE(chi2, kChiSquare3Dof999) << c.poses << " poses";
    EXPECT_EQ(result.method, Method::kMultiApproach);
    EXPECT_EQ(result.formulation, Formulation::kPivot);
    EXPECT_TRUE(result.has_covariance);
    EXPECT_TRUE(result.unobservable_directions_in_flange.empty());
    ASSERT_EQ(result.residual_mm.size(), s.problem.poses.size());
  }
}

TEST(LossNone, MatchesClosedFormLeastSquaresOnCleanData) {
  SyntheticSpec spec;
  spec.poses_per_group = 20;
  spec.groups = 2;
  spec.sigma_mm = 0.1;
  const SyntheticProblem s = Make(spec, 1001);
  const LinearSolution linear = SolveLinear(s.problem);
  const SolveResult result = Solve(s.problem, WithLoss(LossType::kNone));
  ASSERT_EQ(result.status, SolveStatus::kOk) << result.message;
  EXPECT_EQ(result.loss, LossType::kNone);
  EXPECT_LT((result.tcp_in_flange - linear.tcp_in_flange).norm(), kExactMm);
  ASSERT_EQ(result.pins.size(), 2u);
  for (int g = 0; g < 2; ++g) {
    EXPECT_LT((result.pins[g].pin_in_world - linear.pins_in_world[g]).norm(),
              kExactMm);
  }

  // Residuals, sigma-hat and the outlier rule, recomputed here.
  const int m = static_cast<int>(s.problem.poses.size());
  ASSERT_EQ(result.residual_mm.size(), static_cast<size_t>(m));
  double sum2 = 0.0, sum = 0.0, max = 0.0;
  for (int i = 0; i < m; ++i) {
    EXPECT_NEAR(result.residual_mm[i], linear.residual_mm[i], kExactMm);
    sum2 += linear.residual_mm[i] * linear.residual_mm[i];
    sum += linear.residual_mm[i];
    max = std::max(max, linear.residual_mm[i]);
  }
  const double sigma_hat = std::sqrt(sum2 / (3 * m - linear.unknowns));
  ASSERT_LT(max, 4.03 * sigma_hat) << "this seed has a >4.03 sigma pose";
  EXPECT_TRUE(result.sigma_estimated);
  EXPECT_NEAR(result.sigma_mm, sigma_hat, 1e-9 * sigma_hat);
  EXPECT_TRUE(result.outliers.empty()) << "spurious flags on clean data";
  EXPECT_EQ(result.inlier_count, m);
  EXPECT_NEAR(result.rms_residual_mm, std::sqrt(sum2 / m), kExactMm);
  EXPECT_NEAR(result.mean_residual_mm, sum / m, kExactMm);
  EXPECT_NEAR(result.max_residual_mm, max, kExactMm);
}

}  // namespace
}  // namespace tcpcal
