// The repetitions (solver/internal/repetitions.h): every group in the one
// joint solve with its own pin, and each group solved alone beside it (its
// inliers only; not for the pairwise form; a group that cannot determine
// the TCP alone is reported, not averaged in).
//
// Bounds with noise are statistical (see solver_test_util.h): a TCP error
// e passes when e^T C^-1 e <= kChiSquare3Dof999, C the Cramer-Rao bound.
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
using testing::CramerRaoTcp;
using testing::Geometry;
using testing::kChiSquare3Dof999;
using testing::kExactMm;
using testing::LinearSolution;
using testing::Make;
using testing::SolveLinear;
using testing::SyntheticProblem;
using testing::SyntheticSpec;
using testing::WithLoss;

TEST(MultiApproach, RepetitionsSolvedJointlyEachWithItsPin) {
  SyntheticSpec spec;
  spec.groups = 5;
  spec.poses_per_group = 4;
  spec.sigma_mm = 0.1;
  const SyntheticProblem s = Make(spec, 301);
  const SolveResult result = Solve(s.problem, SolveOptions());
  ASSERT_EQ(result.status, SolveStatus::kOk) << result.message;

  const double chi2 =
      ChiSquare(result.tcp_in_flange - s.tcp_in_flange, s.crlb_tcp_cov);
  std::cout << "joint 5x4: chi2 " << chi2 << "\n";
  EXPECT_LE(chi2, kChiSquare3Dof999);

  ASSERT_EQ(result.pins.size(), 5u);
  for (int g = 0; g < 5; ++g) {
    EXPECT_EQ(result.pins[g].group, g);
    const double pin_chi2 =
        ChiSquare(result.pins[g].pin_in_world - s.pins_in_world[g],
                  result.pins[g].covariance_mm2);
    EXPECT_LE(pin_chi2, kChiSquare3Dof999) << "group " << g;
  }

  // Each group alone: its own TCP within its own bound; the spread is the
  // RMS distance of those TCPs from their mean.
  ASSERT_EQ(result.group_results.size(), 5u);
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double expected_spread2 = 0.0;  // E[spread^2] = (sum tr C_g / G)(1 - 1/G)
  for (int g = 0; g < 5; ++g) {
    const GroupResult& group = result.group_results[g];
    EXPECT_EQ(group.group, g);
    EXPECT_EQ(group.pose_count, 4);
    EXPECT_TRUE(group.observable);
    std::vector<bool> use(s.problem.poses.size(), false);
    for (size_t i = 0; i < use.size(); ++i) {
      use[i] = s.problem.poses[i].group == g;
    }
    const Eigen::Matrix3d group_crlb = CramerRaoTcp(s.problem, use, 0.1);
    const double group_chi2 =
        ChiSquare(group.tcp_in_flange - s.tcp_in_flange, group_crlb);
    std::cout << "group " << g << " alone: chi2 " << group_chi2 << "\n";
    EXPECT_LE(group_chi2, kChiSquare3Dof999) << "group " << g;
    mean += group.tcp_in_flange / 5.0;
    expected_spread2 += group_crlb.trace() / 5.0 * (1.0 - 1.0 / 5.0);
  }
  double spread2 = 0.0;
  for (const GroupResult& group : result.group_results) {
    spread2 += (group.tcp_in_flange - mean).squaredNorm() / 5.0;
  }
  EXPECT_NEAR(result.group_spread_mm, std::sqrt(spread2), 1e-12);
  // spread^2 / E[spread^2] is about chi-square(12) / 12: 99.9% of it lies in
  // [0.40, 1.70] after the square root.
  const double spread_ratio =
      result.group_spread_mm / std::sqrt(expected_spread2);
  std::cout << "group spread " << result.group_spread_mm << " mm, expected "
            << std::sqrt(expected_spread2) << " mm, ratio " << spread_ratio
            << "\n";
  EXPECT_GT(spread_ratio, 0.40);
  EXPECT_LT(spread_ratio, 1.70);
}

