// The server's access control and transport security end to end: real
// servers on 127.0.0.1 with certificates made by openssl for the test,
// bearer tokens from a tokens file, real SQLite files, called through
// tcpcal::Client and through raw stubs.
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/client.h"
#include "google/protobuf/util/json_util.h"
#include "server/auth.h"
#include "server/handler_util.h"
#include "server/server.h"
#include "tests/support/command.h"
#include "tests/support/temp_dir.h"
#include "tests/support/test_certs.h"

namespace tcpcal {
namespace {

namespace fs = std::filesystem;

const fs::path kDatasets = fs::path(TCPCAL_DATASETS_DIR);
constexpr char kReader[] = "reader-token-0123456789";
constexpr char kOperator[] = "operator-token-0123456789";
constexpr char kAdmin[] = "admin-token-0123456789";

v1::CalibrateRequest FourPoint(const std::string& robot,
                               const std::string& tool) {
  absl::StatusOr<LogRequests> log =
      ReadLogRequests((kDatasets / "four_point.csv").string());
  EXPECT_TRUE(log.ok()) << log.status();
  v1::CalibrateRequest request = log->requests.at(0);
  request.mutable_problem()->set_robot(robot);
  request.mutable_problem()->set_tool(tool);
  return request;
}

v1::ToolRecord Record(const std::string& robot, const std::string& tool,
                      double x = 1.0) {
  v1::ToolRecord record;
  record.set_robot(robot);
  record.set_tool(tool);
  record.mutable_tcp()->set_x(x);
  record.mutable_tcp()->set_y(2.0);
  record.mutable_tcp()->set_z(3.0);
  record.set_kind(v1::RECORD_KIND_CAD);
  return record;
}

// ---------------------------------------------------------------- units

TEST(TokenTable, ParsesLinesAndRefusesBadOnes) {
  absl::StatusOr<TokenTable> table = TokenTable::Parse(
      "# comment\n\nabcdefghijklmnop reader Cell 4 reader\n"
      "  qrstuvwxyz0123456 admin  Plant Admin  \n",
      "tokens");
  ASSERT_TRUE(table.ok()) << table.status();
  EXPECT_EQ(table->size(), 2u);
  const Caller* reader = table->Find("abcdefghijklmnop");
  ASSERT_NE(reader, nullptr);
  EXPECT_EQ(reader->role, Role::kReader);
  EXPECT_EQ(reader->name, "Cell 4 reader");
  ASSERT_NE(table->Find("qrstuvwxyz0123456"), nullptr);
  EXPECT_EQ(table->Find("qrstuvwxyz0123456")->name, "Plant Admin");
  EXPECT_EQ(table->Find("nope"), nullptr);

  struct Bad {
    const char* text;
    const char* message;
  };
  for (const Bad& bad :
       {Bad{"short reader x\n", "tokens:1: the token is 5 characters"},
        Bad{"abcdefghijklmnop boss x\n", "tokens:1: role 'boss' is none of"},
        Bad{"abcdefghijklmnop reader\n", "tokens:1: expected TOKEN ROLE NAME"},
        Bad{"abcdefghijklmnop reader a\nabcdefghijklmnop admin b\n",
            "tokens:2: the same token as an earlier line"},
        Bad{"# nothing\n", "tokens: no tokens"}}) {
    absl::StatusOr<TokenTable> refused = TokenTable::Parse(bad.text, "tokens");
    ASSERT_FALSE(refused.ok()) << bad.text;
    EXPECT_NE(refused.status().message().find(bad.message), std::string::npos)
        << refused.status();
    // A token never appears in a message.
    EXPECT_EQ(refused.status().message().find("abcdefghijklmnop"),
              std::string::npos);
  }
}

TEST(TokenTable, RefusesAFileOthersCanRead) {
  testing::ScopedTempDir dir("tcpcal-tokens");
  ASSERT_TRUE(dir.ok());
  const std::string path = testing::WriteTestTokens(dir.path());
  EXPECT_TRUE(TokenTable::ReadFile(path).ok());
  chmod(path.c_str(), 0644);
  absl::StatusOr<TokenTable> refused = TokenTable::ReadFile(path);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kPermissionDenied);
  EXPECT_NE(refused.status().message().find(path), std::string::npos);
  EXPECT_NE(refused.status().message().find("chmod 600"), std::string::npos)
      << refused.status();
  chmod(path.c_str(), 0640);
  EXPECT_FALSE(TokenTable::ReadFile(path).ok());
  EXPECT_FALSE(TokenTable::ReadFile((dir.path() / "missing").string()).ok());
}

TEST(Authenticator, MissingTokenAndLowRoleNameTheRoleNeeded) {
  absl::StatusOr<TokenTable> table =
      TokenTable::Parse("abcdefghijklmnop reader cell\n", "tokens");
  ASSERT_TRUE(table.ok());
  const Authenticator auth(*std::move(table));
  Caller caller;
  absl::Status missing =
      auth.Check("", "", Role::kOperator, "SaveTool", &caller);
  EXPECT_EQ(missing.code(), absl::StatusCode::kUnauthenticated);
  EXPECT_NE(missing.message().find("role operator"), std::string::npos)
      << missing;
  absl::Status unknown = auth.Check("Bearer zzzzzzzzzzzzzzzzzz", "",
                                    Role::kReader, "GetTool", &caller);
  EXPECT_EQ(unknown.code(), absl::StatusCode::kUnauthenticated);
  absl::Status low = auth.Check("Bearer abcdefghijklmnop", "", Role::kAdmin,
                                "DeleteTool", &caller);
  EXPECT_EQ(low.code(), absl::StatusCode::kPermissionDenied);
  EXPECT_NE(low.message().find("DeleteTool needs role admin"),
            std::string::npos)
      << low;
  EXPECT_NE(low.message().find("has role reader"), std::string::npos) << low;
  ASSERT_TRUE(auth.Check("bearer  abcdefghijklmnop ", "", Role::kReader,
                         "GetTool", &caller)
                  .ok());
  EXPECT_EQ(caller.name, "cell");
  EXPECT_EQ(BearerToken("Basic abc"), "");
}

TEST(RequiredRole, EachRpcsRole) {
  EXPECT_EQ(RequiredRole(Rpc::kCalibrate), Role::kReader);
  EXPECT_EQ(RequiredRole(Rpc::kCalibrateBatch), Role::kReader);
  EXPECT_EQ(RequiredRole(Rpc::kGetTool), Role::kReader);
  EXPECT_EQ(RequiredRole(Rpc::kListTools), Role::kReader);
  EXPECT_EQ(RequiredRole(Rpc::kToolHistory), Role::kReader);
  EXPECT_EQ(RequiredRole(Rpc::kGetRobotModel), Role::kReader);
  EXPECT_EQ(RequiredRole(Rpc::kListRobotModels), Role::kReader);
  EXPECT_EQ(RequiredRole(Rpc::kRobotModelHistory), Role::kReader);
  EXPECT_EQ(RequiredRole(Rpc::kSaveTool), Role::kOperator);
  EXPECT_EQ(RequiredRole(Rpc::kDeleteTool), Role::kAdmin);
  EXPECT_EQ(RequiredRole(Rpc::kSaveRobotModel), Role::kAdmin);
  EXPECT_EQ(RequiredRole(Rpc::kDeleteRobotModel), Role::kAdmin);
}

TEST(LogText, EscapesWhatCouldForgeALine) {
  EXPECT_EQ(LogText("r1\nI1216 forged line"), "r1\\nI1216 forged line");
  EXPECT_EQ(ToolName("a\"b", "c\rd"), "a\\\"b/c\\rd");
  EXPECT_EQ(LogText(std::string(300, 'x')).size(), 203u);
}

TEST(CheckName, LengthAndPrintableCharacters) {
  EXPECT_TRUE(CheckName("tool", "gun 2 (Kälte)").ok());
  EXPECT_FALSE(CheckName("tool", "").ok());
  EXPECT_TRUE(CheckName("robot", "", /*required=*/false).ok());
  EXPECT_FALSE(CheckName("tool", std::string(129, 'a')).ok());
  for (const std::string bad :
       {std::string("a\nb"), std::string("a\tb"), std::string("a\x7f"),
        std::string("a\xc2\x85"), std::string("\xff")}) {
    absl::Status status = CheckName("tool", bad);
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << bad;
    EXPECT_NE(status.message().find("tool: "), std::string::npos);
  }
  EXPECT_TRUE(CheckText("note", "line 1\nline 2", 4096).ok());
  EXPECT_FALSE(CheckText("note", std::string(4097, 'a'), 4096).ok());
}

TEST(IsLoopbackListen, OnlyLoopbackAddresses) {
  EXPECT_TRUE(IsLoopbackListen("127.0.0.1:50051"));
  EXPECT_TRUE(IsLoopbackListen("127.1.2.3:0"));
  EXPECT_TRUE(IsLoopbackListen("localhost:50051"));
  EXPECT_TRUE(IsLoopbackListen("[::1]:50051"));
  EXPECT_FALSE(IsLoopbackListen("0.0.0.0:50051"));
  EXPECT_FALSE(IsLoopbackListen("[::]:50051"));
  EXPECT_FALSE(IsLoopbackListen("192.168.1.5:50051"));
  EXPECT_FALSE(IsLoopbackListen("cellserver:50051"));
}

// ---------------------------------------------------------------- servers

class SecurityTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(dir_.ok()) << dir_.error();
    certs_ = testing::MakeTestCertificates(dir_.path());
    ASSERT_TRUE(certs_.ok()) << certs_.error;
    tokens_ = testing::WriteTestTokens(dir_.path());
    config_.listen = "127.0.0.1:0";
    config_.db_path = (dir_.path() / "tools.db").string();
    config_.threads = 2;
  }
  void TearDown() override {
    if (server_) server_->Shutdown(std::chrono::milliseconds(1000));
  }

  void Start() {
    absl::StatusOr<std::unique_ptr<Server>> server = Server::Start(config_);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = *std::move(server);
  }

  ClientOptions Options(const std::string& token = "") const {
    ClientOptions options;
    options.address = server_->address();
    options.timeout = std::chrono::milliseconds(10000);
    options.max_attempts = 1;
    options.token = token;
    if (!config_.tls_cert_file.empty()) options.tls_ca_file = certs_.ca;
    return options;
  }

  testing::ScopedTempDir dir_{
      "tcpcal-security-test-" +
      std::string(
          ::testing::UnitTest::GetInstance()->current_test_info()->name())};
  testing::TestCertificates certs_;
  std::string tokens_;
  ServerConfig config_;
  std::unique_ptr<Server> server_;
};

