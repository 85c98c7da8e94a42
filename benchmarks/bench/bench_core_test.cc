// Unit tests of tcpcal-bench's own pieces: the JSON writer, the SVG plot
// helpers, the flag parser, the bench's closed-form estimator (against the
// engine's least squares, which it must reproduce), the repetition-averaged
// pairwise estimator, the judging of an estimate against truth, and the
// server-free pieces of `load` (percentiles, /proc parsing, the seeded fleet
// requests).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "benchmarks/bench/accuracy.h"
#include "benchmarks/bench/estimators.h"
#include "benchmarks/bench/load.h"
#include "benchmarks/bench/report.h"
#include "benchmarks/bench/speed.h"
#include "benchmarks/bench/svg_plot.h"
#include "benchmarks/bench/sweep.h"
#include "benchmarks/bench/table.h"
#include "engine/convert.h"
#include "tests/support/synthetic.h"

namespace tcpcal::bench {
namespace {

TEST(Report, NonFiniteNumbersBecomeNull) {
  Json j = Json::object();
  j["nan"] = std::numeric_limits<double>::quiet_NaN();
  j["inf"] = -std::numeric_limits<double>::infinity();
  j["x"] = 0.1;
  j["list"] = Numbers({1, kNan, 2.5});
  EXPECT_EQ(DumpJson(j),
            "{\n \"nan\": null,\n \"inf\": null,\n \"x\": 0.1,\n"
            " \"list\": [\n  1.0,\n  null,\n  2.5\n ]\n}\n");
}

TEST(Report, NumbersRoundTrip) {
  for (double v : {0.1, 1.0 / 3.0, -156.865, 1e-300, 6.02214076e23,
                   std::numeric_limits<double>::max(),
                   std::numeric_limits<double>::denorm_min()}) {
    Json j = Json::array();
    j.push_back(v);
    const Json back = Json::parse(DumpJson(j));
    EXPECT_EQ(back[0].get<double>(), v) << DumpJson(j);
  }
}

TEST(Report, KeysKeepTheirOrder) {
  Json j;
  j["b"] = 1;
  j["a"]["list"] = Numbers({1, 2.5});
  j["a"]["empty"] = Json::array();
  j["b"] = true;  // replaces, keeps the position
  j["objects"].push_back(Json::object());
  j["objects"].push_back("s");
  EXPECT_EQ(j.dump(),
            "{\"b\":true,\"a\":{\"list\":[1.0,2.5],\"empty\":[]},"
            "\"objects\":[{},\"s\"]}");
}

// A reader's message may quote bytes of a binary file: the report stays
// valid UTF-8 JSON (U+FFFD for them) instead of failing or writing them.
TEST(Report, BytesThatAreNotUtf8AreReplaced) {
  Json j;
  j["error"] = std::string("bad \xff\xfe byte, ü and \"quotes\"\n");
  const std::string text = DumpJson(j);
  EXPECT_NE(text.find("bad \xef\xbf\xbd"), std::string::npos) << text;
  EXPECT_NE(text.find("ü and \\\"quotes\\\"\\n"), std::string::npos) << text;
  EXPECT_NO_THROW(Json::parse(text));
}

TEST(Table, OneFixedPointFormatPerColumn) {
  EXPECT_EQ(FormatNumber(3937, Fixed(1)), "3,937.0");
  EXPECT_EQ(FormatNumber(10620, Fixed(1)), "10,620.0");
  EXPECT_EQ(FormatNumber(0.000351, Fixed(4)), "0.0004");
  EXPECT_EQ(FormatNumber(-1234567.891, Fixed(2)), "-1,234,567.89");
  EXPECT_EQ(FormatNumber(-0.0001, Fixed(2)), "0.00");
  EXPECT_EQ(FormatNumber(999.5, Fixed(0)), "1,000");
  EXPECT_EQ(FormatNumber(12345, NumberFormat{0, false}), "12345");
  EXPECT_EQ(FormatNumber(kNan, Fixed(2)), "–");
  EXPECT_EQ(FormatNumber(std::numeric_limits<double>::infinity()), "–");

  Table t({{"name"}, {"time µs", Fixed(1)}, {"runs"}, {"ratio", Fixed(2)}});
  t.AddRow({"a|b", 3937.0, 12000, Table::Cell(1.0, " (3)")});
  t.AddRow({"c", 10620.26, 7, kNan});
  t.AddRow({"d"});
  EXPECT_EQ(t.Markdown(),
            "| name | time µs | runs | ratio |\n|---|---|---|---|\n"
            "| a\\|b | 3,937.0 | 12,000 | 1.00 (3) |\n"
            "| c | 10,620.3 | 7 | – |\n"
            "| d |  |  |  |\n");
}

TEST(Table, DecimalsForGivenValues) {
  EXPECT_EQ(DecimalsFor({0.01, 0.1, 1}), 2);
  EXPECT_EQ(DecimalsFor({4, 12, 200}), 0);
  EXPECT_EQ(DecimalsFor({0, 0.05, 0.15}), 2);
  EXPECT_EQ(DecimalsFor({1.0 / 3.0}, 4), 4);
  EXPECT_EQ(DecimalsFor({kNan, 2.5}), 1);
}

TEST(Svg, LogTicksAreDecadesOrOneTwoFive) {
  EXPECT_EQ(AxisTicks(0.8, 30, true), (std::vector<double>{1, 2, 5, 10, 20}));
  const std::vector<double> wide = AxisTicks(3, 30000, true);
  EXPECT_EQ(wide, (std::vector<double>{10, 100, 1000, 10000}));
}

TEST(Svg, LinearTicksAreNiceSteps) {
  const std::vector<double> t = AxisTicks(0, 0.4, false);
  ASSERT_GE(t.size(), 4u);
  EXPECT_DOUBLE_EQ(t[0], 0.0);
  EXPECT_NEAR(t[1] - t[0], 0.1, 1e-12);
}

TEST(Svg, DocumentIsEscapedAndSkipsUndrawablePoints) {
  Plot plot;
  plot.title = "a < b & \"c\"";
  plot.log_y = true;
  plot.series.push_back({"s<1>", {1, 2, 3, 4}, {1, -1, std::nan(""), 4}});
  const std::string svg = RenderSvg(plot);
  EXPECT_NE(svg.find("a &lt; b &amp; &quot;c&quot;"), std::string::npos);
  EXPECT_NE(svg.find("s&lt;1&gt;"), std::string::npos);
  EXPECT_EQ(svg.find("nan"), std::string::npos);
  EXPECT_EQ(svg.find("inf"), std::string::npos);
  // Two drawable points, far apart: the line breaks into two segments.
  size_t polylines = 0;
  for (size_t p = svg.find("<polyline"); p != std::string::npos;
       p = svg.find("<polyline", p + 1)) {
    ++polylines;
  }
  EXPECT_EQ(polylines, 2u);
  EXPECT_EQ(XmlEscape("x'y"), "x&apos;y");
}

size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t p = text.find(what); p != std::string::npos;
       p = text.find(what, p + 1)) {
    ++n;
  }
  return n;
}

