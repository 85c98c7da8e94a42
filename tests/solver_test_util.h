// Helpers shared by the solver's tests: seeded problems, statistical bounds
// and closed forms computed here, independently of the solver.
//
// Every random problem has a fixed seed. Bounds with noise are statistical:
// a TCP error e is accepted when e^T C^-1 e <= kChiSquare3Dof999 with C the
// Cramer-Rao bound of the problem (computed independently of the solver by
// tests/support/synthetic.cc), i.e. a correct, efficient estimator fails
// such a check about once in a thousand seeds. Exact checks (no noise, or
// closed forms the test computes itself) use tolerances in mm.
#ifndef TCPCAL_TESTS_SOLVER_TEST_UTIL_H_
#define TCPCAL_TESTS_SOLVER_TEST_UTIL_H_

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <cstdint>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "solver/calibration.h"
#include "tests/support/synthetic.h"

namespace tcpcal {

// gtest printers (found by argument-dependent lookup).
inline void PrintTo(SolveStatus status, std::ostream* os) {
  *os << ToString(status);
}
inline void PrintTo(Method method, std::ostream* os) {
  *os << ToString(method);
}

namespace testing {

// 99.9% point of the chi-square distribution with 3 degrees of freedom.
inline constexpr double kChiSquare3Dof999 = 16.266;
// Exact-arithmetic checks, mm.
inline constexpr double kExactMm = 1e-9;
inline constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

inline double ChiSquare(const Eigen::Vector3d& error,
                        const Eigen::Matrix3d& cov) {
  return error.dot(cov.ldlt().solve(error));
}

inline SyntheticProblem Make(const SyntheticSpec& spec, uint64_t seed) {
  std::mt19937_64 rng(seed);
  return MakeSynthetic(spec, rng);
}

inline SolveOptions WithLoss(LossType loss) {
  SolveOptions options;
  options.loss = loss;
  return options;
}

inline std::string Lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return text;
}

inline bool Contains(const std::string& text, const std::string& word) {
  return Lower(text).find(Lower(word)) != std::string::npos;
}

// Relative Frobenius distance of two matrices.
inline double RelativeDifference(const Eigen::MatrixXd& actual,
                                 const Eigen::MatrixXd& expected) {
  return (actual - expected).norm() / expected.norm();
}

// Closed-form linear least squares of the pivot model, computed here from
// dense normal equations: unknowns x = [t; q_0; q_1; ...] (groups in
// ascending id order), rows R_i t - q_g = -p_i for tool poses and
// -q_g = -p_j - R_j t_ref for reference poses (t_ref exact).
struct LinearSolution {
  Eigen::Vector3d tcp_in_flange;
  std::vector<int> groups;
  std::vector<Eigen::Vector3d> pins_in_world;
  std::vector<double> residual_mm;  // |e_i| per pose
  int unknowns = 0;
};

inline LinearSolution SolveLinear(const Problem& problem) {
  std::vector<int> groups;
  for (const FlangePose& pose : problem.poses) groups.push_back(pose.group);
  std::sort(groups.begin(), groups.end());
  groups.erase(std::unique(groups.begin(), groups.end()), groups.end());
  auto pin_offset = [&](int group) {
    return 3 + 3 * static_cast<int>(
                       std::lower_bound(groups.begin(), groups.end(), group) -
                       groups.begin());
  };
  const int n = 3 + 3 * static_cast<int>(groups.size());
  Eigen::MatrixXd jtj = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd jtb = Eigen::VectorXd::Zero(n);
  for (const FlangePose& pose : problem.poses) {
    Eigen::MatrixXd j = Eigen::MatrixXd::Zero(3, n);
    Eigen::Vector3d b = -pose.flange_in_world;
    if (pose.role == PoseRole::kTool) {
      j.leftCols(3) = pose.world_from_flange_rotation;
    } else {
      b -= pose.world_from_flange_rotation *
           problem.reference_tcp->tcp_in_flange;
    }
    j.middleCols(pin_offset(pose.group), 3) = -Eigen::Matrix3d::Identity();
    jtj += j.transpose() * j;
    jtb += j.transpose() * b;
  }
  const Eigen::VectorXd x = jtj.ldlt().solve(jtb);
  LinearSolution solution;
  solution.tcp_in_flange = x.head<3>();
  solution.groups = groups;
  for (size_t g = 0; g < groups.size(); ++g) {
    solution.pins_in_world.push_back(x.segment<3>(3 + 3 * g));
  }
  for (const FlangePose& pose : problem.poses) {
    const Eigen::Vector3d& tip = pose.role == PoseRole::kTool
                                     ? solution.tcp_in_flange
                                     : problem.reference_tcp->tcp_in_flange;
    const Eigen::Vector3d e = pose.world_from_flange_rotation * tip +
                              pose.flange_in_world -
                              x.segment<3>(pin_offset(pose.group));
    solution.residual_mm.push_back(e.norm());
  }
  solution.unknowns = n;
  return solution;
}

inline Eigen::Matrix4d Homogeneous(const FlangePose& pose) {
  Eigen::Matrix4d a = Eigen::Matrix4d::Identity();
  a.topLeftCorner<3, 3>() = pose.world_from_flange_rotation;
  a.topRightCorner<3, 1>() = pose.flange_in_world;
  return a;
}

// The axis of world_from_flange rotation a^T b, flange frame.
inline Eigen::Vector3d RelativeRotationAxis(const Eigen::Matrix3d& a,
                                            const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).axis();
}

}  // namespace testing
}  // namespace tcpcal

#endif  // TCPCAL_TESTS_SOLVER_TEST_UTIL_H_