TEST_F(SecurityTest, PlaintextIsRefusedByATlsServer) {
  config_.tls_cert_file = certs_.server_cert;
  config_.tls_key_file = certs_.server_key;
  Start();
  ClientOptions plain = Options();
  plain.tls_ca_file.clear();
  plain.tls = false;
  Client plaintext(plain);
  absl::StatusOr<v1::CalibrateResponse> refused =
      plaintext.Calibrate(FourPoint("r", "t"));
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kUnavailable)
      << refused.status();

  Client tls(Options());
  absl::StatusOr<v1::CalibrateResponse> answered =
      tls.Calibrate(FourPoint("r", "t"));
  ASSERT_TRUE(answered.ok()) << answered.status();
  EXPECT_EQ(answered->result().status(), v1::STATUS_OK);

  // A client that does not trust the server's CA does not talk to it.
  ClientOptions wrong_ca = Options();
  wrong_ca.tls_ca_file = (dir_.path() / "other_ca.pem").string();
  Client distrustful(wrong_ca);
  EXPECT_EQ(distrustful.Calibrate(FourPoint("r", "t")).status().code(),
            absl::StatusCode::kUnavailable);
}

TEST_F(SecurityTest, MutualTlsRefusesClientsWithoutATrustedCertificate) {
  config_.tls_cert_file = certs_.server_cert;
  config_.tls_key_file = certs_.server_key;
  config_.tls_client_ca_file = certs_.ca;
  Start();
  Client anonymous(Options());
  EXPECT_EQ(anonymous.Calibrate(FourPoint("r", "t")).status().code(),
            absl::StatusCode::kUnavailable);

  ClientOptions stranger = Options();
  stranger.tls_cert_file = certs_.stranger_cert;
  stranger.tls_key_file = certs_.stranger_key;
  EXPECT_EQ(Client(stranger).Calibrate(FourPoint("r", "t")).status().code(),
            absl::StatusCode::kUnavailable);

  ClientOptions cell = Options();
  cell.tls_cert_file = certs_.client_cert;
  cell.tls_key_file = certs_.client_key;
  Client client(cell);
  absl::StatusOr<v1::CalibrateResponse> answered =
      client.Calibrate(FourPoint("r", "t"));
  ASSERT_TRUE(answered.ok()) << answered.status();
  // Without tokens the certificate's subject is who saves.
  v1::SaveToolRequest save;
  *save.mutable_record() = Record("r1", "gun");
  absl::StatusOr<v1::ToolRecord> saved = client.SaveTool(save);
  ASSERT_TRUE(saved.ok()) << saved.status();
  EXPECT_EQ(saved->saved_by(), "CN=cell4,O=plant");
}

