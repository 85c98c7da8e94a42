// tcpcal-bench speed: solve time against pose count for the closed-form
// baseline and the engine's solves, one thread, in one run.
//
// Two stages: MeasureSpeed times the solves (speed_measure.cc), SpeedReport
// writes speed.json, speed.md and two plots (speed_report.cc); RunSpeed
// (speed.cc) parses the flags.
#ifndef TCPCAL_BENCHMARKS_BENCH_SPEED_H_
#define TCPCAL_BENCHMARKS_BENCH_SPEED_H_

#include <string>
#include <vector>

#include "benchmarks/bench/report.h"

namespace tcpcal::bench {

struct SpeedOptions {
  std::vector<double> pose_counts = {4,   8,    16,   32,   64,   128,  256,
                                     512, 1024, 2048, 4096, 8192, 20000};
  double min_time_s = 0.2;  // measuring time per case, at least
  int max_reps = 100000;    // runs per case, at most
  int seed = 1;
  double sigma_mm = 0.05;  // touch noise
};

// The estimators timed, in the report's order.
inline constexpr const char* kSpeedEstimators[] = {"closed_form", "pivot_ls",
                                                   "cauchy"};

// One estimator at one pose count: after a warm-up, repeated runs until
// min_time_s and at least 5 runs.
struct Timing {
  double median_s = kNan;
  double min_s = kNan;
  int reps = 0;
  std::string status;  // of the warm-up solve
};

struct SpeedRun {
  int hardware_threads = 0;
  std::string load_average_start, load_average_end;
  // timings[k][i]: kSpeedEstimators[k] at options.pose_counts[i].
  std::vector<std::vector<Timing>> timings;
};

SpeedRun MeasureSpeed(const SpeedOptions& options);

Report SpeedReport(const SpeedOptions& options, const SpeedRun& run);

}  // namespace tcpcal::bench

#endif  // TCPCAL_BENCHMARKS_BENCH_SPEED_H_
