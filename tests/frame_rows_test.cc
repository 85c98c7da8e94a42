// The tool frame's pieces on their own: the right-perturbation manifold,
// and each orientation row's Ceres functor against the analytic Jacobian
// the covariance is built from (frame_rows.h), in the tangent d about the
// tool's axes. Buffers are filled with NaN before each Evaluate, so that a
// value a functor does not write shows.
#include "solver/internal/frame_rows.h"

#include <ceres/cost_function.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "solver/internal/axis_row.h"
#include "solver/internal/direct_input.h"
#include "solver/internal/jog_row.h"
#include "solver/internal/plane_row.h"
#include "solver/internal/rotation_manifold.h"

namespace tcpcal::internal {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

Eigen::Matrix3d Rot(double angle, const Eigen::Vector3d& axis) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

TEST(RightQuaternionManifold, PlusIsRightMultiplicationByExp) {
  const Eigen::Matrix3d r = Rot(0.7, Eigen::Vector3d(1, 2, 3));
  const std::array<double, 4> q = QuaternionFromRotation(r);
  const double d[3] = {0.1, -0.2, 0.05};
  std::array<double, 4> out;
  RightQuaternionManifold m;
  ASSERT_TRUE(m.Plus(q.data(), d, out.data()));
  const Eigen::Matrix3d expected =
      r * ExpSo3(Eigen::Vector3d(d[0], d[1], d[2]));
  EXPECT_LT((RotationFromQuaternion(out.data()) - expected).norm(), 1e-14);
  double back[3] = {kNan, kNan, kNan};
  ASSERT_TRUE(m.Minus(out.data(), q.data(), back));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(back[k], d[k], 1e-14);
}

TEST(RightQuaternionManifold, JacobiansMatchCentralDifferences) {
  const std::array<double, 4> q =
      QuaternionFromRotation(Rot(2.1, Eigen::Vector3d(-1, 0.5, 0.2)));
  RightQuaternionManifold m;
  double plus[12], minus[12];
  std::fill(plus, plus + 12, kNan);
  std::fill(minus, minus + 12, kNan);
  ASSERT_TRUE(m.PlusJacobian(q.data(), plus));
  ASSERT_TRUE(m.MinusJacobian(q.data(), minus));
  const double h = 1e-6;
  for (int c = 0; c < 3; ++c) {
    double dp[3] = {0, 0, 0}, dm[3] = {0, 0, 0};
    dp[c] = h;
    dm[c] = -h;
    std::array<double, 4> a, b;
    m.Plus(q.data(), dp, a.data());
    m.Plus(q.data(), dm, b.data());
    for (int r = 0; r < 4; ++r) {
      EXPECT_NEAR(plus[3 * r + c], (a[r] - b[r]) / (2 * h), 1e-9);
    }
  }
  // MinusJacobian is PlusJacobian's left inverse.
  Eigen::Map<Eigen::Matrix<double, 4, 3, Eigen::RowMajor>> p(plus);
  Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> n(minus);
  EXPECT_LT((n * p - Eigen::Matrix3d::Identity()).norm(), 1e-14);
}

TEST(MinimalRotation, TakesFromOntoToAboutTheirCrossProduct) {
  const Eigen::Vector3d from = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d to = Eigen::Vector3d(0.3, -0.2, 0.9).normalized();
  const Eigen::Matrix3d r = MinimalRotation(from, to);
  EXPECT_LT((r * from - to).norm(), 1e-15);
  const Eigen::Vector3d v = LogSo3(r);
  EXPECT_LT(std::abs(v.dot(from)), 1e-15);  // no spin about from
  EXPECT_LT(std::abs(v.dot(to)), 1e-15);
}

// One row of each kind, its estimate away from any solution so that every
// derivative is non-trivial.
struct Fixture {
  ModelData data;
  Estimate estimate;

