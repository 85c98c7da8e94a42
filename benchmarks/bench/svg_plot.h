// A small SVG line-plot writer for tcpcal-bench: axes with ticks and labels,
// linear or logarithmic scales, one polyline with markers per series, a
// legend, and optional horizontal reference lines (e.g. "error = bound").
// Output is a standalone, well-formed SVG 1.1 document (text is XML-escaped).
// Points that cannot be drawn (non-finite, or <= 0 on a log axis) are left
// out of their series, which then breaks into separate segments there.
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
};

struct ReferenceLine {
  double y = 1.0;
  std::string label;
};

struct LinePlot {
  std::string title;
  std::string x_label;
  std::string y_label;
  bool log_x = false;
  bool log_y = false;
  std::vector<PlotSeries> series;
  std::vector<ReferenceLine> reference_lines;
  int width = 820;
  int height = 500;
};

// The SVG document.
std::string RenderSvg(const LinePlot& plot);

// Tick positions for [lo, hi] (data units): "nice" steps (1, 2, 5 x 10^k) on
// a linear axis, decades (with 2 and 5 when the range spans few decades) on
// a log axis. Exposed for tests.
std::vector<double> AxisTicks(double lo, double hi, bool log_scale);

// XML-escapes &, <, >, " and '.
std::string XmlEscape(const std::string& text);

}  // namespace tcpcal::bench

#endif  // TCPCAL_BENCHMARKS_BENCH_SVG_PLOT_H_
