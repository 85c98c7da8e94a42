// tcpcal-bench load: out-of-process load on tcpcal-server over gRPC, each
// case beside the same load on EchoService (the same payloads, no work), so
// the service's cost over bare gRPC reads as a ratio.
//
// The pieces, one file each:
//   load_requests.cc  the seeded synthetic requests (FleetRequest, ...)
//   load_server.cc    the server's lifecycle: started and stopped by the
//                     bench, or one already running (LoadServer), and
//                     SIGINT / SIGTERM during a run
//   load_measure.cc   the measurement of each mode: MeasureUnary,
//                     MeasureStreams, MeasureFleet
//   load_report.cc    load.json, load.md and the plots from a LoadRun
//   load.cc           the flags, and the run from start to report
#ifndef TCPCAL_BENCHMARKS_BENCH_LOAD_H_
#define TCPCAL_BENCHMARKS_BENCH_LOAD_H_

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "benchmarks/bench/report.h"
#include "client/client.h"
#include "tcpcal/v1/service.pb.h"

namespace tcpcal::bench {

// ---------------------------------------------------------------------------
// Requests (load_requests.cc).

// Synthetic 8-pose request number index of a fleet (or a pool): seeded by
// (seed, index) alone, so any request can be made without the others.
// Robot "robotNNNNN" = index / tools, tool "toolK" = index % tools + 1;
// one pin, tilted poses, touch noise 0.1 mm, no outliers. The request does
// not save.
v1::CalibrateRequest FleetRequest(uint64_t seed, int64_t index, int tools);

// Fleet problem number index, cheaply (a few hundred ns instead of the
// generator's ~15 us, which on a 2-core machine would compete with the
// server): the template moved by a rigid motion of the world frame seeded
// by (seed, index) (rotation about world z, shift within +-200 mm per
// axis), labelled as FleetRequest labels it. Every pose and pin moves with
// the world; the TCP (flange frame) is the template's.
v1::CalibrateRequest MovedFleetRequest(const v1::CalibrateRequest& tmpl,
                                       uint64_t seed, int64_t index, int tools);

// ---------------------------------------------------------------------------
// Figures (load_measure.cc).

// The q-quantile (0 <= q <= 1) of sorted values by the nearest-rank rule
// (the smallest value with at least q of the values at or below it; q = 1
// is the maximum). NaN when empty.
double Percentile(const std::vector<double>& sorted, double q);

// The value in kB of a "Name:   123 kB" line of a /proc/PID/status text
// (e.g. name "VmHWM"); nullopt when missing or malformed.
std::optional<int64_t> StatusFieldKb(const std::string& status_text,
                                     const std::string& name);

// Reads /proc/PID/status and returns StatusFieldKb of it; nullopt when the
// process is not there or not readable.
std::optional<int64_t> ProcStatusKb(int pid, const std::string& name);

// What one case (one service, one concurrency) measured.
struct LoadStats {
  int64_t answered = 0;  // unary: calls OK; streams: problems answered
  std::map<std::string, int64_t> errors;   // gRPC status code -> count
  std::map<std::string, int64_t> results;  // Calibrate result status -> count
  std::vector<double> latency_us;          // sorted
  double seconds = 0;
  int64_t stream_calls = 0;  // streams: stream RPCs made

  double Throughput() const;  // answered per second
  int64_t ErrorCount() const;
  double LatencyUs(double q) const { return Percentile(latency_us, q); }
};

// ---------------------------------------------------------------------------
// The run.

struct LoadOptions {
  // A running server (HOST:PORT) and its pid for its memory (0: unknown);
  // empty: the bench starts server_binary (empty: ../server/tcpcal-server
  // beside the bench) with server_flags.
  std::string server;
  int server_pid = 0;
  std::string server_binary;
  std::vector<std::string> server_flags;
  bool unary = true, stream = true, fleet = true;  // the modes
  std::vector<int> clients = {1, 2, 4, 8};         // unary concurrencies
  std::vector<int> streams = {1, 2, 4, 8};         // stream concurrencies
  // Each unary and stream case: duration_s seconds, or (when > 0) this many
  // requests shared by its clients.
  double duration_s = 3;
  int64_t requests = 0;
  int batch_size = 10000;         // problems per stream RPC (and per EchoBatch)
  StreamOptions stream_options;   // window and chunk size
  int robots = 10000, tools = 5;  // the fleet
  int fleet_streams = 1;
  int fleet_templates = 1024;
  int pool = 64;  // distinct requests of unary and stream mode
  int seed = 1;

  int64_t FleetProblems() const { return static_cast<int64_t>(robots) * tools; }
};

struct UnaryCase {
  int clients = 0;
  LoadStats calibrate, echo;
};

struct StreamCase {
  int streams = 0;
  LoadStats calibrate, echo;  // echo without latencies
};

struct FleetRun {
  int64_t templates = 0;
  LoadStats calibrate, echo;  // echo without latencies
  double calibrate_generate_s = 0, echo_generate_s = 0;  // client's time
  // The server's VmHWM before the fleet and after each service, and its
  // VmRSS at the end; nullopt when unknown.
  std::optional<int64_t> vmhwm_kb_before, vmhwm_kb_after_calibrate,
      vmhwm_kb_after_echo, vmrss_kb_after;
};

struct LoadRun {
  int hardware_threads = 0;
  std::string load_average_start, load_average_end;
  // The server: its address, whether the bench started it (then its
  // command and how it exited), its pid when known, its peak memory at
  // the end of the run.
  std::string address;
  bool spawned = false;
  std::string command;
  int pid = 0;
  std::optional<int64_t> peak_memory_kb;
  std::optional<int> exit_status;  // -1: killed by a signal
  std::string exit_how;
  // The modes that ran.
  std::optional<std::vector<UnaryCase>> unary;
  std::optional<std::vector<StreamCase>> stream;
  std::optional<FleetRun> fleet;
};

// Each mode's measurement, against a server at address. The clients are
// made for the mode and closed when it returns. A non-OK status ends the
// run: CANCELLED when interrupted (SIGINT / SIGTERM), otherwise the
// message of a client that could not connect. memory(field) reads the
// server's /proc status field (VmHWM, VmRSS) when known.
absl::StatusOr<std::vector<UnaryCase>> MeasureUnary(
    const std::string& address, const LoadOptions& options,
    const std::vector<v1::CalibrateRequest>& pool);
absl::StatusOr<std::vector<StreamCase>> MeasureStreams(
    const std::string& address, const LoadOptions& options,
    const std::vector<v1::CalibrateRequest>& pool);
absl::StatusOr<FleetRun> MeasureFleet(
    const std::string& address, const LoadOptions& options,
    const std::function<std::optional<int64_t>(const std::string&)>& memory);

Report LoadReport(const LoadOptions& options, const LoadRun& run);

}  // namespace tcpcal::bench

#endif  // TCPCAL_BENCHMARKS_BENCH_LOAD_H_