// Points that are not a series (one per dataset) are markers alone: no
// line joins them; a series keeps its line. Each series its own marker.
TEST(Svg, MarkersOnlySeriesHaveNoLine) {
  Plot plot;
  plot.dodge_px = 20;
  PlotSeries a{"a", {1, 2, 3}, {1, 2, 3}}, b{"b", {1, 2, 3}, {3, 2, 1}};
  a.lines = b.lines = false;
  plot.series = {a, b};
  const std::string points = RenderSvg(plot);
  EXPECT_EQ(Count(points, "<polyline"), 0u);
  EXPECT_EQ(Count(points, "<circle"), 3u + 1u);  // series a, and its legend
  EXPECT_EQ(Count(points, "<rect x="), 3u + 1u + 2u);  // b, legend, frames
  plot.series[1].lines = true;
  EXPECT_EQ(Count(RenderSvg(plot), "<polyline"), 1u);
}

TEST(Svg, TickLabels) {
  EXPECT_EQ(TickLabel(20000), "20,000");
  EXPECT_EQ(TickLabel(1000000), "1,000,000");
  EXPECT_EQ(TickLabel(0.5), "0.5");
  EXPECT_EQ(TickLabel(0.0001), "1e-04");
  EXPECT_EQ(TickLabel(0), "0");
}

