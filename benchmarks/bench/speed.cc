// tcpcal-bench speed: its flags, then the two stages (speed.h).
#include "benchmarks/bench/speed.h"

#include <memory>

#include "benchmarks/bench/report.h"
#include "benchmarks/bench/subcommands.h"

namespace tcpcal::bench {

Subcommand AddSpeed(CLI::App* program) {
  struct State {
    std::string out = "bench-out";
    SpeedOptions options;
  };
  auto s = std::make_shared<State>();
  SpeedOptions& o = s->options;
  CLI::App* app = program->add_subcommand(
      "speed",
      "solve time against pose count, closed form vs robust\n\n"
      "Times, on one thread and for each pose count, the solve of one "
      "synthetic problem (one pin, poses tilted 20-50 deg, touch noise "
      "--sigma, no outliers) by three estimators: closed_form (the bench's "
      "own linear least squares, no Ceres: the floor), pivot_ls (the engine "
      "with no loss: closed form plus residual analysis and covariance) and "
      "cauchy (the engine's default robust solve: inlier reweighting, Ceres "
      "refinement, covariance). Each case runs once to warm up, then "
      "repeatedly until --min-time seconds and at least 5 runs (at most "
      "--max-reps); the median and fastest run are reported, and the ratio "
      "of the medians cauchy / closed_form. Wall-clock time: on a busy "
      "machine the numbers include interference (the load average is "
      "recorded). Writes speed.json, speed.md, speed_time.svg and "
      "speed_ratio.svg into --out.");
  AddOutFlag(app, &s->out);
  flags::AddNumberList(app, "--poses", &o.pose_counts, {{4, 1000000}},
                       "pose counts")
      ->type_name("N,...")
      ->group("the problems");
  flags::AddNumber(app, "--sigma", &o.sigma_mm, {0.0, 10.0},
                   "touch noise, mm per axis")
      ->type_name("MM")
      ->group("the problems");
  flags::AddInt(app, "--seed", &o.seed, 0, 2147483647, "random seed")
      ->group("the problems");
  flags::AddNumber(app, "--min-time,--min_time", &o.min_time_s, {0.0, 60.0},
                   "measuring time per case, at least, s")
      ->type_name("S")
      ->group("timing");
  flags::AddInt(app, "--max-reps,--max_reps", &o.max_reps, 5, 10000000,
                "runs per case, at most")
      ->group("timing");
  return {app, [app, s] {
            std::string error;
            const SpeedRun run = MeasureSpeed(s->options);
            if (!WriteReport(SpeedReport(s->options, run), s->out, &error)) {
              return Failure(*app, error);
            }
            return 0;
          }};
}

}  // namespace tcpcal::bench