  Fixture() {
    data.pin_count = 1;
    data.pin_group = {0};
    auto add = [&](RowKind kind, int axis, int sign, int other,
                   const Eigen::Matrix3d& r, const Eigen::Vector3d& p) {
      ModelRow row;
      row.kind = kind;
      row.rotation = r;
      row.position = p;
      row.pin = kind == RowKind::kJog ? -1 : 0;
      row.tool_axis = axis;
      row.axis_sign = sign;
      row.other_axis = other;
      if (kind != RowKind::kTool) {
        row.offset = data.offset_count;
        data.offset_count += kind == RowKind::kPlane ? 2 : 1;
      }
      data.rows.push_back(row);
    };
    add(RowKind::kTool, 2, 1, -1, Rot(0.4, {1, 0, 0}), {600, 10, 400});
    add(RowKind::kAxis, 0, -1, -1, Rot(0.9, {0, 1, 1}), {650, -20, 380});
    add(RowKind::kPlane, 1, 1, 0, Rot(-0.5, {1, 1, 0}), {620, 30, 390});
    add(RowKind::kJog, 2, 1, -1, Rot(0.4, {1, 0, 0}), {610, 40, 300});
    data.rows[3].origin_row = 0;
    data.has_frame = true;
    estimate.tcp_in_flange = {3, -4, 180};
    estimate.pins_in_world = {{700, 5, 150}};
    estimate.tool_rotation = Rot(0.6, {0.2, -1, 0.4});
    estimate.offsets = {95.0, 80.0, -12.0, 140.0};
  }
};

// Evaluates the functor and returns its Jacobian in the dense unknowns,
// the quaternion block taken to the tangent with PlusJacobian.
Eigen::MatrixXd FunctorJacobian(const ceres::CostFunction& cost,
                                const std::vector<double*>& blocks,
                                const std::vector<int>& columns,
                                const std::vector<int>& tangent_sizes, int n,
                                Eigen::Vector3d* residual) {
  const std::vector<int32_t>& sizes = cost.parameter_block_sizes();
  std::vector<std::vector<double>> jac(sizes.size());
  std::vector<double*> jp;
  for (size_t b = 0; b < sizes.size(); ++b) {
    jac[b].assign(3 * sizes[b], kNan);
    jp.push_back(jac[b].data());
  }
  double r[3] = {kNan, kNan, kNan};
  EXPECT_TRUE(cost.Evaluate(blocks.data(), r, jp.data()));
  *residual = Eigen::Vector3d(r[0], r[1], r[2]);
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(3, n);
  RightQuaternionManifold manifold;
  for (size_t b = 0; b < sizes.size(); ++b) {
    Eigen::MatrixXd j = Eigen::Map<
        Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        jac[b].data(), 3, sizes[b]);
    if (sizes[b] == 4) {
      double plus[12];
      manifold.PlusJacobian(blocks[b], plus);
      j = j * Eigen::Map<Eigen::Matrix<double, 4, 3, Eigen::RowMajor>>(plus);
    }
    out.block(0, columns[b], 3, tangent_sizes[b]) = j;
  }
  return out;
}

