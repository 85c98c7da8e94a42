// Direct input (solver/internal/direct_input.h): a measured pin, the CAD
// TCP as given, and a CAD TCP with a covariance as a prior on the fit.
//
// Bounds with noise are statistical (see solver_test_util.h): a TCP error
// e passes when e^T C^-1 e <= kChiSquare3Dof999, C the Cramer-Rao bound.
#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "gtest/gtest.h"
#include "solver/calibration.h"
#include "tests/solver_test_util.h"

namespace tcpcal {
namespace {

using testing::ChiSquare;
using testing::CramerRaoTcp;
using testing::Geometry;
using testing::Homogeneous;
using testing::kChiSquare3Dof999;
using testing::kExactMm;
using testing::Make;
using testing::RelativeDifference;
using testing::RelativeRotationAxis;
using testing::SyntheticProblem;
using testing::SyntheticSpec;
using testing::WithLoss;

Eigen::Vector3d MeanInverseTransform(const Problem& problem,
                                     const Eigen::Vector3d& pin_in_world) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const FlangePose& pose : problem.poses) {
    sum += pose.world_from_flange_rotation.transpose() *
           (pin_in_world - pose.flange_in_world);
  }
  return sum / static_cast<double>(problem.poses.size());
}

TEST(DirectMeasured, ExactDataGivesMeanOfInverseTransforms) {
  SyntheticSpec spec;
  spec.sigma_mm = 0.0;
  spec.poses_per_group = 5;
  SyntheticProblem s = Make(spec, 601);
  s.problem.method = Method::kDirectMeasured;
  s.problem.pin_in_world = s.pins_in_world[0];
  const SolveResult result = Solve(s.problem, SolveOptions());
  ASSERT_EQ(result.status, SolveStatus::kOk) << result.message;
  EXPECT_EQ(result.method, Method::kDirectMeasured);
  EXPECT_LT((result.tcp_in_flange - s.tcp_in_flange).norm(), kExactMm);
  EXPECT_LT((result.tcp_in_flange -
             MeanInverseTransform(s.problem, s.pins_in_world[0]))
                .norm(),
            kExactMm);
}

TEST(DirectMeasured, LossNoneIsMeanOfInverseTransformsWithNoise) {
  SyntheticSpec spec;
  spec.sigma_mm = 0.1;
  spec.poses_per_group = 6;
  SyntheticProblem s = Make(spec, 602);
  s.problem.method = Method::kDirectMeasured;
  s.problem.pin_in_world = s.pins_in_world[0];
  SolveOptions options;
  options.loss = LossType::kNone;
  options.sigma_mm = 0.1;
  const SolveResult result = Solve(s.problem, options);
  ASSERT_EQ(result.status, SolveStatus::kOk) << result.message;
  EXPECT_LT((result.tcp_in_flange -
             MeanInverseTransform(s.problem, s.pins_in_world[0]))
                .norm(),
            kExactMm);
  // sum R_i^T R_i = m I: the covariance is sigma^2 / m per axis.
  ASSERT_TRUE(result.has_covariance);
  const Eigen::Matrix3d expected_cov = Eigen::Matrix3d::Identity() * 0.01 / 6.0;
  EXPECT_LT(RelativeDifference(result.tcp_covariance_mm2, expected_cov), 1e-9);
  EXPECT_LT(RelativeDifference(result.tcp_covariance_mm2,
                               CramerRaoTcp(s.problem, {}, 0.1)),
            1e-9);
}

TEST(DirectMeasured, SinglePose) {
  SyntheticSpec spec;
  spec.sigma_mm = 0.1;
  spec.poses_per_group = 1;
  SyntheticProblem s = Make(spec, 603);
  s.problem.method = Method::kDirectMeasured;
  s.problem.pin_in_world = s.pins_in_world[0];
  const FlangePose& pose = s.problem.poses[0];
  const Eigen::Vector3d expected = pose.world_from_flange_rotation.transpose() *
                                   (s.pins_in_world[0] - pose.flange_in_world);
  // r = A^-1 q with the homogeneous matrices.
  const Eigen::Vector4d r =
      Homogeneous(pose).inverse() * s.pins_in_world[0].homogeneous();
  EXPECT_LT((expected - r.head<3>()).norm(), kExactMm);
  for (LossType loss : {LossType::kCauchy, LossType::kNone}) {
    SCOPED_TRACE(ToString(loss));
    const SolveResult result = Solve(s.problem, WithLoss(loss));
    EXPECT_EQ(result.status, SolveStatus::kOk) << result.message;
    EXPECT_LT((result.tcp_in_flange - expected).norm(), kExactMm);
    EXPECT_TRUE(result.outliers.empty()) << result.outliers.size();
  }
}

TEST(DirectCad, ReturnsGivenTcpAsIs) {
  Problem problem;
  problem.method = Method::kDirectCad;
  TcpPrior cad;
  cad.tcp_in_flange = Eigen::Vector3d(1.25, -3.5, 187.125);
  problem.cad_tcp = cad;
  const SolveResult result = Solve(problem, SolveOptions());
  ASSERT_EQ(result.status, SolveStatus::kOk) << result.message;
  EXPECT_EQ(result.method, Method::kDirectCad);
  EXPECT_EQ(result.tcp_in_flange, cad.tcp_in_flange);
  EXPECT_FALSE(result.has_covariance);
  EXPECT_EQ(result.tcp_covariance_mm2, Eigen::Matrix3d::Zero());
}