TEST_F(SecurityTest, MutualTlsWithTokensRecordsTheTokensName) {
  config_.tls_cert_file = certs_.server_cert;
  config_.tls_key_file = certs_.server_key;
  config_.tls_client_ca_file = certs_.ca;
  config_.auth_tokens_file = tokens_;
  Start();
  ClientOptions cell = Options(kOperator);
  cell.tls_cert_file = certs_.client_cert;
  cell.tls_key_file = certs_.client_key;
  Client client(cell);
  v1::SaveToolRequest save;
  *save.mutable_record() = Record("r1", "gun");
  absl::StatusOr<v1::ToolRecord> saved = client.SaveTool(save);
  ASSERT_TRUE(saved.ok()) << saved.status();
  EXPECT_EQ(saved->saved_by(), "cell operator");
}

// Every RPC, called with each role's token and with none: each role is
// allowed exactly its RPCs, and the refusals name the role needed.
TEST_F(SecurityTest, EachRoleIsAllowedExactlyItsRpcs) {
  config_.auth_tokens_file = tokens_;
  Start();
  // Something to read, get and delete.
  {
    Client admin(Options(kAdmin));
    v1::SaveToolRequest save;
    for (int i = 0; i < 3; ++i) {
      *save.mutable_record() = Record("r1", "t" + std::to_string(i));
      ASSERT_TRUE(admin.SaveTool(save).ok());
    }
  }
  int deleted = 0;
  struct Case {
    const char* rpc;
    Role needed;
    std::function<absl::Status(Client&)> call;
  };
  const v1::RobotModel model;  // no joints: admitted, then INVALID_ARGUMENT
  const std::vector<Case> cases = {
      {"Calibrate", Role::kReader,
       [](Client& c) { return c.Calibrate(FourPoint("r", "t")).status(); }},
      {"Calibrate with a save", Role::kOperator,
       [](Client& c) {
         v1::CalibrateRequest request = FourPoint("r2", "saved");
         request.mutable_save()->set_save(true);
         return c.Calibrate(request).status();
       }},
      {"CalibrateBatch", Role::kReader,
       [](Client& c) {
         return c.CalibrateBatch({FourPoint("r", "t")},
                                 [](int64_t, v1::CalibrateResponse&&) {});
       }},
      {"CalibrateBatch with a save", Role::kOperator,
       [](Client& c) {
         v1::CalibrateRequest request = FourPoint("r2", "batch");
         request.mutable_save()->set_save(true);
         return c.CalibrateBatch({request},
                                 [](int64_t, v1::CalibrateResponse&&) {});
       }},
      {"GetTool", Role::kReader,
       [](Client& c) { return c.GetTool("r1", "t0").status(); }},
      {"ListTools", Role::kReader,
       [](Client& c) { return c.ListTools().status(); }},
      {"ToolHistory", Role::kReader,
       [](Client& c) { return c.ToolHistory("r1", "t0").status(); }},
      {"GetRobotModel", Role::kReader,
       [](Client& c) {
         absl::Status s = c.GetRobotModel("none").status();
         return absl::IsNotFound(s) ? absl::OkStatus() : s;
       }},
      {"ListRobotModels", Role::kReader,
       [](Client& c) { return c.ListRobotModels().status(); }},
      {"RobotModelHistory", Role::kReader,
       [](Client& c) {
         absl::Status s = c.RobotModelHistory("none").status();
         return absl::IsNotFound(s) ? absl::OkStatus() : s;
       }},
      {"SaveTool", Role::kOperator,
       [](Client& c) {
         v1::SaveToolRequest save;
         *save.mutable_record() = Record("r3", "x");
         return c.SaveTool(save).status();
       }},
      {"SaveTool with a looser drift limit", Role::kAdmin,
       [](Client& c) {
         v1::SaveToolRequest save;
         *save.mutable_record() = Record("r3", "x", 50.0);
         save.mutable_drift_limit()->set_max_mm(100.0);
         return c.SaveTool(save).status();
       }},
      {"DeleteTool", Role::kAdmin,
       [&deleted](Client& c) {
         return c.DeleteTool("r1", "t" + std::to_string(deleted++ % 3))
             .status();
       }},
      {"SaveRobotModel", Role::kAdmin,
       [&model](Client& c) {
         absl::Status s = c.SaveRobotModel("m", model).status();
         return absl::IsInvalidArgument(s) ? absl::OkStatus() : s;
       }},
      {"DeleteRobotModel", Role::kAdmin,
       [](Client& c) {
         absl::Status s = c.DeleteRobotModel("none").status();
         return absl::IsNotFound(s) ? absl::OkStatus() : s;
       }},
  };
  const std::vector<std::pair<Role, const char*>> roles = {
      {Role::kReader, kReader},
      {Role::kOperator, kOperator},
      {Role::kAdmin, kAdmin}};
  for (const Case& c : cases) {
    // No token, and a token the server does not know.
    for (const char* token : {"", "not-a-token-of-this-server"}) {
      Client client(Options(token));
      const absl::Status status = c.call(client);
      EXPECT_EQ(status.code(), absl::StatusCode::kUnauthenticated)
          << c.rpc << " token '" << token << "': " << status;
      EXPECT_NE(status.message().find("bearer token"), std::string::npos)
          << c.rpc << ": " << status;
    }
    for (const auto& [role, token] : roles) {
      Client client(Options(token));
      const absl::Status status = c.call(client);
      if (static_cast<int>(role) >= static_cast<int>(c.needed)) {
        EXPECT_TRUE(status.ok())
            << c.rpc << " as " << RoleName(role) << ": " << status;
      } else {
        EXPECT_EQ(status.code(), absl::StatusCode::kPermissionDenied)
            << c.rpc << " as " << RoleName(role) << ": " << status;
        // The role of the first check it fails: the RPC's, or the step's
        // (a save, a looser drift limit).
        EXPECT_NE(status.message().find("needs role "), std::string::npos)
            << c.rpc << ": " << status;
      }
    }
  }
}

