#include "benchmarks/bench/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace tcpcal::bench {
namespace {

const char* const kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                "#9467bd", "#8c564b", "#e377c2", "#17becf",
                                "#7f7f7f", "#bcbd22"};

bool Drawable(double v, bool log_scale) {
  return std::isfinite(v) && (!log_scale || v > 0.0);
}

std::string Num(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.2f", v);
  return buffer;
}

struct Axis {
  double lo = 0.0;
  double hi = 1.0;
  bool log_scale = false;
  double pixel_lo = 0.0;  // pixel of lo
  double pixel_hi = 1.0;  // pixel of hi

  double Map(double v) const {
    const double a = log_scale ? std::log10(lo) : lo;
    const double b = log_scale ? std::log10(hi) : hi;
    const double t = ((log_scale ? std::log10(v) : v) - a) / (b - a);
    return pixel_lo + t * (pixel_hi - pixel_lo);
  }
};

// Data range of one axis, padded; falls back to [1, 10] / [0, 1].
void Range(const std::vector<double>& values, bool log_scale, double* lo,
           double* hi) {
  double a = std::numeric_limits<double>::infinity();
  double b = -a;
  for (double v : values) {
    if (!Drawable(v, log_scale)) continue;
    a = std::min(a, v);
    b = std::max(b, v);
  }
  if (!(a <= b)) {
    *lo = log_scale ? 1.0 : 0.0;
    *hi = log_scale ? 10.0 : 1.0;
    return;
  }
  if (log_scale) {
    double la = std::log10(a), lb = std::log10(b);
    if (lb - la < 1e-9) {
      la -= 0.5;
      lb += 0.5;
    }
    const double pad = 0.05 * (lb - la);
    *lo = std::pow(10.0, la - pad);
    *hi = std::pow(10.0, lb + pad);
  } else {
    if (b - a < 1e-12 * std::max(1.0, std::abs(a))) {
      a -= std::max(0.5, std::abs(a) * 0.1);
      b += std::max(0.5, std::abs(b) * 0.1);
    }
    const double pad = 0.05 * (b - a);
    *lo = a - pad;
    *hi = b + pad;
    // Keep zero as the edge when the data start at zero.
    if (a >= 0.0 && *lo < 0.0) *lo = 0.0;
  }
}

// Marker k (of the palette's order) at (px, py), in the current colour.
std::string Marker(size_t k, double px, double py) {
  const std::string x = Num(px), y = Num(py);
  auto at = [&](double dx, double dy) {
    return Num(px + dx) + "," + Num(py + dy);
  };
  switch (k % 7) {
    case 0:
      return "<circle cx=\"" + x + "\" cy=\"" + y + "\" r=\"3.2\"/>";
    case 1:
      return "<rect x=\"" + Num(px - 3) + "\" y=\"" + Num(py - 3) +
             "\" width=\"6\" height=\"6\"/>";
    case 2:
      return "<polygon points=\"" + at(0, -4) + " " + at(3.6, 2.6) + " " +
             at(-3.6, 2.6) + "\"/>";
    case 3:
      return "<polygon points=\"" + at(0, -4.2) + " " + at(4.2, 0) + " " +
             at(0, 4.2) + " " + at(-4.2, 0) + "\"/>";
    case 4:
      return "<polygon points=\"" + at(0, 4) + " " + at(3.6, -2.6) + " " +
             at(-3.6, -2.6) + "\"/>";
    case 5:
      return "<circle cx=\"" + x + "\" cy=\"" + y +
             "\" r=\"3.2\" fill=\"white\" stroke-width=\"1.5\"/>";
    default:
      return "<rect x=\"" + Num(px - 3) + "\" y=\"" + Num(py - 3) +
             "\" width=\"6\" height=\"6\" fill=\"white\" "
             "stroke-width=\"1.5\"/>";
  }
}

}  // namespace

std::string TickLabel(double v) {
  char buffer[64];
  const double a = std::abs(v);
  if (v != 0.0 && (a >= 1e9 || a < 1e-3)) {
    std::snprintf(buffer, sizeof(buffer), "%.0e", v);
    return buffer;
  }
  if (a >= 1000 && v == std::round(v)) {
    // Whole thousands: grouped, "20,000".
    std::snprintf(buffer, sizeof(buffer), "%.0f", v);
    std::string plain = buffer, out;
    const size_t start = plain[0] == '-' ? 1 : 0;
    out = plain.substr(0, start);
    for (size_t i = start; i < plain.size(); ++i) {
      out.push_back(plain[i]);
      const size_t left = plain.size() - i - 1;
      if (left > 0 && left % 3 == 0) out.push_back(',');
    }
    return out;
  }
  std::snprintf(buffer, sizeof(buffer), "%.6g", v);
  return buffer;
}

