// The model in closed form (solver/internal/linear_model.h, with the pivot
// model's elimination of the pins, pivot_model.h), against dense linear
// algebra done here on the stacked system [R_i -E_g] [t; q] = -p_i: the
// reduced 3x3 system is its Schur complement, the TCP and pins its solution,
// zero weights leave rows out, the prior enters with sigma^2, and the
// covariance is ceres::Covariance's on the same problem (unit weights) or
// the dense sandwich (any weights, a prior, an uncertain reference TCP).
#include "solver/internal/linear_model.h"

#include <ceres/autodiff_cost_function.h>
#include <ceres/covariance.h>
#include <ceres/problem.h>
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "solver/calibration.h"
#include "solver/internal/model.h"
#include "tests/solver_test_util.h"

namespace tcpcal::internal {
namespace {

using testing::Geometry;
using testing::kExactMm;
using testing::Make;
using testing::RelativeDifference;
using testing::SyntheticProblem;
using testing::SyntheticSpec;

// Relative agreement of two computations of the same matrix in double.
constexpr double kRelative = 1e-9;

std::unique_ptr<Model> ModelOf(const Problem& problem) {
  std::string error;
  std::unique_ptr<Model> model = MakeModel(problem, SolveOptions(), &error);
  EXPECT_NE(model, nullptr) << error;
  return model;
}

std::vector<double> RandomWeights(size_t n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<double> w(n);
  // 0.2 + 0.8 * a uniform draw from the bit stream.
  for (double& x : w) x = 0.2 + 0.8 * (rng() >> 11) * 0x1.0p-53;
  return w;
}

// The stacked system of the model's rows, densely: unknowns
// x = [t; q_0; ...; q_{G-1}] (the model's pin order), 3 equations per row,
//   tool       R_i t - q_g = -p_i
//   reference       -q_g = -(R_j t_ref + p_j)
//   known pin  R_i t     = q_known - p_i
// and each row's weight on its three equations.
struct Stacked {
  Eigen::MatrixXd a;
  Eigen::VectorXd b;
  Eigen::VectorXd w;
};

Stacked Stack(const ModelData& data, const std::vector<double>& weights) {
  const int m = static_cast<int>(data.rows.size());
  const int n = 3 + 3 * data.pin_count;
  Stacked s;
  s.a = Eigen::MatrixXd::Zero(3 * m, n);
  s.b = Eigen::VectorXd::Zero(3 * m);
  s.w = Eigen::VectorXd::Ones(3 * m);
  for (int i = 0; i < m; ++i) {
    const ModelRow& row = data.rows[i];
    if (!weights.empty()) s.w.segment<3>(3 * i).setConstant(weights[i]);
    switch (row.kind) {
      case RowKind::kTool:
        s.a.block<3, 3>(3 * i, 0) = row.rotation;
        s.a.block<3, 3>(3 * i, 3 + 3 * row.pin) = -Eigen::Matrix3d::Identity();
        s.b.segment<3>(3 * i) = -row.position;
        break;
      case RowKind::kReference:
        s.a.block<3, 3>(3 * i, 3 + 3 * row.pin) = -Eigen::Matrix3d::Identity();
        s.b.segment<3>(3 * i) =
            -(row.rotation * data.reference_tcp + row.position);
        break;
      case RowKind::kKnownPin:
        s.a.block<3, 3>(3 * i, 0) = row.rotation;
        s.b.segment<3>(3 * i) = data.known_pin_in_world - row.position;
        break;
    }
  }
  return s;
}

// The weighted normal equations N x = r, optionally with the prior on t
// weighed with sigma_prior (N_tt += sigma^2 Lambda, r_t += sigma^2 Lambda
// t_cad).
struct Normal {
  Eigen::MatrixXd n;
  Eigen::VectorXd r;
};

Normal NormalEquations(const ModelData& data, const Stacked& s,
                       double sigma_prior_mm = 0.0) {
  Normal normal;
  normal.n = s.a.transpose() * s.w.asDiagonal() * s.a;
  normal.r = s.a.transpose() * s.w.asDiagonal() * s.b;
  const double p2 = sigma_prior_mm * sigma_prior_mm;
  normal.n.topLeftCorner<3, 3>() += p2 * data.prior_information;
  normal.r.head<3>() += p2 * data.prior_information * data.prior_tcp;
  return normal;
}

// The normal equations with the pins eliminated: the Schur complement onto t.
std::pair<Eigen::Matrix3d, Eigen::Vector3d> Eliminate(const Normal& normal) {
  const int q = static_cast<int>(normal.n.rows()) - 3;
  if (q == 0) return {normal.n.topLeftCorner<3, 3>(), normal.r.head<3>()};
  const Eigen::MatrixXd n_tq = normal.n.topRightCorner(3, q);
  const Eigen::MatrixXd n_qq_inverse =
      normal.n.bottomRightCorner(q, q).inverse();
  return {
      normal.n.topLeftCorner<3, 3>() - n_tq * n_qq_inverse * n_tq.transpose(),
      normal.r.head<3>() - n_tq * n_qq_inverse * normal.r.tail(q)};
}

struct Case {
  std::string name;
  Problem problem;
};

// One problem per row kind: tool rows with three pins, reference rows with
// tool rows, known-pin rows.
std::vector<Case> Cases() {
  std::vector<Case> cases;
  SyntheticSpec spec;
  spec.groups = 3;
  spec.poses_per_group = 6;
  spec.sigma_mm = 0.1;
  cases.push_back({"multi-approach", Make(spec, 2201).problem});
  spec = SyntheticSpec();
  spec.groups = 2;
  spec.poses_per_group = 4;
  spec.reference_poses_per_group = 3;
  spec.sigma_mm = 0.1;
  cases.push_back({"base tool", Make(spec, 2202).problem});
  spec = SyntheticSpec();
  spec.poses_per_group = 6;
  spec.sigma_mm = 0.1;
  SyntheticProblem measured = Make(spec, 2203);
  measured.problem.method = Method::kDirectMeasured;
  measured.problem.pin_in_world = measured.pins_in_world[0];
  cases.push_back({"measured pin", measured.problem});
  return cases;
}

// A CAD prior, correlated, a few mm wide.
TcpPrior CadPrior(const Eigen::Vector3d& tcp) {
  TcpPrior prior;
  prior.tcp_in_flange = tcp + Eigen::Vector3d(1.0, -2.0, 0.5);
  prior.covariance_mm2 << 4.0, 0.5, 0.0, 0.5, 2.0, -0.3, 0.0, -0.3, 9.0;
  return prior;
}

TEST(LinearModel, ReducedSystemIsTheSchurComplementOfTheStackedSystem) {
  for (const Case& c : Cases()) {
    SCOPED_TRACE(c.name);
    const std::unique_ptr<Model> model = ModelOf(c.problem);
    const ModelData& data = model->data();
    for (const std::vector<double>& weights :
         {std::vector<double>(), RandomWeights(data.rows.size(), 7)}) {
      SCOPED_TRACE(weights.empty() ? "unit weights" : "random weights");
      const ReducedSystem system = model->ReducedSystemAt(weights);
      const auto [information, rhs] =
          Eliminate(NormalEquations(data, Stack(data, weights)));
      EXPECT_LT(RelativeDifference(system.information, information), 1e-12)
          << system.information << "\nvs\n"
          << information;
      EXPECT_LT(RelativeDifference(system.rhs, rhs), 1e-12)
          << system.rhs.transpose() << " vs " << rhs.transpose();
    }
  }
}

TEST(LinearModel, TcpAndPinsAreTheDenseLeastSquaresSolution) {
  for (const Case& c : Cases()) {
    SCOPED_TRACE(c.name);
    const std::unique_ptr<Model> model = ModelOf(c.problem);
    const ModelData& data = model->data();
    const std::vector<double> weights = RandomWeights(data.rows.size(), 8);
    const Normal normal = NormalEquations(data, Stack(data, weights));
    const Eigen::VectorXd x = normal.n.ldlt().solve(normal.r);
    const ReducedSystem system = model->ReducedSystemAt(weights);
    const Eigen::Vector3d tcp = SolveTcp(data, system, 0.0, 1e-4);
    EXPECT_LT((tcp - x.head<3>()).norm(), kExactMm)
        << tcp.transpose() << " vs " << x.head<3>().transpose();
    std::vector<Eigen::Vector3d> pins;
    model->PinsAt(system, tcp, &pins);
    ASSERT_EQ(pins.size(), static_cast<size_t>(data.pin_count));
    for (int g = 0; g < data.pin_count; ++g) {
      EXPECT_LT((pins[g] - x.segment<3>(3 + 3 * g)).norm(), kExactMm)
          << "pin " << g;
    }
  }
}

TEST(LinearModel, ZeroWeightsLeaveRowsAndPinsOut) {
  SyntheticSpec spec;
  spec.groups = 3;
  spec.poses_per_group = 5;
  spec.sigma_mm = 0.1;
  const Problem problem = Make(spec, 2204).problem;
  const std::unique_ptr<Model> model = ModelOf(problem);
  // Poses 1 and 7 weighted 0, and every pose of group 2 (poses 10-14).
  std::vector<double> weights(problem.poses.size(), 1.0);
  Problem kept;
  for (size_t i = 0; i < problem.poses.size(); ++i) {
    if (i == 1 || i == 7 || problem.poses[i].group == 2) {
      weights[i] = 0.0;
    } else {
      kept.poses.push_back(problem.poses[i]);
    }
  }
  const ReducedSystem zeroed = model->ReducedSystemAt(weights);
  const std::unique_ptr<Model> kept_model = ModelOf(kept);
  const ReducedSystem expected = kept_model->ReducedSystemAt({});
  EXPECT_LT(RelativeDifference(zeroed.information, expected.information),
            1e-12);
  EXPECT_LT(RelativeDifference(zeroed.rhs, expected.rhs), 1e-12);
  // The pin without weight is left at zero, the others are as without it.
  const Eigen::Vector3d tcp = SolveTcp(kept_model->data(), expected, 0, 1e-4);
  std::vector<Eigen::Vector3d> pins, expected_pins;
  model->PinsAt(zeroed, tcp, &pins);
  kept_model->PinsAt(expected, tcp, &expected_pins);
  ASSERT_EQ(pins.size(), 3u);
  ASSERT_EQ(expected_pins.size(), 2u);
  EXPECT_LT((pins[0] - expected_pins[0]).norm(), kExactMm);
  EXPECT_LT((pins[1] - expected_pins[1]).norm(), kExactMm);
  EXPECT_EQ(pins[2], Eigen::Vector3d::Zero());
}

TEST(LinearModel, PriorEntersWithSigmaSquaredTimesItsInformation) {
  SyntheticSpec spec;
  spec.groups = 2;
  spec.poses_per_group = 5;
  spec.sigma_mm = 0.1;
  const SyntheticProblem s = Make(spec, 2205);
  Problem problem = s.problem;
  problem.cad_tcp = CadPrior(s.tcp_in_flange);
  const std::unique_ptr<Model> model = ModelOf(problem);
  const ModelData& data = model->data();
  ASSERT_TRUE(data.has_prior());
  EXPECT_LT(RelativeDifference(data.prior_information,
                               problem.cad_tcp->covariance_mm2.inverse()),
            1e-15);
  // A sigma large enough for the prior to move the answer measurably.
  for (double sigma_mm : {0.1, 3.0}) {
    SCOPED_TRACE(sigma_mm);
    const Normal normal = NormalEquations(data, Stack(data, {}), sigma_mm);
    const Eigen::VectorXd x = normal.n.ldlt().solve(normal.r);
    const Eigen::Vector3d tcp =
        SolveTcp(data, model->ReducedSystemAt({}), sigma_mm, 1e-4);
    EXPECT_LT((tcp - x.head<3>()).norm(), kExactMm)
        << tcp.transpose() << " vs " << x.head<3>().transpose();
  }
}

TEST(LinearModel, UnobservableDirectionTakesThePriorOrZero) {
  SyntheticSpec spec;
  spec.geometry = Geometry::kTwoApproaches;
  spec.poses_per_group = 2;
  spec.sigma_mm = 0.05;
  const SyntheticProblem s = Make(spec, 2206);
  const Eigen::Vector3d axis = testing::RelativeRotationAxis(
      s.problem.poses[0].world_from_flange_rotation,
      s.problem.poses[1].world_from_flange_rotation);
  const std::unique_ptr<Model> free_model = ModelOf(s.problem);
  const Eigen::Vector3d free_tcp =
      SolveTcp(free_model->data(), free_model->ReducedSystemAt({}), 0.0, 1e-4);
  EXPECT_LT(std::abs(free_tcp.dot(axis)), kExactMm) << free_tcp.transpose();

  Problem with_prior = s.problem;
  with_prior.cad_tcp = CadPrior(s.tcp_in_flange);
  const std::unique_ptr<Model> prior_model = ModelOf(with_prior);
  // sigma 0: the prior has no weight, only the free direction's value.
  const Eigen::Vector3d tcp = SolveTcp(
      prior_model->data(), prior_model->ReducedSystemAt({}), 0.0, 1e-4);
  EXPECT_NEAR(tcp.dot(axis), with_prior.cad_tcp->tcp_in_flange.dot(axis),
              kExactMm);
  const Eigen::Vector3d across =
      (tcp - free_tcp) - (tcp - free_tcp).dot(axis) * axis;
  EXPECT_LT(across.norm(), kExactMm) << across.transpose();
}

// Ceres' residual for the covariance reference, written here: e = R a + p - b
// over two 3-vector blocks (a = t or t_ref, b = q_g or q_known).
struct TipMiss {
  TipMiss(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& position)
      : rotation(rotation), position(position) {}