TEST_F(SecurityTest, SavedByIsTheTokensNameAndNotTheCallers) {
  config_.auth_tokens_file = tokens_;
  Start();
  Client op(Options(kOperator));
  v1::SaveToolRequest save;
  *save.mutable_record() = Record("r1", "gun");
  save.mutable_record()->set_saved_by("someone else");
  absl::StatusOr<v1::ToolRecord> saved = op.SaveTool(save);
  ASSERT_TRUE(saved.ok()) << saved.status();
  EXPECT_EQ(saved->saved_by(), "cell operator");

  v1::CalibrateRequest request = FourPoint("r1", "pin");
  request.mutable_save()->set_save(true);
  absl::StatusOr<v1::CalibrateResponse> calibrated = op.Calibrate(request);
  ASSERT_TRUE(calibrated.ok()) << calibrated.status();
  ASSERT_TRUE(calibrated->save().saved()) << calibrated->save().reason();
  EXPECT_EQ(calibrated->save().record().saved_by(), "cell operator");

  Client admin(Options(kAdmin));
  absl::StatusOr<v1::ToolRecord> deletion = admin.DeleteTool("r1", "gun");
  ASSERT_TRUE(deletion.ok()) << deletion.status();
  EXPECT_EQ(deletion->saved_by(), "plant admin");
  absl::StatusOr<std::vector<v1::ToolRecord>> history =
      admin.ToolHistory("r1", "gun");
  ASSERT_TRUE(history.ok());
  ASSERT_EQ(history->size(), 2u);
  EXPECT_EQ((*history)[0].saved_by(), "cell operator");
  EXPECT_EQ((*history)[1].saved_by(), "plant admin");
}

