// Several tcpcal-server processes on one PostgreSQL database, and clients
// balancing over them: a replica killed with SIGKILL in the middle of eight
// clients' saves and restarted; retries on another replica; replicas that
// stop or turn NOT_SERVING are avoided (checked, not trusted); the
// database going away and coming back. Real processes, a real PostgreSQL
// server this binary starts (once, stopped at the end), real signals.
//
// No assertion is about time: waits are bounded, and how long the clients
// took to avoid a replica is printed (and recorded as a test property),
// not asserted.
#include <google/protobuf/util/message_differencer.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_join.h"
#include "client/client.h"
#include "standard/health.grpc.pb.h"
#include "tests/support/postgres_cluster.h"
#include "tests/support/server_process.h"
#include "tests/support/temp_dir.h"

namespace tcpcal {
namespace {

namespace fs = std::filesystem;
using google::protobuf::util::MessageDifferencer;
using Health = grpc::health::v1::HealthCheckResponse;
using Clock = std::chrono::steady_clock;
using testing::ServerProcess;

const fs::path kDatasets = fs::path(TCPCAL_DATASETS_DIR);

// The PostgreSQL server of this process: started by the first test,
// stopped after the last.
class PostgresEnvironment : public ::testing::Environment {
 public:
  static testing::PostgresCluster& Cluster() {
    if (!cluster_) cluster_ = std::make_unique<testing::PostgresCluster>();
    return *cluster_;
  }
  void TearDown() override { cluster_.reset(); }

 private:
  static std::unique_ptr<testing::PostgresCluster> cluster_;
};
std::unique_ptr<testing::PostgresCluster> PostgresEnvironment::cluster_;
::testing::Environment* const kPostgresEnvironment =
    ::testing::AddGlobalTestEnvironment(new PostgresEnvironment);

std::string TestName() {
  const ::testing::TestInfo* info =
      ::testing::UnitTest::GetInstance()->current_test_info();
  return std::string(info->test_suite_name()) + "." + info->name();
}

// The server's health (service ""), asked directly; UNKNOWN when it does
// not answer.
Health::ServingStatus HealthOf(const std::string& address) {
  auto stub = grpc::health::v1::Health::NewStub(
      grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(5));
  Health response;
  if (!stub->Check(&context, grpc::health::v1::HealthCheckRequest(), &response)
           .ok()) {
    return Health::UNKNOWN;
  }
  return response.status();
}

// Polls until the server's health is status; false after timeout.
bool AwaitHealth(const std::string& address, Health::ServingStatus status,
                 std::chrono::seconds timeout = std::chrono::seconds(30)) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    if (HealthOf(address) == status) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

v1::CalibrateRequest FourPoint(const std::string& robot,
                               const std::string& tool) {
  absl::StatusOr<LogRequests> log =
      ReadLogRequests((kDatasets / "four_point.csv").string());
  EXPECT_TRUE(log.ok()) << log.status();
  v1::CalibrateRequest request;
  if (!log.ok() || log->requests.empty()) return request;
  request = log->requests[0];
  request.mutable_problem()->set_robot(robot);
  request.mutable_problem()->set_tool(tool);
  return request;
}

v1::SaveToolRequest SaveOf(const std::string& robot, const std::string& tool,
                           double x, double y, const std::string& note) {
  v1::SaveToolRequest request;
  v1::ToolRecord* r = request.mutable_record();
  r->set_robot(robot);
  r->set_tool(tool);
  r->set_kind(v1::RECORD_KIND_CAD);
  r->mutable_tcp()->set_x(x);
  r->mutable_tcp()->set_y(y);
  r->mutable_tcp()->set_z(100);
  r->set_note(note);
  return request;
}

size_t Count(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos;
       at = text.find(what, at + what.size())) {
    ++n;
  }
  return n;
}

// Each test: a schema of its own on the cluster, replicas started in
// folders of their own (kept when the test fails, for their logs).
class ReplicasTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(tmp_.ok()) << tmp_.error();
    testing::PostgresCluster& cluster = PostgresEnvironment::Cluster();
    ASSERT_TRUE(cluster.ok()) << cluster.error();
    std::string error;
    schema_ = cluster.CreateSchema(TestName(), &error);
    ASSERT_FALSE(schema_.empty()) << error;
    uri_ = cluster.Uri(schema_);
  }
  void TearDown() override {
    if (HasFailure()) {
      tmp_.Keep();
      for (const auto& r : replicas_) {
        if (r) std::fprintf(stderr, "replica log: %s\n", r->log_path().c_str());
      }
    }
    replicas_.clear();
  }

  // Starts replica i (a new one, or again after it stopped, on the same
  // port) on db (default: this test's schema).
  ServerProcess& StartReplica(size_t i, const std::string& db = "",
                              const std::string& listen = "") {
    if (replicas_.size() <= i) replicas_.resize(i + 1);
    const fs::path dir = tmp_.path() / ("replica" + std::to_string(i) + "-" +
                                        std::to_string(++starts_));
    fs::create_directories(dir);
    std::vector<std::string> flags = {"--db=" + (db.empty() ? uri_ : db),
                                      "--threads=1",
                                      "--shutdown_grace_ms=2000"};
    if (!listen.empty()) flags.push_back("--listen=" + listen);
    replicas_[i] = std::make_unique<ServerProcess>(TCPCAL_SERVER, dir, flags);
    EXPECT_TRUE(replicas_[i]->started()) << replicas_[i]->error();
    return *replicas_[i];
  }

  // Every replica's address, comma-separated: the balanced target.
  std::string Target() const {
    std::vector<std::string> addresses;
    for (const auto& r : replicas_) addresses.push_back(r->address());
    return absl::StrJoin(addresses, ",");
  }

  static ClientOptions Options(const std::string& address) {
    ClientOptions options;
    options.address = address;
    options.timeout = std::chrono::milliseconds(20000);
    options.max_attempts = 8;
    options.initial_backoff = std::chrono::milliseconds(50);
    options.max_backoff = std::chrono::milliseconds(1000);
    return options;
  }

  testing::ScopedTempDir tmp_{"tcpcal-replicas-test-" + TestName()};
  std::string schema_;
  std::string uri_;
  std::vector<std::unique_ptr<ServerProcess>> replicas_;
  int starts_ = 0;
};

