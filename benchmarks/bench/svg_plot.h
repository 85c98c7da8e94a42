// A small SVG plot writer for tcpcal-bench: axes with ticks and labels,
// linear or logarithmic scales, a legend, optional horizontal reference
// lines (e.g. "error = bound"), and per series either a line through its
// points in x order (a real series: a sweep, pose counts, concurrency) or
// markers alone (points that are not a series, e.g. one per dataset). Each
// series has its own colour and marker shape. Output is a standalone,
// well-formed SVG 1.1 document (text is XML-escaped). Points that cannot be
// drawn (non-finite, or <= 0 on a log axis) are left out of their series,
// whose line then breaks into separate segments there.
//
// Written here rather than taken from a library: Debian has no C++ SVG
// plotting library, and gnuplot or matplotlib at run time would be a
// dependency of every run for ~300 lines of output.
#ifndef TCPCAL_BENCHMARKS_BENCH_SVG_PLOT_H_
#define TCPCAL_BENCHMARKS_BENCH_SVG_PLOT_H_

#include <string>
#include <vector>

namespace tcpcal::bench {

struct PlotSeries {
  std::string name;
  std::vector<double> x;
  std::vector<double> y;  // same length as x
  bool dashed = false;
  // True: a polyline through the points in the order given (give them in
  // x order); false: markers only.
  bool lines = true;
};

struct ReferenceLine {
  double y = 1.0;
  std::string label;
};

struct Plot {
  std::string title;
  std::string x_label;
  std::string y_label;
  bool log_x = false;
  bool log_y = false;
  std::vector<PlotSeries> series;
  std::vector<ReferenceLine> reference_lines;
  // Markers-only series at the same x (several estimators on one dataset)
  // are spread over this many pixels, series k at its own offset, so that
  // none hides another. 0: drawn at x exactly.
  double dodge_px = 0;
  int width = 820;
  int height = 500;
};

// The SVG document.
std::string RenderSvg(const Plot& plot);

// Tick positions for [lo, hi] (data units): "nice" steps (1, 2, 5 x 10^k) on
// a linear axis, decades (with 2 and 5 when the range spans few decades) on
// a log axis. Exposed for tests.
std::vector<double> AxisTicks(double lo, double hi, bool log_scale);

// An axis tick's label: whole numbers grouped ("20,000"), others in the
// fewest digits up to 6 significant, powers of ten below 0.001 or from 10^9
// as "1e-05", "1e+09".
std::string TickLabel(double value);

// XML-escapes &, <, >, " and '.
std::string XmlEscape(const std::string& text);

}  // namespace tcpcal::bench

#endif  // TCPCAL_BENCHMARKS_BENCH_SVG_PLOT_H_