TEST_F(SecurityTest, TheDriftFlagCannotBeSilencedBelowAdmin) {
  config_.auth_tokens_file = tokens_;
  Start();
  Client op(Options(kOperator));
  v1::SaveToolRequest save;
  *save.mutable_record() = Record("r1", "gun", 0.0);
  ASSERT_TRUE(op.SaveTool(save).ok());
  // Moved by 100 mm, with a limit of 1000 mm that would hide it.
  *save.mutable_record() = Record("r1", "gun", 100.0);
  save.mutable_drift_limit()->set_max_mm(1000.0);
  absl::StatusOr<v1::ToolRecord> refused = op.SaveTool(save);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kPermissionDenied);
  // A tighter limit is anyone's.
  save.mutable_drift_limit()->set_max_mm(0.5);
  absl::StatusOr<v1::ToolRecord> tighter = op.SaveTool(save);
  ASSERT_TRUE(tighter.ok()) << tighter.status();
  EXPECT_TRUE(tighter->drift().exceeds_limit());
}

TEST_F(SecurityTest, ANonLoopbackAddressWithoutTlsIsRefused) {
  config_.listen = "0.0.0.0:0";
  absl::StatusOr<std::unique_ptr<Server>> refused = Server::Start(config_);
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_NE(refused.status().message().find("without TLS"), std::string::npos)
      << refused.status();
  EXPECT_NE(refused.status().message().find("--allow-insecure-remote"),
            std::string::npos);
  // Refused before anything else: no database was opened.
  EXPECT_FALSE(fs::exists(config_.db_path));
}

TEST_F(SecurityTest, ASecondServerOnAPortInUseFailsNamingThePort) {
  Start();
  ServerConfig second = config_;
  second.listen = server_->address();
  second.db_path = (dir_.path() / "other.db").string();
  absl::StatusOr<std::unique_ptr<Server>> refused = Server::Start(second);
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.status().message().find(
                absl::StrCat("port ", server_->port(), " is in use")),
            std::string::npos)
      << refused.status();
}

TEST_F(SecurityTest, EchoIsOffUnlessAskedFor) {
  Start();
  Client client(Options());
  EXPECT_EQ(client.Echo(FourPoint("r", "t")).status().code(),
            absl::StatusCode::kUnimplemented);
}

grpc::ByteBuffer Bytes(const std::string& bytes) {
  grpc::Slice slice(bytes);
  return grpc::ByteBuffer(&slice, 1);
}

// A unary call of raw bytes; its status.
grpc::Status RawCall(const std::string& address, const std::string& method,
                     const std::string& bytes) {
  grpc::GenericStub stub(
      grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
  grpc::CompletionQueue cq;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(30));
  auto call = stub.PrepareUnaryCall(&context, method, Bytes(bytes), &cq);
  call->StartCall();
  grpc::ByteBuffer response;
  grpc::Status status;
  call->Finish(&response, &status, call.get());
  void* tag = nullptr;
  bool ok = false;
  EXPECT_TRUE(cq.Next(&tag, &ok));
  return status;
}

TEST_F(SecurityTest, UnparseableLibraryRequestsAreInvalidArgument) {
  Start();
  for (const char* method :
       {"SaveTool", "GetTool", "ListTools", "ToolHistory", "DeleteTool",
        "SaveRobotModel", "GetRobotModel", "ListRobotModels",
        "RobotModelHistory", "DeleteRobotModel"}) {
    const grpc::Status status =
        RawCall(server_->address(),
                absl::StrCat("/tcpcal.v1.CalibrationService/", method),
                "\xff\xff\xff\xff\x0f\x12");
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << method;
    EXPECT_NE(status.error_message().find("do not parse as a tcpcal.v1."),
              std::string::npos)
        << method << ": " << status.error_message();
  }
}