// The issue's test: three replicas on one database; eight clients, each
// balancing over all three, save shared and own tools (SaveTool, Calibrate
// with a save, CalibrateBatch with saves); replica 1 is SIGKILLed a third
// of the way and restarted two thirds of the way. Then: no call failed;
// every acknowledged save is in the library exactly once, as acknowledged;
// revisions 1..N per tool; each record drifts from the one before it.
TEST_F(ReplicasTest, EightClientsThreeReplicasOneKilledAndRestarted) {
  for (size_t i = 0; i < 3; ++i) ASSERT_TRUE(StartReplica(i).started());
  const std::string target = Target();
  const std::string killed_address = replicas_[1]->address();
  constexpr int kClients = 8;
  constexpr int kRounds = 24;
  // Acknowledged records; the saves each client made, by client.
  std::mutex mu;
  std::vector<v1::ToolRecord> acknowledged;
  std::atomic<int> count{0};
  std::atomic<int> failures{0};
  const v1::CalibrateRequest base = FourPoint("", "");
  auto tool_for = [](int c, int i) {
    return i % 2 == 0 ? "shared" + std::to_string(i / 2 % 2)
                      : "own" + std::to_string(c);
  };
  auto acknowledge = [&](const v1::ToolRecord& record) {
    std::lock_guard<std::mutex> lock(mu);
    acknowledged.push_back(record);
    count.fetch_add(1);
  };
  auto fail = [&](const std::string& what, const absl::Status& status) {
    ADD_FAILURE() << what << ": " << status;
    failures.fetch_add(1);
  };
  std::vector<std::thread> clients;
  for (int c = 0; c < kClients; ++c) {
    clients.emplace_back([&, c] {
      Client client(Options(target));
      for (int i = 0; i < kRounds; ++i) {
        const std::string note = std::to_string(c) + "/" + std::to_string(i);
        if (c < 4) {  // SaveTool
          absl::StatusOr<v1::ToolRecord> saved = client.SaveTool(
              SaveOf("cell", tool_for(c, i), c, i * 0.01, note));
          if (!saved.ok()) {
            fail("SaveTool " + note, saved.status());
            continue;
          }
          acknowledge(*saved);
        } else if (c < 6) {  // Calibrate with a save
          v1::CalibrateRequest request = base;
          request.mutable_problem()->set_robot("cell");
          request.mutable_problem()->set_tool(tool_for(c, i));
          request.mutable_save()->set_save(true);
          request.mutable_save()->set_note(note);
          absl::StatusOr<v1::CalibrateResponse> response =
              client.Calibrate(request);
          if (!response.ok()) {
            fail("Calibrate " + note, response.status());
            continue;
          }
          if (!response->save().saved()) {
            fail("Calibrate " + note,
                 absl::InternalError(response->save().reason()));
            continue;
          }
          acknowledge(response->save().record());
        } else {  // CalibrateBatch: three saves a stream
          if (i % 3 != 0) continue;
          std::vector<v1::CalibrateRequest> batch;
          for (int k = 0; k < 3; ++k) {
            v1::CalibrateRequest request = base;
            request.mutable_problem()->set_robot("cell");
            request.mutable_problem()->set_tool(tool_for(c, i + k));
            request.mutable_save()->set_save(true);
            request.mutable_save()->set_note(note + "/" + std::to_string(k));
            batch.push_back(request);
          }
          const absl::Status status = client.CalibrateBatch(
              batch, [&](int64_t, v1::CalibrateResponse&& response) {
                if (response.save().saved()) {
                  acknowledge(response.save().record());
                } else {
                  fail("CalibrateBatch " + note,
                       absl::InternalError(response.save().reason()));
                }
              });
          if (!status.ok()) fail("CalibrateBatch " + note, status);
        }
      }
    });
  }
  // 4 * 24 + 2 * 24 + 2 * 8 * 3 acknowledgements in all.
  const int total = 4 * kRounds + 2 * kRounds + 2 * (kRounds / 3) * 3;
  auto await_count = [&](int n) {
    const auto deadline = Clock::now() + std::chrono::seconds(120);
    while (count.load() < n && failures.load() == 0 &&
           Clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return count.load() >= n;
  };
  const bool third = await_count(total / 3);
  EXPECT_TRUE(third) << count.load() << " of " << total;
  ASSERT_TRUE(replicas_[1]->Signal(SIGKILL));
  EXPECT_EQ(replicas_[1]->Wait(std::chrono::seconds(30)), 128 + SIGKILL);
  const int at_kill = count.load();
  const bool two_thirds = await_count(2 * total / 3);
  EXPECT_TRUE(two_thirds) << count.load() << " of " << total;
  const int at_restart = count.load();
  const std::unique_ptr<ServerProcess> killed = std::move(replicas_[1]);
  ASSERT_TRUE(StartReplica(1, "", killed_address).started());
  EXPECT_EQ(replicas_[1]->address(), killed_address);
  for (std::thread& t : clients) t.join();
  std::printf(
      "[ replicas ] %d saves acknowledged: %d before the SIGKILL, "
      "%d before the restart\n",
      count.load(), at_kill, at_restart);
  ASSERT_EQ(failures.load(), 0);
  ASSERT_EQ(count.load(), total);

  // Each replica took saves (round_robin spread them), the killed one
  // before it died.
  EXPECT_GT(Count(replicas_[0]->log(), "saved revision") +
                Count(replicas_[0]->log(), "SaveTool cell/"),
            0u);
  EXPECT_GT(Count(killed->log(), "saved revision") +
                Count(killed->log(), "SaveTool cell/"),
            0u)
      << killed->log();
  EXPECT_GT(Count(replicas_[2]->log(), "saved revision") +
                Count(replicas_[2]->log(), "SaveTool cell/"),
            0u);

  // What the library holds, read through the balanced client.
  Client reader(Options(target));
  std::map<std::string, std::vector<v1::ToolRecord>> by_tool;
  for (const v1::ToolRecord& r : acknowledged) by_tool[r.tool()].push_back(r);
  size_t stored = 0;
  for (const auto& [tool, acked] : by_tool) {
    absl::StatusOr<std::vector<v1::ToolRecord>> history =
        reader.ToolHistory("cell", tool);
    ASSERT_TRUE(history.ok()) << history.status();
    stored += history->size();
    std::map<std::string, const v1::ToolRecord*> by_id;
    for (size_t i = 0; i < history->size(); ++i) {
      const v1::ToolRecord& r = (*history)[i];
      EXPECT_EQ(r.revision(), static_cast<int64_t>(i + 1)) << tool;
      EXPECT_FALSE(r.request_id().empty());
      EXPECT_TRUE(by_id.emplace(r.request_id(), &r).second)
          << tool << ": request id " << r.request_id() << " twice";
      ASSERT_TRUE(r.has_drift());
      EXPECT_EQ(r.drift().has_previous(), i > 0);
      if (i > 0) {
        const v1::ToolRecord& p = (*history)[i - 1];
        EXPECT_EQ(r.drift().previous_revision(), p.revision()) << tool;
        EXPECT_EQ(r.drift().delta_mm().x(), r.tcp().x() - p.tcp().x());
        EXPECT_EQ(r.drift().delta_mm().y(), r.tcp().y() - p.tcp().y());
        EXPECT_EQ(r.drift().delta_mm().z(), r.tcp().z() - p.tcp().z());
      }
    }
    // Every acknowledged save exactly once, as acknowledged.
    EXPECT_EQ(acked.size(), history->size()) << tool;
    for (const v1::ToolRecord& a : acked) {
      auto it = by_id.find(a.request_id());
      ASSERT_NE(it, by_id.end()) << tool << ": " << a.DebugString();
      EXPECT_TRUE(MessageDifferencer::Equals(*it->second, a))
          << a.DebugString();
    }
  }
  EXPECT_EQ(stored, static_cast<size_t>(total));

  // The restarted replica is back in the rotation: a fresh balanced
  // client's saves reach it within a bounded number of calls.
  const size_t before = Count(replicas_[1]->log(), "SaveTool");
  Client after(Options(target));
  int calls = 0;
  while (Count(replicas_[1]->log(), "SaveTool") == before && calls < 300) {
    ASSERT_TRUE(
        after.SaveTool(SaveOf("cell", "after", calls, 0, std::to_string(calls)))
            .ok());
    ++calls;
  }
  EXPECT_GT(Count(replicas_[1]->log(), "SaveTool"), before)
      << "no save reached the restarted replica in " << calls << " calls";
}

// A save retried on another replica under the same request id (its first
// answer lost, say) gets the first save's record; nothing is added.
TEST_F(ReplicasTest, ARetryOnAnotherReplicaReturnsTheFirstRecord) {
  ASSERT_TRUE(StartReplica(0).started());
  // The second replica connects with a password in its URI (trust
  // authentication ignores it): the log shows the URI without it.
  std::string with_password = uri_;
  with_password.replace(with_password.find("postgresql://"), 13,
                        "postgresql://tcpcal:hunter2@");
  ASSERT_TRUE(StartReplica(1, with_password).started());
  EXPECT_EQ(replicas_[1]->log().find("hunter2"), std::string::npos)
      << replicas_[1]->log();
  EXPECT_NE(replicas_[1]->log().find("postgresql://tcpcal:***@"),
            std::string::npos)
      << replicas_[1]->log();

  ClientOptions only0 = Options(replicas_[0]->address());
  only0.balance = false;
  ClientOptions only1 = Options(replicas_[1]->address());
  only1.balance = false;
  Client a(only0);
  Client b(only1);
  v1::SaveToolRequest save = SaveOf("r1", "t", 1, 2, "first");
  save.mutable_record()->set_request_id("retry-1");
  absl::StatusOr<v1::ToolRecord> first = a.SaveTool(save);
  ASSERT_TRUE(first.ok()) << first.status();
  absl::StatusOr<v1::ToolRecord> again = b.SaveTool(save);
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_TRUE(MessageDifferencer::Equals(*again, *first))
      << again->DebugString();

  // The same through Calibrate.
  v1::CalibrateRequest calibrate = FourPoint("r1", "u");
  calibrate.mutable_save()->set_save(true);
  calibrate.set_request_id("retry-2");
  absl::StatusOr<v1::CalibrateResponse> solved = a.Calibrate(calibrate);
  ASSERT_TRUE(solved.ok() && solved->save().saved()) << solved.status();
  absl::StatusOr<v1::CalibrateResponse> resolved = b.Calibrate(calibrate);
  ASSERT_TRUE(resolved.ok() && resolved->save().saved()) << resolved.status();
  EXPECT_TRUE(MessageDifferencer::Equals(resolved->save().record(),
                                         solved->save().record()));

  EXPECT_EQ(b.ToolHistory("r1", "t")->size(), 1u);
  EXPECT_EQ(a.ToolHistory("r1", "u")->size(), 1u);
  // And a deletion.
  absl::StatusOr<v1::ToolRecord> deleted = a.DeleteTool("r1", "t", "", "del-1");
  ASSERT_TRUE(deleted.ok()) << deleted.status();
  absl::StatusOr<v1::ToolRecord> redeleted =
      b.DeleteTool("r1", "t", "", "del-1");
  ASSERT_TRUE(redeleted.ok()) << redeleted.status();
  EXPECT_TRUE(MessageDifferencer::Equals(*redeleted, *deleted));
}

// Three replicas; one is stopped with SIGTERM (it says NOT_SERVING, then
// goes), another with SIGKILL (it just goes). A balanced client that does
// not retry (max_attempts 1) is then answered by the one left, every time:
// the stopped replicas are really out of the rotation.
TEST_F(ReplicasTest, ReplicasThatStopAreAvoided) {
  for (size_t i = 0; i < 3; ++i) ASSERT_TRUE(StartReplica(i).started());
  {
    Client saver(Options(Target()));
    ASSERT_TRUE(saver.SaveTool(SaveOf("r1", "t", 0, 0, "")).ok());
  }
  ClientOptions options = Options(Target());
  options.max_attempts = 1;
  Client client(options);
  for (int i = 0; i < 30; ++i) {  // all three in use
    ASSERT_TRUE(client.GetTool("r1", "t").ok());
  }
  for (const auto& [replica, signal] :
       std::vector<std::pair<size_t, int>>{{2, SIGTERM}, {1, SIGKILL}}) {
    const auto stopped = Clock::now();
    ASSERT_TRUE(replicas_[replica]->Signal(signal));
    // Until the client has noticed: a bounded number of calls, each of
    // which may fail once.
    int streak = 0;
    int calls = 0;
    int failed = 0;
    for (; streak < 20 && calls < 2000; ++calls) {
      if (client.GetTool("r1", "t").ok()) {
        ++streak;
      } else {
        streak = 0;
        ++failed;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    }
    const double seconds = SecondsSince(stopped);
    ASSERT_EQ(streak, 20) << "calls kept failing after replica " << replica
                          << " stopped";
    std::printf(
        "[ replicas ] replica %zu stopped by signal %d: %d calls "
        "failed, then 20 in a row answered, %.3f s after the "
        "signal\n",
        replica, signal, failed, seconds);
    RecordProperty("avoided_after_signal_" + std::to_string(signal) + "_ms",
                   static_cast<int>(seconds * 1000));
    // It has gone (SIGTERM: after the grace period, which the clients'
    // health watches keep waiting).
    EXPECT_EQ(replicas_[replica]->Wait(std::chrono::seconds(30)),
              signal == SIGTERM ? 0 : 128 + SIGKILL);
    const size_t served_before = Count(replicas_[0]->log(), "GetTool r1/t");
    for (int i = 0; i < 100; ++i) {
      absl::StatusOr<v1::ToolRecord> got = client.GetTool("r1", "t");
      ASSERT_TRUE(got.ok()) << "call " << i << ": " << got.status();
    }
    if (signal == SIGKILL) {  // replica 0 alone is left: it answered all
      EXPECT_EQ(Count(replicas_[0]->log(), "GetTool r1/t"),
                served_before + 100);
    }
  }
}

// A replica whose database is unreachable reports NOT_SERVING and gets no
// calls; when the database is back it is SERVING and gets calls again.
// Replica A serves this test's schema, which holds the tool; replica B a
// database of its own, which does not, so every answer says who gave it.
TEST_F(ReplicasTest, ANotServingReplicaIsAvoidedAndTakenBack) {
  testing::PostgresCluster& cluster = PostgresEnvironment::Cluster();
  ASSERT_EQ(cluster.Exec("CREATE DATABASE replica_b"), "");
  struct Drop {
    testing::PostgresCluster& cluster;
    ~Drop() {
      cluster.Exec("ALTER DATABASE replica_b WITH ALLOW_CONNECTIONS true");
      cluster.Exec("DROP DATABASE replica_b WITH (FORCE)");
    }
  } drop{cluster};
  std::string b_uri = cluster.Uri();
  b_uri.replace(b_uri.find("/postgres?"), 10, "/replica_b?");
  ASSERT_TRUE(StartReplica(0).started());
  ASSERT_TRUE(StartReplica(1, b_uri).started());
  const std::string b = replicas_[1]->address();
  {
    ClientOptions to_a = Options(replicas_[0]->address());
    to_a.balance = false;
    ASSERT_TRUE(Client(to_a).SaveTool(SaveOf("r1", "here", 0, 0, "")).ok());
  }
  ClientOptions options = Options(Target());
  options.max_attempts = 1;
  Client client(options);
  // From A: OK; from B: NOT_FOUND; anything else is a failure.
  auto ask = [&]() { return client.GetTool("r1", "here").status().code(); };
  int from_a = 0;
  int from_b = 0;
  for (int i = 0; i < 200 && (from_a < 5 || from_b < 5); ++i) {
    const absl::StatusCode code = ask();
    ASSERT_TRUE(code == absl::StatusCode::kOk ||
                code == absl::StatusCode::kNotFound)
        << absl::StatusCodeToString(code);
    (code == absl::StatusCode::kOk ? from_a : from_b)++;
  }
  ASSERT_GE(from_a, 5);
  ASSERT_GE(from_b, 5);

  // B's database goes away: its sessions are ended and no new ones let in.
  ASSERT_EQ(cluster.Exec("ALTER DATABASE replica_b WITH ALLOW_CONNECTIONS "
                         "false"),
            "");
  ASSERT_EQ(cluster.Exec("SELECT pg_terminate_backend(pid) FROM "
                         "pg_stat_activity WHERE datname = 'replica_b'"),
            "");
  const auto cut = Clock::now();
  ASSERT_TRUE(AwaitHealth(b, Health::NOT_SERVING)) << replicas_[1]->log();
  const double noticed = SecondsSince(cut);
  int streak = 0;
  int calls = 0;
  for (; streak < 20 && calls < 2000; ++calls) {
    if (ask() == absl::StatusCode::kOk) {
      ++streak;
    } else {
      streak = 0;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  ASSERT_EQ(streak, 20);
  const double avoided = SecondsSince(cut);
  std::printf(
      "[ replicas ] database of replica B cut: NOT_SERVING after "
      "%.3f s, avoided by the client after %.3f s\n",
      noticed, avoided);
  RecordProperty("not_serving_after_ms", static_cast<int>(noticed * 1000));
  RecordProperty("avoided_after_ms", static_cast<int>(avoided * 1000));
  for (int i = 0; i < 100; ++i) {
    ASSERT_EQ(ask(), absl::StatusCode::kOk) << "call " << i;
  }
  EXPECT_NE(replicas_[1]->log().find("NOT_SERVING until it is back"),
            std::string::npos)
      << replicas_[1]->log();

  // Back: SERVING again, by itself, and in the rotation again.
  ASSERT_EQ(cluster.Exec("ALTER DATABASE replica_b WITH ALLOW_CONNECTIONS "
                         "true"),
            "");
  ASSERT_TRUE(AwaitHealth(b, Health::SERVING)) << replicas_[1]->log();
  bool b_again = false;
  for (int i = 0; i < 2000 && !b_again; ++i) {
    const absl::StatusCode code = ask();
    b_again = code == absl::StatusCode::kNotFound;
    if (code != absl::StatusCode::kOk && !b_again) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
  EXPECT_TRUE(b_again) << "replica B got no call after it recovered";
}

// The database stops: a replica turns NOT_SERVING; solves without a save
// still work (asked directly: balance off), the calls that need the
// database are UNAVAILABLE, and a balancing client finds no healthy
// replica. The database comes back: SERVING again and saves work, with no
// revision lost to the failed ones.
TEST_F(ReplicasTest, TheDatabaseGoingAwayAndComingBack) {
  testing::PostgresCluster& cluster = PostgresEnvironment::Cluster();
  ASSERT_TRUE(StartReplica(0).started());
  const std::string address = replicas_[0]->address();
  ClientOptions direct = Options(address);
  direct.balance = false;
  direct.max_attempts = 1;
  Client client(direct);
  ClientOptions balanced_options = Options(address);
  balanced_options.max_attempts = 1;
  Client balanced(balanced_options);
  ASSERT_TRUE(client.SaveTool(SaveOf("r1", "t", 0, 0, "")).ok());
  ASSERT_EQ(HealthOf(address), Health::SERVING);

  ASSERT_TRUE(cluster.Stop());
  struct Restart {
    testing::PostgresCluster& cluster;
    ~Restart() { cluster.Start(); }
  } restart{cluster};
  ASSERT_TRUE(AwaitHealth(address, Health::NOT_SERVING)) << replicas_[0]->log();

  v1::CalibrateRequest solve = FourPoint("r1", "t");
  absl::StatusOr<v1::CalibrateResponse> solved = client.Calibrate(solve);
  ASSERT_TRUE(solved.ok()) << solved.status();
  EXPECT_EQ(solved->result().status(), v1::STATUS_OK);

  v1::CalibrateRequest save = solve;
  save.mutable_save()->set_save(true);
  absl::StatusOr<v1::CalibrateResponse> unsaved = client.Calibrate(save);
  EXPECT_EQ(unsaved.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_NE(unsaved.status().message().find("not saved: tool library"),
            std::string::npos)
      << unsaved.status();
  const absl::Status batch = client.CalibrateBatch(
      {solve, save}, [](int64_t, v1::CalibrateResponse&&) {});
  EXPECT_EQ(batch.code(), absl::StatusCode::kUnavailable) << batch;
  EXPECT_EQ(client.GetTool("r1", "t").status().code(),
            absl::StatusCode::kUnavailable);
  EXPECT_EQ(client.SaveTool(SaveOf("r1", "t", 1, 0, "")).status().code(),
            absl::StatusCode::kUnavailable);
  EXPECT_EQ(client.ListTools().status().code(), absl::StatusCode::kUnavailable);
  // The balancing client leaves a NOT_SERVING replica alone, even for a
  // solve: with no other replica, it has none to ask.
  EXPECT_EQ(balanced.Calibrate(solve).status().code(),
            absl::StatusCode::kUnavailable);

  ASSERT_TRUE(cluster.Start()) << cluster.error();
  ASSERT_TRUE(AwaitHealth(address, Health::SERVING)) << replicas_[0]->log();
  absl::StatusOr<v1::ToolRecord> saved =
      client.SaveTool(SaveOf("r1", "t", 1, 0, ""));
  ASSERT_TRUE(saved.ok()) << saved.status();
  EXPECT_EQ(saved->revision(), 2);
  absl::StatusOr<v1::CalibrateResponse> calibrated = balanced.Calibrate(save);
  ASSERT_TRUE(calibrated.ok()) << calibrated.status();
  EXPECT_EQ(calibrated->save().record().revision(), 3);
  EXPECT_NE(replicas_[0]->log().find("tool library reachable again"),
            std::string::npos);
}

}  // namespace
}  // namespace tcpcal
