// tcpcal-server on loopback, each call measured beside an echo of the same
// payload in the same run, so that the service's cost over bare gRPC reads
// as a ratio:
//
//   build/benchmarks/tcpcal_rpc_benchmarks
//
// The server runs in this process (its own threads, a real TCP socket on
// 127.0.0.1, a real SQLite file and its per-call log lines in a temporary
// folder, removed at the end); every client has a channel of
// its own. Unary cases report latency percentiles (p50_us, p90_us, p99_us)
// besides the mean; stream cases report problems per second.
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <memory>
#include <vector>

#include "client/client.h"
#include "engine/convert.h"
#include "glog/logging.h"
#include "io/robot_model_file.h"
#include "server/server.h"
#include "solver/kinematics.h"
#include "tests/support/temp_dir.h"

namespace tcpcal {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct Env {
  std::unique_ptr<Server> server;
  // Eight-pose problems: windows of eight of the twelve poses of
  // twelve_noisy.csv, so consecutive requests differ.
  std::vector<v1::CalibrateRequest> eight;
  // joints_ur5e.csv as a cell sends it (joints and the name of a model kept
  // in the server's library), and the same poses as flange poses.
  v1::CalibrateRequest joints;
  v1::CalibrateRequest joint_poses;
};

// The flange poses of a joint-angle problem, by the model's kinematics.
v1::Problem AsFlangePoses(const v1::Problem& joints,
                          const v1::RobotModel& model) {
  KinematicChain chain;
  if (!ChainFromProto(model, &chain).ok()) std::exit(1);
  v1::Problem poses = joints;
  poses.clear_robot_model_name();
  for (v1::Pose& pose : *poses.mutable_poses()) {
    std::vector<double> q(chain.joints.size());
    if (!ModelJointValues(chain, pose.joints().data(), pose.joints_size(),
                          q.data())) {
      std::exit(1);
    }
    Eigen::Matrix3d rotation;
    Eigen::Vector3d position;
    ForwardKinematics(chain, q.data(), &rotation, &position);
    const Eigen::Quaterniond quaternion(rotation);
    pose.clear_joints();
    pose.mutable_position()->set_x(position.x());
    pose.mutable_position()->set_y(position.y());
    pose.mutable_position()->set_z(position.z());
    pose.mutable_quaternion()->set_w(quaternion.w());
    pose.mutable_quaternion()->set_x(quaternion.x());
    pose.mutable_quaternion()->set_y(quaternion.y());
    pose.mutable_quaternion()->set_z(quaternion.z());
  }
  return poses;
}

// The run's folder (set by main) and its environment, made on first use.
fs::path scratch_dir;
Env* env = nullptr;

Env& GetEnv() {
  if (env == nullptr) {
    auto* e = new Env();
    ServerConfig config;
    config.listen = "127.0.0.1:0";
    config.db_path = (scratch_dir / "tools.db").string();
    config.echo = true;  // the baseline of every case
    absl::StatusOr<std::unique_ptr<Server>> server = Server::Start(config);
    if (!server.ok()) {
      std::fprintf(stderr, "cannot start the server: %s\n",
                   server.status().ToString().c_str());
      std::exit(1);
    }
    e->server = *std::move(server);
    const std::string twelve_path =
        std::string(TCPCAL_DATASETS_DIR) + "/twelve_noisy.csv";
    absl::StatusOr<LogRequests> log = ReadLogRequests(twelve_path);
    if (!log.ok() || log->requests.empty()) {
      std::fprintf(stderr, "cannot read %s: %s\n", twelve_path.c_str(),
                   log.ok() ? "no problem in it"
                            : std::string(log.status().message()).c_str());
      std::exit(1);
    }
    const v1::Problem& twelve = log->requests[0].problem();
    for (int offset = 0; offset < twelve.poses_size(); ++offset) {
      v1::CalibrateRequest& request = e->eight.emplace_back();
      *request.mutable_problem() = twelve;
      request.mutable_problem()->clear_poses();
      for (int k = 0; k < 8; ++k) {
        *request.mutable_problem()->add_poses() =
            twelve.poses((offset + k) % twelve.poses_size());
      }
    }
    const std::string joints_dir = std::string(TCPCAL_DATASETS_DIR) + "/joints";
    absl::StatusOr<LogRequests> joint_log =
        ReadLogRequests(joints_dir + "/joints_ur5e.csv");
    absl::StatusOr<v1::RobotModel> model =
        ReadRobotModelFile(joints_dir + "/robots/ur5e.dh.json");
    ClientOptions options;
    options.address = e->server->address();
    if (!joint_log.ok() || joint_log->requests.empty() || !model.ok() ||
        !Client(options).SaveRobotModel("ur5e", *model).ok()) {
      std::fprintf(stderr,
                   "cannot set up the joint-angle case from %s/joints_ur5e.csv "
                   "and %s/robots/ur5e.dh.json\n",
                   joints_dir.c_str(), joints_dir.c_str());
      std::exit(1);
    }
    e->joints = joint_log->requests[0];
    e->joints.mutable_problem()->set_robot_model_name("ur5e");
    *e->joint_poses.mutable_problem() =
        AsFlangePoses(e->joints.problem(), *model);
    env = e;
  }
  return *env;
}

// Stops the server, if one was started, before its folder goes.
void StopEnv() {
  if (env == nullptr) return;
  env->server->Shutdown(std::chrono::seconds(5));
  delete env;
  env = nullptr;
}

Client MakeClient() {
  ClientOptions options;
  options.address = GetEnv().server->address();
  return Client(options);
}

void Percentiles(benchmark::State& state, std::vector<double>& us) {
  if (us.empty()) return;
  std::sort(us.begin(), us.end());
  auto at = [&](double q) {
    return us[std::min(us.size() - 1, static_cast<size_t>(q * us.size()))];
  };
  const auto avg = benchmark::Counter::kAvgThreads;
  state.counters["p50_us"] = benchmark::Counter(at(0.50), avg);
  state.counters["p90_us"] = benchmark::Counter(at(0.90), avg);
  state.counters["p99_us"] = benchmark::Counter(at(0.99), avg);
}

// One 8-pose problem per call: Calibrate (robust solve with covariance)
// against Echo of the same request.
template <bool kEcho>
void BM_Unary(benchmark::State& state) {
  Env& env = GetEnv();
  Client client = MakeClient();
  std::vector<double> us;
  us.reserve(1 << 16);
  size_t i = 0;
  for (auto _ : state) {
    const v1::CalibrateRequest& request = env.eight[i++ % env.eight.size()];
    const Clock::time_point start = Clock::now();
    const bool ok =
        kEcho ? client.Echo(request).ok() : client.Calibrate(request).ok();
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - start)
                     .count());
    if (!ok) {
      state.SkipWithError("call failed");
      break;
    }
  }
  Percentiles(state, us);
  state.SetItemsProcessed(state.iterations());
}

