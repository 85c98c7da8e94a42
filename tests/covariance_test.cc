// The covariance of the result (solver/internal/summarise.h, the models'
// TcpCovariance): against ceres::Covariance of the same problem, and sigma
// estimated within its chi-square band.
#include <array>
#include <iostream>
#include <utility>
#include <vector>

#include "ceres/ceres.h"
#include "gtest/gtest.h"
#include "solver/calibration.h"
#include "tests/solver_test_util.h"

namespace tcpcal {
namespace {

using testing::LinearSolution;
using testing::Make;
using testing::RelativeDifference;
using testing::SolveLinear;
using testing::SyntheticProblem;
using testing::SyntheticSpec;
using testing::WithLoss;

// e = R t + p - q: 3 residuals, mm; parameters t (flange), q (world).
struct PivotResidual {
  PivotResidual(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& p)
      : world_from_flange_rotation(rotation), flange_in_world(p) {}

  template <typename T>
  bool operator()(const T* tcp_in_flange, const T* pin_in_world,
                  T* residual) const {
    for (int r = 0; r < 3; ++r) {
      residual[r] = T(flange_in_world(r)) - pin_in_world[r];
      for (int c = 0; c < 3; ++c) {
        residual[r] += T(world_from_flange_rotation(r, c)) * tcp_in_flange[c];
      }
    }
    return true;
  }

  static ceres::CostFunction* Create(const FlangePose& pose) {
    return new ceres::AutoDiffCostFunction<PivotResidual, 3, 3, 3>(
        new PivotResidual(pose.world_from_flange_rotation,
                          pose.flange_in_world));
  }

  const Eigen::Matrix3d world_from_flange_rotation;
  const Eigen::Vector3d flange_in_world;
};

// (J^T J)^-1 blocks of the unweighted pivot problem by ceres::Covariance,
// evaluated at (tcp, pins): TCP block first, then one per group.
std::vector<Eigen::Matrix3d> CeresCovariance(
    const Problem& problem, const Eigen::Vector3d& tcp_in_flange,
    const std::vector<Eigen::Vector3d>& pins_in_world) {
  double tcp[3] = {tcp_in_flange.x(), tcp_in_flange.y(), tcp_in_flange.z()};
  std::vector<std::array<double, 3>> pins;
  for (const Eigen::Vector3d& pin : pins_in_world) {
    pins.push_back({pin.x(), pin.y(), pin.z()});
  }
  ceres::Problem ceres_problem;
  for (const FlangePose& pose : problem.poses) {
    ceres_problem.AddResidualBlock(PivotResidual::Create(pose), nullptr, tcp,
                                   pins[pose.group].data());
  }
  ceres::Covariance::Options options;
  options.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance covariance(options);
  std::vector<std::pair<const double*, const double*>> blocks = {{tcp, tcp}};
  for (const auto& pin : pins) blocks.emplace_back(pin.data(), pin.data());
  EXPECT_TRUE(covariance.Compute(blocks, &ceres_problem));
  std::vector<Eigen::Matrix3d> result;
  for (const auto& [a, b] : blocks) {
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> block;
    EXPECT_TRUE(covariance.GetCovarianceBlock(a, b, block.data()));
    result.push_back(block);
  }
  return result;
}

TEST(Covariance, GivenSigmaMatchesCeresCovariance) {
  SyntheticSpec spec;
  spec.poses_per_group = 6;
  spec.groups = 2;
  spec.sigma_mm = 0.1;
  const SyntheticProblem s = Make(spec, 1101);
  SolveOptions options;
  options.loss = LossType::kNone;
  options.sigma_mm = 0.1;
  const SolveResult result = Solve(s.problem, options);
  ASSERT_EQ(result.status, SolveStatus::kOk) << result.message;
  ASSERT_TRUE(result.has_covariance);
  EXPECT_FALSE(result.sigma_estimated);
  EXPECT_EQ(result.sigma_mm, 0.1);

  const LinearSolution linear = SolveLinear(s.problem);
  const std::vector<Eigen::Matrix3d> ceres_cov =
      CeresCovariance(s.problem, linear.tcp_in_flange, linear.pins_in_world);
  const double relative =
      RelativeDifference(result.tcp_covariance_mm2, 0.01 * ceres_cov[0]);
  std::cout << "tcp covariance vs ceres::Covariance: relative difference "
            << relative << "\n";
  EXPECT_LT(relative, 1e-9) << result.tcp_covariance_mm2 << "\nvs\n"
                            << 0.01 * ceres_cov[0];
  // The same as the Cramer-Rao bound of this (linear Gaussian) model.
  EXPECT_LT(RelativeDifference(result.tcp_covariance_mm2, s.crlb_tcp_cov),
            1e-9);
  ASSERT_EQ(result.pins.size(), 2u);
  for (int g = 0; g < 2; ++g) {
    EXPECT_LT(RelativeDifference(result.pins[g].covariance_mm2,
                                 0.01 * ceres_cov[1 + g]),
              1e-9)
        << "group " << g;
  }

  // Sigma estimated instead: the same (J^T J)^-1 scaled by sigma-hat^2.
  const SolveResult estimated = Solve(s.problem, WithLoss(LossType::kNone));
  ASSERT_EQ(estimated.status, SolveStatus::kOk) << estimated.message;
  ASSERT_TRUE(estimated.has_covariance);
  EXPECT_TRUE(estimated.sigma_estimated);
  EXPECT_LT(RelativeDifference(
                estimated.tcp_covariance_mm2,
                estimated.sigma_mm * estimated.sigma_mm * ceres_cov[0]),
            1e-9);
}

TEST(Covariance, EstimatedSigmaWithinChiSquareBand) {
  SyntheticSpec spec;
  spec.poses_per_group = 200;
  spec.sigma_mm = 0.1;
  const SyntheticProblem s = Make(spec, 1201);
  // sigma-hat^2 (3m - n) / sigma^2 ~ chi-square(594): 99.9% of sigma-hat /
  // sigma lies in [0.906, 1.096]. The robust default is held to the same.
  for (LossType loss : {LossType::kNone, LossType::kCauchy}) {
    SCOPED_TRACE(ToString(loss));
    const SolveResult result = Solve(s.problem, WithLoss(loss));
    ASSERT_EQ(result.status, SolveStatus::kOk) << result.message;
    EXPECT_TRUE(result.sigma_estimated);
    std::cout << ToString(loss)
              << ": sigma-hat / sigma = " << result.sigma_mm / 0.1 << "\n";
    EXPECT_GT(result.sigma_mm / 0.1, 0.906);
    EXPECT_LT(result.sigma_mm / 0.1, 1.096);
    EXPECT_TRUE(result.has_covariance);
  }
}

}  // namespace
}  // namespace tcpcal
