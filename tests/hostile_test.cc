// The hostile requests of the hardening issue against tcpcal-server as a
// process with its default flags: each is answered with the right status
// and a clear message, the server stays up, and its peak memory (VmHWM)
// stays within 512 MiB. Also the start-up refusals: a port in use, a
// non-loopback address without TLS, a tokens file others can read, --db
// values that name no store.
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/stat.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "client/client.h"
#include "tests/support/command.h"
#include "tests/support/server_process.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_certs.h"

namespace tcpcal {
namespace {

namespace fs = std::filesystem;

const fs::path kDatasets = fs::path(TCPCAL_DATASETS_DIR);
constexpr int64_t kMemoryBoundKb = 512 * 1024;

// A length-delimited field's bytes.
std::string Field(int number, const std::string& payload) {
  std::string out(1, static_cast<char>((number << 3) | 2));
  uint64_t n = payload.size();
  while (n >= 0x80) {
    out.push_back(static_cast<char>(0x80 | (n & 0x7f)));
    n >>= 7;
  }
  out.push_back(static_cast<char>(n));
  return out + payload;
}

// A CalibrateRequest of a problem of `poses` empty poses, as bytes.
std::string EmptyPosesRequest(int poses) {
  std::string problem;
  problem.reserve(2 * poses);
  for (int i = 0; i < poses; ++i) problem += std::string("\x1a\x00", 2);
  return Field(1, problem);
}

// A BatchRequestChunk of `requests` such requests.
std::string EmptyPosesChunk(int requests, int poses) {
  const std::string request = Field(1, EmptyPosesRequest(poses));
  std::string chunk;
  chunk.reserve(request.size() * requests);
  for (int i = 0; i < requests; ++i) chunk += request;
  return chunk;
}

grpc::ByteBuffer Bytes(const std::string& bytes) {
  grpc::Slice slice(bytes);
  return grpc::ByteBuffer(&slice, 1);
}

int64_t PeakKb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stoll(line.substr(6));
  }
  return -1;
}

struct StreamOutcome {
  grpc::Status status;
  int responses = 0;
};

// A CalibrateBatch stream of raw messages: writes them, half-closes, reads
// every answer; the final status.
StreamOutcome RawStream(
    const std::string& address, const std::vector<std::string>& messages,
    std::chrono::seconds timeout = std::chrono::seconds(60)) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(256 << 20);
  args.SetMaxSendMessageSize(64 << 20);
  grpc::GenericStub stub(grpc::CreateCustomChannel(
      address, grpc::InsecureChannelCredentials(), args));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + timeout);
  grpc::CompletionQueue cq;
  StreamOutcome outcome;
  auto call = stub.PrepareCall(
      &context, "/tcpcal.v1.CalibrationService/CalibrateBatch", &cq);
  void* tag = nullptr;
  bool ok = false;
  call->StartCall(reinterpret_cast<void*>(1));
  cq.Next(&tag, &ok);
  bool writing = ok;
  for (const std::string& message : messages) {
    if (!writing) break;
    call->Write(Bytes(message), reinterpret_cast<void*>(2));
    cq.Next(&tag, &ok);
    writing = ok;
  }
  if (writing) {
    call->WritesDone(reinterpret_cast<void*>(3));
    cq.Next(&tag, &ok);
  }
  while (true) {
    grpc::ByteBuffer response;
    call->Read(&response, reinterpret_cast<void*>(4));
    cq.Next(&tag, &ok);
    if (!ok) break;
    ++outcome.responses;
  }
  call->Finish(&outcome.status, reinterpret_cast<void*>(5));
  cq.Next(&tag, &ok);
  return outcome;
}

