// Solve() on tool-frame problems (stage 2): the controllers' procedures on
// exact data, the 5D convention and its free spin, what the poses cannot
// tell, malformed orientation rows, planted mis-touches, CAD frames.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <string>

#include "solver/calibration.h"
#include "tests/support/synthetic_frame.h"

namespace tcpcal {
namespace {

using testing::FrameProcedure;
using testing::FrameSpec;
using testing::FrameSynthetic;
using testing::MakeFrameSynthetic;

double RotationErrorRad(const Eigen::Matrix3d& truth,
                        const Eigen::Matrix3d& estimate) {
  return Eigen::AngleAxisd(truth.transpose() * estimate).angle();
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) *
         180.0 / M_PI;
}

FrameSynthetic Make(FrameProcedure procedure, unsigned seed,
                    double sigma_mm = 1e-6) {
  FrameSpec spec;
  spec.procedure = procedure;
  spec.sigma_mm = sigma_mm;
  spec.jog_sigma_mm = sigma_mm;
  std::mt19937_64 rng(seed);
  return MakeFrameSynthetic(spec, rng);
}

class ExactFrame : public ::testing::TestWithParam<FrameProcedure> {};

TEST_P(ExactFrame, RecoversTcpAndRotation) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const FrameSynthetic s = Make(GetParam(), seed);
    const SolveResult r = Solve(s.problem, SolveOptions());
    ASSERT_EQ(r.status, SolveStatus::kOk) << r.message;
    ASSERT_TRUE(r.tool_frame.has_value());
    EXPECT_EQ(r.tool_frame->status, SolveStatus::kOk) << r.tool_frame->message;
    EXPECT_LT((r.tcp_in_flange - s.tcp_in_flange).norm(), 1e-4);
    EXPECT_LT(RotationErrorRad(s.tool_rotation, r.tool_frame->tool_rotation),
              1e-6);
    EXPECT_TRUE(r.tool_frame->unobservable_axes_in_tool.empty());
    EXPECT_TRUE(r.outliers.empty());
  }
}

INSTANTIATE_TEST_SUITE_P(Procedures, ExactFrame,
                         ::testing::Values(FrameProcedure::kKukaAbc2Point,
                                           FrameProcedure::kAbbElongator,
                                           FrameProcedure::kFanucSixPointXz,
                                           FrameProcedure::kFanucSixPointXy));

TEST(FiveDTool, NamesTheSpinAndFixesItByTheConvention) {
  const FrameSynthetic s = Make(FrameProcedure::kFiveD, 7, 0.05);
  const SolveResult r = Solve(s.problem, SolveOptions());
  ASSERT_EQ(r.status, SolveStatus::kOk) << r.message;
  ASSERT_TRUE(r.tool_frame.has_value());
  const ToolFrameResult& f = *r.tool_frame;
  EXPECT_EQ(f.status, SolveStatus::kUnderdetermined);
  EXPECT_NE(f.message.find("spin"), std::string::npos) << f.message;
  ASSERT_EQ(f.unobservable_axes_in_tool.size(), 1u);
  EXPECT_LT(AngleDeg(f.unobservable_axes_in_tool[0], Eigen::Vector3d::UnitZ()),
            1.0);
  // The taught axis is right; the spin is the minimal rotation's.
  const Eigen::Vector3d taught = f.tool_rotation.col(2);
  EXPECT_LT(AngleDeg(taught, s.tool_rotation.col(2)), 0.2);
  const Eigen::Matrix3d convention =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), taught)
          .toRotationMatrix();
  EXPECT_LT(RotationErrorRad(convention, f.tool_rotation), 1e-9);
  // No variance is made up for the free spin.
  EXPECT_LT(f.rotation_covariance_rad2(2, 2), 1e-12);
  EXPECT_GT(f.rotation_covariance_rad2(0, 0), 0.0);
}

TEST(FiveDTool, FreeSpinMakesTheFrameOkAndStillNamesTheAxis) {
  FrameSynthetic s = Make(FrameProcedure::kFiveD, 7, 0.05);
  s.problem.free_spin = true;
  const SolveResult r = Solve(s.problem, SolveOptions());
  ASSERT_TRUE(r.tool_frame.has_value());
  EXPECT_EQ(r.tool_frame->status, SolveStatus::kOk) << r.tool_frame->message;
  ASSERT_EQ(r.tool_frame->unobservable_axes_in_tool.size(), 1u);
  EXPECT_NE(r.tool_frame->message.find("free spin"), std::string::npos);
}

