// tcpcal-bench sweep: Monte Carlo sweeps over the seeded generator. For each
// point of a sweep, G pose sets (geometries) are drawn and each is re-run
// with T fresh draws of the touch errors (the planted outliers keep their
// poses), and every estimator solves every draw. Per estimator and point:
//   rms_error_over_crlb  sqrt(sum |e|^2 / sum trace CRLB) over OK draws,
//                        1 for an efficient unbiased estimator;
//   calibration          sum over geometries of trace(empirical covariance
//                        of the estimates) / sum of mean trace(reported
//                        covariance): 1 when the reported covariance is
//                        honest, < 1 when it overstates the uncertainty;
//   mse_over_reported    mean |e|^2 / mean trace(reported): the same with
//                        the bias included;
//   coverage_99          fraction of OK draws whose reported covariance
//                        covers the error at 99% (3-dof chi-square);
//   outliers found / missed / extra (means per draw), failures (non-OK
//   draws), mean solve time.
//
// Two stages: MeasureSweep draws and solves (sweep_measure.cc), SweepReport
// writes sweep.json, sweep.md and two plots per sweep (sweep_report.cc);
// RunSweep (sweep.cc) parses the flags.
#ifndef TCPCAL_BENCHMARKS_BENCH_SWEEP_H_
#define TCPCAL_BENCHMARKS_BENCH_SWEEP_H_

#include <functional>
#include <string>
#include <vector>

#include "benchmarks/bench/report.h"
#include "tests/support/synthetic.h"

namespace tcpcal::bench {

struct SweepOptions {
  int geometries = 4;  // pose sets per point
  int trials = 50;     // touch-error draws per pose set
  int seed = 1;
  // The sweeps to run, in this order (names of SweepDefinitions).
  std::vector<std::string> sweeps = {"noise",    "poses",        "tilt",
                                     "outliers", "outlier_size", "repetitions"};
  // The base problem: one pin, base_poses poses tilted 20-50 deg, touch
  // noise base_sigma_mm per axis, no outliers.
  int base_poses = 12;
  double base_sigma_mm = 0.1;
  // Poses in the outlier sweeps.
  int outlier_poses = 20;
  // Each sweep's x values.
  std::vector<double> noise = {0.01, 0.03, 0.1, 0.3, 1.0};
  std::vector<double> poses = {4, 6, 8, 12, 20, 50, 100, 200};
  std::vector<double> tilt = {10, 15, 20, 30, 45, 60};
  std::vector<double> outliers = {0, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4};
  std::vector<double> outlier_size = {1, 3, 10, 30, 100};
  std::vector<double> repetitions = {1, 2, 3, 5, 8};
};

// One sweep: what it varies, its x values, and how an x sets the spec.
struct SweepDef {
  std::string name;  // "noise", ...
  std::string x_label;
  bool log_x = false;
  std::vector<double> values;
  std::function<void(double, testing::SyntheticSpec*)> apply;
};

// The six sweeps (noise, poses, tilt, outliers, outlier_size,
// repetitions) with the options' values.
std::vector<SweepDef> SweepDefinitions(const SweepOptions& options);

// The sweeps options.sweeps names, in its order; false with *error naming
// one that does not exist.
bool SelectSweeps(const SweepOptions& options, std::vector<SweepDef>* sweeps,
                  std::string* error);

// One estimator at one point, accumulated over its draws.
struct PointStats {
  int draws = 0, ok = 0;
  double sum_e2 = 0, sum_crlb = 0;
  double sum_emp_trace = 0, sum_rep_trace = 0;  // calibration, by geometry
  double sum_rep = 0;
  int rep_n = 0;
  int covered = 0, with_cov = 0;
  long found = 0, missed = 0, extra = 0;
  double seconds = 0;

  double ErrorOverCrlb() const;  // NaN without draws judged against a CRLB
  double Calibration() const;    // NaN without a calibrated pose set
  double Coverage() const;       // NaN without a reported covariance
};

struct SweepResult {
  SweepDef def;
  // stats[x][k]: x value x, estimator k of AllEstimators().
  std::vector<std::vector<PointStats>> stats;
};

struct SweepRun {
  testing::SyntheticSpec base;
  std::vector<SweepResult> sweeps;
};

// Draws and solves every point of sweeps, in order, from one generator
// seeded by options.seed.
SweepRun MeasureSweep(const SweepOptions& options,
                      const std::vector<SweepDef>& sweeps);

Report SweepReport(const SweepOptions& options, const SweepRun& run);

}  // namespace tcpcal::bench

#endif  // TCPCAL_BENCHMARKS_BENCH_SWEEP_H_
