// A small metrics registry (counters, gauges, histograms) rendered in the
// Prometheus text exposition format, version 0.0.4:
// https://prometheus.io/docs/instrumenting/exposition_formats/
//
// Written here rather than taken from a library: Debian 12 packages no C++
// Prometheus client (prometheus-cpp is not in bookworm), and what the server
// needs is a few hundred lines. The hot path is one relaxed atomic add per
// counter and two per histogram observation: no lock and no allocation. Every
// series is made before the server serves (Register* under the registry's
// lock); scrapes take the same lock to walk the families.
#ifndef TCPCAL_SERVER_METRICS_H_
#define TCPCAL_SERVER_METRICS_H_

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace tcpcal {
namespace metrics {

// Label names and values of one series, in the family's label order.
using Labels = std::vector<std::pair<std::string, std::string>>;

class Counter {
 public:
  void Increment(uint64_t n = 1) {
    value_.fetch_add(n, std::memory_order_relaxed);
  }
  uint64_t value() const { return value_.load(std::memory_order_relaxed); }

 private:
  std::atomic<uint64_t> value_{0};
};

class Gauge {
 public:
  void Set(double value) { value_.store(value, std::memory_order_relaxed); }
  double value() const { return value_.load(std::memory_order_relaxed); }

 private:
  std::atomic<double> value_{0.0};
};

// Observations counted into fixed buckets (upper bounds, ascending, +Inf
// implied), with their sum. Rendered as NAME_bucket{le=...} (cumulative),
// NAME_sum and NAME_count.
class Histogram {
 public:
  explicit Histogram(std::vector<double> upper_bounds);

  void Observe(double value);

  const std::vector<double>& upper_bounds() const { return upper_bounds_; }
  // Per-bucket (not cumulative) counts; the last is the +Inf bucket.
  std::vector<uint64_t> BucketCounts() const;
  double sum() const { return sum_.load(std::memory_order_relaxed); }

 private:
  const std::vector<double> upper_bounds_;
  std::unique_ptr<std::atomic<uint64_t>[]> counts_;  // upper_bounds_ + 1
  std::atomic<double> sum_{0.0};
};

// Latency buckets in seconds, 50 us to 60 s: a small Calibrate takes about
// 0.1 ms, a save a few ms, a long stream seconds.
std::vector<double> LatencyBucketsSeconds();

enum class Type { kCounter, kGauge, kHistogram };

class Registry {
 public:
  Registry() = default;
  Registry(const Registry&) = delete;
  Registry& operator=(const Registry&) = delete;

  // A family of series sharing a name, help text, type and label names.
  // Families are rendered in the order they were first registered, series in
  // the order they were added. The name must be a valid metric name (and end
  // in _total for counters), label names valid, the same name always with the
  // same help, type and label names, and no series added twice: programmer
  // errors, CHECKed. hide_when_zero: a counter series is left out of the
  // output while it is 0 (e.g. calls by status code, most of which never
  // happen).
  Counter* AddCounter(const std::string& name, const std::string& help,
                      const Labels& labels = {}, bool hide_when_zero = false);
  Gauge* AddGauge(const std::string& name, const std::string& help,
                  const Labels& labels = {});
  // A gauge read at each scrape (queue depths, memory). read must be
  // thread-safe and quick; it runs under the registry's lock.
  void AddGaugeFunction(const std::string& name, const std::string& help,
                        const Labels& labels, std::function<double()> read);
  Histogram* AddHistogram(const std::string& name, const std::string& help,
                          const Labels& labels,
                          const std::vector<double>& upper_bounds);

  // Every family in the text format 0.0.4: # HELP, # TYPE, then its samples.
  std::string Render() const;

 private:
  struct Series {
    Labels labels;
    std::string label_text;  // {a="b",c="d"} or empty, escaped
    bool hide_when_zero = false;
    std::unique_ptr<Counter> counter;
    std::unique_ptr<Gauge> gauge;
    std::function<double()> gauge_function;
    std::unique_ptr<Histogram> histogram;
  };
  struct Family {
    std::string name;
    std::string help;
    Type type;
    std::vector<std::string> label_names;
    std::deque<Series> series;
  };

  // The family of name (made when new) with a new series for labels.
  Series* NewSeries(const std::string& name, const std::string& help, Type type,
                    const Labels& labels);

  mutable std::mutex mu_;
  std::deque<Family> families_;
};

// The text format's escapes: in label values \ " and newline; in HELP text
// \ and newline.
std::string EscapeLabelValue(const std::string& value);
std::string EscapeHelp(const std::string& help);
// A sample value as the format writes it: integers without a fraction,
// others in the shortest form that reads back the same, NaN, +Inf, -Inf.
std::string FormatValue(double value);

// The resident set size of this process (VmRSS of /proc/self/status), in
// bytes; 0 when it cannot be read.
double ResidentMemoryBytes();

}  // namespace metrics
}  // namespace tcpcal

#endif  // TCPCAL_SERVER_METRICS_H_