// The bench's closed form is an independent implementation of the
// engine's least squares: they must agree to rounding, estimate and
// covariance, for multi-approach with repetitions and for base tool.
TEST(ClosedForm, MatchesTheEngineLeastSquares) {
  std::mt19937_64 rng(11);
  for (int reference_poses : {0, 3}) {
    testing::SyntheticSpec spec;
    spec.poses_per_group = 6;
    spec.groups = 3;
    spec.sigma_mm = 0.2;
    spec.reference_poses_per_group = reference_poses;
    const testing::SyntheticProblem sp = testing::MakeSynthetic(spec, rng);
    SolveOptions ls;
    ls.loss = LossType::kNone;
    const SolveResult engine = Solve(sp.problem, ls);
    ASSERT_EQ(engine.status, SolveStatus::kOk) << engine.message;
    const Estimate mine = ClosedFormLeastSquares(sp.problem);
    ASSERT_EQ(mine.status, SolveStatus::kOk) << mine.message;
    EXPECT_LT((mine.tcp - engine.tcp_in_flange).norm(), 1e-9);
    ASSERT_TRUE(mine.has_covariance);
    EXPECT_LT((mine.covariance - engine.tcp_covariance_mm2).norm(),
              1e-9 * engine.tcp_covariance_mm2.norm());
  }
}

TEST(ClosedForm, ReportsTheUnobservableCase) {
  std::mt19937_64 rng(5);
  testing::SyntheticSpec spec;
  spec.geometry = testing::Geometry::kSpinOnly;
  spec.poses_per_group = 6;
  const testing::SyntheticProblem sp = testing::MakeSynthetic(spec, rng);
  EXPECT_EQ(ClosedFormLeastSquares(sp.problem).status,
            SolveStatus::kUnderdetermined);
}

// Averaging repetitions: each group solved alone with the pairwise form,
// the TCPs averaged, the covariance sum C_g / k^2.
TEST(PairwiseAveraged, AveragesTheRepetitionsSolvedAlone) {
  std::mt19937_64 rng(3);
  testing::SyntheticSpec spec;
  spec.poses_per_group = 5;
  spec.groups = 3;
  spec.sigma_mm = 0.1;
  const testing::SyntheticProblem sp = testing::MakeSynthetic(spec, rng);
  SolveOptions pairwise;
  pairwise.loss = LossType::kNone;
  pairwise.formulation = Formulation::kPairwise;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int g = 0; g < 3; ++g) {
    Problem sub = sp.problem;
    sub.poses.clear();
    for (const FlangePose& p : sp.problem.poses) {
      if (p.group == g) sub.poses.push_back(p);
    }
    const SolveResult r = Solve(sub, pairwise);
    ASSERT_EQ(r.status, SolveStatus::kOk);
    sum += r.tcp_in_flange;
    cov += r.tcp_covariance_mm2;
  }
  const Estimate e =
      RunEstimator(EstimatorId::kPairwiseAveraged, sp.problem, SolveOptions());
  ASSERT_EQ(e.status, SolveStatus::kOk) << e.message;
  EXPECT_LT((e.tcp - sum / 3).norm(), 1e-12);
  EXPECT_LT((e.covariance - cov / 9).norm(), 1e-12);
}

TEST(PairwiseAveraged, DoesNotApplyToBaseTool) {
  std::mt19937_64 rng(2);
  testing::SyntheticSpec spec;
  spec.reference_poses_per_group = 3;
  const testing::SyntheticProblem sp = testing::MakeSynthetic(spec, rng);
  const Estimate e =
      RunEstimator(EstimatorId::kPairwiseAveraged, sp.problem, SolveOptions());
  EXPECT_FALSE(e.applicable);
}