TEST_F(SecurityTest, NamesAndNotesOverTheLimitsAreInvalidArgument) {
  Start();
  Client client(Options());
  v1::SaveToolRequest save;
  *save.mutable_record() = Record("r1", "gun\nI1216 12:00:00 forged");
  absl::StatusOr<v1::ToolRecord> newline = client.SaveTool(save);
  EXPECT_EQ(newline.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(newline.status().message().find("record.tool"), std::string::npos)
      << newline.status();
  *save.mutable_record() = Record(std::string(200, 'r'), "gun");
  EXPECT_EQ(client.SaveTool(save).status().code(),
            absl::StatusCode::kInvalidArgument);
  *save.mutable_record() = Record("r1", "gun");
  save.mutable_record()->set_note(std::string(15 << 20, 'n'));
  absl::StatusOr<v1::ToolRecord> huge = client.SaveTool(save);
  EXPECT_EQ(huge.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(huge.status().message().find("record.note: 15728640 bytes"),
            std::string::npos)
      << huge.status();
  // A save through Calibrate: answered, not saved, and says why.
  v1::CalibrateRequest request = FourPoint("r1", "t\x01");
  request.mutable_save()->set_save(true);
  absl::StatusOr<v1::CalibrateResponse> calibrated = client.Calibrate(request);
  ASSERT_TRUE(calibrated.ok()) << calibrated.status();
  EXPECT_FALSE(calibrated->save().saved());
  EXPECT_NE(calibrated->save().reason().find("not saved: tool: "),
            std::string::npos)
      << calibrated->save().reason();
  EXPECT_EQ(client.ListTools().value().size(), 0u);
}

TEST_F(SecurityTest, ListToolsAndToolHistoryComeByPages) {
  Start();
  Client client(Options());
  v1::SaveToolRequest save;
  for (int i = 0; i < 250; ++i) {
    *save.mutable_record() =
        Record(absl::StrCat("r", i % 3), absl::StrCat("t", 1000 + i));
    ASSERT_TRUE(client.SaveTool(save).ok());
  }
  for (int i = 0; i < 7; ++i) {
    *save.mutable_record() = Record("r0", "hist", i * 0.01);
    ASSERT_TRUE(client.SaveTool(save).ok());
  }
  auto stub = v1::CalibrationService::NewStub(grpc::CreateChannel(
      server_->address(), grpc::InsecureChannelCredentials()));
  v1::ListToolsRequest request;
  request.set_page_size(100);
  std::vector<std::string> keys;
  int pages = 0;
  do {
    grpc::ClientContext context;
    v1::ListToolsResponse response;
    ASSERT_TRUE(stub->ListTools(&context, request, &response).ok());
    EXPECT_LE(response.tools_size(), 100);
    for (const v1::ToolRecord& r : response.tools()) {
      keys.push_back(r.robot() + "/" + r.tool());
    }
    request.set_page_token(response.next_page_token());
    ++pages;
  } while (!request.page_token().empty() && pages < 10);
  EXPECT_EQ(pages, 3);
  ASSERT_EQ(keys.size(), 251u);
  EXPECT_TRUE(std::is_sorted(keys.begin(), keys.end()));
  EXPECT_EQ(std::adjacent_find(keys.begin(), keys.end()), keys.end());

  // The client follows the pages.
  absl::StatusOr<std::vector<v1::ToolRecord>> all = client.ListTools("", 7);
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->size(), 251u);
  absl::StatusOr<std::vector<v1::ToolRecord>> r0 = client.ListTools("r0", 10);
  ASSERT_TRUE(r0.ok());
  EXPECT_EQ(r0->size(), 85u);  // 84 of the 250, and "hist"
  absl::StatusOr<std::vector<v1::ToolRecord>> history =
      client.ToolHistory("r0", "hist", 3);
  ASSERT_TRUE(history.ok());
  ASSERT_EQ(history->size(), 7u);
  for (int i = 0; i < 7; ++i) EXPECT_EQ((*history)[i].revision(), i + 1);

  // A token that is not one of the server's.
  grpc::ClientContext context;
  v1::ListToolsResponse response;
  request.set_page_token("garbage!");
  const grpc::Status bad = stub->ListTools(&context, request, &response);
  EXPECT_EQ(bad.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(bad.error_message().find("page_token"), std::string::npos);
  grpc::ClientContext negative_context;
  request.set_page_token("");
  request.set_page_size(-1);
  EXPECT_EQ(stub->ListTools(&negative_context, request, &response).error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);
}

// The database locked from outside: saves (SaveTool, and Calibrate's on a
// solver thread) give UNAVAILABLE within their deadline, with an error id
// and neither the path nor SQL; reads still answer (they do not queue
// behind the saves).
TEST_F(SecurityTest, ALockedStoreIsUnavailableWithoutLeakingItsPath) {
  Start();
  {
    Client client(Options());
    v1::SaveToolRequest save;
    *save.mutable_record() = Record("r1", "gun");
    ASSERT_TRUE(client.SaveTool(save).ok());
  }
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(config_.db_path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr),
            SQLITE_OK);
  ClientOptions options = Options();
  options.timeout = std::chrono::milliseconds(3000);
  Client client(options);
  // As many saves as the library has writer threads: each waits for the
  // lock (the database's, or the writer connection's) within its deadline.
  std::vector<absl::Status> saves(2);
  std::vector<std::thread> threads;
  for (size_t i = 0; i < saves.size(); ++i) {
    threads.emplace_back([&, i] {
      v1::SaveToolRequest save;
      *save.mutable_record() = Record("r1", absl::StrCat("t", i));
      saves[i] = client.SaveTool(save).status();
    });
  }
  // And a solve that saves, whose save waits on a solver thread.
  absl::Status solve_and_save;
  threads.emplace_back([&] {
    v1::CalibrateRequest request = FourPoint("r1", "solved");
    request.mutable_save()->set_save(true);
    solve_and_save = client.Calibrate(request).status();
  });
  // Reads answer meanwhile, from their own pool.
  for (int i = 0; i < 5; ++i) {
    absl::StatusOr<std::vector<v1::ToolRecord>> listed = client.ListTools();
    ASSERT_TRUE(listed.ok()) << listed.status();
    EXPECT_EQ(listed->size(), 1u);
  }
  for (std::thread& t : threads) t.join();
  sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(db);
  saves.push_back(solve_and_save);
  for (const absl::Status& status : saves) {
    EXPECT_EQ(status.code(), absl::StatusCode::kUnavailable) << status;
    EXPECT_NE(status.message().find("error id e-"), std::string::npos)
        << status;
    EXPECT_EQ(status.message().find(dir_.path().string()), std::string::npos)
        << status;
    EXPECT_EQ(status.message().find("BEGIN"), std::string::npos) << status;
  }
  // Unlocked, saves go through again.
  v1::SaveToolRequest save;
  *save.mutable_record() = Record("r1", "after");
  EXPECT_TRUE(Client(Options()).SaveTool(save).ok());
}

// ------------------------------------------------------------ the CLI

// tcpcal with args, TCPCAL_TOKEN set to token when it is not empty.
testing::CommandRun Tcpcal(const std::string& args,
                           const std::string& token = "") {
  const std::string cli = std::string("'") + TCPCAL_CLI + "' " + args;
  if (token.empty())
    return testing::RunCommand("/usr/bin/env", "-u TCPCAL_TOKEN " + cli);
  return testing::RunCommand("/usr/bin/env",
                             "TCPCAL_TOKEN=" + token + " " + cli);
}

// A file holding token, mode 600.
std::string TokenFile(const fs::path& dir, const std::string& name,
                      const std::string& token) {
  const fs::path path = dir / name;
  std::ofstream(path) << token << "\n";
  chmod(path.c_str(), 0600);
  return path.string();
}

// tcpcal against a server with mutual TLS and tokens: --tls-ca, --tls-cert,
// --tls-key, --token-file and TCPCAL_TOKEN; the server's refusals and the
// CLI's own (exit 2 before any call).
TEST_F(SecurityTest, TheCliTalksTlsAndSendsItsToken) {
  config_.tls_cert_file = certs_.server_cert;
  config_.tls_key_file = certs_.server_key;
  config_.tls_client_ca_file = certs_.ca;
  config_.auth_tokens_file = tokens_;
  Start();
  const std::string server = " --server " + server_->address();
  const std::string tls = " --tls-ca '" + certs_.ca + "' --tls-cert '" +
                          certs_.client_cert + "' --tls-key '" +
                          certs_.client_key + "'";
  const std::string log = "'" + (kDatasets / "four_point.csv").string() + "'";
  const std::string operator_file =
      TokenFile(dir_.path(), "operator.token", kOperator);

  // Plaintext against TLS: no answer.
  testing::CommandRun run = Tcpcal("tools list" + server, kReader);
  EXPECT_EQ(run.code, 3) << run.err;
  // TLS without a client certificate under mutual TLS: no answer either.
  run =
      Tcpcal("tools list" + server + " --tls-ca '" + certs_.ca + "'", kReader);
  EXPECT_EQ(run.code, 3) << run.err;
  // Certificates without a token: the server names the role needed.
  run = Tcpcal("tools list" + server + tls);
  EXPECT_EQ(run.code, 3) << run.err;
  EXPECT_NE(run.err.find("needs a bearer token of role reader"),
            std::string::npos)
      << run.err;
  // TCPCAL_TOKEN of a reader: reads, and solves without saving.
  run = Tcpcal("tools list" + server + tls, kReader);
  EXPECT_EQ(run.code, 0) << run.err;
  EXPECT_EQ(run.out, "no tools in the library\n");
  run = Tcpcal("solve --quiet " + log + server + tls, kReader);
  EXPECT_EQ(run.code, 0) << run.err;
  // ... but not a save: the role needed, named.
  run = Tcpcal("solve --quiet --save " + log + server + tls, kReader);
  EXPECT_EQ(run.code, 3) << run.err;
  EXPECT_NE(run.err.find("needs role operator"), std::string::npos) << run.err;
  // --token-file of an operator saves, and wins over TCPCAL_TOKEN.
  run = Tcpcal("solve --save " + log + server + tls + " --token-file '" +
                   operator_file + "'",
               kReader);
  EXPECT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.err.find("saved revision 1"), std::string::npos) << run.err;
  run = Tcpcal("tools list --format json" + server + tls, kReader);
  ASSERT_EQ(run.code, 0) << run.err;
  v1::ListToolsResponse listed;
  ASSERT_TRUE(
      google::protobuf::util::JsonStringToMessage(run.out, &listed).ok())
      << run.out;
  ASSERT_EQ(listed.tools_size(), 1);
  EXPECT_EQ(listed.tools(0).saved_by(), "cell operator");
  // Deleting needs admin.
  run = Tcpcal("tools delete " + listed.tools(0).robot() + " " +
               listed.tools(0).tool() + server + tls + " --token-file '" +
               operator_file + "'");
  EXPECT_NE(run.code, 0);
  EXPECT_NE(run.err.find("needs role admin"), std::string::npos) << run.err;

  // The CLI's own refusals, before any call: exit 2, naming the flag.
  const std::vector<std::pair<std::string, std::string>> refusals = {
      {"tools list" + server + " --tls-cert '" + certs_.client_cert + "'",
       "--tls-cert and --tls-key go together"},
      {"tools list" + server + tls + " --token-file " +
           (dir_.path() / "absent").string(),
       "--token-file " + (dir_.path() / "absent").string()},
      {"tools list" + server + " --tls-ca " +
           (dir_.path() / "absent.pem").string(),
       "--tls-ca " + (dir_.path() / "absent.pem").string()},
      {"solve " + log + " --token-file '" + operator_file + "'",
       "give --server"},
  };
  for (const auto& [args, message] : refusals) {
    run = Tcpcal(args, kReader);
    EXPECT_EQ(run.code, 2) << args << "\n" << run.err;
    EXPECT_NE(run.err.find(message), std::string::npos) << args << "\n"
                                                        << run.err;
  }
  // A token file that holds no token.
  const std::string empty = TokenFile(dir_.path(), "empty.token", "");
  run = Tcpcal("tools list" + server + tls + " --token-file '" + empty + "'");
  EXPECT_EQ(run.code, 2) << run.err;
  EXPECT_NE(run.err.find("empty"), std::string::npos) << run.err;
}