TEST(FrameRows, FunctorsMatchTheAnalyticJacobians) {
  Fixture f;
  const FrameLayout layout = LayoutOf(f.data);
  std::array<double, 3> t = {f.estimate.tcp_in_flange.x(),
                             f.estimate.tcp_in_flange.y(),
                             f.estimate.tcp_in_flange.z()};
  std::array<double, 3> q = {700, 5, 150};
  std::array<double, 4> rot = QuaternionFromRotation(f.estimate.tool_rotation);
  std::vector<double> offsets = f.estimate.offsets;
  const ModelRow& axis = f.data.rows[1];
  const ModelRow& plane = f.data.rows[2];
  const ModelRow& jog = f.data.rows[3];
  const ModelRow& origin = f.data.rows[0];
  std::unique_ptr<ceres::CostFunction> costs[3] = {
      std::unique_ptr<ceres::CostFunction>(AxisResidual::Create(
          axis.rotation, axis.position, SignedAxis(0, -1))),
      std::unique_ptr<ceres::CostFunction>(PlaneResidual::Create(
          plane.rotation, plane.position, SignedAxis(1, 1), SignedAxis(0, 1))),
      std::unique_ptr<ceres::CostFunction>(
          JogResidual::Create(origin.rotation, origin.position, jog.position,
                              SignedAxis(2, 1), 1.0))};
  const int r0 = layout.rotation();
  const std::vector<std::vector<double*>> blocks = {
      {t.data(), q.data(), rot.data(), &offsets[0]},
      {t.data(), q.data(), rot.data(), &offsets[1]},
      {rot.data(), &offsets[3]}};
  const std::vector<std::vector<int>> columns = {
      {0, layout.pin(0), r0, layout.offset(0)},
      {0, layout.pin(0), r0, layout.offset(1)},
      {r0, layout.offset(3)}};
  const std::vector<std::vector<int>> tangents = {
      {3, 3, 3, 1}, {3, 3, 3, 2}, {3, 1}};
  for (int k = 0; k < 3; ++k) {
    SCOPED_TRACE(k);
    Eigen::Vector3d residual;
    const Eigen::MatrixXd functor =
        FunctorJacobian(*costs[k], blocks[k], columns[k], tangents[k],
                        layout.size(), &residual);
    RowJacobian rj;
    FrameRowJacobian(f.data, k + 1, f.estimate, &rj);
    Eigen::MatrixXd analytic;
    DenseRowJacobian(f.data, layout, k + 1, rj, &analytic);
    EXPECT_LT((residual - rj.residual).norm(), 1e-9);
    EXPECT_LT((functor - analytic).cwiseAbs().maxCoeff(), 1e-8)
        << "functor\n"
        << functor << "\nanalytic\n"
        << analytic;
  }
}

TEST(FrameRows, ZeroAtGroundTruth) {
  Fixture f;
  // Place every row on the truth of the fixture's estimate.
  const Estimate& e = f.estimate;
  const Eigen::Matrix3d& r = e.tool_rotation;
  auto point = [&](int i) -> Eigen::Vector3d {
    const ModelRow& row = f.data.rows[i];
    if (row.kind == RowKind::kTool) return e.tcp_in_flange;
    if (row.kind == RowKind::kAxis) {
      return e.tcp_in_flange + e.offsets[row.offset] * r *
                                   SignedAxis(row.tool_axis, row.axis_sign);
    }
    return e.tcp_in_flange +
           r * (e.offsets[row.offset] *
                    SignedAxis(row.tool_axis, row.axis_sign) +
                e.offsets[row.offset + 1] * SignedAxis(row.other_axis, 1));
  };
  for (int i = 0; i < 3; ++i) {
    ModelRow& row = f.data.rows[i];
    row.position = e.pins_in_world[0] - row.rotation * point(i);
  }
  ModelRow& jog = f.data.rows[3];
  jog.rotation = f.data.rows[0].rotation;
  jog.position = f.data.rows[0].position +
                 e.offsets[jog.offset] * jog.rotation * r * SignedAxis(2, 1);
  std::vector<double> norms;
  FrameNorms(f.data, e, &norms);
  for (double n : norms) EXPECT_LT(n, 1e-10);
}

TEST(RotationPriorResidual, IsTheRotationErrorInTheTangent) {
  const Eigen::Matrix3d prior = Rot(1.0, {0, 1, 0});
  const Eigen::Vector3d d(0.01, -0.02, 0.005);
  const std::array<double, 4> q = QuaternionFromRotation(prior * ExpSo3(d));
  std::unique_ptr<ceres::CostFunction> cost(
      RotationPriorResidual::Create(Eigen::Quaterniond(prior), 2.0));
  const double* blocks[1] = {q.data()};
  double r[3] = {kNan, kNan, kNan};
  ASSERT_TRUE(cost->Evaluate(blocks, r, nullptr));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(r[k], 2.0 * d[k], 1e-6);
}

}  // namespace
}  // namespace tcpcal::internal
