// tcpcal-replicas-bench: saves and solves through several tcpcal-server
// replicas on one PostgreSQL database, beside one server on its SQLite
// file. Starts everything itself: a PostgreSQL server (initdb into a
// temporary folder, fsync on: PostgreSQL's defaults, as durable as SQLite's
// synchronous=FULL), the replicas as processes, and the clients as threads
// of this process, each with a channel of its own balancing over every
// replica (round_robin, health checking), as tcpcal::Client does.
//
// Cases (--cases, comma-separated; all by default):
//   save_pg_3         SaveTool from --clients clients through 3 replicas,
//                     each client its own tool
//   save_pg_3_shared  the same, every client saving one shared tool
//   save_pg_1         the same as save_pg_3 through one replica
//   save_sqlite_1     SaveTool from --clients clients through one server
//                     on SQLite, each client its own tool
//   solve_pg_1        unary Calibrate (fleet.csv's 6-pose problems, no
//                     save) through one replica
//   solve_pg_3        the same through 3 replicas
// Each case runs for --seconds after a warm-up; printed as a Markdown
// table (calls/s, latency p50 and p99 per call), and written as JSON to
// --out when given.
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "client/client.h"
#include "gflags/gflags.h"
#include "tests/support/postgres_cluster.h"
#include "tests/support/server_process.h"
#include "tests/support/temp_dir.h"

DEFINE_int32(clients, 8, "client threads, each with a channel of its own");
DEFINE_double(seconds, 5.0, "measured duration of each case");
DEFINE_double(warmup_seconds, 0.5, "unmeasured calls before each case");
DEFINE_string(cases,
              "save_pg_3,save_pg_3_shared,save_pg_1,save_sqlite_1,"
              "solve_pg_1,solve_pg_3",
              "cases to run, comma-separated (see the file's comment)");
DEFINE_string(server_binary, "",
              "tcpcal-server to start (empty: ../server/tcpcal-server beside "
              "this binary)");
DEFINE_string(datasets, TCPCAL_DATASETS_DIR,
              "the project's datasets (fleet.csv is solved)");
DEFINE_string(out, "", "write the figures as JSON to this file");