class HostileTest : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(dir_.ok()) << dir_.error(); }

  void Start(const std::vector<std::string>& flags = {}) {
    server_ = std::make_unique<testing::ServerProcess>(TCPCAL_SERVER,
                                                       dir_.path(), flags);
    ASSERT_TRUE(server_->started()) << server_->error();
  }

  // The server still answers a real solve (with token, for --auth-tokens).
  void ExpectStillServing(const std::string& token = "") {
    ClientOptions options;
    options.address = server_->address();
    options.token = token;
    options.timeout = std::chrono::milliseconds(20000);
    Client client(options);
    absl::StatusOr<LogRequests> log =
        ReadLogRequests((kDatasets / "four_point.csv").string());
    ASSERT_TRUE(log.ok());
    absl::StatusOr<v1::CalibrateResponse> response =
        client.Calibrate(log->requests.at(0));
    ASSERT_TRUE(response.ok()) << response.status() << "\n"
                               << server_->LogTail();
    EXPECT_EQ(response->result().status(), v1::STATUS_OK);
  }

  void ExpectPeakWithinBound() {
    const int64_t peak = PeakKb(server_->pid());
    ASSERT_GT(peak, 0);
    std::printf("server peak memory (VmHWM): %.1f MiB\n", peak / 1024.0);
    EXPECT_LE(peak, kMemoryBoundKb) << "peak " << peak << " kB";
  }

  testing::ScopedTempDir dir_{
      "tcpcal-hostile-test-" +
      std::string(
          ::testing::UnitTest::GetInstance()->current_test_info()->name())};
  std::unique_ptr<testing::ServerProcess> server_;
};

// One 16 MB CalibrateBatch message of empty poses took the server from 164
// to 688 MB; six streams reached 1.8 GB. Now the message's poses are
// counted before it is parsed, and one over a stream's budget is refused.
TEST_F(HostileTest, SixStreamsOfSixteenMegabyteEmptyPoseMessages) {
  Start();
  // 1,000 requests of 8,000 empty poses: 16,009,000 bytes.
  const std::string message = EmptyPosesChunk(1000, 8000);
  ASSERT_LT(message.size(), 16u << 20);
  std::vector<StreamOutcome> outcomes(6);
  std::vector<std::thread> threads;
  for (size_t i = 0; i < outcomes.size(); ++i) {
    threads.emplace_back([&, i] {
      outcomes[i] = RawStream(server_->address(), {message, message});
    });
  }
  for (std::thread& t : threads) t.join();
  for (const StreamOutcome& outcome : outcomes) {
    EXPECT_EQ(outcome.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED)
        << outcome.status.error_message();
    EXPECT_NE(outcome.status.error_message().find("over a stream's budget"),
              std::string::npos)
        << outcome.status.error_message();
    EXPECT_NE(outcome.status.error_message().find("8000000 poses"),
              std::string::npos)
        << outcome.status.error_message();
  }
  ExpectStillServing();
  ExpectPeakWithinBound();
}

// Messages that each fit a stream's budget, from six streams at once: more
// than the server's budget together. Every stream is answered in full or
// refused RESOURCE_EXHAUSTED, never more memory than the bound.
TEST_F(HostileTest, ManyStreamsWithinTheirBudgetsStayWithinTheServers) {
  Start();
  // 100 requests of 2,000 empty poses: about 52 MB estimated parsed.
  const std::string message = EmptyPosesChunk(100, 2000);
  std::vector<StreamOutcome> outcomes(6);
  std::vector<std::thread> threads;
  for (size_t i = 0; i < outcomes.size(); ++i) {
    threads.emplace_back([&, i] {
      outcomes[i] = RawStream(server_->address(), {message, message, message});
    });
  }
  for (std::thread& t : threads) t.join();
  int answered = 0;
  for (const StreamOutcome& outcome : outcomes) {
    if (outcome.status.ok()) {
      ++answered;
      EXPECT_GE(outcome.responses, 1);
    } else {
      EXPECT_EQ(outcome.status.error_code(),
                grpc::StatusCode::RESOURCE_EXHAUSTED)
          << outcome.status.error_message();
      EXPECT_NE(outcome.status.error_message().find("retry later"),
                std::string::npos)
          << outcome.status.error_message();
    }
  }
  std::printf("%d of 6 streams answered in full\n", answered);
  EXPECT_GE(answered, 1);
  ExpectStillServing();
  ExpectPeakWithinBound();
}