std::string XmlEscape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        // Control characters are not allowed in XML 1.0 text.
        if (static_cast<unsigned char>(c) >= 0x20 || c == '\t' || c == '\n') {
          out.push_back(c);
        }
    }
  }
  return out;
}

std::vector<double> AxisTicks(double lo, double hi, bool log_scale) {
  std::vector<double> ticks;
  if (!(lo < hi)) return ticks;
  if (log_scale) {
    const int first = static_cast<int>(std::floor(std::log10(lo)));
    const int last = static_cast<int>(std::ceil(std::log10(hi)));
    const int decades = last - first;
    // Within about two decades of data, 2 and 5 are worth a tick too.
    std::vector<double> mantissas = {1.0};
    if (std::log10(hi / lo) <= 2.5) mantissas = {1.0, 2.0, 5.0};
    const int stride = decades > 8 ? 2 : 1;
    for (int e = first; e <= last; ++e) {
      if (mantissas.size() == 1 && (e - first) % stride != 0) continue;
      for (double m : mantissas) {
        const double v = m * std::pow(10.0, e);
        if (v >= lo * (1 - 1e-12) && v <= hi * (1 + 1e-12)) ticks.push_back(v);
      }
    }
    if (ticks.size() < 2) {  // less than a decade: fall back to linear ticks
      return AxisTicks(lo, hi, false);
    }
    return ticks;
  }
  const double raw = (hi - lo) / 6.0;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * magnitude;
    if (step >= raw) break;
  }
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step;
       v += step) {
    ticks.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  }
  return ticks;
}