TEST(DirectCad, ReportsGivenCovariance) {
  Problem problem;
  problem.method = Method::kDirectCad;
  TcpPrior cad;
  cad.tcp_in_flange = Eigen::Vector3d(0.1, 0.2, 150.0);
  cad.covariance_mm2 << 0.04, 0.01, 0.0, 0.01, 0.09, 0.0, 0.0, 0.0, 0.25;
  problem.cad_tcp = cad;
  const SolveResult result = Solve(problem, SolveOptions());
  ASSERT_EQ(result.status, SolveStatus::kOk) << result.message;
  EXPECT_EQ(result.tcp_in_flange, cad.tcp_in_flange);
  EXPECT_TRUE(result.has_covariance);
  EXPECT_EQ(result.tcp_covariance_mm2, cad.covariance_mm2);
}

// ---------------------------------------------------------------------------
// A CAD value with a covariance as a prior.

// MAP of the linear model plus the prior, by dense normal equations.
Eigen::Vector3d SolveLinearWithPrior(const Problem& problem, double sigma_mm) {
  Eigen::Matrix<double, 6, 6> h = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> v = Eigen::Matrix<double, 6, 1>::Zero();
  for (const FlangePose& pose : problem.poses) {
    Eigen::Matrix<double, 3, 6> j;
    j << pose.world_from_flange_rotation, -Eigen::Matrix3d::Identity();
    h += j.transpose() * j / (sigma_mm * sigma_mm);
    v -= j.transpose() * pose.flange_in_world / (sigma_mm * sigma_mm);
  }
  const Eigen::Matrix3d prior_information =
      problem.cad_tcp->covariance_mm2.inverse();
  h.topLeftCorner<3, 3>() += prior_information;
  v.head<3>() += prior_information * problem.cad_tcp->tcp_in_flange;
  return h.ldlt().solve(v).head<3>();
}

TEST(CadPrior, MovesTwoApproachTcpOnlyAlongUnobservableAxis) {
  SyntheticSpec spec;
  spec.geometry = Geometry::kTwoApproaches;
  spec.poses_per_group = 2;
  spec.sigma_mm = 0.05;
  const SyntheticProblem s = Make(spec, 701);
  const Eigen::Vector3d axis =
      RelativeRotationAxis(s.problem.poses[0].world_from_flange_rotation,
                           s.problem.poses[1].world_from_flange_rotation);
  const Eigen::Vector3d across = axis.unitOrthogonal();
  const double prior_variance_mm2 = 25.0;

  auto with_prior = [&](const Eigen::Vector3d& prior_tcp) {
    Problem problem = s.problem;
    TcpPrior cad;
    cad.tcp_in_flange = prior_tcp;
    cad.covariance_mm2 = prior_variance_mm2 * Eigen::Matrix3d::Identity();
    problem.cad_tcp = cad;
    return problem;
  };
  const Problem along = with_prior(s.tcp_in_flange + 2.0 * axis);
  const Problem along_and_across =
      with_prior(s.tcp_in_flange + 2.0 * axis + 3.0 * across);

  for (LossType loss : {LossType::kNone, LossType::kCauchy}) {
    SCOPED_TRACE(ToString(loss));
    SolveOptions options;
    options.loss = loss;
    options.sigma_mm = 0.05;
    const SolveResult a = Solve(along, options);
    const SolveResult b = Solve(along_and_across, options);
    ASSERT_EQ(a.status, SolveStatus::kOk) << a.message;
    ASSERT_EQ(b.status, SolveStatus::kOk) << b.message;
    // No data along the axis: the prior decides that component alone.
    EXPECT_NEAR(a.tcp_in_flange.dot(axis),
                along.cad_tcp->tcp_in_flange.dot(axis), 1e-6);
    EXPECT_NEAR(b.tcp_in_flange.dot(axis),
                along_and_across.cad_tcp->tcp_in_flange.dot(axis), 1e-6);
    // Across it the data (information ~ 1/sigma^2) outweighs the 5 mm prior:
    // moving the prior 3 mm across moves the TCP by well under 0.01 mm.
    EXPECT_LT((a.tcp_in_flange - b.tcp_in_flange).norm(), 0.01);
    ASSERT_TRUE(a.has_covariance);
    EXPECT_NEAR(axis.dot(a.tcp_covariance_mm2 * axis), prior_variance_mm2,
                1e-3 * prior_variance_mm2);
    if (loss == LossType::kNone) {
      // The prior is ~1e4 times weaker than the data: the iterated solution
      // agrees with the closed form to ~1e-11 relative, not to the last bit.
      EXPECT_LT((a.tcp_in_flange - SolveLinearWithPrior(along, 0.05)).norm(),
                1e-7);
      EXPECT_LT((b.tcp_in_flange - SolveLinearWithPrior(along_and_across, 0.05))
                    .norm(),
                1e-7);
      EXPECT_LT(RelativeDifference(a.tcp_covariance_mm2,
                                   CramerRaoTcp(along, {}, 0.05)),
                1e-6);
    }
  }
}

}  // namespace
}  // namespace tcpcal