TEST(Judge, ErrorChiSquareCoverageAndOutliers) {
  Truth truth;
  truth.tcp = Eigen::Vector3d(1, 2, 3);
  truth.crlb = Eigen::Matrix3d::Identity() * 0.01;  // 0.1 mm per axis
  truth.has_crlb = true;
  truth.outliers = {2, 5, 9};
  Estimate e;
  e.status = SolveStatus::kOk;
  e.tcp = truth.tcp + Eigen::Vector3d(0.3, 0, 0.4);
  e.covariance = Eigen::Matrix3d::Identity() * 0.01;
  e.has_covariance = true;
  e.outliers = {1, 2, 9};
  const Judgement j = Judge(e, truth);
  EXPECT_TRUE(j.as_expected);
  EXPECT_NEAR(j.error_mm, 0.5, 1e-12);
  EXPECT_NEAR(j.error_over_crlb, 0.5 / std::sqrt(0.03), 1e-12);
  EXPECT_NEAR(j.chi2_crlb, 25.0, 1e-9);
  EXPECT_FALSE(j.covered);  // 25 > 11.34
  EXPECT_EQ(j.outliers_found, 2);
  EXPECT_EQ(j.outliers_missed, 1);
  EXPECT_EQ(j.outliers_extra, 1);
  truth.expect_status = "UNDERDETERMINED";
  const Judgement u = Judge(e, truth);
  EXPECT_FALSE(u.as_expected);
  EXPECT_TRUE(std::isnan(u.error_mm));
}

TEST(Load, PercentileIsNearestRank) {
  EXPECT_TRUE(std::isnan(Percentile({}, 0.5)));
  const std::vector<double> one = {7};
  EXPECT_EQ(Percentile(one, 0.0), 7);
  EXPECT_EQ(Percentile(one, 1.0), 7);
  std::vector<double> v;
  for (int i = 1; i <= 100; ++i) v.push_back(i);
  EXPECT_EQ(Percentile(v, 0.5), 50);
  EXPECT_EQ(Percentile(v, 0.9), 90);
  EXPECT_EQ(Percentile(v, 0.99), 99);
  EXPECT_EQ(Percentile(v, 1.0), 100);
  EXPECT_EQ(Percentile(v, 0.0), 1);
  const std::vector<double> four = {1, 2, 3, 4};
  EXPECT_EQ(Percentile(four, 0.5), 2);
  EXPECT_EQ(Percentile(four, 0.51), 3);
}

TEST(Load, StatusFieldKb) {
  const std::string status =
      "Name:\ttcpcal-server\nVmPeak:\t  900000 kB\nVmHWM:\t   26256 kB\n"
      "VmRSS:\t   20000 kB\nThreads:\t12\n";
  EXPECT_EQ(StatusFieldKb(status, "VmHWM"), 26256);
  EXPECT_EQ(StatusFieldKb(status, "VmRSS"), 20000);
  EXPECT_FALSE(StatusFieldKb(status, "VmSwap").has_value());
  EXPECT_FALSE(StatusFieldKb(status, "Threads").has_value());  // no kB
  EXPECT_FALSE(StatusFieldKb("VmHWM:\tlots kB\n", "VmHWM").has_value());
  // This process has a /proc entry; a pid that cannot exist has none.
  EXPECT_GT(ProcStatusKb(static_cast<int>(getpid()), "VmHWM").value_or(0), 0);
  EXPECT_FALSE(ProcStatusKb(0x3fffffff, "VmHWM").has_value());
}

TEST(Load, FleetRequestsAreSeededPerIndexAndSolvable) {
  const v1::CalibrateRequest a = FleetRequest(3, 12, 5);
  EXPECT_EQ(a.SerializeAsString(), FleetRequest(3, 12, 5).SerializeAsString());
  EXPECT_NE(a.SerializeAsString(), FleetRequest(3, 13, 5).SerializeAsString());
  EXPECT_NE(a.SerializeAsString(), FleetRequest(4, 12, 5).SerializeAsString());
  EXPECT_EQ(a.problem().robot(), "robot00002");
  EXPECT_EQ(a.problem().tool(), "tool3");
  EXPECT_EQ(a.problem().poses_size(), 8);
  EXPECT_FALSE(a.save().save());
  for (int i = 0; i < 20; ++i) {
    const v1::Result r = SolveProblem(FleetRequest(1, i, 5).problem());
    EXPECT_EQ(r.status(), v1::STATUS_OK) << i << ": " << r.message();
  }
}