// range(0) eight-pose problems through one stream per client thread:
// CalibrateBatch against EchoBatch of the same requests.
template <bool kEcho>
void BM_Stream(benchmark::State& state) {
  Env& env = GetEnv();
  Client client = MakeClient();
  std::vector<v1::CalibrateRequest> requests;
  for (int64_t i = 0; i < state.range(0); ++i) {
    requests.push_back(env.eight[i % env.eight.size()]);
  }
  int64_t answered = 0;
  for (auto _ : state) {
    const absl::Status status =
        kEcho ? client.EchoBatch(requests)
              : client.CalibrateBatch(
                    requests, [&](int64_t, v1::CalibrateResponse&& response) {
                      answered += response.result().status() == v1::STATUS_OK;
                    });
    if (!status.ok()) {
      state.SkipWithError(status.ToString().c_str());
      break;
    }
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

// joints_ur5e.csv through the server: the cell's way (joints and a model
// name, forward kinematics on the server) against the same poses sent as
// flange poses.
template <bool kJoints>
void BM_JointLog(benchmark::State& state) {
  Env& env = GetEnv();
  Client client = MakeClient();
  const std::vector<v1::CalibrateRequest> requests(
      state.range(0), kJoints ? env.joints : env.joint_poses);
  for (auto _ : state) {
    int ok = 0;
    const absl::Status status = client.CalibrateBatch(
        requests, [&](int64_t, v1::CalibrateResponse&& response) {
          ok += response.result().status() == v1::STATUS_OK;
        });
    if (!status.ok() || ok != state.range(0)) {
      state.SkipWithError("not every problem solved");
      break;
    }
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

BENCHMARK_TEMPLATE(BM_JointLog, true)
    ->Name("BM_JointLogByModelName")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Arg(5000);
BENCHMARK_TEMPLATE(BM_JointLog, false)
    ->Name("BM_JointLogAsFlangePoses")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Arg(5000);

BENCHMARK_TEMPLATE(BM_Unary, true)
    ->Name("BM_EchoUnary")
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond)
    ->Threads(1)
    ->Threads(8);
BENCHMARK_TEMPLATE(BM_Unary, false)
    ->Name("BM_CalibrateUnary")
    ->UseRealTime()
    ->Unit(benchmark::kMicrosecond)
    ->Threads(1)
    ->Threads(8);
// 20,000 problems from one client; 2,500 from each of 8 clients at once.
BENCHMARK_TEMPLATE(BM_Stream, true)
    ->Name("BM_EchoBatch")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Args({20000})
    ->Threads(1);
BENCHMARK_TEMPLATE(BM_Stream, false)
    ->Name("BM_CalibrateBatch")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Args({20000})
    ->Threads(1);
BENCHMARK_TEMPLATE(BM_Stream, true)
    ->Name("BM_EchoBatch")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Args({2500})
    ->Threads(8);
BENCHMARK_TEMPLATE(BM_Stream, false)
    ->Name("BM_CalibrateBatch")
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Args({2500})
    ->Threads(8);

}  // namespace
}  // namespace tcpcal

int main(int argc, char** argv) {
  tcpcal::testing::ScopedTempDir scratch("tcpcal-rpc-benchmark");
  if (!scratch.ok()) {
    std::fprintf(stderr, "%s\n", scratch.error().c_str());
    return 1;
  }
  tcpcal::scratch_dir = scratch.path();
  // The server logs one line per call, as in production: to files in the
  // run's folder, not to the terminal.
  FLAGS_log_dir = scratch.path().string();
  // As tcpcal-server does: no stat(2) of the zone file per log line.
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
