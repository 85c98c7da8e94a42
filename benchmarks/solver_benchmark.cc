// Benchmarks of the calibration engine against the targets (2-core
// machine), each beside a baseline in the same run:
//   - robust solve plus covariance of an 8-pose problem, <= 25 us median on
//     one core: BM_RobustWithCovariance/poses:8, baseline the closed-form
//     solve BM_ClosedForm/poses:8 (loss none: no Ceres call);
//   - the 20,000-pose long_stream.csv, <= 25 ms: BM_LongStream/robust,
//     baseline BM_LongStream/closed_form (and BM_LongStreamRead);
//   - fleet.csv end to end through the CLI (read, solve on all cores, print
//     JSON), < 0.3 s: BM_FleetEndToEnd/all_cores, baselines BM_FleetReadOnly,
//     BM_FleetSolveBatch (solve only) and BM_FleetToJson (print only);
//   - cost linear in the number of poses: the _BigO / _RMS rows of the two
//     pose-count families (4 ... 20000 poses) and their per_pose counter.
// Solve() is single-threaded; only the fleet cases use more threads (and
// report wall time). Medians are the *_median rows.
//
// Run: tcpcal_benchmarks [--benchmark_filter=REGEX]. Every family sets its
// own repetitions and minimum time, so the whole default run is short (~30 s)
// and --benchmark_min_time / --benchmark_repetitions do not override them.
//
// Large solves are sensitive to glibc malloc's state: with the default
// dynamic mmap / trim thresholds, memory of a 20,000-pose solve may be given
// back to the kernel after every solve and faulted in again by the next, and
// whether it is depends on what ran before in the process. For numbers that
// do not depend on the order, pin the thresholds through GLIBC_TUNABLES:
//   T=glibc.malloc.trim_threshold=1073741824
//   M=glibc.malloc.mmap_threshold=33554432
//   GLIBC_TUNABLES=$T:$M tcpcal_benchmarks
// (steady state of a long-running service), or
//   GLIBC_TUNABLES=glibc.malloc.mmap_threshold=131072 tcpcal_benchmarks
// (every large block mmapped afresh, like a one-shot CLI run).
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli.h"
#include "cli/output.h"
#include "engine/batch.h"
#include "engine/convert.h"
#include "io/approach_log.h"
#include "solver/calibration.h"

