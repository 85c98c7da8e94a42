// tcpcal-bench load: its flags, then the run (load.h): the server started
// or attached, each mode measured, the server stopped, the report written.
#include "benchmarks/bench/load.h"

#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include "absl/status/status.h"
#include "benchmarks/bench/load_server.h"
#include "benchmarks/bench/report.h"
#include "benchmarks/bench/subcommands.h"

namespace tcpcal::bench {
namespace {

// Comma-separated whole numbers in [min, max] into *value (the layer has
// lists of numbers only).
CLI::Option* AddIntList(CLI::App* app, const std::string& names,
                        std::vector<int>* value, int min, int max,
                        const std::string& help) {
  std::string default_text;
  for (int v : *value) {
    default_text += (default_text.empty() ? "" : ",") + std::to_string(v);
  }
  return flags::AddValue(
      app, names,
      [value, min, max](const std::string& text, std::string* why) {
        std::vector<double> numbers;
        if (!flags::ParseNumberList(text, {{double(min), double(max)}},
                                    &numbers, why)) {
          return false;
        }
        std::vector<int> ints;
        for (double v : numbers) {
          if (v != std::floor(v)) {
            *why = "'" + text + "' is not a list of whole numbers";
            return false;
          }
          ints.push_back(static_cast<int>(v));
        }
        *value = std::move(ints);
        return true;
      },
      help + " (comma-separated, each in [" + std::to_string(min) + ", " +
          std::to_string(max) + "])",
      "N,...", default_text);
}

// The run once the flags are valid: 0 with the report written, 2 when the
// server cannot be started or reached or the report written, 128 + N on
// signal N.
int Run(const CLI::App& app, const LoadOptions& o, const std::string& out) {
  // From here on, SIGINT and SIGTERM end the run through interrupted().
  InterruptHandlers interrupt_handlers;
  std::unique_ptr<LoadServer> server;
  // Ends an interrupted run. The measurements have closed their clients
  // (open connections would hold the server's graceful shutdown for its
  // whole grace period).
  auto interrupted = [&] {
    if (server) server->Stop(/*show_log=*/false);
    std::cerr << "tcpcal-bench load: interrupted\n";
    return 128 + InterruptSignal();
  };
  auto fail = [&](const absl::Status& status) {
    if (absl::IsCancelled(status)) return interrupted();
    if (server) server->Stop(/*show_log=*/false);
    return Failure(app, std::string(status.message()));
  };
  if (o.server.empty()) {
    absl::StatusOr<std::unique_ptr<LoadServer>> started =
        LoadServer::Start(o.server_binary, o.server_flags);
    if (!started.ok()) return fail(started.status());
    server = std::move(*started);
  } else {
    server = LoadServer::Attach(o.server, o.server_pid);
    if (o.server_pid > 0 && !server->MemoryKb("VmHWM")) {
      std::cerr << "tcpcal-bench load: cannot read /proc/" << o.server_pid
                << "/status; peak server memory will be unknown\n";
    }
  }
  auto memory = [&](const std::string& field) {
    return server->MemoryKb(field);
  };

  // Requests for unary and stream modes.
  std::vector<v1::CalibrateRequest> pool;
  for (int i = 0; i < o.pool && !Interrupted(); ++i) {
    pool.push_back(FleetRequest(static_cast<uint64_t>(o.seed) + 1000003, i, 5));
  }
  if (Interrupted()) return interrupted();

  LoadRun run;
  run.hardware_threads = static_cast<int>(std::thread::hardware_concurrency());
  run.load_average_start = LoadAverage();
  run.address = server->address();
  run.spawned = server->spawned();
  run.command = server->command();
  run.pid = server->pid();
  if (o.unary) {
    absl::StatusOr<std::vector<UnaryCase>> cases =
        MeasureUnary(run.address, o, pool);
    if (!cases.ok()) return fail(cases.status());
    run.unary = std::move(*cases);
  }
  if (o.stream) {
    absl::StatusOr<std::vector<StreamCase>> cases =
        MeasureStreams(run.address, o, pool);
    if (!cases.ok()) return fail(cases.status());
    run.stream = std::move(*cases);
  }
  if (o.fleet) {
    absl::StatusOr<FleetRun> fleet = MeasureFleet(run.address, o, memory);
    if (!fleet.ok()) return fail(fleet.status());
    run.fleet = std::move(*fleet);
  }
  run.load_average_end = LoadAverage();
  run.peak_memory_kb = memory("VmHWM");

  if (Interrupted()) return interrupted();
  if (std::optional<testing::ProcessExit> exit = server->Stop()) {
    run.exit_status = exit->signal == 0 ? exit->code : -1;
    run.exit_how = exit->how;
  }
  if (Interrupted()) return interrupted();
  std::string error;
  if (!WriteReport(LoadReport(o, run), out, &error)) return Failure(app, error);
  return 0;
}

}  // namespace

Subcommand AddLoad(CLI::App* program) {
  struct State {
    std::string out = "bench-out";
    LoadOptions options;
    std::string server_flags;
    std::string modes = "unary,stream,fleet";
    double duration_s = 0;  // 0: unset
    int requests = 0;       // 0: unset
  };
  auto s = std::make_shared<State>();
  LoadOptions& o = s->options;
  o.stream_options.timeout = std::chrono::milliseconds(600000);
  CLI::App* app = program->add_subcommand(
      "load",
      "gRPC load on tcpcal-server beside Echo: unary, streams, fleet\n\n"
      "Load on a tcpcal-server over gRPC, out of process. Without --server "
      "it starts its own (--server-binary on 127.0.0.1:0 with a temporary "
      "database and its log in a temporary folder, removed afterwards) and "
      "stops it with SIGTERM at the end, expecting exit status 0. Requests "
      "are seeded synthetic 8-pose problems (one pin, tilted poses, noise "
      "0.1 mm; the server's default robust solve with covariance; nothing "
      "is saved).\n\n"
      "Each case runs against CalibrationService, then the same load with "
      "the same payloads against EchoService (no work: bare gRPC), so "
      "service / echo reads as the service's cost. The modes (--modes):\n"
      "  unary   for each --clients C: C threads, each its own channel and\n"
      "          connection, calling Calibrate (then Echo) in a closed loop.\n"
      "          Calls/s, latency p50/p90/p99/max per call, errors by gRPC\n"
      "          status code; ratio Calibrate / Echo of the latencies.\n"
      "  stream  for each --streams S: S concurrent clients each making\n"
      "          stream RPCs of --batch-size problems through CalibrateBatch\n"
      "          (then EchoBatch). Problems/s, per-problem latency in the\n"
      "          stream (CalibrateBatch only: EchoBatch answers the stream\n"
      "          as a whole), errors; ratio of the throughputs.\n"
      "  fleet   --robots x --tools problems, made on the fly (the client\n"
      "          never holds the fleet: each is one of --fleet-templates\n"
      "          generated problems moved by its own seeded rigid motion of\n"
      "          the world frame, distinct poses, the same TCP), through\n"
      "          CalibrateBatch on --fleet-streams streams, then EchoBatch;\n"
      "          problems/s, result statuses, peak server memory, and the\n"
      "          client's time making the requests.\n\n"
      "Unary and stream cases each run for --duration seconds or --requests "
      "requests (give one; by default 3 seconds). Peak server memory is "
      "VmHWM of /proc/PID/status of the started server, or of --server-pid; "
      "\"unknown\" otherwise. Wall-clock figures on a shared machine include "
      "interference (the load average is recorded; the client runs on the "
      "same machine). Writes load.json, load.md, load_latency.svg, "
      "load_throughput.svg and load_ratio.svg into --out.");
  app->footer(
      "exit status: 0 when the report was written (failed calls are in it); "
      "2 on bad usage, a server that cannot be started or reached, or a "
      "report that cannot be written. SIGINT (Ctrl-C) or SIGTERM ends the run "
      "without a report: the started server is stopped, its folder removed, "
      "and the exit status is 128 + the signal's number (130 for SIGINT).");
  AddOutFlag(app, &s->out);
  flags::AddText(app, "--server", &o.server,
                 "a running tcpcal-server to load instead of starting one")
      ->type_name("HOST:PORT")
      ->default_str("")
      ->group("server");
  flags::AddInt(app, "--server-pid", &o.server_pid, 0, 2147483647,
                "the --server process's pid on this machine, for its peak "
                "memory (0: unknown)")
      ->group("server");
  flags::AddText(app, "--server-binary", &o.server_binary,
                 "the tcpcal-server to start without --server")
      ->type_name("PATH")
      ->default_str("../server/tcpcal-server beside this binary")
      ->group("server");
  flags::AddText(app, "--server-flags", &s->server_flags,
                 "more flags for the started server, space-separated (e.g. "
                 "\"--threads=2\")")
      ->default_str("")
      ->group("server");
  flags::AddText(app, "--modes", &s->modes,
                 "comma-separated: unary, stream, fleet (run in that order)")
      ->type_name("MODES")
      ->group("cases");
  AddIntList(app, "--clients", &o.clients, 1, 256,
             "unary concurrencies: clients at once")
      ->group("cases");
  AddIntList(app, "--streams", &o.streams, 1, 64,
             "stream concurrencies: streams at once")
      ->group("cases");
  flags::AddNumber(app, "--duration", &s->duration_s, {0.1, 600},
                   "seconds per unary and stream case and service")
      ->type_name("S")
      ->default_str("3 without --requests")
      ->group("cases");
  flags::AddInt(app, "--requests", &s->requests, 1, 10000000,
                "requests per unary and stream case and service, shared by "
                "its clients")
      ->default_str("")
      ->group("cases");
  flags::AddInt(app, "--pool", &o.pool, 1, 100000,
                "distinct requests cycled through in unary and stream mode")
      ->group("cases");
  flags::AddInt(app, "--seed", &o.seed, 0, 2147483647, "random seed")
      ->group("cases");
  flags::AddInt(app, "--batch-size,--batch_size", &o.batch_size, 1, 100000,
                "problems per stream RPC in stream mode, and per EchoBatch "
                "RPC in fleet mode")
      ->group("streams");
  flags::AddInt(app, "--max-in-flight,--max_in_flight",
                &o.stream_options.max_in_flight, 1, 100000,
                "client stream window: problems sent but not answered")
      ->group("streams");
  flags::AddInt(app, "--chunk-size,--chunk_size", &o.stream_options.chunk_size,
                1, 10000, "problems per stream message")
      ->group("streams");
  flags::AddInt(app, "--robots", &o.robots, 1, 1000000, "robots")
      ->group("fleet");
  flags::AddInt(app, "--tools", &o.tools, 1, 100, "tools per robot")
      ->group("fleet");
  flags::AddInt(app, "--fleet-streams,--fleet_streams", &o.fleet_streams, 1, 64,
                "concurrent CalibrateBatch streams, each its own connection")
      ->group("fleet");
  flags::AddInt(app, "--fleet-templates,--fleet_templates", &o.fleet_templates,
                1, 1000000,
                "distinct generated problems, each fleet problem one of them "
                "moved by its own rigid motion of the world")
      ->group("fleet");
  return {app, [app, s] {
            LoadOptions& o = s->options;
            auto usage = [&](const std::string& what) {
              return flags::UsageError(*app, what, std::cerr);
            };
            if (s->duration_s > 0 && s->requests > 0) {
              return usage("give --duration or --requests, not both");
            }
            o.duration_s =
                s->duration_s > 0 || s->requests > 0 ? s->duration_s : 3;
            o.requests = s->requests;
            o.unary = o.stream = o.fleet = false;
            {
              std::stringstream in(s->modes);
              std::string m;
              int count = 0;
              while (std::getline(in, m, ',')) {
                ++count;
                if (m == "unary") {
                  o.unary = true;
                } else if (m == "stream") {
                  o.stream = true;
                } else if (m == "fleet") {
                  o.fleet = true;
                } else {
                  return usage("--modes: '" + m +
                               "' is not one of unary, stream, fleet");
                }
              }
              if (count == 0) return usage("--modes is empty");
            }
            if (o.fleet && o.FleetProblems() > 2000000) {
              return usage("the fleet is " + std::to_string(o.FleetProblems()) +
                           " problems; at most 2,000,000");
            }
            o.server_flags.clear();
            {
              std::stringstream in(s->server_flags);
              std::string f;
              while (in >> f) o.server_flags.push_back(f);
            }
            if (!o.server.empty() &&
                (!o.server_binary.empty() || !o.server_flags.empty())) {
              return usage(
                  "--server-binary and --server-flags are for a started "
                  "server; not with --server");
            }
            if (o.server.empty() && o.server_pid != 0) {
              return usage("--server-pid goes with --server");
            }
            if (o.server.empty() && o.server_binary.empty()) {
              absl::StatusOr<std::string> binary = DefaultServerBinary();
              if (!binary.ok()) {
                return Failure(*app, std::string(binary.status().message()));
              }
              o.server_binary = *binary;
            }
            return Run(*app, o, s->out);
          }};
}

}  // namespace tcpcal::bench
