// The report stage of `tcpcal-bench speed` (speed.h): speed.json, speed.md
// and two plots along the pose count.
#include <cmath>

#include "benchmarks/bench/report.h"
#include "benchmarks/bench/speed.h"
#include "benchmarks/bench/table.h"

namespace tcpcal::bench {

Report SpeedReport(const SpeedOptions& options, const SpeedRun& run) {
  Report report;
  report.subcommand = "speed";
  Json& j = report.json;
  j["subcommand"] = "speed";
  j["seed"] = options.seed;
  j["sigma_mm"] = options.sigma_mm;
  j["min_time_s"] = options.min_time_s;
  j["hardware_threads"] = run.hardware_threads;
  j["load_average_start"] = run.load_average_start;
  j["load_average_end"] = run.load_average_end;

  const NumberFormat us = Fixed(2);
  Table table({{"poses", Fixed(0)},
               {"closed_form median µs", us},
               {"fastest µs", us},
               {"pivot_ls median µs", us},
               {"cauchy + covariance median µs", us},
               {"fastest µs", us},
               {"runs"},
               {"cauchy / closed_form", Fixed(2)},
               {"cauchy µs per pose", Fixed(3)}});
  Plot time_plot, ratio_plot;
  time_plot.title = "Solve time against pose count (one thread, median)";
  time_plot.x_label = "poses";
  time_plot.y_label = "time per solve (µs)";
  time_plot.log_x = time_plot.log_y = true;
  ratio_plot.title = "Robust solve with covariance over the closed form";
  ratio_plot.x_label = "poses";
  ratio_plot.y_label = "median time ratio cauchy / closed_form";
  ratio_plot.log_x = ratio_plot.log_y = true;
  PlotSeries ratio_series;
  ratio_series.name = "cauchy / closed_form";
  const std::vector<double>& poses = options.pose_counts;
  const std::vector<std::vector<Timing>>& t = run.timings;
  for (int k = 0; k < 3; ++k) {
    PlotSeries s;
    s.name = kSpeedEstimators[k];
    for (size_t i = 0; i < poses.size(); ++i) {
      s.x.push_back(poses[i]);
      s.y.push_back(1e6 * t[k][i].median_s);
    }
    time_plot.series.push_back(s);
  }
  Json cases = Json::array();
  for (size_t i = 0; i < poses.size(); ++i) {
    const double ratio = t[2][i].median_s / t[0][i].median_s;
    ratio_series.x.push_back(poses[i]);
    ratio_series.y.push_back(ratio);
    Json c = Json::object();
    c["poses"] = std::lround(poses[i]);
    for (int k = 0; k < 3; ++k) {
      Json timing = Json::object();
      timing["status"] = t[k][i].status;
      timing["median_s"] = t[k][i].median_s;
      timing["min_s"] = t[k][i].min_s;
      timing["runs"] = t[k][i].reps;
      c[kSpeedEstimators[k]] = timing;
    }
    c["ratio_cauchy_over_closed_form"] = ratio;
    cases.push_back(c);
    table.AddRow({poses[i], 1e6 * t[0][i].median_s, 1e6 * t[0][i].min_s,
                  1e6 * t[1][i].median_s, 1e6 * t[2][i].median_s,
                  1e6 * t[2][i].min_s, t[2][i].reps, ratio,
                  1e6 * t[2][i].median_s / poses[i]});
  }
  ratio_plot.series.push_back(ratio_series);
  j["cases"] = cases;
  report.markdown =
      "# tcpcal-bench speed\n\nOne thread, one synthetic problem per pose "
      "count (one pin, sigma " +
      FormatNumber(options.sigma_mm, Fixed(DecimalsFor({options.sigma_mm}))) +
      " mm, no outliers); median and fastest of the runs, µs. Load average "
      "(1, 5, 15 min): " +
      run.load_average_start + " at the start, " + run.load_average_end +
      " at the end; " + std::to_string(run.hardware_threads) +
      " hardware threads.\n\n" + table.Markdown() +
      "\n![time](speed_time.svg)\n\n![ratio](speed_ratio.svg)\n";
  report.plots.emplace_back("speed_time.svg", time_plot);
  report.plots.emplace_back("speed_ratio.svg", ratio_plot);
  return report;
}

}  // namespace tcpcal::bench