namespace tcpcal {
namespace {

constexpr int kRepetitions = 5;
constexpr double kMinTimeS = 0.1;

// The fastest repetition, beside the median: on a shared machine it shows
// how much of the median is interference.
double Fastest(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::min_element(v.begin(), v.end());
}

std::string DatasetPath(const std::string& name) {
  return std::string(TCPCAL_DATASETS_DIR) + "/" + name;
}

// The synthetic problems' TCP in the flange frame, mm.
const Eigen::Vector3d& TrueTcp() {
  static const auto* tcp = new Eigen::Vector3d(12.0, -4.0, 155.0);  // mm
  return *tcp;
}

// A fixed synthetic multi-approach problem: one pin, n tool poses whose
// flange axis is tilted 20-50 deg from vertical (downwards) at azimuths a
// golden angle apart, with a spin about the flange axis, and isotropic
// Gaussian touch noise of 0.05 mm per axis. Deterministic (fixed seed).
Problem SyntheticProblem(int n) {
  const Eigen::Vector3d& tcp = TrueTcp();          // flange frame
  const Eigen::Vector3d pin(820.0, 140.0, 260.0);  // world, mm
  constexpr double kSigmaMm = 0.05;
  constexpr double kDeg = M_PI / 180.0;
  std::mt19937_64 rng(20240611);
  std::normal_distribution<double> noise(0.0, kSigmaMm);
  std::uniform_real_distribution<double> spin_deg(-40.0, 40.0);
  Problem problem;
  problem.poses.resize(n);
  for (int i = 0; i < n; ++i) {
    // Tilts spread over [20, 50] deg by a low-discrepancy sequence, so every
    // prefix of the sequence already spans the range.
    const double fraction = std::fmod(0.5 + i * 0.6180339887498949, 1.0);
    const double tilt = (20.0 + 30.0 * fraction) * kDeg;
    const double azimuth = std::fmod(i * 137.50776405003785, 360.0) * kDeg;
    const double spin = spin_deg(rng) * kDeg;
    const Eigen::Matrix3d rotation =
        (Eigen::AngleAxisd(azimuth, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(spin, Eigen::Vector3d::UnitZ()))
            .toRotationMatrix();
    const Eigen::Vector3d miss(noise(rng), noise(rng), noise(rng));
    FlangePose& pose = problem.poses[i];
    pose.world_from_flange_rotation = rotation;
    pose.flange_in_world = pin + miss - rotation * tcp;
  }
  return problem;
}

const Problem& CachedSyntheticProblem(int n) {
  static auto* cache = new std::map<int, Problem>();
  auto it = cache->find(n);
  if (it == cache->end()) it = cache->emplace(n, SyntheticProblem(n)).first;
  return it->second;
}

// Seconds per pose (shown as e.g. "per_pose=1.2us").
benchmark::Counter PerPose(int n) {
  return benchmark::Counter(n, benchmark::Counter::kIsIterationInvariantRate |
                                   benchmark::Counter::kInvert);
}

// Solves once outside the timing loop; false (and the benchmark skipped)
// unless the solve succeeds. With a true TCP, reports the error (um) as a
// sanity check of the fixed problem.
bool CheckSolve(benchmark::State& state, const Problem& problem,
                const SolveOptions& options,
                const Eigen::Vector3d* true_tcp = nullptr) {
  const SolveResult result = Solve(problem, options);
  if (result.status != SolveStatus::kOk) {
    state.SkipWithError(
        ("solve not OK: " + std::string(ToString(result.status)) + ": " +
         result.message)
            .c_str());
    return false;
  }
  state.counters["ceres_iters"] = result.iterations;
  state.counters["outliers"] = static_cast<double>(result.outliers.size());
  if (true_tcp != nullptr) {
    state.counters["tcp_err_um"] =
        1e3 * (result.tcp_in_flange - *true_tcp).norm();
  }
  return true;
}

void RunSolveLoop(benchmark::State& state, const Problem& problem,
                  const SolveOptions& options,
                  const Eigen::Vector3d* true_tcp = nullptr) {
  if (!CheckSolve(state, problem, options, true_tcp)) return;
  for (auto _ : state) {
    SolveResult result = Solve(problem, options);
    benchmark::DoNotOptimize(result.tcp_in_flange.data());
    benchmark::DoNotOptimize(result.tcp_covariance_mm2.data());
    benchmark::ClobberMemory();
  }
  const int n = static_cast<int>(problem.poses.size());
  state.SetComplexityN(n);
  state.counters["per_pose"] = PerPose(n);
}

// --- Pose-count families: closed form (baseline) and robust + covariance.

void BM_ClosedForm(benchmark::State& state) {
  SolveOptions options;
  options.loss = LossType::kNone;
  RunSolveLoop(state, CachedSyntheticProblem(state.range(0)), options,
               &TrueTcp());
}

void BM_RobustWithCovariance(benchmark::State& state) {
  RunSolveLoop(state, CachedSyntheticProblem(state.range(0)), SolveOptions(),
               &TrueTcp());
}

void PoseCounts(benchmark::internal::Benchmark* b) {
  for (int n : {4, 8, 16, 64, 256, 1024, 4096, 20000}) b->Arg(n);
  b->ArgName("poses")
      ->Unit(benchmark::kMicrosecond)
      ->Repetitions(kRepetitions)
      ->MinTime(kMinTimeS)
      ->ComputeStatistics("min", Fastest)
      ->ReportAggregatesOnly(true)
      ->Complexity(benchmark::oN);
}

BENCHMARK(BM_ClosedForm)->Apply(PoseCounts);
BENCHMARK(BM_RobustWithCovariance)->Apply(PoseCounts);

// --- 8-pose micro-benchmarks: each loss, and the pairwise formulation.

void BM_Loss8(benchmark::State& state, LossType loss) {
  SolveOptions options;
  options.loss = loss;
  RunSolveLoop(state, CachedSyntheticProblem(8), options);
}

void BM_Pairwise8(benchmark::State& state, LossType loss) {
  SolveOptions options;
  options.formulation = Formulation::kPairwise;
  options.loss = loss;
  RunSolveLoop(state, CachedSyntheticProblem(8), options);
}

void Micro(benchmark::internal::Benchmark* b) {
  b->Unit(benchmark::kMicrosecond)
      ->Repetitions(3)
      ->MinTime(0.05)
      ->ReportAggregatesOnly(true);
}

BENCHMARK_CAPTURE(BM_Loss8, none, LossType::kNone)->Apply(Micro);
BENCHMARK_CAPTURE(BM_Loss8, huber, LossType::kHuber)->Apply(Micro);
BENCHMARK_CAPTURE(BM_Loss8, cauchy, LossType::kCauchy)->Apply(Micro);
BENCHMARK_CAPTURE(BM_Loss8, soft_l1, LossType::kSoftL1)->Apply(Micro);
BENCHMARK_CAPTURE(BM_Loss8, tukey, LossType::kTukey)->Apply(Micro);
BENCHMARK_CAPTURE(BM_Pairwise8, none, LossType::kNone)->Apply(Micro);
BENCHMARK_CAPTURE(BM_Pairwise8, cauchy, LossType::kCauchy)->Apply(Micro);

// --- long_stream.csv: one 20,000-pose problem, 2% outliers.

struct LoadedProblem {
  Problem problem;
  SolveOptions options;
  std::string error;  // non-empty: could not be loaded
};

LoadedProblem LoadSingleProblem(const std::string& path) {
  LoadedProblem loaded;
  absl::StatusOr<ApproachLog> log = ReadApproachLog(path);
  if (!log.ok()) {
    loaded.error = std::string(log.status().message());
    return loaded;
  }
  if (log->problems.size() != 1 || !log->problems[0].errors.empty()) {
    loaded.error = path + ": expected one problem without bad rows";
    return loaded;
  }
  const absl::Status status =
      FromProto(log->problems[0].problem, &loaded.problem, &loaded.options);
  if (!status.ok()) loaded.error = std::string(status.message());
  return loaded;
}

const LoadedProblem& LongStream() {
  static const auto* loaded =
      new LoadedProblem(LoadSingleProblem(DatasetPath("long_stream.csv")));
  return *loaded;
}

void BM_LongStream(benchmark::State& state, LossType loss) {
  const LoadedProblem& loaded = LongStream();
  if (!loaded.error.empty()) {
    state.SkipWithError(loaded.error.c_str());
    return;
  }
  // The options the CLI would use (none set in the log: the defaults), with
  // the loss of this case.
  SolveOptions options = loaded.options;
  options.loss = loss;
  RunSolveLoop(state, loaded.problem, options);
}

void BM_LongStreamRead(benchmark::State& state) {
  const std::string path = DatasetPath("long_stream.csv");
  for (auto _ : state) {
    absl::StatusOr<ApproachLog> log = ReadApproachLog(path);
    if (!log.ok()) {
      state.SkipWithError(std::string(log.status().message()).c_str());
      break;
    }
    benchmark::DoNotOptimize(log->row_count);
  }
}

void LongCase(benchmark::internal::Benchmark* b) {
  b->Unit(benchmark::kMillisecond)
      ->Repetitions(kRepetitions)
      ->MinTime(kMinTimeS)
      ->ComputeStatistics("min", Fastest)
      ->ReportAggregatesOnly(true);
}

BENCHMARK_CAPTURE(BM_LongStream, closed_form, LossType::kNone)->Apply(LongCase);
BENCHMARK_CAPTURE(BM_LongStream, robust, LossType::kCauchy)->Apply(LongCase);
BENCHMARK(BM_LongStreamRead)->Apply(LongCase);

// --- The tool frame (stage 2): a 6D frame from 6 rows (ABB elongator:
// 4 approaches, axis+z, axis+x) beside the TCP-only solve of its 4
// approach rows, both under the default Cauchy loss.
//   build/benchmarks/tcpcal_benchmarks --benchmark_filter='BM_Frame6D'

Problem FrameLogProblem(bool approach_rows_only) {
  absl::StatusOr<ApproachLog> log =
      ReadApproachLog(DatasetPath("frame/abb_elongator.csv"));
  Problem problem;
  SolveOptions options;
  if (!log.ok() || log->problems.empty() ||
      !FromProto(log->problems[0].problem, &problem, &options).ok()) {
    return problem;
  }
  if (approach_rows_only) {
    std::vector<FlangePose> touches;
    for (const FlangePose& p : problem.poses) {
      if (p.role == PoseRole::kTool) touches.push_back(p);
    }
    problem.poses = touches;
  }
  return problem;
}

void BM_Frame6D(benchmark::State& state, bool approach_rows_only) {
  const Problem problem = FrameLogProblem(approach_rows_only);
  if (problem.poses.empty()) {
    state.SkipWithError("cannot read datasets/frame/abb_elongator.csv");
    return;
  }
  const SolveOptions options;
  for (auto _ : state) {
    SolveResult r = Solve(problem, options);
    benchmark::DoNotOptimize(r.tcp_in_flange);
  }
  state.counters["rows"] = static_cast<double>(problem.poses.size());
}

BENCHMARK_CAPTURE(BM_Frame6D, six_rows, false)->Apply(Micro);
BENCHMARK_CAPTURE(BM_Frame6D, approach_rows_only, true)->Apply(Micro);

// --- fleet.csv end to end through the CLI, in process.

void BM_FleetReadOnly(benchmark::State& state) {
  const std::string path = DatasetPath("fleet.csv");
  for (auto _ : state) {
    absl::StatusOr<ApproachLog> log = ReadApproachLog(path);
    if (!log.ok()) {
      state.SkipWithError(std::string(log.status().message()).c_str());
      break;
    }
    benchmark::DoNotOptimize(log->problems.size());
  }
}

// The solve alone: the log read and turned into a request once, then
// SolveBatch on all cores (what RunCli does between reading and printing).
void BM_FleetSolveBatch(benchmark::State& state) {
  absl::StatusOr<ApproachLog> log = ReadApproachLog(DatasetPath("fleet.csv"));
  if (!log.ok()) {
    state.SkipWithError(std::string(log.status().message()).c_str());
    return;
  }
  v1::BatchRequest request;
  for (LogProblem& p : log->problems) {
    *request.add_problems() = std::move(p.problem);
  }
  for (auto _ : state) {
    v1::BatchResponse response = SolveBatch(request);
    benchmark::DoNotOptimize(response.results_size());
  }
  state.counters["problems"] = request.problems_size();
}

// The printing alone: the solved fleet's response rendered as JSON.
void BM_FleetToJson(benchmark::State& state) {
  absl::StatusOr<ApproachLog> log = ReadApproachLog(DatasetPath("fleet.csv"));
  if (!log.ok()) {
    state.SkipWithError(std::string(log.status().message()).c_str());
    return;
  }
  v1::BatchRequest request;
  for (LogProblem& p : log->problems) {
    *request.add_problems() = std::move(p.problem);
  }
  const v1::BatchResponse response = SolveBatch(request);
  for (auto _ : state) {
    std::string json = ToJson(response);
    benchmark::DoNotOptimize(json.data());
  }
}

// threads: the --threads value (0: all cores, the CLI default); file: the
// fleet log (fleet.csv: 300 TCP problems; frame/frame_fleet.csv: 120 tool
// frames).
void BM_FleetEndToEnd(benchmark::State& state, int threads,
                      const char* file = "fleet.csv") {
  const std::vector<std::string> args = {
      "solve",          "--format",  "json",
      "--quiet",        "--threads", std::to_string(threads),
      DatasetPath(file)};
  {
    std::ostringstream out, err;
    const int code = RunCli(args, out, err);
    if (code == kExitRefused || out.str().empty()) {
      state.SkipWithError(("tcpcal solve failed: " + err.str()).c_str());
      return;
    }
    state.counters["exit_code"] = code;
    state.counters["json_bytes"] = static_cast<double>(out.str().size());
  }
  for (auto _ : state) {
    std::ostringstream out, err;
    benchmark::DoNotOptimize(RunCli(args, out, err));
    benchmark::DoNotOptimize(out.tellp());
  }
}

void FleetCase(benchmark::internal::Benchmark* b) {
  // Wall time: the solve runs on worker threads.
  b->Unit(benchmark::kMillisecond)
      ->UseRealTime()
      ->Repetitions(kRepetitions)
      ->MinTime(kMinTimeS)
      ->ComputeStatistics("min", Fastest)
      ->ReportAggregatesOnly(true);
}

BENCHMARK(BM_FleetReadOnly)->Apply(FleetCase);
BENCHMARK(BM_FleetSolveBatch)->Apply(FleetCase);
BENCHMARK(BM_FleetToJson)->Apply(FleetCase);
BENCHMARK_CAPTURE(BM_FleetEndToEnd, all_cores, 0)->Apply(FleetCase);
BENCHMARK_CAPTURE(BM_FleetEndToEnd, one_thread, 1)->Apply(FleetCase);
BENCHMARK_CAPTURE(BM_FleetEndToEnd, frame_fleet_all_cores, 0,
                  "frame/frame_fleet.csv")
    ->Apply(FleetCase);
BENCHMARK_CAPTURE(BM_FleetEndToEnd, frame_fleet_one_thread, 1,
                  "frame/frame_fleet.csv")
    ->Apply(FleetCase);

}  // namespace
}  // namespace tcpcal