// A request of 10^6 empty poses was fully parsed (6 s, 807 MB) before it
// was refused.
TEST_F(HostileTest, AMillionEmptyPosesAreRefusedBeforeParsing) {
  Start();
  grpc::GenericStub stub(grpc::CreateChannel(
      server_->address(), grpc::InsecureChannelCredentials()));
  for (int i = 0; i < 3; ++i) {
    grpc::CompletionQueue cq;
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() +
                         std::chrono::seconds(30));
    auto call = stub.PrepareUnaryCall(&context,
                                      "/tcpcal.v1.CalibrationService/Calibrate",
                                      Bytes(EmptyPosesRequest(1000000)), &cq);
    call->StartCall();
    grpc::ByteBuffer response;
    grpc::Status status;
    call->Finish(&response, &status, call.get());
    void* tag = nullptr;
    bool ok = false;
    ASSERT_TRUE(cq.Next(&tag, &ok));
    EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
    EXPECT_EQ(status.error_message(),
              "problem.poses: 1000000 poses, over the server's limit of "
              "100000 (counted before parsing)");
  }
  ExpectStillServing();
  ExpectPeakWithinBound();
}

// 64 streams that sent nothing held every stream slot indefinitely.
TEST_F(HostileTest, IdleStreamsAreEndedAndFreeTheirSlots) {
  Start({"--stream-idle-timeout-s=1"});
  grpc::GenericStub stub(grpc::CreateChannel(
      server_->address(), grpc::InsecureChannelCredentials()));
  grpc::CompletionQueue cq;
  struct Idle {
    grpc::ClientContext context;
    std::unique_ptr<grpc::GenericClientAsyncReaderWriter> call;
    grpc::ByteBuffer response;
    grpc::Status status;
  };
  std::vector<std::unique_ptr<Idle>> idle;
  for (int i = 0; i < 64; ++i) {
    auto s = std::make_unique<Idle>();
    s->context.set_deadline(std::chrono::system_clock::now() +
                            std::chrono::seconds(60));
    s->call = stub.PrepareCall(
        &s->context, "/tcpcal.v1.CalibrationService/CalibrateBatch", &cq);
    s->call->StartCall(&s->context);
    void* tag = nullptr;
    bool ok = false;
    ASSERT_TRUE(cq.Next(&tag, &ok));
    ASSERT_EQ(tag, &s->context);
    idle.push_back(std::move(s));
  }
  // Each reads until the server ends it, then takes its status.
  for (auto& s : idle) s->call->Read(&s->response, &s->response);
  size_t finished = 0;
  while (finished < idle.size()) {
    void* tag = nullptr;
    bool ok = false;
    ASSERT_TRUE(cq.Next(&tag, &ok));
    for (auto& s : idle) {
      if (tag == &s->response) {
        // No answer: the stream ended.
        ASSERT_FALSE(ok) << "an answer to a stream that sent nothing";
        s->call->Finish(&s->status, &s->status);
      } else if (tag == &s->status) {
        ++finished;
      }
    }
  }
  for (auto& s : idle) {
    EXPECT_EQ(s->status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED)
        << s->status.error_message();
    EXPECT_NE(s->status.error_message().find("sent no message for 1 s"),
              std::string::npos)
        << s->status.error_message();
  }
  // The slots are free again: a real stream is answered.
  ClientOptions options;
  options.address = server_->address();
  Client client(options);
  absl::StatusOr<v1::BatchResponse> results =
      client.CalibrateFile((kDatasets / "fleet.csv").string());
  ASSERT_TRUE(results.ok()) << results.status();
  EXPECT_EQ(results->results_size(), 300);
  ExpectPeakWithinBound();
}

