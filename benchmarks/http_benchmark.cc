// The HTTP front end of tcpcal-server (--http): /metrics and the JSON API
// over loopback, beside their parts, with a 1,000-tool library:
//
//   build/benchmarks/tcpcal_http_benchmarks
//
// The server runs in this process (its own threads, real TCP sockets on
// 127.0.0.1, a real SQLite file and its log in a temporary folder, removed
// at the end). Setting up saves the 1,000 tools first (a few seconds: each
// save is a durable commit).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_format.h"
#include "client/client.h"
#include "glog/logging.h"
#include "server/http_api.h"
#include "server/server.h"
#include "tests/support/temp_dir.h"
// After the rest: cpp-httplib's <resolv.h> macros (see http_lib.h).
#include "server/http_lib.h"

namespace tcpcal {
namespace {

namespace fs = std::filesystem;

constexpr int kTools = 1000;

struct Env {
  std::unique_ptr<Server> server;
  std::unique_ptr<Client> client;
  std::unique_ptr<httplib::Client> http;
  v1::ListToolsResponse fleet;
};

fs::path scratch_dir;
Env* env = nullptr;

Env& GetEnv() {
  if (env != nullptr) return *env;
  auto* e = new Env();
  ServerConfig config;
  config.listen = "127.0.0.1:0";
  config.db_path = (scratch_dir / "tools.db").string();
  config.http.listen = "127.0.0.1:0";
  absl::StatusOr<std::unique_ptr<Server>> server = Server::Start(config);
  if (!server.ok()) {
    std::fprintf(stderr, "cannot start the server: %s\n",
                 server.status().ToString().c_str());
    std::exit(1);
  }
  e->server = *std::move(server);
  ClientOptions options;
  options.address = e->server->address();
  e->client = std::make_unique<Client>(options);
  const std::string fleet_path =
      std::string(TCPCAL_DATASETS_DIR) + "/fleet.csv";
  absl::StatusOr<LogRequests> log = ReadLogRequests(fleet_path);
  if (!log.ok() || log->requests.empty()) {
    std::fprintf(stderr, "cannot read %s\n", fleet_path.c_str());
    std::exit(1);
  }
  // 1,000 tools, 200 robots of 5 tools, each with the poses of one of the
  // fleet's problems, saved through CalibrateBatch.
  const char* tools[] = {"weld", "grip", "glue", "probe", "spindle"};
  std::vector<v1::CalibrateRequest> requests;
  for (int k = 0; k < kTools; ++k) {
    v1::CalibrateRequest request = log->requests[k % log->requests.size()];
    request.mutable_problem()->set_robot(absl::StrFormat("robot%04d", k / 5));
    request.mutable_problem()->set_tool(tools[k % 5]);
    request.mutable_save()->set_save(true);
    requests.push_back(std::move(request));
  }
  int saved = 0;
  const absl::Status batch = e->client->CalibrateBatch(
      requests, [&](int64_t, v1::CalibrateResponse&& response) {
        saved += response.save().saved();
      });
  if (!batch.ok() || saved != kTools) {
    std::fprintf(stderr, "saved %d of %d tools: %s\n", saved, kTools,
                 batch.ToString().c_str());
    std::exit(1);
  }
  absl::StatusOr<std::vector<v1::ToolRecord>> listed = e->client->ListTools();
  if (!listed.ok()) std::exit(1);
  for (const v1::ToolRecord& r : *listed) *e->fleet.add_tools() = r;
  const std::string url = e->server->http_url();
  e->http = std::make_unique<httplib::Client>(url.substr(0, url.size() - 1));
  e->http->set_keep_alive(true);
  env = e;
  return *env;
}

void StopEnv() {
  if (env == nullptr) return;
  env->http.reset();
  env->client.reset();
  env->server->Shutdown(std::chrono::seconds(5));
  delete env;
  env = nullptr;
}

// The registry's text alone.
void BM_MetricsRender(benchmark::State& state) {
  Env& e = GetEnv();
  size_t bytes = 0;
  for (auto _ : state) {
    std::string text = e.server->metrics().Render();
    bytes = text.size();
    benchmark::DoNotOptimize(text);
  }
  state.counters["bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_MetricsRender)->Unit(benchmark::kMicrosecond);

// GET /metrics over loopback, as Prometheus scrapes it (a kept-alive
// connection; gzip when accept_gzip).
void BM_MetricsHttp(benchmark::State& state) {
  Env& e = GetEnv();
  const httplib::Headers headers =
      state.range(0) ? httplib::Headers{{"Accept-Encoding", "gzip"}}
                     : httplib::Headers{};
  for (auto _ : state) {
    httplib::Result result = e.http->Get("/metrics", headers);
    if (!result || result->status != 200) {
      state.SkipWithError("GET /metrics failed");
      return;
    }
  }
}
BENCHMARK(BM_MetricsHttp)
    ->ArgName("gzip")
    ->Arg(0)
    ->Arg(1)
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond);

// The protobuf JSON mapping of the 1,000-tool ListToolsResponse alone.
void BM_FleetJson(benchmark::State& state) {
  Env& e = GetEnv();
  size_t bytes = 0;
  for (auto _ : state) {
    absl::StatusOr<std::string> json = ToApiJson(e.fleet);
    bytes = json->size();
    benchmark::DoNotOptimize(json);
  }
  state.counters["bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_FleetJson)->Unit(benchmark::kMillisecond);

// The same list over gRPC (tcpcal::Client, binary protobuf).
void BM_FleetGrpc(benchmark::State& state) {
  Env& e = GetEnv();
  for (auto _ : state) {
    absl::StatusOr<std::vector<v1::ToolRecord>> tools = e.client->ListTools();
    if (!tools.ok() || tools->size() != kTools) {
      state.SkipWithError("ListTools failed");
      return;
    }
  }
}
BENCHMARK(BM_FleetGrpc)->UseRealTime()->Unit(benchmark::kMillisecond);

// GET /api/v1/tools over loopback: the page's poll of a 1,000-tool fleet,
// in full (plain or gzip) and as the browser revalidates it (If-None-Match:
// 304, no body).
void BM_FleetHttp(benchmark::State& state) {
  Env& e = GetEnv();
  httplib::Headers headers;
  if (state.range(0) == 1) headers.emplace("Accept-Encoding", "gzip");
  if (state.range(0) == 2) {
    httplib::Result first = e.http->Get("/api/v1/tools");
    if (!first) {
      state.SkipWithError("GET /api/v1/tools failed");
      return;
    }
    headers.emplace("If-None-Match", first->get_header_value("ETag"));
  }
  const int expected = state.range(0) == 2 ? 304 : 200;
  for (auto _ : state) {
    httplib::Result result = e.http->Get("/api/v1/tools", headers);
    if (!result || result->status != expected) {
      state.SkipWithError("GET /api/v1/tools failed");
      return;
    }
  }
}
BENCHMARK(BM_FleetHttp)
    ->ArgName("plain0_gzip1_etag2")
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace tcpcal

int main(int argc, char** argv) {
  tcpcal::testing::ScopedTempDir scratch("tcpcal-http-benchmark");
  if (!scratch.ok()) {
    std::fprintf(stderr, "%s\n", scratch.error().c_str());
    return 1;
  }
  tcpcal::scratch_dir = scratch.path();
  FLAGS_log_dir = scratch.path().string();
  setenv("TZ", ":/etc/localtime", /*overwrite=*/0);
  tzset();
  google::InitGoogleLogging(argv[0]);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  tcpcal::StopEnv();
  google::ShutdownGoogleLogging();
  return 0;
}
