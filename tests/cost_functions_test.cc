// The solver's Ceres residual functors, each on its own: zero at the ground
// truth of exact synthetic data, the autodiff Jacobian against Ceres'
// central differences of the same functor, and a NaN parameter giving NaN
// residuals (never a zero that hides it).
//
// Residual and Jacobian buffers are filled with NaN before each Evaluate, so
// a value the functor does not write shows as NaN and fails the check;
// where NaN is the expected output, they are filled with a finite sentinel
// instead.
#include <ceres/cost_function.h>
#include <ceres/numeric_diff_cost_function.h>
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "solver/calibration.h"
#include "solver/internal/base_tool.h"
#include "solver/internal/direct_input.h"
#include "solver/internal/pairwise_model.h"
#include "solver/internal/pivot_model.h"
#include "tests/solver_test_util.h"

namespace tcpcal::internal {
namespace {

using testing::kExactMm;
using testing::Make;
using testing::SyntheticProblem;
using testing::SyntheticSpec;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
// Marks a residual the functor did not write where NaN is the answer.
constexpr double kSentinel = 12345.678;
// |autodiff - central difference| per Jacobian entry (mm/mm): the residuals
// are linear, so the difference is rounding over the step only.
constexpr double kJacobianTolerance = 1e-7;

using Jacobian = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

struct Evaluation {
  bool ok = false;
  Eigen::Vector3d residual;
  std::vector<Jacobian> jacobians;  // one per parameter block
};

// Evaluates a cost function of 3 residuals and 3-vector parameter blocks,
// its buffers filled with `fill` first.
Evaluation Evaluate(const ceres::CostFunction& cost,
                    const std::vector<Eigen::Vector3d>& parameters,
                    bool with_jacobians, double fill = kNan) {
  EXPECT_EQ(cost.num_residuals(), 3);
  EXPECT_EQ(cost.parameter_block_sizes().size(), parameters.size());
  std::vector<const double*> blocks;
  for (const Eigen::Vector3d& p : parameters) blocks.push_back(p.data());
  Evaluation e;
  e.residual.setConstant(fill);
  e.jacobians.assign(parameters.size(), Jacobian::Constant(fill));
  std::vector<double*> jacobians;
  for (Jacobian& j : e.jacobians) jacobians.push_back(j.data());
  e.ok = cost.Evaluate(blocks.data(), e.residual.data(),
                       with_jacobians ? jacobians.data() : nullptr);
  return e;
}

void ExpectZero(const ceres::CostFunction& cost,
                const std::vector<Eigen::Vector3d>& parameters) {
  const Evaluation e = Evaluate(cost, parameters, false);
  ASSERT_TRUE(e.ok);
  EXPECT_TRUE(e.residual.allFinite()) << e.residual.transpose();
  EXPECT_LT(e.residual.norm(), kExactMm) << e.residual.transpose();
}

// The autodiff cost against central differences of the same functor.
void ExpectJacobiansMatch(const ceres::CostFunction& autodiff,
                          const ceres::CostFunction& numeric,
                          const std::vector<Eigen::Vector3d>& parameters) {
  const Evaluation a = Evaluate(autodiff, parameters, true);
  const Evaluation n = Evaluate(numeric, parameters, true);
  ASSERT_TRUE(a.ok);
  ASSERT_TRUE(n.ok);
  EXPECT_TRUE(a.residual.allFinite());
  EXPECT_GT(a.residual.norm(), 0.1) << "evaluate away from the truth";
  EXPECT_LT((a.residual - n.residual).norm(), 1e-12 * (1 + a.residual.norm()));
  for (size_t b = 0; b < parameters.size(); ++b) {
    SCOPED_TRACE(::testing::Message() << "parameter block " << b);
    EXPECT_TRUE(a.jacobians[b].allFinite()) << a.jacobians[b];
    EXPECT_GT(a.jacobians[b].cwiseAbs().maxCoeff(), 0.1) << a.jacobians[b];
    EXPECT_LT((a.jacobians[b] - n.jacobians[b]).cwiseAbs().maxCoeff(),
              kJacobianTolerance)
        << "autodiff\n"
        << a.jacobians[b] << "\ncentral differences\n"
        << n.jacobians[b];
  }
}

// A NaN in each coordinate of each parameter block in turn: every residual
// that depends on it (a non-zero Jacobian entry at a finite point) is NaN,
// and every other one is NaN or its finite value, never left unwritten.
void ExpectNanPropagates(const ceres::CostFunction& cost,
                         const std::vector<Eigen::Vector3d>& parameters) {
  const Evaluation finite = Evaluate(cost, parameters, true);
  ASSERT_TRUE(finite.ok);
  ASSERT_TRUE(finite.residual.allFinite());
  for (size_t b = 0; b < parameters.size(); ++b) {
    for (int k = 0; k < 3; ++k) {
      SCOPED_TRACE(::testing::Message()
                   << "NaN in parameter block " << b << " coordinate " << k);
      std::vector<Eigen::Vector3d> with_nan = parameters;
      with_nan[b][k] = kNan;
      const Evaluation e = Evaluate(cost, with_nan, false, kSentinel);
      EXPECT_TRUE(e.ok);
      int nan_count = 0;
      for (int r = 0; r < 3; ++r) {
        if (std::isnan(e.residual[r])) {
          ++nan_count;
        } else {
          EXPECT_EQ(finite.jacobians[b](r, k), 0.0)
              << "residual " << r << " depends on the NaN but is "
              << e.residual[r];
          EXPECT_EQ(e.residual[r], finite.residual[r]) << "residual " << r;
        }
      }
      EXPECT_GT(nan_count, 0);
    }
  }
}

SyntheticProblem ExactProblem(int reference_poses = 0) {
  SyntheticSpec spec;
  spec.sigma_mm = 0.0;
  spec.groups = 2;
  spec.poses_per_group = 4;
  spec.reference_poses_per_group = reference_poses;
  return Make(spec, 2101);
}

// A point away from the truth, so that residuals and Jacobians are generic.
const Eigen::Vector3d kOffset(1.5, -2.25, 3.0);

// ---------------------------------------------------------------------------
// PivotResidual: e = R t + p - q.

TEST(PivotResidual, ZeroAtGroundTruth) {
  const SyntheticProblem s = ExactProblem();
  for (const FlangePose& pose : s.problem.poses) {
    const std::unique_ptr<ceres::CostFunction> cost(PivotResidual::Create(
        pose.world_from_flange_rotation, pose.flange_in_world));
    ExpectZero(*cost, {s.tcp_in_flange, s.pins_in_world[pose.group]});
  }
}

TEST(PivotResidual, JacobianMatchesCentralDifferences) {
  const SyntheticProblem s = ExactProblem();
  for (const FlangePose& pose : s.problem.poses) {
    const Eigen::Matrix3d& r = pose.world_from_flange_rotation;
    const Eigen::Vector3d& p = pose.flange_in_world;
    const std::unique_ptr<ceres::CostFunction> cost(
        PivotResidual::Create(r, p));
    ceres::NumericDiffCostFunction<PivotResidual, ceres::CENTRAL, 3, 3, 3>
        numeric(new PivotResidual(r, p));
    ExpectJacobiansMatch(*cost, numeric,
                         {s.tcp_in_flange + kOffset,
                          s.pins_in_world[pose.group] - 2.0 * kOffset});
  }
}

TEST(PivotResidual, NanInGivesNanOut) {
  const SyntheticProblem s = ExactProblem();
  const FlangePose& pose = s.problem.poses[1];
  const std::unique_ptr<ceres::CostFunction> cost(PivotResidual::Create(
      pose.world_from_flange_rotation, pose.flange_in_world));
  ExpectNanPropagates(*cost, {s.tcp_in_flange, s.pins_in_world[0]});
}

// ---------------------------------------------------------------------------
// PairwiseResidual: d = (R_j - R_i) t + (p_j - p_i).

// Every pair of tool poses of one group.
template <typename Check>
void ForEachPair(const SyntheticProblem& s, Check check) {
  const std::vector<FlangePose>& poses = s.problem.poses;
  for (size_t i = 0; i < poses.size(); ++i) {
    for (size_t j = i + 1; j < poses.size(); ++j) {
      if (poses[i].group != poses[j].group) continue;
      check(poses[j].world_from_flange_rotation -
                poses[i].world_from_flange_rotation,
            poses[j].flange_in_world - poses[i].flange_in_world);
    }
  }
}

TEST(PairwiseResidual, ZeroAtGroundTruth) {
  const SyntheticProblem s = ExactProblem();
  int pairs = 0;
  ForEachPair(s, [&](const Eigen::Matrix3d& dr, const Eigen::Vector3d& dp) {
    const std::unique_ptr<ceres::CostFunction> cost(
        PairwiseResidual::Create(dr, dp));
    ExpectZero(*cost, {s.tcp_in_flange});
    ++pairs;
  });
  EXPECT_EQ(pairs, 12);
}

TEST(PairwiseResidual, JacobianMatchesCentralDifferences) {
  const SyntheticProblem s = ExactProblem();
  ForEachPair(s, [&](const Eigen::Matrix3d& dr, const Eigen::Vector3d& dp) {
    const std::unique_ptr<ceres::CostFunction> cost(
        PairwiseResidual::Create(dr, dp));
    ceres::NumericDiffCostFunction<PairwiseResidual, ceres::CENTRAL, 3, 3>
        numeric(new PairwiseResidual(dr, dp));
    ExpectJacobiansMatch(*cost, numeric, {s.tcp_in_flange + kOffset});
  });
}

TEST(PairwiseResidual, NanInGivesNanOut) {
  const SyntheticProblem s = ExactProblem();
  const std::vector<FlangePose>& poses = s.problem.poses;
  const std::unique_ptr<ceres::CostFunction> cost(PairwiseResidual::Create(
      poses[2].world_from_flange_rotation - poses[0].world_from_flange_rotation,
      poses[2].flange_in_world - poses[0].flange_in_world));
  ExpectNanPropagates(*cost, {s.tcp_in_flange});
}

// ---------------------------------------------------------------------------
// ReferencePoseResidual: e = (R t_ref + p) - q.

TEST(ReferencePoseResidual, ZeroAtGroundTruth) {
  const SyntheticProblem s = ExactProblem(/*reference_poses=*/3);
  int references = 0;
  for (const FlangePose& pose : s.problem.poses) {
    if (pose.role != PoseRole::kReference) continue;
    const std::unique_ptr<ceres::CostFunction> cost(
        ReferencePoseResidual::Create(pose.world_from_flange_rotation,
                                      pose.flange_in_world, *s.reference_tcp));
    ExpectZero(*cost, {s.pins_in_world[pose.group]});
    ++references;
  }
  EXPECT_EQ(references, 6);
}

TEST(ReferencePoseResidual, JacobianMatchesCentralDifferences) {
  const SyntheticProblem s = ExactProblem(/*reference_poses=*/3);
  for (const FlangePose& pose : s.problem.poses) {
    if (pose.role != PoseRole::kReference) continue;
    const Eigen::Matrix3d& r = pose.world_from_flange_rotation;
    const Eigen::Vector3d& p = pose.flange_in_world;
    const std::unique_ptr<ceres::CostFunction> cost(
        ReferencePoseResidual::Create(r, p, *s.reference_tcp));
    ceres::NumericDiffCostFunction<ReferencePoseResidual, ceres::CENTRAL, 3, 3>
        numeric(new ReferencePoseResidual(r, p, *s.reference_tcp));
    ExpectJacobiansMatch(*cost, numeric,
                         {s.pins_in_world[pose.group] + kOffset});
  }
}

TEST(ReferencePoseResidual, NanInGivesNanOut) {
  const SyntheticProblem s = ExactProblem(/*reference_poses=*/3);
  const FlangePose& pose = s.problem.poses[0];
  ASSERT_EQ(pose.role, PoseRole::kReference);
  const std::unique_ptr<ceres::CostFunction> cost(ReferencePoseResidual::Create(
      pose.world_from_flange_rotation, pose.flange_in_world, *s.reference_tcp));
  ExpectNanPropagates(*cost, {s.pins_in_world[0]});
}

// ---------------------------------------------------------------------------
// KnownPinResidual: e = R t + (p - q_known).

TEST(KnownPinResidual, ZeroAtGroundTruth) {
  const SyntheticProblem s = ExactProblem();
  for (const FlangePose& pose : s.problem.poses) {
    const std::unique_ptr<ceres::CostFunction> cost(KnownPinResidual::Create(
        pose.world_from_flange_rotation, pose.flange_in_world,
        s.pins_in_world[pose.group]));
    ExpectZero(*cost, {s.tcp_in_flange});
  }
}

TEST(KnownPinResidual, JacobianMatchesCentralDifferences) {
  const SyntheticProblem s = ExactProblem();
  for (const FlangePose& pose : s.problem.poses) {
    const Eigen::Matrix3d& r = pose.world_from_flange_rotation;
    const Eigen::Vector3d& p = pose.flange_in_world;
    const Eigen::Vector3d& q = s.pins_in_world[pose.group];
    const std::unique_ptr<ceres::CostFunction> cost(
        KnownPinResidual::Create(r, p, q));
    ceres::NumericDiffCostFunction<KnownPinResidual, ceres::CENTRAL, 3, 3>
        numeric(new KnownPinResidual(r, p, q));
    ExpectJacobiansMatch(*cost, numeric, {s.tcp_in_flange + kOffset});
  }
}

TEST(KnownPinResidual, NanInGivesNanOut) {
  const SyntheticProblem s = ExactProblem();
  const FlangePose& pose = s.problem.poses[3];
  const std::unique_ptr<ceres::CostFunction> cost(
      KnownPinResidual::Create(pose.world_from_flange_rotation,
                               pose.flange_in_world, s.pins_in_world[0]));
  ExpectNanPropagates(*cost, {s.tcp_in_flange});
}

// ---------------------------------------------------------------------------
// TcpPriorResidual: r = U (t - t_cad), U^T U = sigma^2 C^-1.

struct Prior {
  Eigen::Vector3d tcp_in_flange = Eigen::Vector3d(1.0, 36.0, 114.5);
  Eigen::Matrix3d covariance_mm2;
  double sigma_mm = 0.05;
  Eigen::Matrix3d sqrt_information;  // U, upper triangular