TEST(PlaneRows, NamingOnlyTheTaughtAxisSideLeavesTheSignOpen) {
  // KUKA 2-point with the plane row naming the x side (xy-x) of the one
  // taught axis: the y axis' sign is open.
  FrameSynthetic s = Make(FrameProcedure::kKukaAbc2Point, 3, 0.05);
  for (FlangePose& pose : s.problem.poses) {
    if (pose.role != PoseRole::kPlane) continue;
    pose.tool_axis = 0;
    pose.axis_sign = -1;
  }
  // Keep the point on the named side: it was at (v, 100) in (x, y); make
  // it (-100, v') by turning the truth is not needed: the sign-open case is
  // structural and reported whatever the fit.
  const SolveResult r = Solve(s.problem, SolveOptions());
  if (r.status == SolveStatus::kOk) {
    ASSERT_TRUE(r.tool_frame.has_value());
    EXPECT_EQ(r.tool_frame->status, SolveStatus::kUnderdetermined);
    EXPECT_NE(r.tool_frame->message.find("sign"), std::string::npos)
        << r.tool_frame->message;
  } else {
    // The plane point lies on the other side at the fit: refused naming it.
    EXPECT_EQ(r.status, SolveStatus::kInvalidInput);
    EXPECT_NE(r.message.find("pose 5"), std::string::npos) << r.message;
  }
}

