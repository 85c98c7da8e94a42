// tcpcal-server as a process: real signals, a real SQLite file, and the
// tcpcal CLI talking to it, all on 127.0.0.1 with an ephemeral port.
#include "tests/support/server_process.h"

#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "client/client.h"
#include "standard/health.grpc.pb.h"
#include "tests/support/command.h"
#include "tests/support/temp_dir.h"

namespace tcpcal {
namespace {

namespace fs = std::filesystem;
using Health = grpc::health::v1::HealthCheckResponse;

const fs::path kDatasets = fs::path(TCPCAL_DATASETS_DIR);

using testing::ServerProcess;

// A test's folder (tcpcal-server-process-test-NAME-XXXXXX): kept when the
// test has failed, for its server.log and tools.db.
class TestDir : public testing::ScopedTempDir {
 public:
  explicit TestDir(const std::string& name)
      : ScopedTempDir("tcpcal-server-process-test-" + name) {}
  ~TestDir() {
    if (::testing::Test::HasFailure()) Keep();
  }
};

Client MakeClient(const std::string& address) {
  ClientOptions options;
  options.address = address;
  return Client(options);
}

std::vector<v1::CalibrateRequest> Fleet() {
  absl::StatusOr<LogRequests> log =
      ReadLogRequests((kDatasets / "fleet.csv").string());
  EXPECT_TRUE(log.ok()) << log.status();
  return log.ok() ? log->requests : std::vector<v1::CalibrateRequest>{};
}

std::string IntegrityCheck(const fs::path& db) {
  sqlite3* handle = nullptr;
  std::string result = "cannot open";
  if (sqlite3_open_v2(db.c_str(), &handle, SQLITE_OPEN_READONLY, nullptr) ==
      SQLITE_OK) {
    sqlite3_stmt* statement = nullptr;
    if (sqlite3_prepare_v2(handle, "PRAGMA integrity_check", -1, &statement,
                           nullptr) == SQLITE_OK &&
        sqlite3_step(statement) == SQLITE_ROW) {
      result = reinterpret_cast<const char*>(sqlite3_column_text(statement, 0));
    }
    sqlite3_finalize(statement);
  }
  sqlite3_close(handle);
  return result;
}

TEST(ServerProcess, SigtermDuringABatchKeepsEveryAcknowledgedSave) {
  TestDir tmp("sigterm");
  ASSERT_TRUE(tmp.ok()) << tmp.error();
  const fs::path& dir = tmp.path();
  ServerProcess server(TCPCAL_SERVER, dir,
                       {"--threads=2", "--shutdown_grace_ms=3000"});
  ASSERT_TRUE(server.started()) << server.error();

  // A long stream of saves (about 5 ms each, synchronous=FULL): SIGTERM
  // lands in the middle of it.
  const std::vector<v1::CalibrateRequest> fleet = Fleet();
  std::mutex mu;
  std::set<std::tuple<std::string, std::string, int64_t>> acknowledged;
  std::atomic<int> count{0};
  absl::Status stream_status;
  std::thread streamer([&] {
    Client client = MakeClient(server.address());
    int64_t sent = 0;
    StreamOptions options;
    options.max_in_flight = 32;
    options.chunk_size = 4;
    options.timeout = std::chrono::milliseconds(120000);
    stream_status = client.CalibrateStream(
        [&](v1::CalibrateRequest* request) {
          if (sent == 20000) return false;
          *request = fleet[sent % fleet.size()];
          request->mutable_save()->set_save(true);
          ++sent;
          return true;
        },
        [&](int64_t, v1::CalibrateResponse&& response) {
          if (!response.save().saved()) return;
          std::lock_guard<std::mutex> lock(mu);
          acknowledged.emplace(response.save().record().robot(),
                               response.save().record().tool(),
                               response.save().record().revision());
          count.fetch_add(1);
        },
        options);
  });
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (count.load() < 100 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_GE(count.load(), 100) << server.log();
  server.Signal(SIGTERM);
  EXPECT_EQ(server.Wait(std::chrono::seconds(30)), 0) << server.log();
  streamer.join();
  // The stream was cut short: an error, never a crash or a hang.
  EXPECT_FALSE(stream_status.ok());
  EXPECT_NE(server.log().find("shut down; tool library closed"),
            std::string::npos)
      << server.log();

  EXPECT_EQ(IntegrityCheck(dir / "tools.db"), "ok");
  // Every acknowledged save is there after a restart.
  ServerProcess again(TCPCAL_SERVER, dir);
  ASSERT_TRUE(again.started()) << again.error();
  Client client = MakeClient(again.address());
  std::map<std::pair<std::string, std::string>, std::set<int64_t>> stored;
  for (const auto& [robot, tool, revision] : acknowledged) {
    auto& revisions = stored[{robot, tool}];
    if (revisions.empty()) {
      absl::StatusOr<std::vector<v1::ToolRecord>> history =
          client.ToolHistory(robot, tool);
      ASSERT_TRUE(history.ok()) << history.status();
      for (const v1::ToolRecord& r : *history) revisions.insert(r.revision());
    }
    EXPECT_EQ(revisions.count(revision), 1u)
        << robot << "/" << tool << " " << revision;
  }
  again.Signal(SIGINT);
  EXPECT_EQ(again.Wait(std::chrono::seconds(30)), 0) << again.log();
}

TEST(ServerProcess, HealthTurnsNotServingOnShutdown) {
  TestDir tmp("health");
  ASSERT_TRUE(tmp.ok()) << tmp.error();
  const fs::path& dir = tmp.path();
  ServerProcess server(TCPCAL_SERVER, dir, {"--shutdown_grace_ms=500"});
  ASSERT_TRUE(server.started()) << server.error();
  auto stub = grpc::health::v1::Health::NewStub(grpc::CreateChannel(
      server.address(), grpc::InsecureChannelCredentials()));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(30));
  auto watch = stub->Watch(&context, grpc::health::v1::HealthCheckRequest());
  Health status;
  ASSERT_TRUE(watch->Read(&status));
  EXPECT_EQ(status.status(), Health::SERVING);
  server.Signal(SIGTERM);
  std::vector<Health::ServingStatus> seen;
  while (watch->Read(&status)) seen.push_back(status.status());
  ASSERT_FALSE(seen.empty()) << server.log();
  EXPECT_EQ(seen.front(), Health::NOT_SERVING);
  EXPECT_EQ(server.Wait(std::chrono::seconds(30)), 0) << server.log();
}

TEST(ServerProcess, HelpListsItsOwnFlagsInKebabCaseWithoutSourcePaths) {
  const testing::CommandRun run = testing::RunCommand(TCPCAL_SERVER, "--help");
  EXPECT_EQ(run.code, 0);
  EXPECT_EQ(run.out.find("usage: tcpcal-server [flags]\n"), 0u) << run.out;
  for (const char* flag :
       {"  --listen HOST:PORT\n", "  --db PATH\n", "  --max-streams N\n",
        "  --shutdown-grace-ms MS\n", "  --drift-max-mm MM\n",
        "  --echo, --no-echo\n", "(default: 127.0.0.1:50051)"}) {
    EXPECT_NE(run.out.find(flag), std::string::npos) << flag << run.out;
  }
  EXPECT_EQ(run.out.find("Flags from"), std::string::npos) << run.out;
  EXPECT_EQ(run.out.find(".cc"), std::string::npos) << run.out;
  EXPECT_EQ(run.out.find("max_streams "), std::string::npos) << run.out;
  std::istringstream lines(run.out);
  for (std::string line; std::getline(lines, line);) {
    EXPECT_LE(line.size(), 80u) << line;
  }
}

TEST(ServerProcess, TakesKebabCaseFlags) {
  TestDir tmp("kebab");
  ASSERT_TRUE(tmp.ok()) << tmp.error();
  ServerProcess server(TCPCAL_SERVER, tmp.path(),
                       {"--shutdown-grace-ms=300", "--max-streams", "2",
                        "--no-echo", "--batch_window=8"});
  ASSERT_TRUE(server.started()) << server.error();
  server.Signal(SIGTERM);
  EXPECT_EQ(server.Wait(std::chrono::seconds(30)), 0) << server.log();
  EXPECT_NE(server.log().find("up to 300 ms"), std::string::npos)
      << server.log();
}

TEST(ServerProcess, BadFlagsAndAnUnusableDatabaseExitNonZero) {
  TestDir tmp("flags");
  ASSERT_TRUE(tmp.ok()) << tmp.error();
  const fs::path& dir = tmp.path();
  {
    ServerProcess server(TCPCAL_SERVER, dir, {"--max_poses=0"});
    EXPECT_FALSE(server.started());
    EXPECT_EQ(server.error().rfind(
                  "tcpcal-server exited before listening (exit status 2); "
                  "its log:\n",
                  0),
              0u)
        << server.error();
    EXPECT_EQ(server.Wait(std::chrono::seconds(30)), 2);
    EXPECT_NE(server.log().find("--max-poses must be > 0"), std::string::npos)
        << server.log();
  }
  for (const std::vector<std::string>& spelling :
       std::vector<std::vector<std::string>>{{"--max-poses=0"},
                                             {"--max-poses", "0"}}) {
    ServerProcess server(TCPCAL_SERVER, dir, spelling);
    EXPECT_FALSE(server.started()) << spelling[0];
    EXPECT_EQ(server.Wait(std::chrono::seconds(30)), 2) << spelling[0];
    EXPECT_NE(server.log().find("--max-poses must be > 0"), std::string::npos)
        << server.log();
  }
  {
    fs::create_directories(dir / "adir");
    ServerProcess server(TCPCAL_SERVER, dir,
                         {"--db=" + (dir / "adir").string()});
    EXPECT_EQ(server.Wait(std::chrono::seconds(30)), 1);
    EXPECT_NE(server.log().find((dir / "adir").string()), std::string::npos)
        << server.log();
  }
}

// The tcpcal CLI against the server.
using CliRun = testing::CommandRun;

CliRun Tcpcal(const std::string& args) {
  return testing::RunCommand(TCPCAL_CLI, args);
}

class CliServerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::ScopedTempDir("tcpcal-server-process-test-cli");
    if (dir_->ok()) server_ = new ServerProcess(TCPCAL_SERVER, dir_->path());
  }
  static void TearDownTestSuite() {
    if (server_ != nullptr) server_->Stop();
    delete server_;
    delete dir_;
  }
  void SetUp() override {
    ASSERT_TRUE(dir_->ok()) << dir_->error();
    ASSERT_TRUE(server_->started()) << server_->error();
  }
  std::string Server() const { return " --server " + server_->address(); }

