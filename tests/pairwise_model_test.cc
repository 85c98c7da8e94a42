// The pairwise formulation (solver/internal/pairwise_model.h): through
// Solve() against the pivot model and the Cramer-Rao bound; on its own, its
// pairs, its reduced system against the dense pair equations, its covariance
// against every pose's error propagated through the correlated pairs, and
// its pins.
//
// Bounds with noise are statistical (see solver_test_util.h): a TCP error
// e passes when e^T C^-1 e <= kChiSquare3Dof999, C the Cramer-Rao bound.
#include "solver/internal/pairwise_model.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "solver/calibration.h"
#include "solver/internal/model.h"
#include "tests/solver_test_util.h"

namespace tcpcal {
namespace {

using internal::MakeModel;
using internal::Model;
using internal::ModelData;
using internal::ModelRow;
using internal::ReducedSystem;
using internal::RowPair;
using testing::ChiSquare;
using testing::kChiSquare3Dof999;
using testing::kExactMm;
using testing::Make;
using testing::RelativeDifference;
using testing::SyntheticProblem;
using testing::SyntheticSpec;
using testing::WithLoss;

TEST(Pairwise, ExactDataMatchesPivot) {
  SyntheticSpec spec;
  spec.sigma_mm = 0.0;
  spec.groups = 2;
  spec.poses_per_group = 5;
  const SyntheticProblem s = Make(spec, 401);
  SolveOptions pairwise;
  pairwise.formulation = Formulation::kPairwise;
  const SolveResult pivot_result = Solve(s.problem, SolveOptions());
  const SolveResult pairwise_result = Solve(s.problem, pairwise);
  ASSERT_EQ(pivot_result.status, SolveStatus::kOk) << pivot_result.message;
  ASSERT_EQ(pairwise_result.status, SolveStatus::kOk)
      << pairwise_result.message;
  EXPECT_EQ(pairwise_result.formulation, Formulation::kPairwise);
  EXPECT_LT((pairwise_result.tcp_in_flange - s.tcp_in_flange).norm(), kExactMm);
  EXPECT_LT((pairwise_result.tcp_in_flange - pivot_result.tcp_in_flange).norm(),
            kExactMm);
}

TEST(Pairwise, NoisyErrorWithinCramerRaoBound) {
  for (uint64_t seed : {402, 403}) {
    SyntheticSpec spec;
    spec.poses_per_group = 8;
    spec.groups = seed == 402 ? 1 : 3;
    spec.sigma_mm = 0.1;
    const SyntheticProblem s = Make(spec, seed);
    SolveOptions options;
    options.formulation = Formulation::kPairwise;
    const SolveResult result = Solve(s.problem, options);
    ASSERT_EQ(result.status, SolveStatus::kOk) << result.message;
    const double chi2 =
        ChiSquare(result.tcp_in_flange - s.tcp_in_flange, s.crlb_tcp_cov);
    std::cout << "pairwise " << spec.groups << " groups: chi2 " << chi2 << "\n";
    EXPECT_LE(chi2, kChiSquare3Dof999) << "seed " << seed;
  }
}

// ---------------------------------------------------------------------------
// The model on its own.

std::unique_ptr<Model> PairwiseModelOf(const Problem& problem) {
  SolveOptions options;
  options.formulation = Formulation::kPairwise;
  std::string error;
  std::unique_ptr<Model> model = MakeModel(problem, options, &error);
  EXPECT_NE(model, nullptr) << error;
  return model;
}

// Tool rows; row i in group pins[i].
ModelData ToolRows(const std::vector<int>& pins, int pin_count) {
  ModelData data;
  data.pin_count = pin_count;
  for (int g = 0; g < pin_count; ++g) data.pin_group.push_back(g);
  for (int pin : pins) {
    ModelRow row;
    row.rotation = Eigen::Matrix3d::Identity();
    row.position = Eigen::Vector3d::Zero();
    row.pin = pin;
    data.rows.push_back(row);
  }
  return data;
}

bool SamePairs(const std::vector<RowPair>& a, const std::vector<RowPair>& b) {
  if (a.size() != b.size()) return false;
  for (size_t k = 0; k < a.size(); ++k) {
    if (a[k].i != b[k].i || a[k].j != b[k].j) return false;
  }
  return true;
}

TEST(PairwiseModel, EveryPairUpTo32PosesElseSuccessorsAndHalfAGroupAhead) {
  // Group 0: rows 0, 2, 4, 6, 8 (5 poses); group 1: the other 40 rows.
  std::vector<int> pins(45, 1);
  for (int i = 0; i <= 8; i += 2) pins[i] = 0;
  const std::vector<RowPair> pairs = internal::MakePairs(ToolRows(pins, 2));
  std::vector<int> group0 = {0, 2, 4, 6, 8}, group1;
  for (int i = 0; i < 45; ++i) {
    if (pins[i] == 1) group1.push_back(i);
  }
  std::vector<RowPair> expected;
  for (int a = 0; a < 5; ++a) {
    for (int b = a + 1; b < 5; ++b) expected.push_back({group0[a], group0[b]});
  }
  for (int a = 0; a + 1 < 40; ++a)
    expected.push_back({group1[a], group1[a + 1]});
  for (int a = 0; a + 20 < 40; ++a)
    expected.push_back({group1[a], group1[a + 20]});
  ASSERT_EQ(pairs.size(), 10u + 39u + 20u);
  EXPECT_TRUE(SamePairs(pairs, expected));

  // 32 poses: all 496 pairs; 33: 32 successors and 17 half a group ahead.
  EXPECT_EQ(internal::MakePairs(ToolRows(std::vector<int>(32, 0), 1)).size(),
            496u);
  EXPECT_EQ(internal::MakePairs(ToolRows(std::vector<int>(33, 0), 1)).size(),
            32u + 17u);
  // One pose per group: no pair at all.
  EXPECT_TRUE(internal::MakePairs(ToolRows({0, 1, 2}, 3)).empty());
}

TEST(PairwiseModel, OnePosePerGroupIsSolvedByThePivotModel) {
  SyntheticSpec spec;
  spec.groups = 3;
  spec.poses_per_group = 1;
  const std::unique_ptr<Model> singles =
      PairwiseModelOf(Make(spec, 2301).problem);
  EXPECT_EQ(singles->TermCount(), 3);  // one term per row: the pivot model
  EXPECT_EQ(singles->TermScaleRatio(), 1.0);
  spec.poses_per_group = 4;
  const std::unique_ptr<Model> pairs =
      PairwiseModelOf(Make(spec, 2302).problem);
  EXPECT_EQ(pairs->TermCount(), 3 * 6);
  EXPECT_EQ(pairs->TermScaleRatio(), std::sqrt(2.0));
}

// The test's own pairs: every pair of poses of one group, in pose order.
std::vector<RowPair> AllPairs(const Problem& problem) {
  std::vector<RowPair> pairs;
  for (int g = 0; g < 64; ++g) {
    std::vector<int> rows;
    for (size_t i = 0; i < problem.poses.size(); ++i) {
      if (problem.poses[i].group == g) rows.push_back(static_cast<int>(i));
    }
    for (size_t a = 0; a < rows.size(); ++a) {
      for (size_t b = a + 1; b < rows.size(); ++b) {
        pairs.push_back({rows[a], rows[b]});
      }
    }
  }
  return pairs;
}

// The pair equations sqrt(w_k) (R_j - R_i) t = -sqrt(w_k) (p_j - p_i),
// solved densely: the normal matrix, its right-hand side and t.
struct DensePairs {
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  Eigen::Vector3d tcp = Eigen::Vector3d::Zero();
};

DensePairs SolvePairsDensely(const Problem& problem,
                             const std::vector<RowPair>& pairs,
                             const std::vector<double>& weights) {
  const int k = static_cast<int>(pairs.size());
  Eigen::MatrixXd a(3 * k, 3);
  Eigen::VectorXd b(3 * k);
  for (int n = 0; n < k; ++n) {
    const FlangePose& pi = problem.poses[pairs[n].i];
    const FlangePose& pj = problem.poses[pairs[n].j];
    const double root = std::sqrt(weights[n]);
    a.middleRows<3>(3 * n) =
        root * (pj.world_from_flange_rotation - pi.world_from_flange_rotation);
    b.segment<3>(3 * n) = -root * (pj.flange_in_world - pi.flange_in_world);
  }
  DensePairs dense;
  dense.information = a.transpose() * a;
  dense.rhs = a.transpose() * b;
  dense.tcp = dense.information.ldlt().solve(dense.rhs);
  return dense;
}

std::vector<double> RandomPairWeights(size_t n) {
  std::mt19937_64 rng(2303);
  std::vector<double> w(n);
  for (double& x : w) x = 0.2 + 0.8 * (rng() >> 11) * 0x1.0p-53;
  return w;
}

TEST(PairwiseModel, ReducedSystemIsTheDensePairEquations) {
  SyntheticSpec spec;
  spec.groups = 2;
  spec.poses_per_group = 6;
  spec.sigma_mm = 0.1;
  const Problem problem = Make(spec, 2304).problem;
  const std::unique_ptr<Model> model = PairwiseModelOf(problem);
  const auto& pairwise = dynamic_cast<const internal::PairwiseModel&>(*model);
  const std::vector<RowPair> pairs = AllPairs(problem);
  ASSERT_TRUE(SamePairs(pairwise.pairs(), pairs));
  const std::vector<double> weights = RandomPairWeights(pairs.size());
  const DensePairs dense = SolvePairsDensely(problem, pairs, weights);
  const ReducedSystem system = model->ReducedSystemAt(weights);
  EXPECT_LT(RelativeDifference(system.information, dense.information), 1e-12);
  EXPECT_LT(RelativeDifference(system.rhs, dense.rhs), 1e-12);
  const Eigen::Vector3d tcp =
      internal::SolveTcp(model->data(), system, 0, 1e-4);
  EXPECT_LT((tcp - dense.tcp).norm(), kExactMm);
}

TEST(PairwiseModel, CovarianceIsEveryPoseErrorPropagatedThroughThePairs) {
  SyntheticSpec spec;
  spec.groups = 2;
  spec.poses_per_group = 5;
  spec.sigma_mm = 0.1;
  const Problem problem = Make(spec, 2305).problem;
  const std::unique_ptr<Model> model = PairwiseModelOf(problem);
  const std::vector<RowPair> pairs = AllPairs(problem);
  const std::vector<double> weights = RandomPairWeights(pairs.size());
  // t is linear in the flange positions: its Jacobian J by unit shifts of
  // each coordinate of each position, and C = sigma^2 J J^T.
  const Eigen::Vector3d t0 = SolvePairsDensely(problem, pairs, weights).tcp;
  Eigen::MatrixXd j(3, 3 * problem.poses.size());
  for (size_t i = 0; i < problem.poses.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      Problem shifted = problem;
      shifted.poses[i].flange_in_world[c] += 1.0;
      j.col(3 * i + c) = SolvePairsDensely(shifted, pairs, weights).tcp - t0;
    }
  }
  const Eigen::Matrix3d expected = 0.01 * j * j.transpose();
  const Eigen::Matrix3d covariance =
      model->TcpCovariance(model->ReducedSystemAt(weights), weights, 0.1, 0.1);
  EXPECT_LT(RelativeDifference(covariance, expected), 1e-8)
      << covariance << "\nvs\n"
      << expected;
  EXPECT_EQ(
      model->PinCovariance(model->ReducedSystemAt(weights), 0, covariance, 0.1),
      Eigen::Matrix3d::Zero());
}

TEST(PairwiseModel, PinsAreTheMeanTipsOfTheInliers) {
  SyntheticSpec spec;
  spec.groups = 2;
  spec.poses_per_group = 4;
  spec.sigma_mm = 0.1;
  const SyntheticProblem s = Make(spec, 2306);
  const std::unique_ptr<Model> model = PairwiseModelOf(s.problem);
  const Eigen::Vector3d tcp = s.tcp_in_flange;
  std::vector<bool> outlier(8, false);
  outlier[1] = outlier[6] = true;
  std::vector<Eigen::Vector3d> pins;
  ASSERT_TRUE(model->PinsFromInliers(tcp, outlier, &pins));
  ASSERT_EQ(pins.size(), 2u);
  for (int g = 0; g < 2; ++g) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    int count = 0;
    for (int i = 0; i < 8; ++i) {
      const FlangePose& pose = s.problem.poses[i];
      if (pose.group != g || outlier[i]) continue;
      sum += pose.world_from_flange_rotation * tcp + pose.flange_in_world;
      ++count;
    }
    EXPECT_EQ(count, 3);
    EXPECT_LT((pins[g] - sum / count).norm(), kExactMm) << "group " << g;
  }
  // Without outlier flags, every pose's tip: the same as PinsAt.
  std::vector<Eigen::Vector3d> all, at;
  model->PinsFromInliers(tcp, std::vector<bool>(8, false), &all);
  model->PinsAt(model->ReducedSystemAt({}), tcp, &at);
  EXPECT_EQ(all, at);
}

}  // namespace
}  // namespace tcpcal
