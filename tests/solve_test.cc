// Solve() as an entry point: refusals of invalid input and options, bit
// identical results on any number of threads, and cancellation.
#include <atomic>
#include <cstring>
#include <iostream>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "gtest/gtest.h"
#include "solver/calibration.h"
#include "tests/solver_test_util.h"

namespace tcpcal {
namespace {

using testing::Contains;
using testing::Make;
using testing::SyntheticProblem;
using testing::SyntheticSpec;

SyntheticProblem Valid() { return Make(SyntheticSpec(), 1301); }

void ExpectInvalid(const Problem& problem, const SolveOptions& options,
                   const std::string& what) {
  const SolveResult result = Solve(problem, options);
  EXPECT_EQ(result.status, SolveStatus::kInvalidInput)
      << what << ": " << ToString(result.status) << " " << result.message;
  EXPECT_FALSE(result.message.empty()) << what;
  std::cout << what << ": " << result.message << "\n";
}

TEST(InvalidInput, EmptyPoses) {
  ExpectInvalid(Problem(), SolveOptions(), "empty poses");
}

TEST(InvalidInput, NonFinitePose) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Problem problem = Valid().problem;
  problem.poses[1].flange_in_world.y() = nan;
  ExpectInvalid(problem, SolveOptions(), "NaN position");
  problem = Valid().problem;
  problem.poses[2].world_from_flange_rotation(1, 2) = nan;
  ExpectInvalid(problem, SolveOptions(), "NaN rotation");
  problem = Valid().problem;
  problem.poses[0].flange_in_world.x() =
      std::numeric_limits<double>::infinity();
  ExpectInvalid(problem, SolveOptions(), "infinite position");
}

TEST(InvalidInput, NotARotation) {
  Problem problem = Valid().problem;
  problem.poses[1].world_from_flange_rotation *= 1.01;
  ExpectInvalid(problem, SolveOptions(), "scaled rotation");
  problem = Valid().problem;
  problem.poses[3].world_from_flange_rotation.col(2) *= -1.0;
  ExpectInvalid(problem, SolveOptions(), "reflection");
}

TEST(InvalidInput, ReferenceRowsWithoutReferenceTcp) {
  SyntheticSpec spec;
  spec.reference_poses_per_group = 2;
  Problem problem = Make(spec, 1302).problem;
  problem.reference_tcp.reset();
  ExpectInvalid(problem, SolveOptions(), "base tool without reference_tcp");
  problem.method = Method::kMultiApproach;
  ExpectInvalid(problem, SolveOptions(),
                "multi-approach reference rows without reference_tcp");
}

TEST(InvalidInput, PairwiseWithReferenceRows) {
  SyntheticSpec spec;
  spec.reference_poses_per_group = 2;
  const Problem problem = Make(spec, 1303).problem;
  SolveOptions options;
  options.formulation = Formulation::kPairwise;
  ExpectInvalid(problem, options, "pairwise with reference rows");
}

TEST(InvalidInput, MissingKnowns) {
  Problem problem = Valid().problem;
  problem.method = Method::kDirectMeasured;
  ExpectInvalid(problem, SolveOptions(), "measured without pin_in_world");
  problem.method = Method::kDirectCad;
  ExpectInvalid(problem, SolveOptions(), "CAD without cad_tcp");
}

TEST(InvalidInput, InvalidOptions) {
  SolveOptions options;
  options.sigma_mm = -0.1;
  ExpectInvalid(Valid().problem, options, "negative sigma");
}

TEST(SolveOptions, IsValidRejectsOutOfRangeValues) {
  std::string error;
  EXPECT_TRUE(SolveOptions().IsValid(&error)) << error;

  auto expect_rejected = [](SolveOptions options, const std::string& what) {
    std::string error;
    EXPECT_FALSE(options.IsValid(&error)) << what;
    EXPECT_FALSE(error.empty()) << what;
  };
  SolveOptions options;
  options.sigma_mm = -0.05;
  expect_rejected(options, "negative sigma");
  options = SolveOptions();
  options.loss_scale_mm = -1.0;
  expect_rejected(options, "negative loss scale");
  options = SolveOptions();
  options.outlier_threshold_sigma = -3.0;
  expect_rejected(options, "negative outlier threshold");
  options = SolveOptions();
  options.sigma_mm = std::numeric_limits<double>::quiet_NaN();
  expect_rejected(options, "NaN sigma");
}

// ---------------------------------------------------------------------------
// Thread safety.

void ExpectBitIdentical(const SolveResult& a, const SolveResult& b, int k) {
  auto same = [](const auto& x, const auto& y) {
    return x.size() == y.size() &&
           std::memcmp(x.data(), y.data(), x.size() * sizeof(x.data()[0])) == 0;
  };
  EXPECT_EQ(a.status, b.status) << k;
  EXPECT_EQ(a.message, b.message) << k;
  EXPECT_EQ(a.warnings, b.warnings) << k;
  EXPECT_TRUE(same(a.tcp_in_flange, b.tcp_in_flange)) << k;
  EXPECT_TRUE(same(a.tcp_covariance_mm2, b.tcp_covariance_mm2)) << k;
  EXPECT_TRUE(same(a.residual_mm, b.residual_mm)) << k;
  EXPECT_EQ(a.is_outlier, b.is_outlier) << k;
  EXPECT_EQ(std::memcmp(&a.sigma_mm, &b.sigma_mm, sizeof(double)), 0) << k;
  EXPECT_EQ(a.iterations, b.iterations) << k;
  ASSERT_EQ(a.pins.size(), b.pins.size()) << k;
  for (size_t g = 0; g < a.pins.size(); ++g) {
    EXPECT_TRUE(same(a.pins[g].pin_in_world, b.pins[g].pin_in_world)) << k;
  }
}

TEST(ThreadSafety, ConcurrentSolvesMatchSerialBitForBit) {
  constexpr int kProblems = 64;
  constexpr int kThreads = 4;
  std::vector<Problem> problems;
  for (int k = 0; k < kProblems; ++k) {
    SyntheticSpec spec;
    spec.poses_per_group = 4 + k % 9;
    spec.groups = 1 + k % 3;
    spec.sigma_mm = 0.05 + 0.01 * (k % 5);
    spec.outlier_fraction = k % 4 == 0 ? 0.15 : 0.0;
    problems.push_back(Make(spec, 1400 + k).problem);
  }
  std::vector<SolveResult> serial;
  for (const Problem& problem : problems) {
    serial.push_back(Solve(problem, SolveOptions()));
  }
  std::vector<SolveResult> parallel(kProblems);
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      for (int k = t; k < kProblems; k += kThreads) {
        parallel[k] = Solve(problems[k], SolveOptions());
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  for (int k = 0; k < kProblems; ++k) {
    ASSERT_EQ(serial[k].status, SolveStatus::kOk) << k << serial[k].message;
    ExpectBitIdentical(serial[k], parallel[k], k);
  }
}

// ---------------------------------------------------------------------------
// Cancellation.

TEST(Cancellation, RaisedFlagStopsTheRefinement) {
  const SyntheticProblem s = Make(SyntheticSpec(), 1501);
  std::atomic<bool> cancel{true};
  SolveOptions options;
  options.cancel = &cancel;
  const SolveResult result = Solve(s.problem, options);
  EXPECT_EQ(result.status, SolveStatus::kFailed) << result.message;
  EXPECT_TRUE(Contains(result.message, "cancel")) << result.message;

  cancel = false;
  EXPECT_EQ(Solve(s.problem, options).status, SolveStatus::kOk);
}

}  // namespace
}  // namespace tcpcal