TEST(Load, MovedFleetRequestsKeepTheTcp) {
  const v1::CalibrateRequest tmpl = FleetRequest(1, 3, 5);
  const v1::Result base = SolveProblem(tmpl.problem());
  ASSERT_EQ(base.status(), v1::STATUS_OK) << base.message();
  const v1::CalibrateRequest a = MovedFleetRequest(tmpl, 9, 123, 5);
  EXPECT_EQ(a.SerializeAsString(),
            MovedFleetRequest(tmpl, 9, 123, 5).SerializeAsString());
  EXPECT_NE(a.SerializeAsString(),
            MovedFleetRequest(tmpl, 9, 124, 5).SerializeAsString());
  EXPECT_EQ(a.problem().robot(), "robot00024");
  EXPECT_EQ(a.problem().tool(), "tool4");
  ASSERT_EQ(a.problem().poses_size(), 8);
  double moved_mm = 0;
  for (int k = 0; k < 8; ++k) {
    const v1::Vector3& p = a.problem().poses(k).position();
    const v1::Vector3& q = tmpl.problem().poses(k).position();
    moved_mm =
        std::max(moved_mm, std::abs(p.x() - q.x()) + std::abs(p.y() - q.y()) +
                               std::abs(p.z() - q.z()));
  }
  EXPECT_GT(moved_mm, 1.0);
  for (int64_t index : {0, 1, 77, 49999}) {
    const v1::Result r =
        SolveProblem(MovedFleetRequest(tmpl, 9, index, 5).problem());
    ASSERT_EQ(r.status(), v1::STATUS_OK) << index << ": " << r.message();
    EXPECT_NEAR(r.tcp().x(), base.tcp().x(), 1e-6) << index;
    EXPECT_NEAR(r.tcp().y(), base.tcp().y(), 1e-6) << index;
    EXPECT_NEAR(r.tcp().z(), base.tcp().z(), 1e-6) << index;
  }
}

// A file of many problems that solved (a fleet), and one of many problems
// none of which could be solved.
AccuracyRun TwoFleets() {
  AccuracyRun run;
  std::mt19937_64 rng(17);
  FileRun solved;
  solved.name = solved.path = "fleet.csv";
  solved.has_truth = true;
  for (int i = 0; i < 4; ++i) {
    testing::SyntheticSpec spec;
    spec.poses_per_group = 6;
    spec.sigma_mm = 0.1;
    const testing::SyntheticProblem sp = testing::MakeSynthetic(spec, rng);
    ProblemRun p;
    p.robot = "r" + std::to_string(i);
    p.tool = "t";
    p.poses = 6;
    p.has_truth = true;
    p.truth.tcp = sp.tcp_in_flange;
    p.truth.crlb = sp.crlb_tcp_cov;
    p.truth.has_crlb = true;
    for (const Estimator& e : AllEstimators()) {
      p.estimates.push_back(RunEstimator(e.id, sp.problem, SolveOptions()));
      p.judgements.push_back(Judge(p.estimates.back(), p.truth));
    }
    solved.problems.push_back(p);
  }
  run.files.push_back(solved);
  FileRun unsolved;
  unsolved.name = unsolved.path = "frame/frame_fleet.csv";
  unsolved.has_truth = true;
  for (int i = 0; i < 120; ++i) {
    ProblemRun p;
    p.robot = "cell" + std::to_string(i);
    p.tool = "weld";
    p.poses = 8;
    p.has_truth = true;
    p.error = "frame_fleet.csv:" + std::to_string(8 * i + 8) +
              ": column role: 'axis+z' — expected tool or reference";
    unsolved.problems.push_back(p);
  }
  run.files.push_back(unsolved);
  return run;
}

std::vector<std::string> LinesStartingWith(const std::string& text,
                                           const std::string& prefix) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.compare(0, prefix.size(), prefix) == 0) lines.push_back(line);
  }
  return lines;
}