// Notes of 15 MB were accepted; after 18 such saves tools list failed for
// an answer over the client's 256 MB limit.
TEST_F(HostileTest, HugeNotesAreRefusedAndTheListStaysSmall) {
  Start();
  ClientOptions options;
  options.address = server_->address();
  Client client(options);
  v1::SaveToolRequest save;
  v1::ToolRecord* record = save.mutable_record();
  record->set_robot("r1");
  record->mutable_tcp()->set_z(100.0);
  record->set_note(std::string(15 << 20, 'n'));
  for (int i = 0; i < 18; ++i) {
    record->set_tool(absl::StrCat("t", i));
    absl::StatusOr<v1::ToolRecord> refused = client.SaveTool(save);
    ASSERT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument)
        << refused.status();
    EXPECT_NE(refused.status().message().find("record.note"),
              std::string::npos);
  }
  record->set_note(std::string(4096, 'n'));  // the limit
  for (int i = 0; i < 18; ++i) {
    record->set_tool(absl::StrCat("t", i));
    ASSERT_TRUE(client.SaveTool(save).ok());
  }
  absl::StatusOr<std::vector<v1::ToolRecord>> tools = client.ListTools();
  ASSERT_TRUE(tools.ok()) << tools.status();
  EXPECT_EQ(tools->size(), 18u);
  ExpectStillServing();
  ExpectPeakWithinBound();
}

// What a remote error leaves out, the server's log has under the error id;
// every denial is logged; a name with a line break forges no log line.
TEST_F(HostileTest, TheLogHasTheDetailsUnderTheErrorIdAndEveryDenial) {
  const std::string tokens = testing::WriteTestTokens(dir_.path());
  Start({"--auth-tokens=" + tokens});
  ClientOptions options;
  options.address = server_->address();
  options.max_attempts = 1;
  v1::SaveToolRequest save;
  v1::ToolRecord* record = save.mutable_record();
  record->set_robot("r1");
  record->set_tool("gun");
  record->mutable_tcp()->set_z(100.0);

  // Denials: no token, and a token below the role.
  const absl::Status anonymous = Client(options).SaveTool(save).status();
  EXPECT_EQ(anonymous.code(), absl::StatusCode::kUnauthenticated) << anonymous;
  EXPECT_NE(anonymous.message().find("operator"), std::string::npos)
      << anonymous;
  options.token = "reader-token-0123456789";
  const absl::Status reader = Client(options).SaveTool(save).status();
  EXPECT_EQ(reader.code(), absl::StatusCode::kPermissionDenied) << reader;
  EXPECT_NE(reader.message().find("operator"), std::string::npos) << reader;

  // A name that would start a forged log line.
  options.token = "admin-token-0123456789";
  Client admin(options);
  record->set_tool("gun\nE1216 12:00:00.000000 1 forged.cc:1] tool deleted");
  const absl::Status forged = admin.SaveTool(save).status();
  EXPECT_EQ(forged.code(), absl::StatusCode::kInvalidArgument) << forged;

  // The database locked from outside: the remote error carries an id and
  // neither the path nor SQL; the log has both under that id.
  record->set_tool("gun");
  ASSERT_TRUE(admin.SaveTool(save).ok());
  const std::string db_path = (dir_.path() / "tools.db").string();
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(db_path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr),
            SQLITE_OK);
  options.timeout = std::chrono::milliseconds(2000);
  record->set_tool("torch");
  const absl::Status locked = Client(options).SaveTool(save).status();
  sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(db);
  EXPECT_EQ(locked.code(), absl::StatusCode::kUnavailable) << locked;
  EXPECT_EQ(locked.message().find(db_path), std::string::npos) << locked;
  const std::string message(locked.message());
  const size_t at = message.find("error id ");
  ASSERT_NE(at, std::string::npos) << message;
  const std::string id = message.substr(at + 9, message.find(';', at) - at - 9);
  ASSERT_EQ(id.rfind("e-", 0), 0u) << message;

  const std::string log = server_->log();
  std::vector<std::string> lines = absl::StrSplit(log, '\n');
  int denials = 0;
  bool detailed = false;
  for (const std::string& line : lines) {
    EXPECT_NE(line.rfind("E1216", 0), 0u) << "a forged line: " << line;
    if (line.find("denied SaveTool") != std::string::npos) ++denials;
    if (line.find("error " + id) != std::string::npos) {
      detailed = line.find(db_path) != std::string::npos;
    }
  }
  // The name is in the log, escaped, on the line of its call.
  EXPECT_NE(log.find("gun\\nE1216"), std::string::npos) << log;
  EXPECT_EQ(denials, 2) << log;
  EXPECT_TRUE(detailed) << "no line with error " << id << " and " << db_path
                        << ":\n"
                        << log;
  ExpectStillServing("reader-token-0123456789");
}

