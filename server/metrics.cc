#include "server/metrics.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "glog/logging.h"

namespace tcpcal {
namespace metrics {
namespace {

bool ValidMetricName(const std::string& name) {
  if (name.empty()) return false;
  for (size_t i = 0; i < name.size(); ++i) {
    const char c = name[i];
    const bool ok = absl::ascii_isalpha(c) || c == '_' || c == ':' ||
                    (i > 0 && absl::ascii_isdigit(c));
    if (!ok) return false;
  }
  return true;
}

bool ValidLabelName(const std::string& name) {
  if (name.empty() || absl::StartsWith(name, "__")) return false;
  for (size_t i = 0; i < name.size(); ++i) {
    const char c = name[i];
    const bool ok =
        absl::ascii_isalpha(c) || c == '_' || (i > 0 && absl::ascii_isdigit(c));
    if (!ok) return false;
  }
  return true;
}

std::string LabelText(const Labels& labels) {
  if (labels.empty()) return "";
  std::string text = "{";
  for (size_t i = 0; i < labels.size(); ++i) {
    absl::StrAppend(&text, i > 0 ? "," : "", labels[i].first, "=\"",
                    EscapeLabelValue(labels[i].second), "\"");
  }
  text += "}";
  return text;
}

// {a="b",le="0.5"}: the series' labels with le added last.
std::string WithLe(const std::string& label_text, const std::string& le) {
  const std::string le_text = absl::StrCat("le=\"", le, "\"");
  if (label_text.empty()) return absl::StrCat("{", le_text, "}");
  return absl::StrCat(label_text.substr(0, label_text.size() - 1), ",", le_text,
                      "}");
}

const char* TypeName(Type type) {
  switch (type) {
    case Type::kCounter:
      return "counter";
    case Type::kGauge:
      return "gauge";
    case Type::kHistogram:
      return "histogram";
  }
  return "untyped";
}

}  // namespace

Histogram::Histogram(std::vector<double> upper_bounds)
    : upper_bounds_(std::move(upper_bounds)),
      counts_(new std::atomic<uint64_t>[upper_bounds_.size() + 1]) {
  CHECK(std::is_sorted(upper_bounds_.begin(), upper_bounds_.end()) &&
        std::adjacent_find(upper_bounds_.begin(), upper_bounds_.end()) ==
            upper_bounds_.end())
      << "histogram bounds must ascend strictly";
  for (size_t i = 0; i <= upper_bounds_.size(); ++i) {
    counts_[i].store(0, std::memory_order_relaxed);
  }
}

void Histogram::Observe(double value) {
  // The first bucket whose upper bound is >= value (le: less or equal).
  const size_t bucket =
      std::lower_bound(upper_bounds_.begin(), upper_bounds_.end(), value) -
      upper_bounds_.begin();
  counts_[bucket].fetch_add(1, std::memory_order_relaxed);
  double sum = sum_.load(std::memory_order_relaxed);
  while (!sum_.compare_exchange_weak(sum, sum + value,
                                     std::memory_order_relaxed)) {
  }
}

std::vector<uint64_t> Histogram::BucketCounts() const {
  std::vector<uint64_t> counts(upper_bounds_.size() + 1);
  for (size_t i = 0; i < counts.size(); ++i) {
    counts[i] = counts_[i].load(std::memory_order_relaxed);
  }
  return counts;
}

std::vector<double> LatencyBucketsSeconds() {
  return {5e-5, 1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 0.01, 0.02, 0.05,
          0.1,  0.2,  0.5,  1,    2,    5,    10,   30,   60};
}

Registry::Series* Registry::NewSeries(const std::string& name,
                                      const std::string& help, Type type,
                                      const Labels& labels) {
  CHECK(ValidMetricName(name)) << "metric name '" << name << "'";
  CHECK(type != Type::kCounter || absl::EndsWith(name, "_total"))
      << "counter '" << name << "' must end in _total";
  std::vector<std::string> label_names;
  for (const auto& [label, value] : labels) {
    CHECK(ValidLabelName(label)) << name << ": label name '" << label << "'";
    CHECK(type != Type::kHistogram || label != "le")
        << name << ": a histogram's labels cannot include le";
    label_names.push_back(label);
  }
  std::lock_guard<std::mutex> lock(mu_);
  auto family = std::find_if(families_.begin(), families_.end(),
                             [&](const Family& f) { return f.name == name; });
  if (family == families_.end()) {
    for (const Family& f : families_) {
      // A histogram's NAME_bucket, NAME_sum and NAME_count are names too.
      for (const char* suffix : {"_bucket", "_sum", "_count"}) {
        CHECK(!(f.type == Type::kHistogram && f.name + suffix == name) &&
              !(type == Type::kHistogram && name + suffix == f.name))
            << "metric '" << name << "' collides with '" << f.name << "'";
      }
    }
    families_.push_back(Family{name, help, type, label_names, {}});
    family = families_.end() - 1;
  }
  CHECK(family->help == help && family->type == type &&
        family->label_names == label_names)
      << "metric '" << name << "' registered twice with different help, "
      << "type or labels";
  const std::string label_text = LabelText(labels);
  for (const Series& s : family->series) {
    CHECK(s.label_text != label_text)
        << "series " << name << label_text << " registered twice";
  }
  Series series;
  series.labels = labels;
  series.label_text = label_text;
  family->series.push_back(std::move(series));
  return &family->series.back();
}

Counter* Registry::AddCounter(const std::string& name, const std::string& help,
                              const Labels& labels, bool hide_when_zero) {
  Series* series = NewSeries(name, help, Type::kCounter, labels);
  series->hide_when_zero = hide_when_zero;
  series->counter = std::make_unique<Counter>();
  return series->counter.get();
}

Gauge* Registry::AddGauge(const std::string& name, const std::string& help,
                          const Labels& labels) {
  Series* series = NewSeries(name, help, Type::kGauge, labels);
  series->gauge = std::make_unique<Gauge>();
  return series->gauge.get();
}

void Registry::AddGaugeFunction(const std::string& name,
                                const std::string& help, const Labels& labels,
                                std::function<double()> read) {
  Series* series = NewSeries(name, help, Type::kGauge, labels);
  series->gauge_function = std::move(read);
}

Histogram* Registry::AddHistogram(const std::string& name,
                                  const std::string& help, const Labels& labels,
                                  const std::vector<double>& upper_bounds) {
  Series* series = NewSeries(name, help, Type::kHistogram, labels);
  series->histogram = std::make_unique<Histogram>(upper_bounds);
  return series->histogram.get();
}

std::string Registry::Render() const {
  std::string out;
  out.reserve(16 << 10);
  std::lock_guard<std::mutex> lock(mu_);
  for (const Family& family : families_) {
    absl::StrAppend(&out, "# HELP ", family.name, " ", EscapeHelp(family.help),
                    "\n# TYPE ", family.name, " ", TypeName(family.type), "\n");
    for (const Series& s : family.series) {
      switch (family.type) {
        case Type::kCounter: {
          const uint64_t value = s.counter->value();
          if (value == 0 && s.hide_when_zero) break;
          absl::StrAppend(&out, family.name, s.label_text, " ", value, "\n");
          break;
        }
        case Type::kGauge: {
          const double value =
              s.gauge_function ? s.gauge_function() : s.gauge->value();
          absl::StrAppend(&out, family.name, s.label_text, " ",
                          FormatValue(value), "\n");
          break;
        }
        case Type::kHistogram: {
          const std::vector<uint64_t> counts = s.histogram->BucketCounts();
          const std::vector<double>& bounds = s.histogram->upper_bounds();
          uint64_t cumulative = 0;
          for (size_t i = 0; i < counts.size(); ++i) {
            cumulative += counts[i];
            const std::string le =
                i < bounds.size() ? FormatValue(bounds[i]) : "+Inf";
            absl::StrAppend(&out, family.name, "_bucket",
                            WithLe(s.label_text, le), " ", cumulative, "\n");
          }
          absl::StrAppend(&out, family.name, "_sum", s.label_text, " ",
                          FormatValue(s.histogram->sum()), "\n", family.name,
                          "_count", s.label_text, " ", cumulative, "\n");
          break;
        }
      }
    }
  }
  return out;
}

std::string EscapeLabelValue(const std::string& value) {
  std::string out;
  out.reserve(value.size());
  for (const char c : value) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '"') {
      out += "\\\"";
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

std::string EscapeHelp(const std::string& help) {
  std::string out;
  out.reserve(help.size());
  for (const char c : help) {
    if (c == '\\') {
      out += "\\\\";
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out += c;
    }
  }
  return out;
}

std::string FormatValue(double value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "+Inf" : "-Inf";
  if (value == std::floor(value) && std::fabs(value) < 9007199254740992.0) {
    return absl::StrCat(static_cast<int64_t>(value));
  }
  char buffer[32];
  const std::to_chars_result result =
      std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

double ResidentMemoryBytes() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    unsigned long long kib = 0;  // "VmRSS:	   12345 kB"
    if (std::sscanf(line.c_str(), "VmRSS: %llu kB", &kib) == 1) {
      return static_cast<double>(kib) * 1024.0;
    }
  }
  return 0.0;
}

}  // namespace metrics
}  // namespace tcpcal
