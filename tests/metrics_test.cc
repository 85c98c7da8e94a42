// The metrics registry's text (checked by the strict parser of
// prometheus_text.h, which is itself checked on malformed texts here), and
// the store's metrics on a real SQLite store.
#include "server/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "server/observed_store.h"
#include "store/open_store.h"
#include "tests/prometheus_text.h"
#include "tests/support/temp_dir.h"

namespace tcpcal {
namespace {

using metrics::Registry;
using testing::ParsePrometheusText;

TEST(PrometheusText, AcceptsTheFormatsOwnExample) {
  // The example of the format's documentation (exposition_formats.md),
  // less its summary's quantiles' order, which it does not define.
  const std::string text =
      R"(# HELP http_requests_total The total number of HTTP requests.
# TYPE http_requests_total counter
http_requests_total{method="post",code="200"} 1027 1395066363000
http_requests_total{method="post",code="400"}    3 1395066363000

# Escaping in label values:
msdos_file_access_time_seconds{path="C:\\DIR\\FILE.TXT",error="Cannot find file:\n\"FILE.TXT\""} 1.458255915e9

# Minimalistic line:
metric_without_timestamp_and_labels 12.47

# A weird metric from before the epoch:
something_weird{problem="division by zero"} +Inf -3982045

# A histogram, which has a pretty complex representation in the text format:
# HELP http_request_duration_seconds A histogram of the request duration.
# TYPE http_request_duration_seconds histogram
http_request_duration_seconds_bucket{le="0.05"} 24054
http_request_duration_seconds_bucket{le="0.1"} 33444
http_request_duration_seconds_bucket{le="0.2"} 100392
http_request_duration_seconds_bucket{le="0.5"} 129389
http_request_duration_seconds_bucket{le="1"} 133988
http_request_duration_seconds_bucket{le="+Inf"} 144320
http_request_duration_seconds_sum 53423
http_request_duration_seconds_count 144320
)";
  absl::StatusOr<testing::Exposition> parsed = ParsePrometheusText(text);
  ASSERT_TRUE(parsed.ok()) << parsed.status();
  EXPECT_EQ(*parsed->Value("msdos_file_access_time_seconds",
                           {{"path", "C:\\DIR\\FILE.TXT"},
                            {"error", "Cannot find file:\n\"FILE.TXT\""}}),
            1.458255915e9);
  EXPECT_TRUE(std::isinf(
      *parsed->Value("something_weird", {{"problem", "division by zero"}})));
  EXPECT_EQ(parsed->types.at("http_request_duration_seconds"), "histogram");
}

TEST(PrometheusText, RefusesWhatTheFormatDoesNotAllow) {
  const std::string type = "# TYPE a counter\n";
  const std::string histogram = "# TYPE h histogram\n";
  const std::vector<std::string> bad = {
      "a 1",                                       // no final newline
      "a 1\n# TYPE a counter\n",                   // TYPE after a sample
      type + "# TYPE a counter\na 1\n",            // TYPE twice
      "# TYPE a countr\na 1\n",                    // not a type
      type + "a{x=\"1\"} 1\nb 2\na{x=\"2\"} 3\n",  // not one group
      type + "a 1\na 2\n",                         // a series twice
      type + "a{x=\"1\",x=\"2\"} 1\n",             // a label twice
      type + "a{x=\"\\t\"} 1\n",                   // an undefined escape
      type + "a{x=1} 1\n",                         // an unquoted value
      type + "a{x=\"1\"\n",                        // unterminated
      type + "a -1\n",                             // a negative counter
      type + "a one\n",                            // not a number
      "# HELP a a \\t help\na 1\n",                // an undefined escape
      "1a 1\n",                                    // not a metric name
      type + "a{1x=\"1\"} 1\n",                    // not a label name
      histogram + "h_bucket{le=\"1\"} 1\nh_sum 1\nh_count 1\n",  // no +Inf
      histogram +
          "h_bucket{le=\"1\"} 2\nh_bucket{le=\"+Inf\"} 1\n"
          "h_sum 1\nh_count 1\n",  // not cumulative
      histogram +
          "h_bucket{le=\"2\"} 1\nh_bucket{le=\"1\"} 1\n"
          "h_bucket{le=\"+Inf\"} 1\nh_sum 1\nh_count 1\n",          // le order
      histogram + "h_bucket{le=\"+Inf\"} 2\nh_sum 1\nh_count 1\n",  // count
      histogram + "h_bucket{le=\"+Inf\"} 1\nh_count 1\n",           // no sum
      histogram + "h_bucket 1\nh_sum 1\nh_count 1\n",               // no le
      histogram + "h 1\n",  // a histogram's own name as a sample
  };
  for (const std::string& text : bad) {
    EXPECT_FALSE(ParsePrometheusText(text).ok()) << text;
  }
}

TEST(Registry, RendersCountersGaugesAndHistogramsThatParse) {
  Registry registry;
  metrics::Counter* ok = registry.AddCounter(
      "calls_total", "Calls.\nSecond line with a \\ backslash.",
      {{"method", "Get"}, {"code", "OK"}});
  metrics::Counter* odd = registry.AddCounter(
      "calls_total", "Calls.\nSecond line with a \\ backslash.",
      {{"method", "a \"quoted\"\nname\\"}, {"code", "OK"}});
  metrics::Counter* hidden = registry.AddCounter(
      "calls_total", "Calls.\nSecond line with a \\ backslash.",
      {{"method", "Get"}, {"code", "NotFound"}}, /*hide_when_zero=*/true);
  metrics::Gauge* up = registry.AddGauge("up", "Up.");
  registry.AddGaugeFunction("answer", "Read at each scrape.", {},
                            [] { return 0.25; });
  metrics::Histogram* seconds = registry.AddHistogram(
      "call_seconds", "Latency.", {{"method", "Get"}}, {0.001, 0.01, 0.1});
  ok->Increment();
  ok->Increment(4);
  odd->Increment();
  up->Set(1.0);
  for (double v : {0.0005, 0.001, 0.002, 0.05, 0.5, 3.0}) seconds->Observe(v);

  absl::StatusOr<testing::Exposition> parsed =
      ParsePrometheusText(registry.Render());
  ASSERT_TRUE(parsed.ok()) << parsed.status() << "\n" << registry.Render();
  EXPECT_EQ(parsed->help.at("calls_total"),
            "Calls.\nSecond line with a \\ backslash.");
  EXPECT_EQ(*parsed->Value("calls_total", {{"method", "Get"}, {"code", "OK"}}),
            5);
  EXPECT_EQ(*parsed->Value("calls_total", {{"method", "a \"quoted\"\nname\\"},
                                           {"code", "OK"}}),
            1);
  EXPECT_FALSE(
      parsed->Value("calls_total", {{"method", "Get"}, {"code", "NotFound"}})
          .ok());
  EXPECT_EQ(*parsed->Value("up"), 1);
  EXPECT_EQ(*parsed->Value("answer"), 0.25);
  // le is "less or equal": 0.001 counts in the 0.001 bucket.
  EXPECT_EQ(*parsed->Value("call_seconds_bucket",
                           {{"method", "Get"}, {"le", "0.001"}}),
            2);
  EXPECT_EQ(*parsed->Value("call_seconds_bucket",
                           {{"method", "Get"}, {"le", "0.01"}}),
            3);
  EXPECT_EQ(
      *parsed->Value("call_seconds_bucket", {{"method", "Get"}, {"le", "0.1"}}),
      4);
  EXPECT_EQ(*parsed->Value("call_seconds_bucket",
                           {{"method", "Get"}, {"le", "+Inf"}}),
            6);
  EXPECT_EQ(*parsed->Value("call_seconds_count", {{"method", "Get"}}), 6);
  EXPECT_NEAR(*parsed->Value("call_seconds_sum", {{"method", "Get"}}), 3.5535,
              1e-12);

  hidden->Increment();
  parsed = ParsePrometheusText(registry.Render());
  ASSERT_TRUE(parsed.ok()) << parsed.status();
  EXPECT_EQ(
      *parsed->Value("calls_total", {{"method", "Get"}, {"code", "NotFound"}}),
      1);
}

TEST(Registry, CountsFromManyThreadsWithoutLosingOne) {
  Registry registry;
  metrics::Counter* counter = registry.AddCounter("n_total", "N.");
  metrics::Histogram* histogram =
      registry.AddHistogram("v", "V.", {}, metrics::LatencyBucketsSeconds());
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&] {
      for (int i = 0; i < 10000; ++i) {
        counter->Increment();
        histogram->Observe(0.001);
      }
    });
  }
  for (std::thread& t : threads) t.join();
  absl::StatusOr<testing::Exposition> parsed =
      ParsePrometheusText(registry.Render());
  ASSERT_TRUE(parsed.ok()) << parsed.status();
  EXPECT_EQ(*parsed->Value("n_total"), 40000);
  EXPECT_EQ(*parsed->Value("v_count"), 40000);
  EXPECT_NEAR(*parsed->Value("v_sum"), 40.0, 1e-9);
}