// Two servers on one port split the calls between two databases.
TEST_F(HostileTest, ASecondServerOnTheSamePortDoesNotStart) {
  Start();
  const std::string port =
      server_->address().substr(server_->address().rfind(':') + 1);
  fs::create_directories(dir_.path() / "second");
  testing::ServerProcess second(TCPCAL_SERVER, dir_.path() / "second",
                                {"--listen=" + server_->address()});
  EXPECT_FALSE(second.started());
  EXPECT_EQ(second.Wait(std::chrono::seconds(30)), 1);
  EXPECT_NE(second.log().find("port " + port + " is in use"), std::string::npos)
      << second.log();
  ExpectStillServing();
}

// tcpcal-server's refusals at start: exit status 1, the reason on stderr.
TEST_F(HostileTest, StartUpRefusalsSayWhy) {
  const testing::TestCertificates certs =
      testing::MakeTestCertificates(dir_.path());
  ASSERT_TRUE(certs.ok()) << certs.error;
  const std::string tokens = testing::WriteTestTokens(dir_.path());
  chmod(tokens.c_str(), 0644);
  const std::string db = "--db=" + (dir_.path() / "tools.db").string();
  struct Refusal {
    std::string args;
    std::string message;
  };
  const std::vector<Refusal> refusals = {
      {"--listen=0.0.0.0:0 " + db, "without TLS"},
      {"--listen=0.0.0.0:0 " + db, "--allow-insecure-remote"},
      {"--listen=127.0.0.1:0 --auth-tokens=" + tokens + " " + db,
       "chmod 600 " + tokens},
      {"--listen=127.0.0.1:0 --tls-client-ca=" + certs.ca + " " + db,
       "--tls-client-ca needs --tls-cert"},
      {"--listen=127.0.0.1:0 --tls-cert=" + certs.server_cert + " " + db,
       "TLS needs both"},
      {"--listen=127.0.0.1:0 --db=mysql://u@h/tools",
       "the only URIs tcpcal supports are postgresql://"},
      {"--listen=127.0.0.1:0 --db=" +
           (dir_.path() / "x" / ".." / "y" / "tools.db").string(),
       "does not exist"},
  };
  for (const Refusal& refusal : refusals) {
    const testing::CommandRun run =
        testing::RunCommand(TCPCAL_SERVER, refusal.args);
    EXPECT_EQ(run.code, 1) << refusal.args << "\n" << run.err;
    EXPECT_NE(run.err.find(refusal.message), std::string::npos)
        << refusal.args << "\n"
        << run.err;
    EXPECT_EQ(run.out, "");
  }
  EXPECT_FALSE(fs::exists(dir_.path() / "x"));
  EXPECT_FALSE(fs::exists(dir_.path() / "y"));
  EXPECT_FALSE(fs::exists(dir_.path() / "tools.db"));
}

}  // namespace
}  // namespace tcpcal