TEST(MultiApproach, SingleGroupHasNoGroupResults) {
  const SyntheticProblem s = Make(SyntheticSpec(), 302);
  const SolveResult result = Solve(s.problem, SolveOptions());
  ASSERT_EQ(result.status, SolveStatus::kOk) << result.message;
  EXPECT_TRUE(result.group_results.empty());
  EXPECT_EQ(result.group_spread_mm, 0.0);
}

TEST(Repetitions, GroupsAloneLeaveTheOutliersOut) {
  SyntheticSpec spec;
  spec.groups = 3;
  spec.poses_per_group = 12;
  spec.sigma_mm = 0.1;
  spec.outlier_fraction = 0.2;
  const SyntheticProblem s = Make(spec, 2401);
  const SolveResult result = Solve(s.problem, SolveOptions());
  ASSERT_EQ(result.status, SolveStatus::kOk) << result.message;
  ASSERT_FALSE(result.outliers.empty());
  ASSERT_EQ(result.group_results.size(), 3u);
  for (const GroupResult& group : result.group_results) {
    SCOPED_TRACE(group.group);
    // The group's inliers alone, in closed form, by the test.
    Problem alone;
    for (size_t i = 0; i < s.problem.poses.size(); ++i) {
      if (s.problem.poses[i].group == group.group && !result.is_outlier[i]) {
        alone.poses.push_back(s.problem.poses[i]);
      }
    }
    EXPECT_EQ(group.pose_count, static_cast<int>(alone.poses.size()));
    EXPECT_LT(group.pose_count, 12);
    ASSERT_TRUE(group.observable);
    EXPECT_LT((group.tcp_in_flange - SolveLinear(alone).tcp_in_flange).norm(),
              kExactMm);
  }
}

TEST(Repetitions, NotReportedForThePairwiseForm) {
  SyntheticSpec spec;
  spec.groups = 3;
  spec.poses_per_group = 5;
  const SyntheticProblem s = Make(spec, 2402);
  SolveOptions options;
  options.formulation = Formulation::kPairwise;
  const SolveResult result = Solve(s.problem, options);
  ASSERT_EQ(result.status, SolveStatus::kOk) << result.message;
  EXPECT_TRUE(result.group_results.empty());
  EXPECT_EQ(result.group_spread_mm, 0.0);
}

TEST(Repetitions, GroupThatCannotStandAloneIsLeftOutOfTheSpread) {
  // Groups 0 and 1 tilted every way; group 2 two approaches only, which
  // leave the TCP free along one axis when solved alone.
  SyntheticSpec spec;
  spec.groups = 2;
  spec.poses_per_group = 5;
  spec.sigma_mm = 0.05;
  spec.tcp_in_flange = Eigen::Vector3d(5.0, -3.0, 180.0);
  Problem problem = Make(spec, 2403).problem;
  SyntheticSpec two = spec;
  two.groups = 1;
  two.geometry = Geometry::kTwoApproaches;
  two.poses_per_group = 4;
  for (FlangePose pose : Make(two, 2404).problem.poses) {
    pose.group = 2;
    problem.poses.push_back(pose);
  }
  const SolveResult result = Solve(problem, WithLoss(LossType::kNone));
  ASSERT_EQ(result.status, SolveStatus::kOk) << result.message;
  ASSERT_EQ(result.group_results.size(), 3u);
  EXPECT_TRUE(result.group_results[0].observable);
  EXPECT_TRUE(result.group_results[1].observable);
  EXPECT_FALSE(result.group_results[2].observable);
  EXPECT_EQ(result.group_results[2].pose_count, 4);
  EXPECT_EQ(result.group_results[2].tcp_in_flange, Eigen::Vector3d::Zero());
  // The spread of the two that stand alone: half their distance.
  const double half_distance = 0.5 * (result.group_results[0].tcp_in_flange -
                                      result.group_results[1].tcp_in_flange)
                                         .norm();
  EXPECT_NEAR(result.group_spread_mm, half_distance, 1e-12);
}

}  // namespace
}  // namespace tcpcal