  static testing::ScopedTempDir* dir_;
  static ServerProcess* server_;
};

testing::ScopedTempDir* CliServerTest::dir_ = nullptr;
ServerProcess* CliServerTest::server_ = nullptr;

TEST_F(CliServerTest, SolveGivesTheLocalOutputForEveryDataset) {
  std::vector<fs::path> files;
  for (const fs::path& folder :
       {kDatasets, kDatasets / "real", kDatasets / "frame"}) {
    for (const auto& entry : fs::directory_iterator(folder)) {
      if (entry.path().extension() == ".csv") files.push_back(entry.path());
    }
  }
  ASSERT_GT(files.size(), 10u);
  for (const fs::path& csv : files) {
    for (const std::string format : {"json", "text"}) {
      const std::string args =
          "solve --quiet --format " + format + " '" + csv.string() + "'";
      const CliRun local = Tcpcal(args);
      const CliRun remote = Tcpcal(args + Server());
      EXPECT_EQ(remote.code, local.code) << csv << "\n" << remote.err;
      EXPECT_EQ(remote.out, local.out) << csv << " " << format;
    }
  }
}

TEST_F(CliServerTest, BadInputGivesTheLocalOutput) {
  std::vector<fs::path> files;
  for (const fs::path& folder :
       {kDatasets / "bad", kDatasets / "frame" / "bad"}) {
    for (const auto& entry : fs::directory_iterator(folder)) {
      files.push_back(entry.path());
    }
  }
  for (const fs::path& csv : files) {
    if (csv.extension() != ".csv") continue;
    const std::string args =
        "solve --quiet --format json '" + csv.string() + "'";
    const CliRun local = Tcpcal(args);
    const CliRun remote = Tcpcal(args + Server());
    EXPECT_EQ(remote.code, local.code) << csv << "\n" << remote.err;
    EXPECT_EQ(remote.out, local.out) << csv;
    EXPECT_EQ(remote.err, local.err) << csv;
  }
}

