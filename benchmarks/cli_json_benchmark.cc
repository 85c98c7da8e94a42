// The CLI's JSON output (cli/json.h) beside protobuf's printer on the same
// responses, in bytes per second. By hand only:
//   build/benchmarks/tcpcal_cli_json_benchmarks
// Cases: the 20,000-pose log (one result with 20,000 residuals) and the
// 300-problem fleet, solved once before timing.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "cli/json.h"
#include "cli/output.h"
#include "engine/batch.h"
#include "engine/convert.h"
#include "io/approach_log.h"

namespace tcpcal {
namespace {

const v1::BatchResponse& Solved(const std::string& name) {
  static std::map<std::string, v1::BatchResponse>* cache =
      new std::map<std::string, v1::BatchResponse>;
  auto found = cache->find(name);
  if (found != cache->end()) return found->second;
  absl::StatusOr<ApproachLog> log =
      ReadApproachLog(std::string(TCPCAL_DATASETS_DIR) + "/" + name);
  if (!log.ok()) {
    std::fprintf(stderr, "%s\n", std::string(log.status().message()).c_str());
    std::exit(1);
  }
  v1::BatchRequest request;
  for (LogProblem& p : log->problems) {
    *request.add_problems() = std::move(p.problem);
  }
  return (*cache)[name] = SolveBatch(request);
}

void Run(benchmark::State& state, const std::string& name, bool fast) {
  const v1::BatchResponse& response = Solved(name);
  size_t bytes = 0;
  for (auto _ : state) {
    std::string json;
    if (fast) {
      json = BatchToJson(response, 1);
    } else {
      std::string error;
      json = ProtobufJson(response, &error);
    }
    bytes += json.size();
    benchmark::DoNotOptimize(json.data());
  }
  state.SetBytesProcessed(static_cast<int64_t>(bytes));
}

void BM_FastJsonLongStream(benchmark::State& s) {
  Run(s, "long_stream.csv", true);
}
void BM_ProtobufJsonLongStream(benchmark::State& s) {
  Run(s, "long_stream.csv", false);
}
void BM_FastJsonFleet(benchmark::State& s) { Run(s, "fleet.csv", true); }
void BM_ProtobufJsonFleet(benchmark::State& s) { Run(s, "fleet.csv", false); }

BENCHMARK(BM_FastJsonLongStream)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ProtobufJsonLongStream)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FastJsonFleet)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ProtobufJsonFleet)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace tcpcal

BENCHMARK_MAIN();