TEST(OrientationRows, PairwiseFormulationRefusesThem) {
  const FrameSynthetic s = Make(FrameProcedure::kAbbElongator, 2);
  SolveOptions options;
  options.formulation = Formulation::kPairwise;
  const SolveResult r = Solve(s.problem, options);
  EXPECT_EQ(r.status, SolveStatus::kInvalidInput);
  EXPECT_NE(r.message.find("pose 4 (axis+z)"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("pivot"), std::string::npos);
}

TEST(OrientationRows, JogWithoutOriginIsRefusedNamingIt) {
  FrameSynthetic s = Make(FrameProcedure::kFanucSixPointXz, 2);
  s.problem.poses[3].role = PoseRole::kTool;  // the origin
  const SolveResult r = Solve(s.problem, SolveOptions());
  EXPECT_EQ(r.status, SolveStatus::kInvalidInput);
  EXPECT_NE(r.message.find("pose 4 (jog+x)"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("origin"), std::string::npos);
}

TEST(OrientationRows, RotatedJogIsRefusedNamingIt) {
  FrameSynthetic s = Make(FrameProcedure::kFanucSixPointXy, 2);
  FlangePose& jog = s.problem.poses[5];
  jog.world_from_flange_rotation =
      jog.world_from_flange_rotation *
      Eigen::AngleAxisd(0.01, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const SolveResult r = Solve(s.problem, SolveOptions());
  EXPECT_EQ(r.status, SolveStatus::kInvalidInput);
  EXPECT_NE(r.message.find("pose 5 (jog+y)"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("orientation"), std::string::npos);
}

TEST(OrientationRows, TwoOriginsInAGroupAreRefused) {
  FrameSynthetic s = Make(FrameProcedure::kFanucSixPointXz, 2);
  s.problem.poses[2].role = PoseRole::kOrigin;
  const SolveResult r = Solve(s.problem, SolveOptions());
  EXPECT_EQ(r.status, SolveStatus::kInvalidInput);
  EXPECT_NE(r.message.find("poses 2 and 3"), std::string::npos) << r.message;
}

TEST(OrientationRows, ARowAgainstItsRoleIsNeverSilentlyAccepted) {
  FrameSpec spec;
  spec.procedure = FrameProcedure::kAbbElongator;
  spec.orientation_repeats = 3;
  std::mt19937_64 rng(11);
  FrameSynthetic s = MakeFrameSynthetic(spec, rng);
  // Pose 7 is the first axis+x row: say it is axis-x.
  ASSERT_EQ(s.problem.poses[7].role, PoseRole::kAxis);
  ASSERT_EQ(s.problem.poses[7].tool_axis, 0);
  s.problem.poses[7].axis_sign = -1;
  const SolveResult r = Solve(s.problem, SolveOptions());
  const bool refused = r.status == SolveStatus::kInvalidInput &&
                       r.message.find("pose 7") != std::string::npos;
  const bool flagged = r.status == SolveStatus::kOk && r.is_outlier[7];
  EXPECT_TRUE(refused || flagged) << ToString(r.status) << ": " << r.message;
}

TEST(OrientationRows, PlantedMisTouchesAreFlaggedAndNoCleanRow) {
  FrameSpec spec;
  spec.procedure = FrameProcedure::kKukaAbc2Point;
  spec.approach_poses = 10;
  spec.orientation_repeats = 5;
  spec.outlier_fraction = 0.15;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    std::mt19937_64 rng(seed);
    const FrameSynthetic s = MakeFrameSynthetic(spec, rng);
    const SolveResult r = Solve(s.problem, SolveOptions());
    ASSERT_EQ(r.status, SolveStatus::kOk) << r.message;
    for (size_t i = 0; i < s.problem.poses.size(); ++i) {
      // A mis-touch along the row's own free direction (an axis point's
      // lever) is absorbed by its offset: only the rest is visible.
      const FlangePose& p = s.problem.poses[i];
      if (s.is_inlier[i]) {
        EXPECT_FALSE(r.is_outlier[i]) << "seed " << seed << " pose " << i;
        continue;
      }
      const Eigen::Vector3d e =
          s.pin_in_world - p.flange_in_world -
          p.world_from_flange_rotation * s.point_in_flange[i];
      Eigen::Vector3d visible = e;
      const Eigen::Matrix3d tool_in_world =
          p.world_from_flange_rotation * s.tool_rotation;
      if (p.role == PoseRole::kAxis) {  // the lever absorbs its direction
        const Eigen::Vector3d u = tool_in_world.col(p.tool_axis);
        visible -= e.dot(u) * u;
      } else if (p.role == PoseRole::kPlane) {  // (u, v) absorb the plane
        const Eigen::Vector3d n = tool_in_world.col(p.plane_normal_axis);
        visible = e.dot(n) * n;
      }
      if (visible.norm() > 1.0) {
        EXPECT_TRUE(r.is_outlier[i]) << "seed " << seed << " pose " << i;
      }
    }
  }
}

TEST(CadFrame, WithoutOrientationRowsItIsTheFrameAsGiven) {
  FrameSynthetic s = Make(FrameProcedure::kAbbElongator, 4, 0.05);
  s.problem.poses.resize(4);  // the tool rows only
  FramePrior prior;
  prior.tool_rotation = s.tool_rotation;
  prior.sigma_rad = 0.01;
  s.problem.cad_frame = prior;
  const SolveResult r = Solve(s.problem, SolveOptions());
  ASSERT_EQ(r.status, SolveStatus::kOk) << r.message;
  ASSERT_TRUE(r.tool_frame.has_value());
  EXPECT_EQ(r.tool_frame->status, SolveStatus::kOk);
  EXPECT_LT(RotationErrorRad(s.tool_rotation, r.tool_frame->tool_rotation),
            1e-12);
  EXPECT_NEAR(r.tool_frame->rotation_covariance_rad2(1, 1), 1e-4, 1e-12);
}

TEST(CadFrame, APriorPullsAFiveDToolsSpin) {
  FrameSynthetic s = Make(FrameProcedure::kFiveD, 9, 0.05);
  FramePrior prior;
  prior.tool_rotation = s.tool_rotation;
  prior.sigma_rad = 0.5 * M_PI / 180.0;
  s.problem.cad_frame = prior;
  const SolveResult r = Solve(s.problem, SolveOptions());
  ASSERT_EQ(r.status, SolveStatus::kOk) << r.message;
  ASSERT_TRUE(r.tool_frame.has_value());
  EXPECT_EQ(r.tool_frame->status, SolveStatus::kOk) << r.tool_frame->message;
  EXPECT_LT(RotationErrorRad(s.tool_rotation, r.tool_frame->tool_rotation),
            0.05);
  // The spin's standard deviation is the prior's.
  EXPECT_NEAR(std::sqrt(r.tool_frame->rotation_covariance_rad2(2, 2)),
              prior.sigma_rad, 0.05 * prior.sigma_rad);
}

TEST(DirectCad, TakesTheCadFrameAsGiven) {
  Problem problem;
  problem.method = Method::kDirectCad;
  problem.cad_tcp =
      TcpPrior{Eigen::Vector3d(1, 2, 200), Eigen::Matrix3d::Zero()};
  FramePrior prior;
  prior.tool_rotation =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix();
  problem.cad_frame = prior;
  const SolveResult r = Solve(problem, SolveOptions());
  ASSERT_EQ(r.status, SolveStatus::kOk);
  ASSERT_TRUE(r.tool_frame.has_value());
  EXPECT_EQ(r.tool_frame->tool_rotation, prior.tool_rotation);
  EXPECT_FALSE(r.tool_frame->has_covariance);
}

TEST(TcpOnlyProblems, HaveNoToolFrame) {
  FrameSynthetic s = Make(FrameProcedure::kAbbElongator, 4, 0.05);
  s.problem.poses.resize(4);
  const SolveResult r = Solve(s.problem, SolveOptions());
  ASSERT_EQ(r.status, SolveStatus::kOk);
  EXPECT_FALSE(r.tool_frame.has_value());
}

}  // namespace
}  // namespace tcpcal
