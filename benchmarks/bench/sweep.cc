// tcpcal-bench sweep: its flags, then the two stages (sweep.h).
#include "benchmarks/bench/sweep.h"

#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "benchmarks/bench/report.h"
#include "benchmarks/bench/subcommands.h"

namespace tcpcal::bench {

Subcommand AddSweep(CLI::App* program) {
  struct State {
    std::string out = "bench-out";
    SweepOptions options;
  };
  auto s = std::make_shared<State>();
  SweepOptions& o = s->options;
  CLI::App* app = program->add_subcommand(
      "sweep",
      "Monte Carlo sweeps of noise, poses, tilt, outliers, repetitions\n\n"
      "Monte Carlo sweeps with the seeded generator. The base problem: one "
      "pin, --base-poses poses tilted 20-50 deg from straight down with a "
      "random spin, touch noise --base-sigma mm per axis, no outliers. Each "
      "sweep varies one thing, over the values of its flag:\n"
      "  noise         sigma (mm), --noise-values\n"
      "  poses         poses per problem, --pose-values\n"
      "  tilt          the largest tilt X (deg), tilts drawn in [0.4 X, X],\n"
      "                --tilt-values\n"
      "  outliers      the fraction of gross mis-touches of 3-15 mm, with\n"
      "                --outlier-poses poses, --outlier-values\n"
      "  outlier_size  the mis-touch size X (mm), drawn in [0.3 X, X], 15% of\n"
      "                --outlier-poses poses, --outlier-size-values\n"
      "  repetitions   approach groups of 4 poses, each on its own pin,\n"
      "                --repetition-values\n\n"
      "Each point draws --geometries pose sets and --trials touch-error draws "
      "of each; every estimator solves every draw: points x geometries x "
      "trials x 7 solves. Reported per estimator and point: RMS error / CRLB, "
      "covariance calibration (trace of the empirical covariance over the "
      "mean reported trace), coverage, outliers found / missed / extra, "
      "failures, time. Writes sweep.json, sweep.md and "
      "sweep_NAME_error.svg, sweep_NAME_calibration.svg into --out.");
  AddOutFlag(app, &s->out);
  flags::AddValue(
      app, "--sweeps",
      [s](const std::string& text, std::string* why) {
        SweepOptions o = s->options;
        o.sweeps = absl::StrSplit(text, ',');
        std::vector<SweepDef> sweeps;
        if (!SelectSweeps(o, &sweeps, why)) return false;
        s->options.sweeps = o.sweeps;
        return true;
      },
      "the sweeps to run, in this order (comma-separated names above)", "NAMES",
      absl::StrJoin(o.sweeps, ","))
      ->group("draws");
  flags::AddInt(app, "--geometries", &o.geometries, 1, 1000,
                "pose sets per point")
      ->group("draws");
  flags::AddInt(app, "--trials", &o.trials, 1, 10000,
                "touch-error draws per pose set")
      ->group("draws");
  flags::AddInt(app, "--seed", &o.seed, 0, 2147483647, "random seed")
      ->group("draws");
  flags::AddInt(app, "--base-poses,--base_poses", &o.base_poses, 3, 100000,
                "poses of the base problem")
      ->group("the base problem");
  flags::AddNumber(app, "--base-sigma,--base_sigma", &o.base_sigma_mm,
                   {1e-6, 100.0},
                   "touch noise of the base problem, mm per axis")
      ->type_name("MM")
      ->group("the base problem");
  flags::AddInt(app, "--outlier-poses,--outlier_poses", &o.outlier_poses, 3,
                100000, "poses in the outliers and outlier_size sweeps")
      ->group("the base problem");
  flags::AddNumberList(app, "--noise-values,--noise_values", &o.noise,
                       {{1e-6, 100.0}}, "the noise sweep, mm")
      ->type_name("MM,...")
      ->group("the sweeps' values");
  flags::AddNumberList(app, "--pose-values,--pose_values", &o.poses,
                       {{3, 100000}}, "the pose-count sweep")
      ->type_name("N,...")
      ->group("the sweeps' values");
  flags::AddNumberList(app, "--tilt-values,--tilt_values", &o.tilt, {{1, 90}},
                       "the tilt sweep, deg")
      ->type_name("DEG,...")
      ->group("the sweeps' values");
  flags::AddNumberList(app, "--outlier-values,--outlier_values", &o.outliers,
                       {{0, 0.9}}, "the outlier-fraction sweep")
      ->type_name("FRACTION,...")
      ->group("the sweeps' values");
  flags::AddNumberList(app, "--outlier-size-values,--outlier_size_values",
                       &o.outlier_size, {{0.01, 10000}},
                       "the outlier-size sweep, mm")
      ->type_name("MM,...")
      ->group("the sweeps' values");
  flags::AddNumberList(app, "--repetition-values,--repetition_values",
                       &o.repetitions, {{1, 1000}},
                       "the repetitions sweep (approach groups)")
      ->type_name("N,...")
      ->group("the sweeps' values");
  return {app, [app, s] {
            std::vector<SweepDef> sweeps;
            std::string error;
            if (!SelectSweeps(s->options, &sweeps, &error)) {
              return flags::UsageError(*app, error, std::cerr);
            }
            const SweepRun run = MeasureSweep(s->options, sweeps);
            if (!WriteReport(SweepReport(s->options, run), s->out, &error)) {
              return Failure(*app, error);
            }
            return 0;
          }};
}

}  // namespace tcpcal::bench
