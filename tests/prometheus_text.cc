#include "tests/prometheus_text.h"

#include <cmath>
#include <limits>
#include <regex>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"

namespace tcpcal {
namespace testing {
namespace {

const std::regex kMetricName("[a-zA-Z_:][a-zA-Z0-9_:]*");
const std::regex kLabelName("[a-zA-Z_][a-zA-Z0-9_]*");
const std::regex kFloat(R"([+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?)");
const std::regex kTimestamp("-?[0-9]+");

bool ParseValue(const std::string& text, double* value) {
  if (text == "NaN") {
    *value = std::numeric_limits<double>::quiet_NaN();
  } else if (text == "+Inf" || text == "Inf") {
    *value = std::numeric_limits<double>::infinity();
  } else if (text == "-Inf") {
    *value = -std::numeric_limits<double>::infinity();
  } else if (std::regex_match(text, kFloat)) {
    *value = std::stod(text);
  } else {
    return false;
  }
  return true;
}

bool Blank(char c) { return c == ' ' || c == '\t'; }

std::string SeriesKey(const Sample& s) {
  std::string key = s.name + "{";
  for (const auto& [name, value] : s.labels) {
    absl::StrAppend(&key, name, "=", value, "\x01");
  }
  return key + "}";
}

class Parser {
 public:
  absl::StatusOr<Exposition> Parse(const std::string& text) {
    if (!text.empty() && text.back() != '\n') {
      return absl::InvalidArgumentError("the last line does not end in \\n");
    }
    std::vector<std::string> lines = absl::StrSplit(text, '\n');
    if (!lines.empty()) lines.pop_back();  // after the final \n
    for (size_t i = 0; i < lines.size(); ++i) {
      line_ = i + 1;
      absl::Status status = Line(lines[i]);
      if (!status.ok()) {
        return absl::InvalidArgumentError(absl::StrCat(
            "line ", line_, " '", lines[i], "': ", status.message()));
      }
    }
    line_ = 0;
    absl::Status histograms = CheckHistograms();
    if (!histograms.ok()) return histograms;
    return out_;
  }

 private:
  absl::Status Error(const std::string& what) const {
    return absl::InvalidArgumentError(what);
  }

  absl::Status Line(const std::string& raw) {
    size_t start = 0;
    while (start < raw.size() && Blank(raw[start])) ++start;
    std::string line = raw.substr(start);
    while (!line.empty() && Blank(line.back())) line.pop_back();
    if (line.empty()) return absl::OkStatus();
    if (line[0] == '#') return Comment(line);
    return SampleLine(line);
  }

  absl::Status Comment(const std::string& line) {
    std::vector<std::string> tokens =
        absl::StrSplit(line.substr(1), absl::MaxSplits(' ', 3));
    tokens.erase(tokens.begin(),
                 std::find_if(tokens.begin(), tokens.end(),
                              [](const std::string& t) { return !t.empty(); }));
    if (tokens.empty() || (tokens[0] != "HELP" && tokens[0] != "TYPE")) {
      return absl::OkStatus();  // a plain comment
    }
    if (tokens.size() < 2 || !std::regex_match(tokens[1], kMetricName)) {
      return Error(absl::StrCat(tokens[0], " without a valid metric name"));
    }
    const std::string& name = tokens[1];
    const std::string rest = tokens.size() > 2 ? tokens[2] : "";
    const std::string more = tokens.size() > 3 ? " " + tokens[3] : "";
    if (closed_.count(name)) {
      return Error(absl::StrCat(tokens[0], " of ", name,
                                " after its group of lines ended"));
    }
    if (tokens[0] == "HELP") {
      if (out_.help.count(name)) return Error("a second HELP for " + name);
      std::string help;
      const std::string text = rest + more;
      for (size_t i = 0; i < text.size(); ++i) {
        if (text[i] != '\\') {
          help += text[i];
          continue;
        }
        if (i + 1 == text.size()) return Error("HELP ends in a lone backslash");
        const char next = text[++i];
        if (next == '\\') {
          help += '\\';
        } else if (next == 'n') {
          help += '\n';
        } else {
          return Error(absl::StrCat("HELP has the escape \\",
                                    std::string(1, next),
                                    " (only \\\\ and \\n are defined)"));
        }
      }
      out_.help[name] = help;
      Enter(name);
      return absl::OkStatus();
    }
    static const std::set<std::string> kTypes = {
        "counter", "gauge", "histogram", "summary", "untyped"};
    if (!more.empty() || !kTypes.count(rest)) {
      return Error(absl::StrCat("TYPE of ", name, " is '", rest + more,
                                "', not a type"));
    }
    if (out_.types.count(name)) return Error("a second TYPE for " + name);
    if (seen_samples_.count(name)) {
      return Error("TYPE of " + name + " after its first sample");
    }
    out_.types[name] = rest;
    Enter(name);
    return absl::OkStatus();
  }

