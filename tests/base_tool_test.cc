// The base-tool method (solver/internal/base_tool.h): a reference tool with
// a known TCP fixes the pins, the new tool's poses give its TCP.
//
// Bounds with noise are statistical (see solver_test_util.h): a TCP error
// e passes when e^T C^-1 e <= kChiSquare3Dof999, C the Cramer-Rao bound.
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <iostream>

#include "gtest/gtest.h"
#include "solver/calibration.h"
#include "tests/solver_test_util.h"

namespace tcpcal {
namespace {

using testing::ChiSquare;
using testing::CramerRaoTcp;
using testing::Homogeneous;
using testing::kChiSquare3Dof999;
using testing::kExactMm;
using testing::Make;
using testing::RelativeDifference;
using testing::SolveLinear;
using testing::SyntheticProblem;
using testing::SyntheticSpec;
using testing::WithLoss;

TEST(BaseTool, OnePoseEachIsTheTransferFormula) {
  SyntheticSpec spec;
  spec.reference_poses_per_group = 1;
  spec.poses_per_group = 1;
  spec.sigma_mm = 0.05;  // Exactly determined: noise does not matter.
  const SyntheticProblem s = Make(spec, 501);
  ASSERT_EQ(s.problem.method, Method::kBaseTool);
  ASSERT_EQ(s.problem.poses[0].role, PoseRole::kReference);
  ASSERT_EQ(s.problem.poses[1].role, PoseRole::kTool);

  // r2 = A2^-1 A1 r1, by hand.
  const Eigen::Matrix4d a1 = Homogeneous(s.problem.poses[0]);
  const Eigen::Matrix4d a2 = Homogeneous(s.problem.poses[1]);
  const Eigen::Vector4d r1 =
      s.problem.reference_tcp->tcp_in_flange.homogeneous();
  const Eigen::Vector4d r2 = a2.inverse() * a1 * r1;

  // Exactly determined: every loss gives the formula; there is no
  // redundancy (and no sigma given), so the covariance cannot be scaled and
  // no pose can be called an outlier.
  for (LossType loss : {LossType::kCauchy, LossType::kNone}) {
    SCOPED_TRACE(ToString(loss));
    const SolveResult result = Solve(s.problem, WithLoss(loss));
    EXPECT_EQ(result.status, SolveStatus::kOk) << result.message;
    EXPECT_EQ(result.method, Method::kBaseTool);
    EXPECT_LT((result.tcp_in_flange - r2.head<3>()).norm(), kExactMm);
    ASSERT_EQ(result.pins.size(), 1u);
    EXPECT_LT((result.pins[0].pin_in_world - (a1 * r1).head<3>()).norm(),
              kExactMm);
    EXPECT_FALSE(result.has_covariance);
    EXPECT_TRUE(result.outliers.empty()) << result.outliers.size();
  }
}

TEST(BaseTool, NoisyErrorWithinCramerRaoBound) {
  SyntheticSpec spec;
  spec.reference_poses_per_group = 4;
  spec.poses_per_group = 4;
  spec.groups = 2;
  spec.sigma_mm = 0.1;
  const SyntheticProblem s = Make(spec, 502);
  const SolveResult result = Solve(s.problem, SolveOptions());
  ASSERT_EQ(result.status, SolveStatus::kOk) << result.message;
  const double chi2 =
      ChiSquare(result.tcp_in_flange - s.tcp_in_flange, s.crlb_tcp_cov);
  std::cout << "base tool: chi2 " << chi2 << "\n";
  EXPECT_LE(chi2, kChiSquare3Dof999);
}

TEST(BaseTool, ReferenceCovarianceIncreasesTcpCovariance) {
  SyntheticSpec spec;
  spec.reference_poses_per_group = 3;
  spec.poses_per_group = 4;
  spec.sigma_mm = 0.1;
  SyntheticProblem s = Make(spec, 503);
  SolveOptions options;
  options.loss = LossType::kNone;
  options.sigma_mm = 0.1;

  const SolveResult exact_reference = Solve(s.problem, options);
  ASSERT_EQ(exact_reference.status, SolveStatus::kOk)
      << exact_reference.message;
  ASSERT_TRUE(exact_reference.has_covariance);
  EXPECT_LT(RelativeDifference(exact_reference.tcp_covariance_mm2,
                               CramerRaoTcp(s.problem, {}, 0.1)),
            1e-6);

  const Eigen::Matrix3d reference_cov = 0.04 * Eigen::Matrix3d::Identity();
  Problem uncertain = s.problem;
  uncertain.reference_tcp->covariance_mm2 = reference_cov;
  const SolveResult uncertain_reference = Solve(uncertain, options);
  ASSERT_EQ(uncertain_reference.status, SolveStatus::kOk)
      << uncertain_reference.message;
  ASSERT_TRUE(uncertain_reference.has_covariance);

  const Eigen::Matrix3d increase = uncertain_reference.tcp_covariance_mm2 -
                                   exact_reference.tcp_covariance_mm2;
  const double min_increase =
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(increase).eigenvalues()(0);
  std::cout << "tcp cov trace: exact reference "
            << exact_reference.tcp_covariance_mm2.trace()
            << ", uncertain reference "
            << uncertain_reference.tcp_covariance_mm2.trace() << "\n";
  EXPECT_GT(increase.trace(), 0.01);
  EXPECT_GT(min_increase, -1e-12);

  // Bracket: no estimator beats the Bayesian bound with the reference TCP
  // as an unknown with its prior; plain propagation with the reference TCP
  // fixed, cov_exact + G C_ref G^T (G = d t / d t_ref of the linear
  // solution), is what ignoring the reference rows' information costs.
  const Eigen::Matrix3d bayesian_bound = CramerRaoTcp(uncertain, {}, 0.1);
  Eigen::Matrix3d g;
  const Eigen::Vector3d t0 = SolveLinear(s.problem).tcp_in_flange;
  for (int k = 0; k < 3; ++k) {
    Problem shifted = s.problem;
    shifted.reference_tcp->tcp_in_flange += Eigen::Vector3d::Unit(k);
    g.col(k) = SolveLinear(shifted).tcp_in_flange - t0;
  }
  const Eigen::Matrix3d propagated =
      exact_reference.tcp_covariance_mm2 + g * reference_cov * g.transpose();
  const auto min_eigenvalue = [](const Eigen::Matrix3d& m) {
    return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(m).eigenvalues()(0);
  };
  EXPECT_GT(
      min_eigenvalue(uncertain_reference.tcp_covariance_mm2 - bayesian_bound),
      -1e-9)
      << "reported\n"
      << uncertain_reference.tcp_covariance_mm2 << "\nbound\n"
      << bayesian_bound;
  EXPECT_GT(min_eigenvalue(propagated - uncertain_reference.tcp_covariance_mm2),
            -1e-9)
      << "reported\n"
      << uncertain_reference.tcp_covariance_mm2 << "\npropagated\n"
      << propagated;
}

}  // namespace
}  // namespace tcpcal
