// What every tcpcal-bench subcommand writes into --out DIR:
// <subcommand>.json (every figure), <subcommand>.md (the summary a person
// reads) and its SVG plots. Plus stderr progress and number formatting for
// the Markdown tables. A future subcommand (e.g. `load`) fills a Report the
// same way and calls WriteReport.
#ifndef TCPCAL_BENCHMARKS_BENCH_REPORT_H_
#define TCPCAL_BENCHMARKS_BENCH_REPORT_H_

#include <chrono>
#include <string>
#include <utility>
#include <vector>

#include "benchmarks/bench/json.h"
#include "benchmarks/bench/svg_plot.h"

namespace tcpcal::bench {

struct Report {
  std::string subcommand;  // file stem: accuracy, sweep, generate, speed
  Json json = Json::Object();
  std::string markdown;
  // File name (e.g. "accuracy_error_vs_outliers.svg") and plot.
  std::vector<std::pair<std::string, LinePlot>> plots;
};

// Creates out_dir (and parents) if needed and writes the report's files.
// Returns false with *error naming the file that could not be written.
// Lists the files written on stderr.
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

// Markdown cell text: %.*g-style with the given significant digits, "–"
// when not finite.
std::string Fmt(double value, int digits = 3);
// Fixed decimals.
std::string FmtFixed(double value, int decimals);

// Text for a Markdown table cell: '|' escaped, newlines as spaces.
std::string MdCell(const std::string& text);

}  // namespace tcpcal::bench

#endif  // TCPCAL_BENCHMARKS_BENCH_REPORT_H_