TEST(Registry, FormatsValuesAsTheTextFormatWritesThem) {
  EXPECT_EQ(metrics::FormatValue(3), "3");
  EXPECT_EQ(metrics::FormatValue(-2), "-2");
  EXPECT_EQ(metrics::FormatValue(0.1), "0.1");
  EXPECT_EQ(metrics::FormatValue(5e-5), "5e-05");
  EXPECT_EQ(metrics::FormatValue(1.0 / 3), "0.3333333333333333");
  EXPECT_EQ(metrics::FormatValue(std::numeric_limits<double>::quiet_NaN()),
            "NaN");
  EXPECT_EQ(metrics::FormatValue(std::numeric_limits<double>::infinity()),
            "+Inf");
  EXPECT_EQ(metrics::FormatValue(-std::numeric_limits<double>::infinity()),
            "-Inf");
  EXPECT_EQ(metrics::FormatValue(1e300), "1e+300");
}

TEST(RegistryDeathTest, RefusesNamesAndSeriesThatWouldBreakTheFormat) {
  EXPECT_DEATH(
      {
        Registry registry;
        registry.AddCounter("calls", "no _total");
      },
      "_total");
  EXPECT_DEATH(
      {
        Registry registry;
        registry.AddGauge("bad name", "x");
      },
      "metric name");
  EXPECT_DEATH(
      {
        Registry registry;
        registry.AddGauge("g", "x", {{"a", "1"}});
        registry.AddGauge("g", "x", {{"a", "1"}});
      },
      "twice");
  EXPECT_DEATH(
      {
        Registry registry;
        registry.AddHistogram("h", "x", {{"le", "1"}}, {1.0});
      },
      "le");
  EXPECT_DEATH(
      {
        Registry registry;
        registry.AddHistogram("h", "x", {}, {1.0});
        registry.AddGauge("h_count", "x");
      },
      "collides");
}

