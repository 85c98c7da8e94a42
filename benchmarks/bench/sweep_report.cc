// The report stage of `tcpcal-bench sweep` (sweep.h): sweep.json with every
// figure of every point, sweep.md with two tables per sweep, and two plots
// per sweep (error and calibration along the swept value).
#include <cmath>
#include <string>

#include "benchmarks/bench/estimators.h"
#include "benchmarks/bench/report.h"
#include "benchmarks/bench/sweep.h"
#include "benchmarks/bench/table.h"

namespace tcpcal::bench {
namespace {

// Error / CRLB, calibration and coverage.
const NumberFormat kRatio = Fixed(2);

// A setting (sigma, tilt, ...) written as given.
std::string Setting(double value) {
  return FormatNumber(value, Fixed(DecimalsFor({value})));
}

Json StatsJson(const PointStats& s) {
  Json j = Json::object();
  j["draws"] = s.draws;
  j["ok"] = s.ok;
  j["failures"] = s.draws - s.ok;
  j["rms_error_mm"] = s.ok > 0 ? std::sqrt(s.sum_e2 / s.ok) : kNan;
  j["rms_error_over_crlb"] = s.ErrorOverCrlb();
  j["calibration"] = s.Calibration();
  j["mse_over_reported"] = s.rep_n > 0 && s.ok > 0
                               ? (s.sum_e2 / s.ok) / (s.sum_rep / s.rep_n)
                               : kNan;
  j["coverage_99"] = s.Coverage();
  j["outliers_found_per_draw"] =
      s.draws > 0 ? static_cast<double>(s.found) / s.draws : kNan;
  j["outliers_missed_per_draw"] =
      s.draws > 0 ? static_cast<double>(s.missed) / s.draws : kNan;
  j["outliers_extra_per_draw"] =
      s.draws > 0 ? static_cast<double>(s.extra) / s.draws : kNan;
  j["seconds_mean"] = s.draws > 0 ? s.seconds / s.draws : kNan;
  return j;
}

}  // namespace

Report SweepReport(const SweepOptions& options, const SweepRun& run) {
  const std::vector<Estimator>& estimators = AllEstimators();
  const size_t ne = estimators.size();
  Report report;
  report.subcommand = "sweep";
  Json& j = report.json;
  j["subcommand"] = "sweep";
  j["seed"] = options.seed;
  j["geometries"] = options.geometries;
  j["trials_per_geometry"] = options.trials;
  j["base"]["poses"] = options.base_poses;
  j["base"]["sigma_mm"] = options.base_sigma_mm;
  j["base"]["tilt_deg"] =
      Numbers({run.base.tilt_min_deg, run.base.tilt_max_deg});
  j["base"]["outlier_poses"] = options.outlier_poses;
  j["estimators"] = Json::array();
  for (const Estimator& e : estimators) j["estimators"].push_back(e.name);
  Json& sj = j["sweeps"];
  sj = Json::object();
  std::string& md = report.markdown;
  md = "# tcpcal-bench sweep\n\nSeed " + std::to_string(options.seed) + ", " +
       std::to_string(options.geometries) + " pose sets x " +
       std::to_string(options.trials) + " touch-error draws per point. Base: " +
       std::to_string(options.base_poses) + " poses, sigma " +
       Setting(options.base_sigma_mm) +
       " mm, tilt 20-50 deg, one pin. *err/CRLB*: sqrt(Σ|e|² / Σ trace "
       "CRLB), 1 is the bound. *calib*: trace of the empirical covariance "
       "over the mean reported trace (1: honest; pooled over pose sets). "
       "*cover*: fraction of draws whose reported covariance covers the "
       "error at 99%. *fail*: draws not OK.\n\n";
  for (const SweepResult& result : run.sweeps) {
    const SweepDef& d = result.def;
    Json sweep = Json::object();
    sweep["x_label"] = d.x_label;
    sweep["x"] = Numbers(d.values);
    Json points = Json::array();
    for (size_t xi = 0; xi < d.values.size(); ++xi) {
      Json point = Json::object();
      point["x"] = d.values[xi];
      for (size_t k = 0; k < ne; ++k) {
        point[estimators[k].name] = StatsJson(result.stats[xi][k]);
      }
      points.push_back(point);
    }
    sweep["points"] = points;
    sj[d.name] = sweep;

    // Markdown: per sweep, a table of err/CRLB (failed draws in brackets)
    // and one of calibration (coverage in brackets). The x column is
    // written as the values were given, to the same decimals.
    std::vector<Table::Column> columns = {{"x", Fixed(DecimalsFor(d.values))}};
    for (const Estimator& e : estimators) columns.push_back({e.name, kRatio});
    Table errors(columns), calibration(columns);
    for (size_t xi = 0; xi < d.values.size(); ++xi) {
      std::vector<Table::Cell> error_row = {d.values[xi]};
      std::vector<Table::Cell> calibration_row = {d.values[xi]};
      for (size_t k = 0; k < ne; ++k) {
        const PointStats& s = result.stats[xi][k];
        error_row.push_back(Table::Cell(
            s.ErrorOverCrlb(),
            s.draws > s.ok ? " (" + std::to_string(s.draws - s.ok) + ")" : ""));
        calibration_row.push_back(Table::Cell(
            s.Calibration(), " (" + FormatNumber(s.Coverage(), kRatio) + ")"));
      }
      errors.AddRow(error_row);
      calibration.AddRow(calibration_row);
    }
    md += "## " + d.name + ": " + d.x_label +
          "\n\nRMS error / CRLB (draws not OK in brackets):\n\n" +
          errors.Markdown() + "\nCalibration (99% coverage in brackets):\n\n" +
          calibration.Markdown();
    md += "\n![" + d.name + " error](sweep_" + d.name + "_error.svg)\n![" +
          d.name + " calibration](sweep_" + d.name + "_calibration.svg)\n\n";

    for (const bool error_plot : {true, false}) {
      Plot plot;
      plot.title = error_plot
                       ? "Monte Carlo: RMS TCP error over the Cramer-Rao bound"
                       : "Monte Carlo: covariance calibration";
      plot.x_label = d.x_label;
      plot.y_label = error_plot ? "RMS error / CRLB"
                                : "trace(empirical cov) / mean trace(reported)";
      plot.log_x = d.log_x;
      plot.log_y = true;
      plot.reference_lines.push_back(
          {1.0, error_plot ? "the bound" : "honest"});
      for (size_t k = 0; k < ne; ++k) {
        PlotSeries s;
        s.name = estimators[k].name;
        s.dashed = k < 2;
        for (size_t xi = 0; xi < d.values.size(); ++xi) {
          const PointStats& stats = result.stats[xi][k];
          s.x.push_back(d.values[xi]);
          s.y.push_back(error_plot ? stats.ErrorOverCrlb()
                                   : stats.Calibration());
        }
        plot.series.push_back(s);
      }
      report.plots.emplace_back(
          "sweep_" + d.name + (error_plot ? "_error.svg" : "_calibration.svg"),
          plot);
    }
  }
  return report;
}

}  // namespace tcpcal::bench