// accuracy.md: a file of many problems is one row wherever it appears,
// with every problem's figures (or error) in accuracy.json.
TEST(AccuracyReport, AFileOfManyProblemsIsOneRow) {
  AccuracyOptions options;
  options.inputs = {"datasets"};
  const AccuracyRun run = TwoFleets();
  const Report report = AccuracyReport(options, run);
  const std::string& md = report.markdown;
  const std::vector<std::string> unsolved =
      LinesStartingWith(md, "| `frame/frame_fleet.csv` |");
  ASSERT_EQ(unsolved.size(), 1u) << md;
  EXPECT_NE(unsolved[0].find("| 120 | cell0/weld: frame_fleet.csv:8:"),
            std::string::npos)
      << unsolved[0];
  // The solved fleet: one overview row, one section of one row per
  // estimator.
  EXPECT_EQ(LinesStartingWith(md, "| `fleet.csv` |").size(), 1u) << md;
  EXPECT_EQ(LinesStartingWith(md, "### `fleet.csv`: 4 problems").size(), 1u);
  EXPECT_EQ(LinesStartingWith(md, "| cauchy | 4/4 OK | 4/4 |").size(), 1u)
      << md;
  const Json& d = report.json["datasets"];
  EXPECT_EQ(d["frame/frame_fleet.csv"]["problem_errors"].size(), 120u);
  EXPECT_EQ(d["fleet.csv"]["estimators"]["cauchy"]["per_problem"].size(), 4u);
  EXPECT_EQ(report.json["summary"]["files_without_solvable_problem"], 1);
  EXPECT_EQ(Summarise(run).unsolved_files, 1);
}

// The datasets are not a series: the accuracy plots draw points only.
TEST(AccuracyReport, PlotsArePointsPerDataset) {
  const Report report = AccuracyReport(AccuracyOptions(), TwoFleets());
  ASSERT_EQ(report.plots.size(), 2u);
  for (const auto& [name, plot] : report.plots) {
    ASSERT_EQ(plot.series.size(), AllEstimators().size()) << name;
    for (const PlotSeries& s : plot.series) {
      EXPECT_FALSE(s.lines) << name << " " << s.name;
      EXPECT_EQ(s.x.size(), 1u) << name << " " << s.name;  // fleet.csv
    }
    EXPECT_EQ(Count(RenderSvg(plot), "<polyline"), 0u) << name;
  }
}
std::vector<std::string> Keys(const Json& j) {
  std::vector<std::string> keys;
  for (const auto& [key, value] : j.items()) keys.push_back(key);
  return keys;
}

using KeyList = std::vector<std::string>;

// Tools outside read the reports: their keys stay in the order and under the
// names of the earlier writer.
TEST(LoadReport, KeysAndTargetsOfARun) {
  LoadOptions options;
  options.requests = 100;
  LoadRun run;
  run.address = "127.0.0.1:1";
  run.spawned = true;
  run.command = "tcpcal-server";
  run.pid = 42;
  run.exit_status = 0;
  run.exit_how = "exit status 0";
  run.unary.emplace();
  for (int clients : {1, 8}) {
    UnaryCase u;
    u.clients = clients;
    u.calibrate.answered = u.echo.answered = 100;
    u.calibrate.seconds = clients == 1 ? 1.0 : 0.5;
    u.echo.seconds = 0.5;
    u.calibrate.latency_us = {100, 200, 300};
    u.echo.latency_us = {50, 100, 150};
    u.calibrate.results["STATUS_OK"] = 100;
    run.unary->push_back(u);
  }
  const Report report = LoadReport(options, run);
  const Json j = Json::parse(DumpJson(report.json));  // as tools read it
  EXPECT_EQ(Keys(j), (KeyList{"subcommand", "seed", "hardware_threads",
                              "load_average_start", "budget", "stream_options",
                              "pool", "poses_per_problem", "unary",
                              "load_average_end", "targets", "server"}));
  EXPECT_EQ(Keys(j["server"]),
            (KeyList{"address", "spawned", "command", "pid", "peak_memory_kb",
                     "peak_memory", "exit_status", "exit"}));
  const Json& c = j["unary"]["cases"][0];
  EXPECT_EQ(Keys(c), (KeyList{"clients", "calibrate", "echo",
                              "latency_ratio_p50", "latency_ratio_p90",
                              "latency_ratio_p99", "throughput_ratio"}));
  EXPECT_EQ(Keys(c["calibrate"]),
            (KeyList{"answered", "seconds", "throughput_per_s", "errors",
                     "error_count", "result_statuses", "latency_us"}));
  EXPECT_EQ(c["latency_ratio_p50"], 2.0);
  // 8 clients: 200 calls/s over 1 client's 100.
  const Json& targets = j["targets"];
  ASSERT_EQ(targets.size(), 5u);
  EXPECT_EQ(targets[0]["name"], "unary_p50_ratio");
  EXPECT_EQ(targets[0]["verdict"], "holds");
  EXPECT_TRUE(targets[1]["measured"].is_null());  // no fleet
  EXPECT_EQ(targets[1]["verdict"], "not measured");
  EXPECT_EQ(targets[3]["name"], "unary_8_over_1");
  EXPECT_EQ(targets[3]["measured"], 2.0);
  EXPECT_NE(report.markdown.find("| 8 clients' Calibrate calls/s ≥ 0.8 × 1 "
                                 "client's (ratio) | 2.00 | holds |"),
            std::string::npos)
      << report.markdown;
  EXPECT_NE(report.markdown.find("| 1 | Calibrate | 100 | 200.0 | 300.0 | "
                                 "300.0 | 300.0 | 0 | STATUS_OK 100 | 2.00 | "
                                 "2.00 |"),
            std::string::npos)
      << report.markdown;
  // The unary cases alone fill all three plots.
  EXPECT_EQ(report.plots.size(), 3u);
}

