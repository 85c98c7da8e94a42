// A strict parser of the Prometheus text exposition format, version 0.0.4,
// written from its specification
// (https://prometheus.io/docs/instrumenting/exposition_formats/), for the
// tests of /metrics: what it accepts a Prometheus server reads the same way.
//
// Checked: every line ends with '\n'; # HELP and # TYPE at most once per
// metric, TYPE before the metric's first sample, a known type; metric and
// label names valid; label values quoted with only the \\ \" \n escapes,
// no label name twice in a sample; values Go-float syntax (NaN, +Inf, -Inf
// included), an optional integer timestamp; each metric's lines one group;
// no series twice; counters non-negative; a histogram's samples only
// NAME_bucket (with le), NAME_sum and NAME_count, per label set its buckets
// in ascending le, cumulative, ending at le="+Inf" equal to NAME_count, and
// a NAME_sum.
#ifndef TCPCAL_TESTS_PROMETHEUS_TEXT_H_
#define TCPCAL_TESTS_PROMETHEUS_TEXT_H_

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"

namespace tcpcal {
namespace testing {

struct Sample {
  std::string name;  // as written: NAME, NAME_bucket, NAME_sum, ...
  std::map<std::string, std::string> labels;  // unescaped values
  double value = 0.0;
};

struct Exposition {
  // Metric family -> type ("counter", "gauge", "histogram", ...), and help.
  std::map<std::string, std::string> types;
  std::map<std::string, std::string> help;
  std::vector<Sample> samples;

  // The value of the one sample of name with exactly labels; NOT_FOUND
  // when there is none.
  absl::StatusOr<double> Value(
      const std::string& name,
      const std::map<std::string, std::string>& labels = {}) const;
};

// The exposition in text, or INVALID_ARGUMENT naming the line and what is
// wrong.
absl::StatusOr<Exposition> ParsePrometheusText(const std::string& text);

}  // namespace testing
}  // namespace tcpcal

#endif  // TCPCAL_TESTS_PROMETHEUS_TEXT_H_