// solve --save exits non-zero when a save did not happen, and says which:
// 1 for a result refused by --max-rms, 3 for a save the library failed.
TEST_F(SecurityTest, SolveSaveFailsWhenASaveDidNotHappen) {
  Start();
  const std::string server = " --server " + server_->address();
  const std::string log = "'" + (kDatasets / "four_point.csv").string() + "'";
  testing::CommandRun run =
      Tcpcal("solve --quiet --save --max-rms 0.000001 " + log + server);
  EXPECT_EQ(run.code, 1) << run.err;
  EXPECT_NE(run.err.find("not saved: RMS residual"), std::string::npos)
      << run.err;
  EXPECT_NE(run.err.find("1 of 1 result not saved"), std::string::npos)
      << run.err;
  run = Tcpcal("solve --quiet --save " + log + server);
  EXPECT_EQ(run.code, 0) << run.err;

  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(config_.db_path.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr),
            SQLITE_OK);
  run = Tcpcal("solve --quiet --save --timeout 3 " + log + server);
  sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(db);
  EXPECT_EQ(run.code, 3) << run.err;
  EXPECT_NE(run.err.find("error id e-"), std::string::npos) << run.err;
  EXPECT_EQ(run.err.find(config_.db_path), std::string::npos) << run.err;
}