  // The family a sample name belongs to.
  std::string FamilyOf(const std::string& name) const {
    if (out_.types.count(name)) return name;
    for (const char* suffix : {"_bucket", "_sum", "_count"}) {
      const std::string s = suffix;
      if (name.size() > s.size() &&
          name.compare(name.size() - s.size(), s.size(), s) == 0) {
        const std::string base = name.substr(0, name.size() - s.size());
        auto type = out_.types.find(base);
        if (type != out_.types.end() &&
            (type->second == "histogram" ||
             (type->second == "summary" && s != "_bucket"))) {
          return base;
        }
      }
    }
    return name;
  }

  // Lines of family from here on; a family's lines must be one group.
  void Enter(const std::string& family) {
    if (family == current_) return;
    if (!current_.empty()) closed_.insert(current_);
    current_ = family;
  }

  absl::Status SampleLine(const std::string& line) {
    size_t i = 0;
    while (i < line.size() && line[i] != '{' && !Blank(line[i])) ++i;
    Sample sample;
    sample.name = line.substr(0, i);
    if (!std::regex_match(sample.name, kMetricName)) {
      return Error("'" + sample.name + "' is not a metric name");
    }
    if (i < line.size() && line[i] == '{') {
      ++i;
      for (;;) {
        if (i < line.size() && line[i] == '}') {
          ++i;
          break;
        }
        size_t eq = line.find('=', i);
        if (eq == std::string::npos) return Error("a label without '='");
        const std::string label = line.substr(i, eq - i);
        if (!std::regex_match(label, kLabelName)) {
          return Error("'" + label + "' is not a label name");
        }
        i = eq + 1;
        if (i >= line.size() || line[i] != '"') {
          return Error("the value of label " + label + " is not quoted");
        }
        ++i;
        std::string value;
        for (;;) {
          if (i >= line.size()) return Error("an unterminated label value");
          const char c = line[i++];
          if (c == '"') break;
          if (c != '\\') {
            value += c;
            continue;
          }
          if (i >= line.size()) return Error("an unterminated label value");
          const char next = line[i++];
          if (next == '\\') {
            value += '\\';
          } else if (next == '"') {
            value += '"';
          } else if (next == 'n') {
            value += '\n';
          } else {
            return Error(absl::StrCat("label value escape \\",
                                      std::string(1, next),
                                      " (only \\\\, \\\" and \\n)"));
          }
        }
        if (!sample.labels.emplace(label, value).second) {
          return Error("label " + label + " twice");
        }
        if (i < line.size() && line[i] == ',') {
          ++i;
        } else if (i >= line.size() || line[i] != '}') {
          return Error("labels not separated by ',' or closed by '}'");
        }
      }
    }
    if (i >= line.size() || !Blank(line[i])) {
      return Error("no blank before the value");
    }
    std::vector<std::string> rest = absl::StrSplit(
        line.substr(i), absl::ByAnyChar(" \t"), absl::SkipEmpty());
    if (rest.empty() || rest.size() > 2) {
      return Error("a sample is NAME[{LABELS}] VALUE [TIMESTAMP]");
    }
    if (!ParseValue(rest[0], &sample.value)) {
      return Error("'" + rest[0] + "' is not a value");
    }
    if (rest.size() == 2 && !std::regex_match(rest[1], kTimestamp)) {
      return Error("'" + rest[1] + "' is not a timestamp (integer ms)");
    }
    const std::string family = FamilyOf(sample.name);
    if (closed_.count(family)) {
      return Error("a sample of " + family +
                   " after its group of lines ended (a metric's lines must "
                   "be one group)");
    }
    Enter(family);
    seen_samples_.insert(family);
    auto type = out_.types.find(family);
    const std::string kind =
        type == out_.types.end() ? "untyped" : type->second;
    if (kind == "counter" && !(sample.value >= 0.0)) {
      return Error("a counter's value must be >= 0");
    }
    if (kind == "histogram" && sample.name == family) {
      return Error("a histogram has only _bucket, _sum and _count samples");
    }
    if (kind == "histogram" && sample.name == family + "_bucket") {
      if (!sample.labels.count("le")) return Error("a bucket without le");
      double le = 0.0;
      if (!ParseValue(sample.labels["le"], &le) || std::isnan(le)) {
        return Error("le='" + sample.labels["le"] + "' is not a bound");
      }
    }
    if (!keys_.insert(SeriesKey(sample)).second) {
      return Error("the series " + SeriesKey(sample) + " twice");
    }
    out_.samples.push_back(std::move(sample));
    return absl::OkStatus();
  }