  template <typename T>
  bool operator()(const T* a, const T* b, T* residual) const {
    for (int r = 0; r < 3; ++r) {
      residual[r] = T(position(r)) - b[r];
      for (int c = 0; c < 3; ++c) residual[r] += T(rotation(r, c)) * a[c];
    }
    return true;
  }

  const Eigen::Matrix3d rotation;
  const Eigen::Vector3d position;
};

// (J^T J)^-1 of the unweighted problem by ceres::Covariance: the TCP block,
// then one block per pin. The reference TCP and a known pin are constant
// parameter blocks.
std::vector<Eigen::Matrix3d> CeresCovariance(const ModelData& data,
                                             const Eigen::Vector3d& tcp) {
  std::array<double, 3> t = {tcp.x(), tcp.y(), tcp.z()};
  std::array<double, 3> t_ref = {data.reference_tcp.x(), data.reference_tcp.y(),
                                 data.reference_tcp.z()};
  std::array<double, 3> known = {data.known_pin_in_world.x(),
                                 data.known_pin_in_world.y(),
                                 data.known_pin_in_world.z()};
  std::vector<std::array<double, 3>> pins(data.pin_count, {0.0, 0.0, 0.0});
  ceres::Problem problem;
  for (const ModelRow& row : data.rows) {
    ceres::CostFunction* cost =
        new ceres::AutoDiffCostFunction<TipMiss, 3, 3, 3>(
            new TipMiss(row.rotation, row.position));
    switch (row.kind) {
      case RowKind::kTool:
        problem.AddResidualBlock(cost, nullptr, t.data(), pins[row.pin].data());
        break;
      case RowKind::kReference:
        problem.AddResidualBlock(cost, nullptr, t_ref.data(),
                                 pins[row.pin].data());
        problem.SetParameterBlockConstant(t_ref.data());
        break;
      case RowKind::kKnownPin:
        problem.AddResidualBlock(cost, nullptr, t.data(), known.data());
        problem.SetParameterBlockConstant(known.data());
        break;
    }
  }
  ceres::Covariance::Options options;
  options.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance covariance(options);
  std::vector<std::pair<const double*, const double*>> blocks = {
      {t.data(), t.data()}};
  for (const auto& pin : pins) blocks.emplace_back(pin.data(), pin.data());
  EXPECT_TRUE(covariance.Compute(blocks, &problem));
  std::vector<Eigen::Matrix3d> result;
  for (const auto& [a, b] : blocks) {
    Eigen::Matrix<double, 3, 3, Eigen::RowMajor> block;
    EXPECT_TRUE(covariance.GetCovarianceBlock(a, b, block.data()));
    result.push_back(block);
  }
  return result;
}

TEST(LinearModel, CovarianceMatchesCeresCovariance) {
  constexpr double kSigmaMm = 0.1;
  for (const Case& c : Cases()) {
    SCOPED_TRACE(c.name);
    const std::unique_ptr<Model> model = ModelOf(c.problem);
    const ModelData& data = model->data();
    const ReducedSystem system = model->ReducedSystemAt({});
    const Eigen::Vector3d tcp = SolveTcp(data, system, kSigmaMm, 1e-4);
    const Eigen::Matrix3d tcp_covariance =
        model->TcpCovariance(system, {}, kSigmaMm, kSigmaMm);
    const std::vector<Eigen::Matrix3d> ceres = CeresCovariance(data, tcp);
    const double s2 = kSigmaMm * kSigmaMm;
    EXPECT_LT(RelativeDifference(tcp_covariance, s2 * ceres[0]), kRelative)
        << tcp_covariance << "\nvs\n"
        << s2 * ceres[0];
    for (int g = 0; g < data.pin_count; ++g) {
      EXPECT_LT(RelativeDifference(
                    model->PinCovariance(system, g, tcp_covariance, kSigmaMm),
                    s2 * ceres[1 + g]),
                kRelative)
          << "pin " << g;
    }
  }
}

// The dense covariance of x = H^-1 (A^T W b + sigma_p^2 Lambda t_cad) for
// noise sigma on b and the prior's own covariance on t_cad:
// H^-1 (sigma^2 A^T W^2 A + sigma_p^4 Lambda) H^-1, its TCP block.
Eigen::Matrix3d DenseTcpCovariance(const ModelData& data, const Stacked& s,
                                   double sigma_mm, double sigma_prior_mm) {
  const Normal normal = NormalEquations(data, s, sigma_prior_mm);
  const Eigen::MatrixXd h_inverse = normal.n.inverse();
  Eigen::MatrixXd middle = sigma_mm * sigma_mm * s.a.transpose() *
                           s.w.cwiseAbs2().asDiagonal() * s.a;
  const double p2 = sigma_prior_mm * sigma_prior_mm;
  middle.topLeftCorner<3, 3>() += p2 * p2 * data.prior_information;
  return (h_inverse * middle * h_inverse).topLeftCorner<3, 3>();
}

TEST(LinearModel, CovarianceOfAWeightedEstimateIsTheSandwich) {
  for (const Case& c : Cases()) {
    SCOPED_TRACE(c.name);
    for (bool prior : {false, true}) {
      SCOPED_TRACE(prior ? "with a CAD prior" : "without a prior");
      Problem problem = c.problem;
      if (prior) problem.cad_tcp = CadPrior(Eigen::Vector3d(0, 0, 150));
      const std::unique_ptr<Model> model = ModelOf(problem);
      const ModelData& data = model->data();
      const std::vector<double> weights = RandomWeights(data.rows.size(), 9);
      const ReducedSystem system = model->ReducedSystemAt(weights);
      const double sigma_prior_mm = prior ? 2.0 : 0.1;
      const Eigen::Matrix3d covariance =
          model->TcpCovariance(system, weights, 0.1, sigma_prior_mm);
      const Eigen::Matrix3d expected =
          DenseTcpCovariance(data, Stack(data, weights), 0.1, sigma_prior_mm);
      EXPECT_LT(RelativeDifference(covariance, expected), kRelative)
          << covariance << "\nvs\n"
          << expected;
    }
  }
}

TEST(LinearModel, ReferenceCovarianceIsPropagatedThroughThePins) {
  Problem problem = Cases()[1].problem;
  ASSERT_EQ(problem.method, Method::kBaseTool);
  Eigen::Matrix3d reference_covariance;
  reference_covariance << 0.04, 0.01, 0.0, 0.01, 0.09, -0.02, 0.0, -0.02, 0.01;
  problem.reference_tcp->covariance_mm2 = reference_covariance;
  const std::unique_ptr<Model> model = ModelOf(problem);
  const ModelData& data = model->data();
  const ReducedSystem system = model->ReducedSystemAt({});
  const Eigen::Matrix3d covariance = model->TcpCovariance(system, {}, 0.1, 0.1);

  // G = dt / dt_ref of the dense solution, column by column (it is linear).
  auto dense_tcp = [](const Problem& p) {
    const std::unique_ptr<Model> m = ModelOf(p);
    const Normal normal = NormalEquations(m->data(), Stack(m->data(), {}));
    return Eigen::Vector3d(normal.n.ldlt().solve(normal.r).head<3>());
  };
  const Eigen::Vector3d t0 = dense_tcp(problem);
  Eigen::Matrix3d g;
  for (int k = 0; k < 3; ++k) {
    Problem shifted = problem;
    shifted.reference_tcp->tcp_in_flange += Eigen::Vector3d::Unit(k);
    g.col(k) = dense_tcp(shifted) - t0;
  }
  const Eigen::Matrix3d expected =
      DenseTcpCovariance(data, Stack(data, {}), 0.1, 0.1) +
      g * reference_covariance * g.transpose();
  EXPECT_LT(RelativeDifference(covariance, expected), 1e-8)
      << covariance << "\nvs\n"
      << expected;
  // And it is a real increase over the exact reference's covariance.
  EXPECT_GT((covariance - DenseTcpCovariance(data, Stack(data, {}), 0.1, 0.1))
                .trace(),
            0.001);
}

}  // namespace
}  // namespace tcpcal::internal