std::string RenderSvg(const Plot& plot) {
  const double left = 80, right = 210, top = 40, bottom = 60;
  const double w = plot.width, h = plot.height;
  std::vector<double> xs, ys;
  for (const PlotSeries& s : plot.series) {
    xs.insert(xs.end(), s.x.begin(), s.x.end());
    ys.insert(ys.end(), s.y.begin(), s.y.end());
  }
  for (const ReferenceLine& r : plot.reference_lines) ys.push_back(r.y);
  Axis x_axis, y_axis;
  x_axis.log_scale = plot.log_x;
  y_axis.log_scale = plot.log_y;
  Range(xs, plot.log_x, &x_axis.lo, &x_axis.hi);
  Range(ys, plot.log_y, &y_axis.lo, &y_axis.hi);
  x_axis.pixel_lo = left;
  x_axis.pixel_hi = w - right;
  y_axis.pixel_lo = h - bottom;
  y_axis.pixel_hi = top;

  std::string s;
  s += "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  s += "<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" +
       Num(w) + "\" height=\"" + Num(h) + "\" viewBox=\"0 0 " + Num(w) + " " +
       Num(h) + "\" font-family=\"sans-serif\" font-size=\"12\">\n";
  s += "<rect x=\"0\" y=\"0\" width=\"" + Num(w) + "\" height=\"" + Num(h) +
       "\" fill=\"white\"/>\n";
  s += "<text x=\"" + Num(w / 2) + "\" y=\"22\" text-anchor=\"middle\" " +
       "font-size=\"15\">" + XmlEscape(plot.title) + "</text>\n";

  // Grid and ticks.
  s += "<g stroke=\"#dddddd\" stroke-width=\"1\">\n";
  const std::vector<double> xt = AxisTicks(x_axis.lo, x_axis.hi, plot.log_x);
  const std::vector<double> yt = AxisTicks(y_axis.lo, y_axis.hi, plot.log_y);
  for (double v : xt) {
    const double px = x_axis.Map(v);
    s += "<line x1=\"" + Num(px) + "\" y1=\"" + Num(top) + "\" x2=\"" +
         Num(px) + "\" y2=\"" + Num(h - bottom) + "\"/>\n";
  }
  for (double v : yt) {
    const double py = y_axis.Map(v);
    s += "<line x1=\"" + Num(left) + "\" y1=\"" + Num(py) + "\" x2=\"" +
         Num(w - right) + "\" y2=\"" + Num(py) + "\"/>\n";
  }
  s += "</g>\n";
  s += "<rect x=\"" + Num(left) + "\" y=\"" + Num(top) + "\" width=\"" +
       Num(w - right - left) + "\" height=\"" + Num(h - bottom - top) +
       "\" fill=\"none\" stroke=\"black\"/>\n";
  s += "<g fill=\"black\">\n";
  for (double v : xt) {
    const double px = x_axis.Map(v);
    s += "<line x1=\"" + Num(px) + "\" y1=\"" + Num(h - bottom) + "\" x2=\"" +
         Num(px) + "\" y2=\"" + Num(h - bottom + 5) + "\" stroke=\"black\"/>\n";
    s += "<text x=\"" + Num(px) + "\" y=\"" + Num(h - bottom + 18) +
         "\" text-anchor=\"middle\">" + XmlEscape(TickLabel(v)) + "</text>\n";
  }
  for (double v : yt) {
    const double py = y_axis.Map(v);
    s += "<line x1=\"" + Num(left - 5) + "\" y1=\"" + Num(py) + "\" x2=\"" +
         Num(left) + "\" y2=\"" + Num(py) + "\" stroke=\"black\"/>\n";
    s += "<text x=\"" + Num(left - 8) + "\" y=\"" + Num(py + 4) +
         "\" text-anchor=\"end\">" + XmlEscape(TickLabel(v)) + "</text>\n";
  }
  s += "</g>\n";
  s += "<text x=\"" + Num((left + w - right) / 2) + "\" y=\"" + Num(h - 18) +
       "\" text-anchor=\"middle\">" +
       XmlEscape(plot.x_label + (plot.log_x ? " (log scale)" : "")) +
       "</text>\n";
  const double ymid = (top + h - bottom) / 2;
  s += "<text x=\"18\" y=\"" + Num(ymid) +
       "\" text-anchor=\"middle\" transform=\"rotate(-90 18 " + Num(ymid) +
       ")\">" + XmlEscape(plot.y_label + (plot.log_y ? " (log scale)" : "")) +
       "</text>\n";

  // Reference lines.
  for (const ReferenceLine& r : plot.reference_lines) {
    if (!Drawable(r.y, plot.log_y)) continue;
    const double py = y_axis.Map(r.y);
    s += "<line x1=\"" + Num(left) + "\" y1=\"" + Num(py) + "\" x2=\"" +
         Num(w - right) + "\" y2=\"" + Num(py) +
         "\" stroke=\"#444444\" stroke-dasharray=\"2,3\"/>\n";
    s += "<text x=\"" + Num(w - right - 4) + "\" y=\"" + Num(py - 4) +
         "\" text-anchor=\"end\" fill=\"#444444\">" + XmlEscape(r.label) +
         "</text>\n";
  }

  // Series: polylines broken at undrawable points (line series), then
  // markers; markers-only series spread over dodge_px.
  size_t point_series = 0;
  for (const PlotSeries& series : plot.series) point_series += !series.lines;
  size_t point_index = 0;
  for (size_t k = 0; k < plot.series.size(); ++k) {
    const PlotSeries& series = plot.series[k];
    const char* color = kPalette[k % (sizeof(kPalette) / sizeof(kPalette[0]))];
    double dodge = 0;
    if (!series.lines && point_series > 1) {
      dodge = plot.dodge_px * (static_cast<double>(point_index) /
                                   static_cast<double>(point_series - 1) -
                               0.5);
    }
    point_index += !series.lines;
    const size_t n = std::min(series.x.size(), series.y.size());
    std::vector<std::string> segments(1);
    std::string markers;
    for (size_t i = 0; i < n; ++i) {
      if (!Drawable(series.x[i], plot.log_x) ||
          !Drawable(series.y[i], plot.log_y)) {
        if (!segments.back().empty()) segments.emplace_back();
        continue;
      }
      const double px = x_axis.Map(series.x[i]);
      const double py = y_axis.Map(series.y[i]);
      segments.back() += Num(px) + "," + Num(py) + " ";
      markers += Marker(k, px + dodge, py);
    }
    s += "<g class=\"series\" stroke=\"" + std::string(color) + "\" fill=\"" +
         color + "\">\n";
    if (series.lines) {
      for (const std::string& points : segments) {
        if (points.empty()) continue;
        s += "<polyline fill=\"none\" stroke-width=\"1.8\"" +
             std::string(series.dashed ? " stroke-dasharray=\"6,4\"" : "") +
             " points=\"" + points + "\"/>\n";
      }
    }
    s += markers + "\n</g>\n";
    // Legend entry: the line (line series) and the marker.
    const double ly = top + 12 + 20 * static_cast<double>(k);
    const double lx = w - right + 15;
    s += "<g stroke=\"" + std::string(color) + "\" fill=\"" + color + "\">";
    if (series.lines) {
      s += "<line x1=\"" + Num(lx) + "\" y1=\"" + Num(ly) + "\" x2=\"" +
           Num(lx + 24) + "\" y2=\"" + Num(ly) + "\" stroke-width=\"2\"" +
           (series.dashed ? " stroke-dasharray=\"6,4\"" : "") + "/>";
    }
    s += Marker(k, lx + 12, ly) + "</g>\n";
    s += "<text x=\"" + Num(lx + 30) + "\" y=\"" + Num(ly + 4) + "\">" +
         XmlEscape(series.name) + "</text>\n";
  }
  s += "</svg>\n";
  return s;
}

}  // namespace tcpcal::bench
