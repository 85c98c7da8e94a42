// tcpcal-bench generate: its flags, then the two stages (generate.h).
#include "benchmarks/bench/generate.h"

#include <iostream>
#include <memory>

#include "benchmarks/bench/report.h"
#include "benchmarks/bench/subcommands.h"

namespace tcpcal::bench {

Subcommand AddGenerate(CLI::App* program) {
  struct State {
    GenerateOptions options;
    std::vector<double> reference_tcp = {0, 0, 250};
  };
  auto s = std::make_shared<State>();
  GenerateOptions& o = s->options;
  testing::SyntheticSpec& spec = o.spec;
  CLI::App* app = program->add_subcommand(
      "generate",
      "write seeded synthetic approach logs with truth files\n\n"
      "Draws seeded synthetic calibration problems (touch error isotropic "
      "Gaussian, sigma per axis; planted gross mis-touches; the recorded "
      "flange poses exact) and writes them into --out as NAME.csv (an "
      "approach log, header robot,tool,group,role,x,y,z,qw,qx,qy,qz, mm) "
      "with NAME.truth.json beside it (true TCP, pins, sigma, planted "
      "outliers, Cramer-Rao bound), the format of the project's datasets "
      "(datasets/FORMAT.md). Problems are labelled robot gen000, gen001, ... "
      "with tool 'tool'. The same flags and seed give the same files. Also "
      "writes generate.json and generate.md (what was drawn); there is no "
      "plot. Then e.g.\n"
      "  tcpcal-bench accuracy --out report DIR");
  AddOutFlag(app, &o.out);
  flags::AddText(app, "--name", &o.name,
                 "file stem of the log and its truth file")
      ->type_name("STEM")
      ->group("output");
  flags::AddInt(app, "--problems", &o.problems, 1, 100000,
                "problems (robots) in the file")
      ->group("the problems");
  flags::AddInt(app, "--poses", &spec.poses_per_group, 1, 1000000,
                "tool poses per approach group")
      ->group("the problems");
  flags::AddInt(app, "--groups", &spec.groups, 1, 1000,
                "approach groups (repetitions), each on its own pin")
      ->group("the problems");
  flags::AddNumber(app, "--sigma", &spec.sigma_mm, {0.0, 100.0},
                   "touch error per axis, mm")
      ->type_name("MM")
      ->group("the problems");
  flags::AddValue(
      app, "--geometry",
      [s](const std::string& text, std::string* why) {
        if (!ParseGeometry(text, &s->options.spec.geometry)) {
          *why = "'" + text +
                 "' is not one of tilted, spin_only, two_approaches, "
                 "identical";
          return false;
        }
        s->options.geometry = text;
        return true;
      },
      "how the orientations are laid out: tilted, spin_only, "
      "two_approaches or identical (the last three are underdetermined by "
      "design)",
      "NAME", o.geometry)
      ->group("the problems");
  flags::AddNumber(app, "--tilt-min,--tilt_min", &spec.tilt_min_deg,
                   {0.0, 90.0},
                   "smallest tilt of the tool axis from straight down, deg")
      ->type_name("DEG")
      ->group("the problems");
  flags::AddNumber(app, "--tilt-max,--tilt_max", &spec.tilt_max_deg,
                   {0.0, 90.0}, "largest tilt, deg")
      ->type_name("DEG")
      ->group("the problems");
  flags::AddNumber(app, "--spin-range,--spin_range", &spec.spin_range_deg,
                   {0.0, 360.0}, "range of the spin about the tool axis, deg")
      ->type_name("DEG")
      ->group("the problems");
  flags::AddNumber(app, "--outlier-fraction,--outlier_fraction",
                   &spec.outlier_fraction, {0.0, 0.9},
                   "fraction of the tool poses that are gross mis-touches")
      ->type_name("FRACTION")
      ->group("the problems");
  flags::AddNumber(app, "--outlier-min,--outlier_min", &spec.outlier_min_mm,
                   {0.0, 1000.0}, "smallest mis-touch, mm")
      ->type_name("MM")
      ->group("the problems");
  flags::AddNumber(app, "--outlier-max,--outlier_max", &spec.outlier_max_mm,
                   {0.0, 1000.0}, "largest mis-touch, mm")
      ->type_name("MM")
      ->group("the problems");
  flags::AddInt(app, "--reference-poses,--reference_poses",
                &spec.reference_poses_per_group, 0, 1000,
                "reference-tool poses per group (not 0: base-tool problems)")
      ->group("the problems");
  flags::AddNumberList(app, "--reference-tcp,--reference_tcp",
                       &s->reference_tcp, kXyz, "the reference tool's TCP, mm")
      ->type_name("X,Y,Z")
      ->group("the problems");
  flags::AddInt(app, "--seed", &o.seed, 0, 2147483647, "random seed")
      ->group("the problems");
  return {app, [app, s] {
            GenerateOptions& o = s->options;
            testing::SyntheticSpec& spec = o.spec;
            if (o.name.empty() || o.name.find('/') != std::string::npos) {
              return flags::UsageError(
                  *app, "--name: '" + o.name + "' is not a plain file stem",
                  std::cerr);
            }
            if (spec.tilt_min_deg > spec.tilt_max_deg) {
              return flags::UsageError(*app, "--tilt-min above --tilt-max",
                                       std::cerr);
            }
            if (spec.outlier_min_mm > spec.outlier_max_mm) {
              return flags::UsageError(
                  *app, "--outlier-min above --outlier-max", std::cerr);
            }
            spec.reference_tcp_in_flange = Eigen::Vector3d(
                s->reference_tcp[0], s->reference_tcp[1], s->reference_tcp[2]);
            GenerateRun run;
            std::string error;
            if (!Generate(o, &run, &error) ||
                !WriteReport(GenerateReport(o, run), o.out, &error)) {
              return Failure(*app, error);
            }
            return 0;
          }};
}

}  // namespace tcpcal::bench
