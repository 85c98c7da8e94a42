// What every tcpcal-bench subcommand shares. Each subcommand is two stages:
// a measurement that returns plain data (e.g. MeasureAccuracy ->
// AccuracyRun) and a report that turns that data into a Report, written by
// WriteReport into the output folder:
//   SUBCOMMAND.json  every figure (nlohmann::ordered_json: keys in the order
//                    set; non-finite numbers as null)
//   SUBCOMMAND.md    the summary tables (table.h: one number format per
//                    column)
//   *.svg            the plots (svg_plot.h)
// Progress on stderr for long runs, the machine's load average and kNan are
// here too, so no subcommand has its own.
#ifndef TCPCAL_BENCHMARKS_BENCH_REPORT_H_
#define TCPCAL_BENCHMARKS_BENCH_REPORT_H_

#include <chrono>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "benchmarks/bench/svg_plot.h"

namespace tcpcal::bench {

// Figures that could not be measured; null in JSON, "–" in tables.
inline constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// Insertion-ordered, so the files list keys as the report sets them.
using Json = nlohmann::ordered_json;

// An array of numbers (e.g. a TCP's x, y, z).
inline Json Numbers(const std::vector<double>& values) { return Json(values); }

struct Report {
  std::string subcommand;  // file stem: accuracy, sweep, generate, ...
  Json json = Json::object();
  std::string markdown;
  // File name (e.g. "accuracy_error_vs_outliers.svg") and plot.
  std::vector<std::pair<std::string, Plot>> plots;
};

// The JSON text of a report: one-space indent, a final newline, NaN and
// infinities as null, bytes that are not UTF-8 (e.g. from a binary file
// named in a message) replaced by U+FFFD so the file is always valid JSON.
std::string DumpJson(const Json& json);

// Creates out_dir (and parents) if needed and writes the report's files.
// Returns false with *error naming the folder or file that could not be
// written. Lists the files written on stderr.
bool WriteReport(const Report& report, const std::string& out_dir,
                 std::string* error);

// Progress on stderr for long runs: silent for the first two seconds, then
// one line at most every two seconds, and a final line if any was printed.
class Progress {
 public:
  Progress(std::string label, long total);
  void Update(long done);
  void Finish();

 private:
  std::string label_;
  long total_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_;
  bool printed_ = false;
};

// "/proc/loadavg"'s 1, 5 and 15 minute figures ("0.52 0.61 0.70"), or
// "unknown"; recorded beside wall-clock measurements.
std::string LoadAverage();

}  // namespace tcpcal::bench

#endif  // TCPCAL_BENCHMARKS_BENCH_REPORT_H_