TEST_F(CliServerTest, SaveThenToolsListShowHistoryDelete) {
  const std::string csv = (kDatasets / "twelve_noisy.csv").string();
  CliRun run =
      Tcpcal("solve --save --note 'first touch-up' '" + csv + "'" + Server());
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.err.find("saved revision 1"), std::string::npos) << run.err;
  // The log names its robot and tool; find them from the list.
  run = Tcpcal("tools list --format json" + Server());
  ASSERT_EQ(run.code, 0) << run.err;
  v1::ListToolsResponse listed;
  ASSERT_TRUE(
      google::protobuf::util::JsonStringToMessage(run.out, &listed).ok())
      << run.out;
  ASSERT_GE(listed.tools_size(), 1);
  const std::string robot = listed.tools(0).robot();
  const std::string tool = listed.tools(0).tool();
  EXPECT_EQ(listed.tools(0).note(), "first touch-up");

  run = Tcpcal("solve --save '" + csv + "'" + Server());
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.err.find("saved revision 2, drift 0.000 mm"), std::string::npos)
      << run.err;

  run = Tcpcal("tools list" + Server());
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find(robot), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("max sd [mm]  rms [mm]  poses  saved (UTC)"),
            std::string::npos)
      << run.out;
  run = Tcpcal("tools history " + robot + " " + tool + Server());
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("0.000 mm, 0.0 sigma"), std::string::npos) << run.out;

  run = Tcpcal("tools show " + robot + " " + tool + Server());
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("revision   2"), std::string::npos) << run.out;

  run = Tcpcal("tools delete " + robot + " " + tool + " --note retired" +
               Server());
  ASSERT_EQ(run.code, 0) << run.err;
  run = Tcpcal("tools show " + robot + " " + tool + Server());
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.err.find(tool), std::string::npos) << run.err;

  run = Tcpcal("tools history --format json " + robot + " " + tool + Server());
  ASSERT_EQ(run.code, 0) << run.err;
  v1::ToolHistoryResponse history;
  ASSERT_TRUE(
      google::protobuf::util::JsonStringToMessage(run.out, &history).ok())
      << run.out;
  ASSERT_EQ(history.records_size(), 3);
  EXPECT_EQ(history.records(0).revision(), 1);
  EXPECT_EQ(history.records(2).kind(), v1::RECORD_KIND_DELETION);
  EXPECT_EQ(history.records(2).note(), "retired");
}