TEST(SpeedReport, KeysAndOneFormatPerColumn) {
  SpeedOptions options;
  options.pose_counts = {4, 20000};
  SpeedRun run;
  run.timings.assign(3, {});
  for (int k = 0; k < 3; ++k) {
    for (double s : {2e-6, 4e-2}) {
      Timing t;
      t.median_s = s * (k + 1);
      t.min_s = s;
      t.reps = 5;
      t.status = "OK";
      run.timings[k].push_back(t);
    }
  }
  const Report report = SpeedReport(options, run);
  EXPECT_EQ(Keys(report.json),
            (KeyList{"subcommand", "seed", "sigma_mm", "min_time_s",
                     "hardware_threads", "load_average_start",
                     "load_average_end", "cases"}));
  EXPECT_EQ(report.json["cases"][1]["poses"], 20000);
  EXPECT_TRUE(report.json["cases"][1]["poses"].is_number_integer());
  EXPECT_NE(report.markdown.find("| 4 | 2.00 | 2.00 | 4.00 | 6.00 | 2.00 | 5 "
                                 "| 3.00 | 1.500 |"),
            std::string::npos)
      << report.markdown;
  EXPECT_NE(report.markdown.find("| 20,000 | 40,000.00 | 40,000.00 | "
                                 "80,000.00 | 120,000.00 | 40,000.00 | 5 | "
                                 "3.00 | 6.000 |"),
            std::string::npos)
      << report.markdown;
}

TEST(SweepReport, TheXColumnAsGiven) {
  SweepOptions options;
  options.noise = {0.01, 0.1, 1};
  std::vector<SweepDef> all = SweepDefinitions(options);
  SweepRun run;
  run.sweeps.push_back(
      {all[0], std::vector<std::vector<PointStats>>(
                   3, std::vector<PointStats>(AllEstimators().size()))});
  const Report report = SweepReport(options, run);
  EXPECT_EQ(Keys(report.json),
            (KeyList{"subcommand", "seed", "geometries", "trials_per_geometry",
                     "base", "estimators", "sweeps"}));
  for (const char* x : {"| 0.01 |", "| 0.10 |", "| 1.00 |"}) {
    EXPECT_NE(report.markdown.find(x), std::string::npos) << x;
  }
  ASSERT_EQ(report.plots.size(), 2u);
  EXPECT_TRUE(report.plots[0].second.series[0].lines);  // along the sweep
  std::string error;
  std::vector<SweepDef> sweeps;
  options.sweeps = {"noise", "nosie"};
  EXPECT_FALSE(SelectSweeps(options, &sweeps, &error));
  EXPECT_EQ(error,
            "unknown sweep 'nosie' (noise, poses, tilt, outliers, "
            "outlier_size, repetitions)");
}

}  // namespace
}  // namespace tcpcal::bench