namespace tcpcal {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct Case {
  std::string name;
  bool postgres = true;
  int replicas = 1;
  bool save = true;
  bool shared_tool = false;
};

struct Figures {
  std::string name;
  int replicas = 0;
  std::string store;
  std::string call;
  int64_t calls = 0;
  int64_t errors = 0;
  double seconds = 0;
  double per_second = 0;
  double p50_us = 0;
  double p99_us = 0;
};

double Percentile(std::vector<double>& v, double p) {
  if (v.empty()) return 0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(p * v.size()));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

std::string LoadAverage() {
  std::ifstream in("/proc/loadavg");
  std::string one, five, fifteen;
  in >> one >> five >> fifteen;
  return one + " " + five + " " + fifteen;
}

// Runs one case against replicas already started; the clients' calls for
// warmup + seconds, the measured ones after the warm-up.
Figures Run(const Case& c, const std::string& target,
            const std::vector<v1::CalibrateRequest>& problems) {
  std::atomic<bool> measuring{false};
  std::atomic<bool> stop{false};
  std::mutex mu;
  std::vector<double> latencies_us;
  int64_t errors = 0;
  std::vector<std::thread> threads;
  for (int k = 0; k < FLAGS_clients; ++k) {
    threads.emplace_back([&, k] {
      ClientOptions options;
      options.address = target;
      Client client(options);
      (void)client.WaitForReady(std::chrono::seconds(30));
      std::vector<double> mine;
      int64_t failed = 0;
      for (int64_t i = 0; !stop.load(); ++i) {
        const auto start = Clock::now();
        bool ok = false;
        if (c.save) {
          v1::SaveToolRequest request;
          v1::ToolRecord* r = request.mutable_record();
          r->set_robot("bench");
          r->set_tool(c.shared_tool ? "shared" : "tool" + std::to_string(k));
          r->set_kind(v1::RECORD_KIND_CAD);
          r->mutable_tcp()->set_x(k);
          r->mutable_tcp()->set_y(0.001 * (i % 1000));
          r->mutable_tcp()->set_z(100);
          ok = client.SaveTool(request).ok();
        } else {
          ok = client.Calibrate(problems[(k * 37 + i) % problems.size()]).ok();
        }
        const double us =
            std::chrono::duration<double, std::micro>(Clock::now() - start)
                .count();
        if (!measuring.load()) continue;
        if (ok) {
          mine.push_back(us);
        } else {
          ++failed;
        }
      }
      std::lock_guard<std::mutex> lock(mu);
      latencies_us.insert(latencies_us.end(), mine.begin(), mine.end());
      errors += failed;
    });
  }
  std::this_thread::sleep_for(
      std::chrono::duration<double>(FLAGS_warmup_seconds));
  measuring = true;
  const auto start = Clock::now();
  std::this_thread::sleep_for(std::chrono::duration<double>(FLAGS_seconds));
  measuring = false;
  const double seconds =
      std::chrono::duration<double>(Clock::now() - start).count();
  stop = true;
  for (std::thread& t : threads) t.join();
  Figures f;
  f.name = c.name;
  f.replicas = c.replicas;
  f.store = c.postgres ? "PostgreSQL" : "SQLite";
  f.call = c.save ? (c.shared_tool ? "SaveTool, one shared tool"
                                   : "SaveTool, a tool per client")
                  : "Calibrate (6 poses, no save)";
  f.calls = static_cast<int64_t>(latencies_us.size());
  f.errors = errors;
  f.seconds = seconds;
  f.per_second = f.calls / seconds;
  f.p50_us = Percentile(latencies_us, 0.50);
  f.p99_us = Percentile(latencies_us, 0.99);
  return f;
}

int Main() {
  std::string server_binary = FLAGS_server_binary;
  if (server_binary.empty()) {
    std::error_code ec;
    const fs::path self = fs::read_symlink("/proc/self/exe", ec);
    server_binary = (self.parent_path() / ".." / "server" / "tcpcal-server")
                        .lexically_normal()
                        .string();
  }
  if (access(server_binary.c_str(), X_OK) != 0) {
    std::fprintf(stderr,
                 "tcpcal-replicas-bench: no tcpcal-server at %s (build it, "
                 "or give --server_binary)\n",
                 server_binary.c_str());
    return 2;
  }
  const std::vector<std::string> names = absl::StrSplit(FLAGS_cases, ',');
  const std::vector<Case> known = {
      {"save_pg_3", true, 3, true, false},
      {"save_pg_3_shared", true, 3, true, true},
      {"save_pg_1", true, 1, true, false},
      {"save_sqlite_1", false, 1, true, false},
      {"solve_pg_1", true, 1, false, false},
      {"solve_pg_3", true, 3, false, false},
  };
  std::vector<Case> cases;
  for (const std::string& name : names) {
    auto it = std::find_if(known.begin(), known.end(),
                           [&](const Case& c) { return c.name == name; });
    if (it == known.end()) {
      std::fprintf(stderr, "tcpcal-replicas-bench: unknown case '%s'\n",
                   name.c_str());
      return 2;
    }
    cases.push_back(*it);
  }
  absl::StatusOr<LogRequests> log =
      ReadLogRequests((fs::path(FLAGS_datasets) / "fleet.csv").string());
  if (!log.ok()) {
    std::fprintf(stderr, "tcpcal-replicas-bench: %s\n",
                 std::string(log.status().message()).c_str());
    return 2;
  }
  const std::vector<v1::CalibrateRequest>& problems = log->requests;

  testing::ScopedTempDir dir("tcpcal-replicas-bench");
  if (!dir.ok()) {
    std::fprintf(stderr, "tcpcal-replicas-bench: %s\n", dir.error().c_str());
    return 1;
  }
  std::unique_ptr<testing::PostgresCluster> cluster;
  const std::string load_before = LoadAverage();
  std::vector<Figures> results;
  int run = 0;
  for (const Case& c : cases) {
    // The server makes no folder but its default var/.
    fs::create_directories(dir.path() / ("sqlite" + std::to_string(run)));
    std::string db =
        (dir.path() / ("sqlite" + std::to_string(run)) / "tools.db").string();
    if (c.postgres) {
      if (!cluster) {
        testing::PostgresClusterOptions options;
        options.durable = true;
        cluster = std::make_unique<testing::PostgresCluster>(options);
        if (!cluster->ok()) {
          std::fprintf(stderr, "tcpcal-replicas-bench: %s\n",
                       cluster->error().c_str());
          return 1;
        }
      }
      std::string error;
      const std::string schema = cluster->CreateSchema(c.name, &error);
      if (schema.empty()) {
        std::fprintf(stderr, "tcpcal-replicas-bench: %s\n", error.c_str());
        return 1;
      }
      db = cluster->Uri(schema);
    }
    std::vector<std::unique_ptr<testing::ServerProcess>> replicas;
    std::vector<std::string> addresses;
    for (int i = 0; i < c.replicas; ++i) {
      const fs::path replica_dir =
          dir.path() / (c.name + "-" + std::to_string(i));
      fs::create_directories(replica_dir);
      replicas.push_back(std::make_unique<testing::ServerProcess>(
          server_binary, replica_dir, std::vector<std::string>{"--db=" + db}));
      if (!replicas.back()->started()) {
        std::fprintf(stderr, "tcpcal-replicas-bench: %s\n",
                     replicas.back()->error().c_str());
        return 1;
      }
      addresses.push_back(replicas.back()->address());
    }
    std::fprintf(stderr, "tcpcal-replicas-bench: %s ...\n", c.name.c_str());
    results.push_back(Run(c, absl::StrJoin(addresses, ","), problems));
    for (auto& r : replicas) r->Stop();
    ++run;
  }
  const std::string load_after = LoadAverage();

  std::printf(
      "| case | store | replicas | call | calls/s | p50 µs | p99 µs | "
      "errors |\n|---|---|---|---|---|---|---|---|\n");
  for (const Figures& f : results) {
    std::printf("| `%s` | %s | %d | %s | %.0f | %.0f | %.0f | %lld |\n",
                f.name.c_str(), f.store.c_str(), f.replicas, f.call.c_str(),
                f.per_second, f.p50_us, f.p99_us,
                static_cast<long long>(f.errors));
  }
  std::printf(
      "\n%d clients, %.1f s a case; load average %s before, %s "
      "after; %u hardware threads\n",
      FLAGS_clients, FLAGS_seconds, load_before.c_str(), load_after.c_str(),
      std::thread::hardware_concurrency());
  if (!FLAGS_out.empty()) {
    std::ofstream out(FLAGS_out);
    out << "{\n  \"clients\": " << FLAGS_clients
        << ",\n  \"seconds_per_case\": " << FLAGS_seconds
        << ",\n  \"load_average_before\": \"" << load_before
        << "\",\n  \"load_average_after\": \"" << load_after
        << "\",\n  \"cases\": [\n";
    for (size_t i = 0; i < results.size(); ++i) {
      const Figures& f = results[i];
      out << absl::StrFormat(
          "    {\"name\": \"%s\", \"store\": \"%s\", \"replicas\": %d, "
          "\"call\": \"%s\", \"calls\": %d, \"errors\": %d, \"seconds\": "
          "%.3f, \"calls_per_second\": %.1f, \"p50_us\": %.1f, \"p99_us\": "
          "%.1f}%s\n",
          f.name, f.store, f.replicas, f.call, f.calls, f.errors, f.seconds,
          f.per_second, f.p50_us, f.p99_us, i + 1 < results.size() ? "," : "");
    }
    out << "  ]\n}\n";
    if (!out) {
      std::fprintf(stderr, "tcpcal-replicas-bench: cannot write %s\n",
                   FLAGS_out.c_str());
      return 1;
    }
  }
  int64_t errors = 0;
  for (const Figures& f : results) errors += f.errors;
  return errors == 0 ? 0 : 1;
}

}  // namespace
}  // namespace tcpcal

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "tcpcal-replicas-bench [flags]: saves and solves through tcpcal-server "
      "replicas on one PostgreSQL database, beside one server on SQLite "
      "(starts the database and the servers itself)");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  if (FLAGS_clients < 1 || !(FLAGS_seconds > 0)) {
    std::fprintf(stderr,
                 "tcpcal-replicas-bench: --clients >= 1, --seconds "
                 "> 0\n");
    return 2;
  }
  return tcpcal::Main();
}