// --save keeps the tool frame with the record, and the next save's drift
// says how far the orientation turned beside the TCP's move.
TEST_F(CliServerTest, SaveKeepsTheToolFrameAndItsDrift) {
  const std::string csv =
      (kDatasets / "frame" / "kuka_abc_2point.csv").string();
  CliRun run = Tcpcal("solve --save '" + csv + "'" + Server());
  ASSERT_EQ(run.code, 0) << run.err;
  run = Tcpcal("solve --save '" + csv + "'" + Server());
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.err.find("saved revision 2, drift 0.000 mm, 0.0 sigma from "
                         "revision 1, turned 0.000 deg (0.0 sigma)"),
            std::string::npos)
      << run.err;
  run = Tcpcal("tools show --format json kr1 gun" + Server());
  ASSERT_EQ(run.code, 0) << run.err;
  v1::ToolRecord record;
  ASSERT_TRUE(
      google::protobuf::util::JsonStringToMessage(run.out, &record).ok())
      << run.out;
  ASSERT_TRUE(record.has_tool_frame()) << run.out;
  EXPECT_EQ(record.tool_frame().status(), v1::STATUS_OK);
  EXPECT_NEAR(record.tool_frame().kuka_abc().a(), -86.05, 0.01);
  EXPECT_EQ(record.tool_frame().rotation_covariance_size(), 9);
  ASSERT_TRUE(record.drift().has_rotation());
  EXPECT_NEAR(record.drift().rotation().angle_deg(), 0.0, 1e-9);
  run = Tcpcal("tools show kr1 gun" + Server());
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("frame      -86.0513 -35.0243 153.8869 deg"),
            std::string::npos)
      << run.out;
}

