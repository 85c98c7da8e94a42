// The measurement stage of `tcpcal-bench speed` (speed.h).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <thread>

#include "benchmarks/bench/estimators.h"
#include "benchmarks/bench/report.h"
#include "benchmarks/bench/speed.h"
#include "tests/support/synthetic.h"

namespace tcpcal::bench {
namespace {

template <typename F>
Timing Time(F&& solve, double min_time_s, int max_reps) {
  Timing t;
  t.status = ToString(solve());  // warm-up, and the status
  std::vector<double> times;
  double total = 0;
  while ((total < min_time_s || times.size() < 5) &&
         static_cast<int>(times.size()) < max_reps) {
    const auto a = std::chrono::steady_clock::now();
    solve();
    const auto b = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(b - a).count();
    times.push_back(s);
    total += s;
  }
  std::sort(times.begin(), times.end());
  t.reps = static_cast<int>(times.size());
  t.min_s = times.front();
  const size_t n = times.size();
  t.median_s = n % 2 ? times[n / 2] : 0.5 * (times[n / 2 - 1] + times[n / 2]);
  return t;
}

}  // namespace

SpeedRun MeasureSpeed(const SpeedOptions& options) {
  SpeedRun run;
  run.hardware_threads = static_cast<int>(std::thread::hardware_concurrency());
  run.load_average_start = LoadAverage();
  run.timings.assign(3, {});
  std::mt19937_64 rng(static_cast<uint64_t>(options.seed));
  Progress progress("speed", static_cast<long>(options.pose_counts.size()));
  for (size_t i = 0; i < options.pose_counts.size(); ++i) {
    testing::SyntheticSpec spec;
    spec.poses_per_group =
        static_cast<int>(std::lround(options.pose_counts[i]));
    spec.sigma_mm = options.sigma_mm;
    const testing::SyntheticProblem sp = testing::MakeSynthetic(spec, rng);
    const Problem& problem = sp.problem;
    SolveOptions ls;
    ls.loss = LossType::kNone;
    SolveOptions robust;
    robust.loss = LossType::kCauchy;
    run.timings[0].push_back(
        Time([&] { return ClosedFormLeastSquares(problem).status; },
             options.min_time_s, options.max_reps));
    run.timings[1].push_back(Time([&] { return Solve(problem, ls).status; },
                                  options.min_time_s, options.max_reps));
    run.timings[2].push_back(Time([&] { return Solve(problem, robust).status; },
                                  options.min_time_s, options.max_reps));
    progress.Update(static_cast<long>(i + 1));
  }
  progress.Finish();
  run.load_average_end = LoadAverage();
  return run;
}

}  // namespace tcpcal::bench
