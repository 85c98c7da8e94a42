// Monte Carlo of the tool frame (the "must show"): for the KUKA
// ABC 2-point, ABB elongator and FANUC six-point (XZ, XY) geometries, clean
// and with 15% mis-touches, the rotation error's RMS over repeated noise
// draws stays within 1.1x its Cramer-Rao bound (sqrt of the trace, computed
// independently in tests/support/synthetic_frame.cc), the TCP's too, and
// the reported rotation covariance matches the bound.
//
// The margin: with 200 draws the RMS of a 3-dof error is known to about 3%
// (one standard deviation); the robust loss costs about 3% on clean data.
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

constexpr int kDraws = 200;

struct Case {
  const char* name;
  FrameProcedure procedure;
  bool outliers;
};

class FrameMonteCarlo : public ::testing::TestWithParam<Case> {};

TEST_P(FrameMonteCarlo, RotationErrorWithinTheCramerRaoBound) {
  const Case& c = GetParam();
  FrameSpec spec;
  spec.procedure = c.procedure;
  if (c.outliers) {
    spec.approach_poses = 10;
    spec.orientation_repeats = 4;
    spec.outlier_fraction = 0.15;
  }
  std::mt19937_64 rng(20261216);
  FrameSynthetic s = testing::MakeFrameSynthetic(spec, rng);
  ASSERT_EQ(s.outliers.empty(), !c.outliers);
  double rotation_sq = 0.0, tcp_sq = 0.0, reported_trace = 0.0;
  int solved = 0;
  for (int draw = 0; draw < kDraws; ++draw) {
    testing::RedrawFrameErrors(spec, rng, &s);
    SolveOptions options;
    options.jog_sigma_mm = spec.jog_sigma_mm;
    const SolveResult r = Solve(s.problem, options);
    ASSERT_EQ(r.status, SolveStatus::kOk) << r.message;
    ASSERT_TRUE(r.tool_frame.has_value());
    ASSERT_EQ(r.tool_frame->status, SolveStatus::kOk)
        << "draw " << draw << ": " << r.tool_frame->message;
    const Eigen::AngleAxisd d(s.tool_rotation.transpose() *
                              r.tool_frame->tool_rotation);
    rotation_sq += d.angle() * d.angle();
    tcp_sq += (r.tcp_in_flange - s.tcp_in_flange).squaredNorm();
    reported_trace += r.tool_frame->rotation_covariance_rad2.trace();
    ++solved;
  }
  const double rotation_bound = std::sqrt(s.crlb_rotation_cov.trace());
  const double tcp_bound = std::sqrt(s.crlb_tcp_cov.trace());
  const double rotation_ratio =
      std::sqrt(rotation_sq / solved) / rotation_bound;
  const double tcp_ratio = std::sqrt(tcp_sq / solved) / tcp_bound;
  const double covariance_ratio =
      reported_trace / solved / s.crlb_rotation_cov.trace();
  std::printf(
      "%s: rotation RMS %.4f deg = %.3f x bound, TCP %.3f x bound, "
      "reported/bound %.3f\n",
      c.name, std::sqrt(rotation_sq / solved) * 180.0 / M_PI, rotation_ratio,
      tcp_ratio, covariance_ratio);
  EXPECT_LE(rotation_ratio, 1.1);
  EXPECT_LE(tcp_ratio, 1.1);
  EXPECT_GT(covariance_ratio, 0.8);
  EXPECT_LT(covariance_ratio, 1.25);
}

INSTANTIATE_TEST_SUITE_P(
    Procedures, FrameMonteCarlo,
    ::testing::Values(
        Case{"KukaAbc2Point", FrameProcedure::kKukaAbc2Point, false},
        Case{"AbbElongator", FrameProcedure::kAbbElongator, false},
        Case{"FanucSixPointXz", FrameProcedure::kFanucSixPointXz, false},
        Case{"FanucSixPointXy", FrameProcedure::kFanucSixPointXy, false},
        Case{"KukaAbc2PointMisTouches", FrameProcedure::kKukaAbc2Point, true},
        Case{"AbbElongatorMisTouches", FrameProcedure::kAbbElongator, true},
        Case{"FanucSixPointXzMisTouches", FrameProcedure::kFanucSixPointXz,
             true},
        Case{"FanucSixPointXyMisTouches", FrameProcedure::kFanucSixPointXy,
             true}),
    [](const ::testing::TestParamInfo<Case>& info) { return info.param.name; });

}  // namespace
}  // namespace tcpcal