// --request-id: the same run again saves nothing new and reports the
// records the first run saved; a run that would save one tool twice under
// one id is refused before anything is sent.
TEST_F(CliServerTest, RequestIdMakesASaveRunSafeToRepeat) {
  TestDir tmp("request-id");
  ASSERT_TRUE(tmp.ok()) << tmp.error();
  // four_point.csv's poses under two tools of a robot of this test's own.
  std::ifstream in(kDatasets / "four_point.csv");
  std::string header;
  std::getline(in, header);
  std::vector<std::string> rows;
  for (std::string line; std::getline(in, line);) {
    rows.push_back(line.substr(line.find(',', line.find(',') + 1)));
  }
  const fs::path csv = tmp.path() / "two_tools.csv";
  {
    std::ofstream out(csv);
    out << header << "\n";
    for (const std::string tool : {"gripper", "torch"}) {
      for (const std::string& row : rows) {
        out << "cli-retry," << tool << row << "\n";
      }
    }
  }
  const std::string run_args =
      "solve --save --request-id job-7 '" + csv.string() + "'" + Server();
  CliRun first = Tcpcal(run_args);
  ASSERT_EQ(first.code, 0) << first.err;
  EXPECT_NE(first.err.find("cli-retry/torch: saved revision 1"),
            std::string::npos)
      << first.err;
  // The same report: the same records.
  CliRun again = Tcpcal(run_args);
  ASSERT_EQ(again.code, 0) << again.err;
  EXPECT_EQ(again.out, first.out);
  EXPECT_EQ(again.err, first.err);
  for (const std::string tool : {"gripper", "torch"}) {
    CliRun history =
        Tcpcal("tools history --format json cli-retry " + tool + Server());
    ASSERT_EQ(history.code, 0) << history.err;
    v1::ToolHistoryResponse records;
    ASSERT_TRUE(
        google::protobuf::util::JsonStringToMessage(history.out, &records).ok())
        << history.out;
    ASSERT_EQ(records.records_size(), 1) << tool;
    EXPECT_EQ(records.records(0).request_id(), "job-7");
  }
  // Without --request-id every run saves anew.
  CliRun fresh = Tcpcal("solve --save '" + csv.string() + "'" + Server());
  ASSERT_EQ(fresh.code, 0) << fresh.err;
  CliRun shown = Tcpcal("tools show cli-retry torch" + Server());
  EXPECT_NE(shown.out.find("revision   2"), std::string::npos) << shown.out;

  CliRun twice = Tcpcal("solve --save --request-id job-8 '" + csv.string() +
                        "' '" + csv.string() + "'" + Server());
  EXPECT_EQ(twice.code, 2);
  EXPECT_NE(twice.err.find("--request-id: two problems save tool 'gripper' "
                           "of robot 'cli-retry'"),
            std::string::npos)
      << twice.err;
  CliRun unsaved =
      Tcpcal("solve --request-id job-9 '" + csv.string() + "'" + Server());
  EXPECT_EQ(unsaved.code, 2);
  EXPECT_NE(unsaved.err.find("--request-id names the saves of a run: give "
                             "--save"),
            std::string::npos)
      << unsaved.err;
}