  Prior() {
    covariance_mm2 << 0.25, 0.05, -0.02, 0.05, 0.16, 0.01, -0.02, 0.01, 0.36;
    sqrt_information = Eigen::LLT<Eigen::Matrix3d>(sigma_mm * sigma_mm *
                                                   covariance_mm2.inverse())
                           .matrixU();
  }
};

TEST(TcpPriorResidual, ZeroAtGroundTruth) {
  const Prior prior;
  const std::unique_ptr<ceres::CostFunction> cost(
      TcpPriorResidual::Create(prior.sqrt_information, prior.tcp_in_flange));
  ExpectZero(*cost, {prior.tcp_in_flange});
}

TEST(TcpPriorResidual, SquaredNormIsTheScaledMahalanobisDistance) {
  const Prior prior;
  const std::unique_ptr<ceres::CostFunction> cost(
      TcpPriorResidual::Create(prior.sqrt_information, prior.tcp_in_flange));
  const Evaluation e = Evaluate(*cost, {prior.tcp_in_flange + kOffset},
                                /*with_jacobians=*/false);
  ASSERT_TRUE(e.ok);
  const double expected = prior.sigma_mm * prior.sigma_mm *
                          kOffset.dot(prior.covariance_mm2.inverse() * kOffset);
  EXPECT_NEAR(e.residual.squaredNorm(), expected, 1e-12 * expected);
}

TEST(TcpPriorResidual, JacobianMatchesCentralDifferences) {
  // sigma 1 mm, so that the Jacobian U (entries ~ sigma / the prior's
  // standard deviation) is of order 1, well above the check's floor.
  Prior prior;
  prior.sigma_mm = 1.0;
  prior.sqrt_information =
      Eigen::LLT<Eigen::Matrix3d>(prior.covariance_mm2.inverse()).matrixU();
  const std::unique_ptr<ceres::CostFunction> cost(
      TcpPriorResidual::Create(prior.sqrt_information, prior.tcp_in_flange));
  ceres::NumericDiffCostFunction<TcpPriorResidual, ceres::CENTRAL, 3, 3>
      numeric(
          new TcpPriorResidual(prior.sqrt_information, prior.tcp_in_flange));
  ExpectJacobiansMatch(*cost, numeric, {prior.tcp_in_flange + kOffset});
}

TEST(TcpPriorResidual, NanInGivesNanOut) {
  const Prior prior;
  const std::unique_ptr<ceres::CostFunction> cost(
      TcpPriorResidual::Create(prior.sqrt_information, prior.tcp_in_flange));
  ExpectNanPropagates(*cost, {prior.tcp_in_flange + kOffset});
}

}  // namespace
}  // namespace tcpcal::internal