  absl::Status CheckHistograms() const {
    for (const auto& [family, type] : out_.types) {
      if (type != "histogram") continue;
      struct Series {
        std::vector<std::pair<double, double>> buckets;  // le, count
        bool has_sum = false;
        bool has_count = false;
        double count = 0.0;
      };
      std::map<std::string, Series> series;
      for (const Sample& s : out_.samples) {
        if (s.name != family + "_bucket" && s.name != family + "_sum" &&
            s.name != family + "_count") {
          continue;
        }
        std::map<std::string, std::string> labels = s.labels;
        double le = 0.0;
        if (s.name == family + "_bucket") {
          ParseValue(labels["le"], &le);
          labels.erase("le");
        }
        Sample key_sample;
        key_sample.labels = labels;
        Series& entry = series[SeriesKey(key_sample)];
        if (s.name == family + "_bucket") {
          entry.buckets.emplace_back(le, s.value);
        } else if (s.name == family + "_sum") {
          entry.has_sum = true;
        } else {
          entry.has_count = true;
          entry.count = s.value;
        }
      }
      for (const auto& [key, entry] : series) {
        const std::string where = family + " " + key;
        if (entry.buckets.empty()) return Error(where + ": no buckets");
        for (size_t b = 1; b < entry.buckets.size(); ++b) {
          if (!(entry.buckets[b].first > entry.buckets[b - 1].first)) {
            return Error(where + ": le not ascending");
          }
          if (entry.buckets[b].second < entry.buckets[b - 1].second) {
            return Error(where + ": bucket counts not cumulative");
          }
        }
        if (!std::isinf(entry.buckets.back().first)) {
          return Error(where + ": no le=\"+Inf\" bucket");
        }
        if (!entry.has_count || !entry.has_sum) {
          return Error(where + ": _sum or _count missing");
        }
        if (entry.count != entry.buckets.back().second) {
          return Error(where + ": _count is not the +Inf bucket's count");
        }
      }
    }
    return absl::OkStatus();
  }

  Exposition out_;
  size_t line_ = 0;
  std::string current_;
  std::set<std::string> closed_;
  std::set<std::string> seen_samples_;
  std::set<std::string> keys_;
};

}  // namespace

absl::StatusOr<double> Exposition::Value(
    const std::string& name,
    const std::map<std::string, std::string>& labels) const {
  for (const Sample& s : samples) {
    if (s.name == name && s.labels == labels) return s.value;
  }
  std::vector<std::string> parts;
  for (const auto& [label, value] : labels) {
    parts.push_back(absl::StrCat(label, "=\"", value, "\""));
  }
  return absl::NotFoundError(
      absl::StrCat("no sample ", name, "{", absl::StrJoin(parts, ","), "}"));
}

absl::StatusOr<Exposition> ParsePrometheusText(const std::string& text) {
  return Parser().Parse(text);
}

}  // namespace testing
}  // namespace tcpcal
