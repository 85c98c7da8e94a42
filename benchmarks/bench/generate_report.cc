// The report stage of `tcpcal-bench generate` (generate.h): generate.json
// and generate.md, what was drawn. There is no plot.
#include <cmath>
#include <filesystem>

#include "benchmarks/bench/generate.h"
#include "benchmarks/bench/report.h"
#include "benchmarks/bench/table.h"

namespace tcpcal::bench {
namespace {

// A setting written as given.
std::string Setting(double value) {
  return FormatNumber(value, Fixed(DecimalsFor({value})));
}

}  // namespace

Report GenerateReport(const GenerateOptions& options, const GenerateRun& run) {
  const testing::SyntheticSpec& spec = options.spec;
  Report report;
  report.subcommand = "generate";
  Json& j = report.json;
  j["subcommand"] = "generate";
  j["csv"] = run.csv_path;
  j["truth"] = run.truth_path;
  Json& s = j["spec"];
  s["problems"] = options.problems;
  s["poses_per_group"] = spec.poses_per_group;
  s["groups"] = spec.groups;
  s["sigma_mm"] = spec.sigma_mm;
  s["geometry"] = options.geometry;
  s["tilt_min_deg"] = spec.tilt_min_deg;
  s["tilt_max_deg"] = spec.tilt_max_deg;
  s["spin_range_deg"] = spec.spin_range_deg;
  s["outlier_fraction"] = spec.outlier_fraction;
  s["outlier_min_mm"] = spec.outlier_min_mm;
  s["outlier_max_mm"] = spec.outlier_max_mm;
  s["reference_poses_per_group"] = spec.reference_poses_per_group;
  s["reference_tcp"] = Numbers({spec.reference_tcp_in_flange.x(),
                                spec.reference_tcp_in_flange.y(),
                                spec.reference_tcp_in_flange.z()});
  s["seed"] = options.seed;
  Json& list = j["problems"];
  list = Json::array();
  int observable = 0, outliers = 0, poses = 0;
  double crlb2 = 0;
  for (size_t i = 0; i < run.drawn.size(); ++i) {
    const testing::SyntheticProblem& p = run.drawn[i];
    Json item = Json::object();
    item["robot"] = run.robots[i];
    item["tool"] = "tool";
    item["poses"] = static_cast<int>(p.problem.poses.size());
    item["outliers"] = static_cast<int>(p.outliers.size());
    const bool ok = p.unobservable_directions_in_flange.empty();
    item["expect_status"] = ok ? "OK" : "UNDERDETERMINED";
    item["crlb_tcp_rms_mm"] = ok ? p.crlb_tcp_rms_mm : kNan;
    list.push_back(item);
    observable += ok;
    outliers += static_cast<int>(p.outliers.size());
    poses += static_cast<int>(p.problem.poses.size());
    if (ok) crlb2 += p.crlb_tcp_rms_mm * p.crlb_tcp_rms_mm;
  }
  const double crlb_rms = observable > 0 ? std::sqrt(crlb2 / observable) : kNan;
  j["summary"]["problems"] = options.problems;
  j["summary"]["observable"] = observable;
  j["summary"]["poses"] = poses;
  j["summary"]["planted_outliers"] = outliers;
  j["summary"]["crlb_tcp_rms_mm"] = crlb_rms;

  Table table({{"file"},
               {"problems"},
               {"observable"},
               {"poses"},
               {"planted outliers"},
               {"CRLB rms mm", Fixed(4)}});
  table.AddRow({Code(std::filesystem::path(run.csv_path).filename().string()),
                options.problems, observable, poses, outliers, crlb_rms});
  report.markdown =
      "# tcpcal-bench generate\n\n" + table.Markdown() +
      "\nSpec: " + std::to_string(spec.groups) + " group(s) x " +
      std::to_string(spec.poses_per_group) + " poses, sigma " +
      Setting(spec.sigma_mm) + " mm, geometry " + options.geometry + ", tilt " +
      Setting(spec.tilt_min_deg) + "-" + Setting(spec.tilt_max_deg) +
      " deg, outliers " + Setting(spec.outlier_fraction) + " of " +
      Setting(spec.outlier_min_mm) + "-" + Setting(spec.outlier_max_mm) +
      " mm, reference poses " + std::to_string(spec.reference_poses_per_group) +
      ", seed " + std::to_string(options.seed) + ".\n";
  return report;
}

}  // namespace tcpcal::bench
