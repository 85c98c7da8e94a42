// The report stage of `tcpcal-bench load` (load.h): load.json, load.md
// (the targets, a table per mode) and three plots along the concurrency.
#include <cmath>
#include <cstring>
#include <string>
#include <thread>

#include "benchmarks/bench/load.h"
#include "benchmarks/bench/report.h"
#include "benchmarks/bench/table.h"

namespace tcpcal::bench {
namespace {

const NumberFormat kPerSecond = Fixed(0);  // calls/s, problems/s
const NumberFormat kRatio = Fixed(2);
const NumberFormat kUnaryUs = Fixed(1);   // a call: ~100 µs
const NumberFormat kStreamUs = Fixed(0);  // a problem in a stream: ~10 ms
const NumberFormat kSeconds = Fixed(3);

Json StatsJson(const LoadStats& s, bool with_results) {
  Json j = Json::object();
  j["answered"] = s.answered;
  j["seconds"] = s.seconds;
  j["throughput_per_s"] = s.Throughput();
  if (s.stream_calls > 0) j["stream_calls"] = s.stream_calls;
  Json errors = Json::object();
  for (const auto& [k, v] : s.errors) errors[k] = v;
  j["errors"] = errors;
  j["error_count"] = s.ErrorCount();
  if (with_results) {
    Json results = Json::object();
    for (const auto& [k, v] : s.results) results[k] = v;
    j["result_statuses"] = results;
  }
  Json lat = Json::object();
  lat["samples"] = static_cast<int64_t>(s.latency_us.size());
  lat["p50"] = s.LatencyUs(0.50);
  lat["p90"] = s.LatencyUs(0.90);
  lat["p99"] = s.LatencyUs(0.99);
  lat["max"] = s.LatencyUs(1.0);
  double sum = 0;
  for (double v : s.latency_us) sum += v;
  lat["mean"] = s.latency_us.empty() ? kNan : sum / s.latency_us.size();
  j["latency_us"] = lat;
  return j;
}

std::string ErrorsText(const LoadStats& s) {
  if (s.errors.empty()) return "0";
  std::string t;
  for (const auto& [k, v] : s.errors) {
    t += (t.empty() ? "" : ", ") + k + " " + std::to_string(v);
  }
  return t;
}

std::string ResultsText(const LoadStats& s) {
  std::string t;
  for (const auto& [k, v] : s.results) {
    t += (t.empty() ? "" : ", ") + k + " " + std::to_string(v);
  }
  return t.empty() ? "–" : t;
}

std::string KbText(const std::optional<int64_t>& kb) {
  if (!kb) return "unknown";
  return FormatNumber(*kb / 1024.0, Fixed(1)) + " MiB";
}

Json KbJson(const std::optional<int64_t>& kb) {
  return kb ? Json(*kb) : Json();
}

std::string Verdict(double value, bool holds_if_finite) {
  if (!std::isfinite(value)) return "not measured";
  return holds_if_finite ? "holds" : "does not hold";
}

// The three plots, along the concurrency.
struct LoadPlots {
  LoadPlots() {
    latency.title = "Unary latency against concurrency (out of process)";
    latency.x_label = "concurrent clients";
    latency.y_label = "latency per call (µs)";
    latency.log_x = latency.log_y = true;
    throughput.title = "Throughput against concurrency";
    throughput.x_label = "concurrent clients / streams";
    throughput.y_label = "problems per second";
    throughput.log_x = throughput.log_y = true;
    ratio.title = "Service cost over bare gRPC (Echo)";
    ratio.x_label = "concurrent clients / streams";
    ratio.y_label = "ratio";
    ratio.log_x = true;
    ratio.reference_lines.push_back({2.0, "unary target: p50 ratio 2"});
    ratio.reference_lines.push_back({1.0, "parity"});
  }
  Plot latency, throughput, ratio;
};

// The figures the targets judge; NaN when their case did not run.
struct TargetFigures {
  double unary_p50_ratio_1 = kNan;
  double unary_tput_1 = kNan, unary_tput_8 = kNan;
  double stream_best = kNan;
  double stream_tput_1 = kNan, stream_tput_8 = kNan;
  double fleet_tput = kNan;
};

// The unary cases: their JSON, their plots' series, their Markdown section.
std::string UnarySection(const std::vector<UnaryCase>& unary,
                         const std::string& budget_text, Json* cases,
                         LoadPlots* plots, TargetFigures* figures) {
  PlotSeries p[6];
  const char* names[6] = {"Calibrate p50", "Calibrate p90", "Calibrate p99",
                          "Echo p50",      "Echo p90",      "Echo p99"};
  const double qs[3] = {0.5, 0.9, 0.99};
  PlotSeries tput_cal, tput_echo, ratio50, ratio99;
  tput_cal.name = "Calibrate (unary)";
  tput_echo.name = "Echo (unary)";
  tput_echo.dashed = true;
  ratio50.name = "unary latency p50 Calibrate / Echo";
  ratio99.name = "unary latency p99 Calibrate / Echo";
  ratio99.dashed = true;
  Table table({{"clients"},
               {"service"},
               {"calls/s", kPerSecond},
               {"p50 µs", kUnaryUs},
               {"p90 µs", kUnaryUs},
               {"p99 µs", kUnaryUs},
               {"max µs", kUnaryUs},
               {"errors"},
               {"results"},
               {"p50 ratio", kRatio},
               {"p99 ratio", kRatio}});
  *cases = Json::array();
  for (const UnaryCase& u : unary) {
    const LoadStats& cal = u.calibrate;
    const LoadStats& echo = u.echo;
    const int c = u.clients;
    const double r50 = cal.LatencyUs(0.5) / echo.LatencyUs(0.5);
    const double r99 = cal.LatencyUs(0.99) / echo.LatencyUs(0.99);
    Json cj = Json::object();
    cj["clients"] = c;
    cj["calibrate"] = StatsJson(cal, true);
    cj["echo"] = StatsJson(echo, false);
    cj["latency_ratio_p50"] = r50;
    cj["latency_ratio_p90"] = cal.LatencyUs(0.9) / echo.LatencyUs(0.9);
    cj["latency_ratio_p99"] = r99;
    cj["throughput_ratio"] = cal.Throughput() / echo.Throughput();
    cases->push_back(cj);
    if (c == 1) {
      figures->unary_p50_ratio_1 = r50;
      figures->unary_tput_1 = cal.Throughput();
    }
    if (c == 8) figures->unary_tput_8 = cal.Throughput();
    for (int k = 0; k < 6; ++k) {
      p[k].name = names[k];
      p[k].dashed = k >= 3;
      p[k].x.push_back(c);
      p[k].y.push_back((k < 3 ? cal : echo).LatencyUs(qs[k % 3]));
    }
    tput_cal.x.push_back(c);
    tput_cal.y.push_back(cal.Throughput());
    tput_echo.x.push_back(c);
    tput_echo.y.push_back(echo.Throughput());
    ratio50.x.push_back(c);
    ratio50.y.push_back(r50);
    ratio99.x.push_back(c);
    ratio99.y.push_back(r99);
    table.AddRow({c, "Calibrate", cal.Throughput(), cal.LatencyUs(0.5),
                  cal.LatencyUs(0.9), cal.LatencyUs(0.99), cal.LatencyUs(1.0),
                  ErrorsText(cal), ResultsText(cal), r50, r99});
    table.AddRow({c, "Echo", echo.Throughput(), echo.LatencyUs(0.5),
                  echo.LatencyUs(0.9), echo.LatencyUs(0.99),
                  echo.LatencyUs(1.0), ErrorsText(echo), "–", "", ""});
  }
  for (PlotSeries& s : p) plots->latency.series.push_back(s);
  plots->throughput.series.push_back(tput_cal);
  plots->throughput.series.push_back(tput_echo);
  plots->ratio.series.push_back(ratio50);
  plots->ratio.series.push_back(ratio99);
  return "## Unary: Calibrate vs Echo\n\nEach client its own connection, "
         "closed loop; " +
         budget_text + " and service. Latency per call.\n\n" + table.Markdown();
}

std::string StreamSection(const LoadOptions& options,
                          const std::vector<StreamCase>& streams,
                          const std::string& budget_text, Json* cases,
                          LoadPlots* plots, TargetFigures* figures) {
  PlotSeries tput_cal, tput_echo, ratio;
  tput_cal.name = "CalibrateBatch (streams)";
  tput_echo.name = "EchoBatch (streams)";
  tput_echo.dashed = true;
  ratio.name = "stream throughput CalibrateBatch / EchoBatch";
  Table table({{"streams"},
               {"service"},
               {"problems/s", kPerSecond},
               {"p50 µs", kStreamUs},
               {"p90 µs", kStreamUs},
               {"p99 µs", kStreamUs},
               {"max µs", kStreamUs},
               {"errors"},
               {"results"},
               {"throughput ratio", kRatio}});
  *cases = Json::array();
  for (const StreamCase& sc : streams) {
    const LoadStats& cal = sc.calibrate;
    const LoadStats& echo = sc.echo;
    const int c = sc.streams;
    const double r = cal.Throughput() / echo.Throughput();
    Json cj = Json::object();
    cj["streams"] = c;
    cj["calibrate"] = StatsJson(cal, true);
    Json ej = StatsJson(echo, false);
    ej["latency_us"] = Json();  // not measured (see --help)
    cj["echo"] = ej;
    cj["throughput_ratio"] = r;
    cases->push_back(cj);
    if (!(cal.Throughput() <= figures->stream_best)) {
      figures->stream_best = cal.Throughput();
    }
    if (c == 1) figures->stream_tput_1 = cal.Throughput();
    if (c == 8) figures->stream_tput_8 = cal.Throughput();
    tput_cal.x.push_back(c);
    tput_cal.y.push_back(cal.Throughput());
    tput_echo.x.push_back(c);
    tput_echo.y.push_back(echo.Throughput());
    ratio.x.push_back(c);
    ratio.y.push_back(r);
    table.AddRow({c, "CalibrateBatch", cal.Throughput(), cal.LatencyUs(0.5),
                  cal.LatencyUs(0.9), cal.LatencyUs(0.99), cal.LatencyUs(1.0),
                  ErrorsText(cal), ResultsText(cal), r});
    table.AddRow({c, "EchoBatch", echo.Throughput(), "–", "–", "–", "–",
                  ErrorsText(echo), "–", ""});
  }
  plots->throughput.series.push_back(tput_cal);
  plots->throughput.series.push_back(tput_echo);
  plots->ratio.series.push_back(ratio);
  return "## Streams: CalibrateBatch vs EchoBatch\n\nEach stream its own "
         "connection; stream RPCs of " +
         FormatNumber(options.batch_size, Fixed(0)) + " problems, window " +
         FormatNumber(options.stream_options.max_in_flight, Fixed(0)) + ", " +
         std::to_string(options.stream_options.chunk_size) + " per message; " +
         budget_text +
         " and service. Latency: per problem within the stream "
         "(CalibrateBatch only).\n\n" +
         table.Markdown();
}

std::string FleetSection(const LoadOptions& options, const FleetRun& fleet,
                         Json* fj, TargetFigures* figures) {
  *fj = Json::object();
  (*fj)["templates"] = fleet.templates;
  (*fj)["robots"] = options.robots;
  (*fj)["tools"] = options.tools;
  (*fj)["problems"] = options.FleetProblems();
  (*fj)["streams"] = options.fleet_streams;
  (*fj)["server_vmhwm_kb_before"] = KbJson(fleet.vmhwm_kb_before);
  Table table({{"service"},
               {"problems/s", kPerSecond},
               {"seconds", kSeconds},
               {"p50 µs", kStreamUs},
               {"p99 µs", kStreamUs},
               {"errors"},
               {"results"},
               {"client generate s", kSeconds},
               {"server VmHWM after"}});
  for (const bool echo : {false, true}) {
    const LoadStats& s = echo ? fleet.echo : fleet.calibrate;
    const double generate_s =
        echo ? fleet.echo_generate_s : fleet.calibrate_generate_s;
    const std::optional<int64_t>& hwm =
        echo ? fleet.vmhwm_kb_after_echo : fleet.vmhwm_kb_after_calibrate;
    Json sj = StatsJson(s, !echo);
    if (echo) sj["latency_us"] = Json();
    sj["client_generate_s"] = generate_s;
    sj["server_vmhwm_kb_after"] = KbJson(hwm);
    (*fj)[echo ? "echo" : "calibrate"] = sj;
    if (echo) {
      table.AddRow({"EchoBatch", s.Throughput(), s.seconds, "–", "–",
                    ErrorsText(s), "–", generate_s, KbText(hwm)});
    } else {
      table.AddRow({"CalibrateBatch", s.Throughput(), s.seconds,
                    s.LatencyUs(0.5), s.LatencyUs(0.99), ErrorsText(s),
                    ResultsText(s), generate_s, KbText(hwm)});
    }
  }
  figures->fleet_tput = fleet.calibrate.Throughput();
  const double ratio = fleet.calibrate.Throughput() / fleet.echo.Throughput();
  (*fj)["throughput_ratio"] = ratio;
  (*fj)["server_vmrss_kb_after"] = KbJson(fleet.vmrss_kb_after);
  return "## Fleet through CalibrateBatch\n\n" +
         FormatNumber(options.robots, Fixed(0)) + " robots × " +
         std::to_string(options.tools) + " tools = " +
         FormatNumber(static_cast<double>(options.FleetProblems()), Fixed(0)) +
         " eight-pose problems, made on the fly (" +
         FormatNumber(static_cast<double>(fleet.templates), Fixed(0)) +
         " generated, each moved rigidly per problem), on " +
         std::to_string(options.fleet_streams) +
         " stream(s); then the same problems through EchoBatch.\n\n" +
         table.Markdown() + "\nThroughput ratio CalibrateBatch / EchoBatch: " +
         FormatNumber(ratio, kRatio) +
         ". Peak server memory (VmHWM, over the server's life so far): " +
         KbText(fleet.vmhwm_kb_before) + " before the fleet, " +
         KbText(fleet.vmhwm_kb_after_calibrate) + " after CalibrateBatch.\n";
}

// The targets ("Performance"), judged on this run. Each measured
// figure in its own unit, so the column is text.
std::string TargetsSection(const TargetFigures& f, Json* targets) {
  *targets = Json::array();
  Table table({{"target"}, {"measured"}, {"verdict"}});
  auto target = [&](const std::string& name, const std::string& goal,
                    double measured, const std::string& measured_text,
                    bool holds) {
    Json t = Json::object();
    t["name"] = name;
    t["target"] = goal;
    t["measured"] = measured;
    t["verdict"] = Verdict(measured, holds);
    targets->push_back(t);
    table.AddRow({goal, std::isfinite(measured) ? measured_text : "–",
                  Verdict(measured, holds)});
  };
  target("unary_p50_ratio", "Calibrate p50 ≤ 2 × Echo p50 (1 client)",
         f.unary_p50_ratio_1, FormatNumber(f.unary_p50_ratio_1, kRatio),
         f.unary_p50_ratio_1 <= 2.0);
  target("fleet_problems_per_s",
         "CalibrateBatch ≥ 30,000 problems/s (fleet mode)", f.fleet_tput,
         FormatNumber(f.fleet_tput, kPerSecond) + " problems/s",
         f.fleet_tput >= 30000);
  target("stream_problems_per_s",
         "CalibrateBatch ≥ 30,000 problems/s (best stream case)", f.stream_best,
         FormatNumber(f.stream_best, kPerSecond) + " problems/s",
         f.stream_best >= 30000);
  const double unary = f.unary_tput_8 / f.unary_tput_1;
  target("unary_8_over_1",
         "8 clients' Calibrate calls/s ≥ 0.8 × 1 client's (ratio)", unary,
         FormatNumber(unary, kRatio), unary >= 0.8);
  const double stream = f.stream_tput_8 / f.stream_tput_1;
  target("stream_8_over_1",
         "8 streams' CalibrateBatch problems/s ≥ 0.8 × 1 stream's (ratio)",
         stream, FormatNumber(stream, kRatio), stream >= 0.8);
  return "## Targets\n\n" + table.Markdown();
}

}  // namespace

Report LoadReport(const LoadOptions& options, const LoadRun& run) {
  Report report;
  report.subcommand = "load";
  Json& j = report.json;
  j["subcommand"] = "load";
  j["seed"] = options.seed;
  j["hardware_threads"] = run.hardware_threads;
  j["load_average_start"] = run.load_average_start;
  Json jbudget = Json::object();
  if (options.requests > 0) {
    jbudget["requests_per_case"] = options.requests;
  } else {
    jbudget["duration_s_per_case"] = options.duration_s;
  }
  j["budget"] = jbudget;
  Json jstream_options = Json::object();
  jstream_options["batch_size"] = options.batch_size;
  jstream_options["max_in_flight"] = options.stream_options.max_in_flight;
  jstream_options["chunk_size"] = options.stream_options.chunk_size;
  j["stream_options"] = jstream_options;
  j["pool"] = options.pool;
  j["poses_per_problem"] = 8;

  const std::string budget_text =
      options.requests > 0
          ? FormatNumber(static_cast<double>(options.requests), Fixed(0)) +
                " requests per case"
          : FormatNumber(options.duration_s,
                         Fixed(DecimalsFor({options.duration_s}))) +
                " s per case";
  LoadPlots plots;
  TargetFigures figures;
  std::string sections;
  if (run.unary) {
    sections += UnarySection(*run.unary, budget_text, &j["unary"]["cases"],
                             &plots, &figures) +
                "\n";
  }
  if (run.stream) {
    sections += StreamSection(options, *run.stream, budget_text,
                              &j["stream"]["cases"], &plots, &figures) +
                "\n";
  }
  if (run.fleet) {
    sections += FleetSection(options, *run.fleet, &j["fleet"], &figures) + "\n";
  }
  j["load_average_end"] = run.load_average_end;
  const std::string targets = TargetsSection(figures, &j["targets"]);

  Json& server = j["server"];
  server["address"] = run.address;
  server["spawned"] = run.spawned;
  if (run.spawned) server["command"] = run.command;
  if (run.pid > 0) server["pid"] = run.pid;
  server["peak_memory_kb"] = KbJson(run.peak_memory_kb);
  server["peak_memory"] = KbText(run.peak_memory_kb);
  std::string stop_note;
  if (run.exit_status) {
    server["exit_status"] = *run.exit_status;
    server["exit"] = run.exit_how;
    stop_note = "; stopped with SIGTERM: " + run.exit_how;
  }

  std::string& md = report.markdown;
  md = "# tcpcal-bench load\n\nServer " + run.address +
       (run.spawned ? " (started by the bench" + stop_note + ")" : "") +
       "; peak server memory " + KbText(run.peak_memory_kb) +
       ". Client on the same machine, " + std::to_string(run.hardware_threads) +
       " hardware threads; load average (1, 5, 15 min) " +
       run.load_average_start + " at the start, " + run.load_average_end +
       " at the end.\n\n" + targets + "\n" + sections;
  const std::pair<const char*, const Plot*> files[] = {
      {"load_latency.svg", &plots.latency},
      {"load_throughput.svg", &plots.throughput},
      {"load_ratio.svg", &plots.ratio}};
  std::string images;
  for (const auto& [name, plot] : files) {
    if (plot->series.empty()) continue;
    report.plots.emplace_back(name, *plot);
    const std::string stem = std::string(name).substr(5, std::strlen(name) - 9);
    images += (images.empty() ? "" : "\n\n") + std::string("![") + stem + "](" +
              name + ")";
  }
  if (!images.empty()) md += images + "\n";
  return report;
}

}  // namespace tcpcal::bench
