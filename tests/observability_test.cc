// Observability (solver/internal/observability.h): what the poses leave
// undetermined is reported with its directions, never made up.
#include <cmath>
#include <iostream>
#include <string>

#include "gtest/gtest.h"
#include "solver/calibration.h"
#include "tests/solver_test_util.h"

namespace tcpcal {
namespace {

using testing::Contains;
using testing::Geometry;
using testing::Make;
using testing::RelativeRotationAxis;
using testing::SyntheticProblem;
using testing::SyntheticSpec;

TEST(Observability, TwoApproachesLeaveRelativeRotationAxisFree) {
  SyntheticSpec spec;
  spec.geometry = Geometry::kTwoApproaches;
  spec.poses_per_group = 2;
  spec.sigma_mm = 0.05;
  const SyntheticProblem s = Make(spec, 801);
  const Eigen::Vector3d axis =
      RelativeRotationAxis(s.problem.poses[0].world_from_flange_rotation,
                           s.problem.poses[1].world_from_flange_rotation);
  const SolveResult result = Solve(s.problem, SolveOptions());
  EXPECT_EQ(result.status, SolveStatus::kUnderdetermined) << result.message;
  EXPECT_FALSE(result.has_covariance);
  ASSERT_EQ(result.unobservable_directions_in_flange.size(), 1u);
  const Eigen::Vector3d& direction =
      result.unobservable_directions_in_flange[0];
  EXPECT_NEAR(direction.norm(), 1.0, 1e-12);
  EXPECT_GT(std::abs(direction.dot(axis)), 1.0 - 1e-6)
      << direction.transpose() << " vs " << axis.transpose();
  EXPECT_GT(std::abs(direction.dot(s.unobservable_directions_in_flange[0])),
            1.0 - 1e-6);
  EXPECT_LT(result.singular_values(2), 1e-4 * result.singular_values(0));
  EXPECT_GT(result.singular_values(1), 1e-4 * result.singular_values(0));
  EXPECT_GT(result.condition_number, 1e4);
  EXPECT_FALSE(result.message.empty());
  EXPECT_TRUE(Contains(result.message, "approach") ||
              Contains(result.message, "prior"))
      << result.message;
  std::cout << "two approaches: " << result.message << "\n";
}

TEST(Observability, SpinOnlyLeavesSpinAxisFree) {
  SyntheticSpec spec;
  spec.geometry = Geometry::kSpinOnly;
  spec.poses_per_group = 6;
  spec.sigma_mm = 0.05;
  const SyntheticProblem s = Make(spec, 802);
  const SolveResult result = Solve(s.problem, SolveOptions());
  EXPECT_EQ(result.status, SolveStatus::kUnderdetermined) << result.message;
  ASSERT_EQ(result.unobservable_directions_in_flange.size(), 1u);
  EXPECT_GT(std::abs(result.unobservable_directions_in_flange[0].dot(
                Eigen::Vector3d::UnitZ())),
            1.0 - 1e-6)
      << result.unobservable_directions_in_flange[0].transpose();
  EXPECT_TRUE(Contains(result.message, "approach") ||
              Contains(result.message, "prior"))
      << result.message;
}

TEST(Observability, SpinAboutTiltedAxis) {
  SyntheticSpec spec;
  spec.geometry = Geometry::kSpinOnly;
  spec.spin_axis_in_flange = Eigen::Vector3d(1.0, 2.0, 2.0) / 3.0;
  spec.poses_per_group = 5;
  spec.groups = 2;
  const SyntheticProblem s = Make(spec, 803);
  const SolveResult result = Solve(s.problem, SolveOptions());
  EXPECT_EQ(result.status, SolveStatus::kUnderdetermined) << result.message;
  ASSERT_EQ(result.unobservable_directions_in_flange.size(), 1u);
  EXPECT_GT(std::abs(result.unobservable_directions_in_flange[0].dot(
                spec.spin_axis_in_flange)),
            1.0 - 1e-6);
}

TEST(Observability, IdenticalPosesLeaveEverythingFree) {
  SyntheticSpec spec;
  spec.geometry = Geometry::kIdentical;
  spec.poses_per_group = 4;
  const SyntheticProblem s = Make(spec, 804);
  const SolveResult result = Solve(s.problem, SolveOptions());
  EXPECT_EQ(result.status, SolveStatus::kUnderdetermined) << result.message;
  ASSERT_EQ(result.unobservable_directions_in_flange.size(), 3u);
  Eigen::Matrix3d directions;
  for (int k = 0; k < 3; ++k) {
    directions.col(k) = result.unobservable_directions_in_flange[k];
  }
  EXPECT_LT((directions.transpose() * directions - Eigen::Matrix3d::Identity())
                .cwiseAbs()
                .maxCoeff(),
            1e-9);
  EXPECT_TRUE(Contains(result.message, "approach")) << result.message;
  // acos near 1 resolves angles of ~1e-8 rad only.
  EXPECT_LT(result.max_orientation_spread_deg, 1e-5);
}

TEST(Observability, SmallOrientationSpreadWarns) {
  SyntheticSpec spec;
  spec.poses_per_group = 5;
  spec.tilt_min_deg = 2.0;
  spec.tilt_max_deg = 4.0;
  spec.spin_range_deg = 4.0;
  spec.sigma_mm = 0.01;
  const SyntheticProblem s = Make(spec, 805);
  const double spread_deg = testing::MaxOrientationSpreadDeg(s.problem);
  ASSERT_LT(spread_deg, 15.0);
  ASSERT_GT(spread_deg, 1.0);
  const SolveResult result = Solve(s.problem, SolveOptions());
  EXPECT_NEAR(result.max_orientation_spread_deg, spread_deg, 1e-6);
  auto mentions_spread = [](const SolveResult& r) {
    for (const std::string& warning : r.warnings) {
      if (Contains(warning, "spread") || Contains(warning, "orientation")) {
        return true;
      }
    }
    return false;
  };
  EXPECT_TRUE(mentions_spread(result)) << "spread " << spread_deg << " deg";

  const SyntheticProblem wide = Make(SyntheticSpec(), 806);
  const SolveResult wide_result = Solve(wide.problem, SolveOptions());
  ASSERT_GT(testing::MaxOrientationSpreadDeg(wide.problem), 15.0);
  EXPECT_NEAR(wide_result.max_orientation_spread_deg,
              testing::MaxOrientationSpreadDeg(wide.problem), 1e-6);
  EXPECT_FALSE(mentions_spread(wide_result));
}

}  // namespace
}  // namespace tcpcal