TEST_F(CliServerTest, JointLogsByModelNameGiveTheLocalOutput) {
  const fs::path joints = kDatasets / "joints";
  for (const auto& [log, model] :
       std::vector<std::pair<std::string, std::string>>{
           {"joints_ur5e.csv", "ur5e.dh.json"},
           {"joints_kr6.csv", "kr6r900sixx.urdf"}}) {
    const std::string model_path = (joints / "robots" / model).string();
    CliRun run = Tcpcal("models save cli-" + model + " '" + model_path +
                        "' --note bundled" + Server());
    ASSERT_EQ(run.code, 0) << run.err;
    EXPECT_NE(run.out.find("revision   1"), std::string::npos) << run.out;
    const std::string csv = "'" + (joints / log).string() + "'";
    const CliRun local = Tcpcal("solve --quiet --format json --robot-model '" +
                                model_path + "' " + csv);
    const CliRun remote =
        Tcpcal("solve --quiet --format json --robot-model-name cli-" + model +
               " " + csv + Server());
    ASSERT_EQ(local.code, 0) << local.err;
    EXPECT_EQ(remote.code, 0) << remote.err;
    EXPECT_EQ(remote.out, local.out) << log;
  }
  CliRun run = Tcpcal("models list" + Server());
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("cli-ur5e.dh.json"), std::string::npos) << run.out;
  run = Tcpcal("models show nothing-like-it" + Server());
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.err.find("nothing-like-it"), std::string::npos) << run.err;
  run = Tcpcal("models save x /nonexistent.urdf" + Server());
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("/nonexistent.urdf"), std::string::npos) << run.err;
  run = Tcpcal("solve --robot-model-name x '" +
               (joints / "joints_kr6.csv").string() + "'");
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("--server"), std::string::npos) << run.err;
}

TEST_F(CliServerTest, UnknownToolsAndAnAbsentServerAreClearErrors) {
  CliRun run = Tcpcal("tools show nobody nothing" + Server());
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.err.find("nothing"), std::string::npos) << run.err;
  run = Tcpcal("tools history nobody nothing" + Server());
  EXPECT_EQ(run.code, 1);
  run = Tcpcal("tools frobnicate" + Server());
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("unknown subcommand 'frobnicate'"), std::string::npos);
  run = Tcpcal("tools list --server 127.0.0.1:1 --timeout 2");
  EXPECT_EQ(run.code, 3);
  EXPECT_NE(run.err.find("127.0.0.1:1"), std::string::npos) << run.err;
  run =
      Tcpcal("solve --save '" + (kDatasets / "four_point.csv").string() + "'");
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("--server"), std::string::npos) << run.err;
}

TEST(Example, TheReadmeClientProgramCalibratesAFile) {
  TestDir tmp("example");
  ASSERT_TRUE(tmp.ok()) << tmp.error();
  const fs::path& dir = tmp.path();
  ServerProcess server(TCPCAL_SERVER, dir, {});
  ASSERT_TRUE(server.started()) << server.error();
  const std::string command = std::string("'") + TCPCAL_EXAMPLE + "' " +
                              server.address() + " '" +
                              (kDatasets / "four_point.csv").string() + "' >'" +
                              (dir / "example.out").string() + "' 2>&1";
  const int status = std::system(command.c_str());
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << testing::ReadFile(dir / "example.out");
  EXPECT_NE(testing::ReadFile(dir / "example.out").find("r1/gripper: TCP 0.96"),
            std::string::npos)
      << testing::ReadFile(dir / "example.out");
  server.Signal(SIGTERM);
  EXPECT_EQ(server.Wait(std::chrono::seconds(30)), 0);
}

}  // namespace
}  // namespace tcpcal