// tools list and tools history follow the pages: more tools than a page.
TEST_F(SecurityTest, TheCliFollowsThePages) {
  Start();
  Client client(Options());
  constexpr int kTools = 230;  // a page is 100
  for (int i = 0; i < kTools; ++i) {
    v1::SaveToolRequest save;
    *save.mutable_record() = Record("r1", absl::StrFormat("t%03d", i));
    ASSERT_TRUE(client.SaveTool(save).ok());
  }
  for (int i = 0; i < 120; ++i) {
    v1::SaveToolRequest save;
    *save.mutable_record() = Record("r1", "t000", 1.0 + 1e-3 * i);
    ASSERT_TRUE(client.SaveTool(save).ok());
  }
  const std::string server = " --server " + server_->address();
  testing::CommandRun run = Tcpcal("tools list --format json" + server);
  ASSERT_EQ(run.code, 0) << run.err;
  v1::ListToolsResponse listed;
  ASSERT_TRUE(
      google::protobuf::util::JsonStringToMessage(run.out, &listed).ok());
  ASSERT_EQ(listed.tools_size(), kTools);
  EXPECT_EQ(listed.tools(kTools - 1).tool(), "t229");
  EXPECT_TRUE(listed.next_page_token().empty());
  run = Tcpcal("tools list" + server);
  ASSERT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("t229"), std::string::npos);
  run = Tcpcal("tools history --format json r1 t000" + server);
  ASSERT_EQ(run.code, 0) << run.err;
  v1::ToolHistoryResponse history;
  ASSERT_TRUE(
      google::protobuf::util::JsonStringToMessage(run.out, &history).ok());
  ASSERT_EQ(history.records_size(), 121);
  EXPECT_EQ(history.records(120).revision(), 121);
}

}  // namespace
}  // namespace tcpcal