TEST(ResidentMemory, IsReadFromProcSelfStatus) {
  const double bytes = metrics::ResidentMemoryBytes();
  EXPECT_GT(bytes, 1 << 20);  // a running test binary has more than 1 MiB
  EXPECT_LT(bytes, 64.0 * (1 << 30));
}

// The store's metrics on a real SQLite file: saves, drift warnings, errors
// (a closed store fails every call) and health.
TEST(ObservedStore, CountsSavesDriftWarningsErrorsAndHealth) {
  testing::ScopedTempDir dir("tcpcal-metrics-test");
  absl::StatusOr<std::unique_ptr<Store>> sqlite =
      OpenStore((dir.path() / "tools.db").string());
  ASSERT_TRUE(sqlite.ok()) << sqlite.status();
  Registry registry;
  ObservedStore store(*std::move(sqlite), &registry);

  v1::ToolRecord record;
  record.set_robot("r1");
  record.set_tool("gun");
  record.set_kind(v1::RECORD_KIND_CALIBRATION);
  record.mutable_tcp()->set_z(100.0);
  ASSERT_TRUE(store.Save(record, DriftLimitValues{1.0, 0.0}).ok());
  record.mutable_tcp()->set_z(100.5);  // within 1 mm
  ASSERT_TRUE(store.Save(record, DriftLimitValues{1.0, 0.0}).ok());
  record.mutable_tcp()->set_z(103.0);  // 2.5 mm: over the limit
  ASSERT_TRUE(store.Save(record, DriftLimitValues{1.0, 0.0}).ok());
  EXPECT_TRUE(absl::IsNotFound(store.Get("r1", "nothing").status()));
  EXPECT_TRUE(absl::IsInvalidArgument(
      store.Save(v1::ToolRecord(), DriftLimitValues{}).status()));
  ASSERT_TRUE(store.Ping().ok());

  absl::StatusOr<testing::Exposition> parsed =
      ParsePrometheusText(registry.Render());
  ASSERT_TRUE(parsed.ok()) << parsed.status();
  EXPECT_EQ(*parsed->Value("tcpcal_tool_saves_total"), 3);
  EXPECT_EQ(*parsed->Value("tcpcal_drift_warnings_total"), 1);
  // The caller's errors (NOT_FOUND, INVALID_ARGUMENT) are not the store's.
  EXPECT_EQ(*parsed->Value("tcpcal_store_errors_total", {{"operation", "get"}}),
            0);
  EXPECT_EQ(
      *parsed->Value("tcpcal_store_errors_total", {{"operation", "save"}}), 0);
  EXPECT_EQ(*parsed->Value("tcpcal_store_up"), 1);

  ASSERT_TRUE(store.Close().ok());
  EXPECT_FALSE(store.Get("r1", "gun").ok());
  EXPECT_FALSE(store.List("").ok());
  EXPECT_FALSE(store.Ping().ok());
  parsed = ParsePrometheusText(registry.Render());
  ASSERT_TRUE(parsed.ok()) << parsed.status();
  EXPECT_EQ(*parsed->Value("tcpcal_store_errors_total", {{"operation", "get"}}),
            1);
  EXPECT_EQ(
      *parsed->Value("tcpcal_store_errors_total", {{"operation", "list"}}), 1);
  EXPECT_EQ(
      *parsed->Value("tcpcal_store_errors_total", {{"operation", "ping"}}), 1);
  EXPECT_EQ(*parsed->Value("tcpcal_store_up"), 0);
}

}  // namespace
}  // namespace tcpcal
