// The gRPC service end to end: a real server on 127.0.0.1 (ephemeral port)
// with a real SQLite tool library, called through tcpcal::Client.
#include "server/server.h"

#include <google/protobuf/util/message_differencer.h>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include "client/client.h"
#include "engine/convert.h"
#include "io/robot_model_file.h"
#include "standard/health.grpc.pb.h"
#include "tests/support/temp_dir.h"

namespace tcpcal {
namespace {

namespace fs = std::filesystem;
using google::protobuf::util::MessageDifferencer;

const fs::path kDatasets = fs::path(TCPCAL_DATASETS_DIR);

std::vector<fs::path> TopLevelDatasets() {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(kDatasets)) {
    if (entry.path().extension() == ".csv") files.push_back(entry.path());
  }
  for (const auto& entry : fs::directory_iterator(kDatasets / "real")) {
    if (entry.path().extension() == ".csv") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<v1::CalibrateRequest> Requests(const fs::path& csv) {
  absl::StatusOr<LogRequests> log = ReadLogRequests(csv.string());
  EXPECT_TRUE(log.ok()) << log.status();
  std::vector<v1::CalibrateRequest> requests;
  if (!log.ok()) return requests;
  for (size_t i = 0; i < log->requests.size(); ++i) {
    if (log->row_errors[i].empty()) requests.push_back(log->requests[i]);
  }
  return requests;
}

v1::CalibrateRequest Named(const fs::path& csv, const std::string& robot,
                           const std::string& tool) {
  std::vector<v1::CalibrateRequest> requests = Requests(csv);
  EXPECT_FALSE(requests.empty());
  v1::CalibrateRequest request = requests.at(0);
  request.mutable_problem()->set_robot(robot);
  request.mutable_problem()->set_tool(tool);
  return request;
}

// A problem of n copies of long_stream's poses: a solve of many ms.
v1::CalibrateRequest Heavy(int copies) {
  v1::CalibrateRequest request = Requests(kDatasets / "long_stream.csv").at(0);
  v1::Problem* problem = request.mutable_problem();
  const int base = problem->poses_size();
  for (int c = 1; c < copies; ++c) {
    for (int i = 0; i < base; ++i) *problem->add_poses() = problem->poses(i);
  }
  return request;
}

class ServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(dir_.ok()) << dir_.error();
    config_.listen = "127.0.0.1:0";
    // The server makes no folder but its default var/.
    fs::create_directories(dir_.path() / "var");
    config_.db_path = (dir_.path() / "var" / "tools.db").string();
    config_.threads = 2;
  }
  void TearDown() override {
    client_.reset();
    if (server_) server_->Shutdown(std::chrono::milliseconds(2000));
    server_.reset();
  }

  void Start() {
    absl::StatusOr<std::unique_ptr<Server>> server = Server::Start(config_);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = *std::move(server);
    ClientOptions options;
    options.address = server_->address();
    options.timeout = std::chrono::milliseconds(30000);
    client_ = std::make_unique<Client>(options);
  }

  void Restart() {
    client_.reset();
    server_->Shutdown(std::chrono::milliseconds(2000));
    server_.reset();
    Start();
  }

  grpc::health::v1::HealthCheckResponse::ServingStatus Health() {
    auto channel = grpc::CreateChannel(server_->address(),
                                       grpc::InsecureChannelCredentials());
    auto stub = grpc::health::v1::Health::NewStub(channel);
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() +
                         std::chrono::seconds(10));
    grpc::health::v1::HealthCheckRequest request;
    grpc::health::v1::HealthCheckResponse response;
    const grpc::Status status = stub->Check(&context, request, &response);
    EXPECT_TRUE(status.ok()) << status.error_message();
    return response.status();
  }

  std::vector<v1::CalibrateResponse> Batch(
      const std::vector<v1::CalibrateRequest>& requests, absl::Status* status,
      const StreamOptions& options = {}) {
    std::vector<v1::CalibrateResponse> responses(requests.size());
    std::vector<int> seen(requests.size(), 0);
    *status = client_->CalibrateBatch(
        requests,
        [&](int64_t index, v1::CalibrateResponse&& response) {
          ASSERT_GE(index, 0);
          ASSERT_LT(index, static_cast<int64_t>(requests.size()));
          ++seen[index];
          responses[index] = std::move(response);
        },
        options);
    if (status->ok()) {
      for (size_t i = 0; i < seen.size(); ++i) {
        EXPECT_EQ(seen[i], 1) << "request " << i;
      }
    }
    return responses;
  }

  testing::ScopedTempDir dir_{
      "tcpcal-server-test-" +
      std::string(
          ::testing::UnitTest::GetInstance()->current_test_info()->name())};
  ServerConfig config_;
  std::unique_ptr<Server> server_;
  std::unique_ptr<Client> client_;
};

TEST_F(ServerTest, EveryDatasetGivesTheLocalResult) {
  Start();
  int compared = 0;
  for (const fs::path& csv : TopLevelDatasets()) {
    for (const v1::CalibrateRequest& request : Requests(csv)) {
      if (request.problem().poses_size() == 0) continue;
      const v1::Result local = SolveProblem(request.problem());
      absl::StatusOr<v1::CalibrateResponse> remote =
          client_->Calibrate(request);
      if (local.status() == v1::STATUS_INVALID_INPUT) {
        EXPECT_EQ(remote.status().code(), absl::StatusCode::kInvalidArgument)
            << csv;
        continue;
      }
      ASSERT_TRUE(remote.ok()) << csv << ": " << remote.status();
      EXPECT_TRUE(MessageDifferencer::Equals(local, remote->result()))
          << csv << "\nlocal:  " << local.ShortDebugString().substr(0, 300)
          << "\nremote: " << remote->result().ShortDebugString().substr(0, 300);
      ++compared;
      if (csv.filename() == "fleet.csv" && compared > 40) break;
    }
  }
  EXPECT_GT(compared, 20);
}

TEST_F(ServerTest, FleetThroughCalibrateBatchMatchesLocal) {
  Start();
  const std::vector<v1::CalibrateRequest> requests =
      Requests(kDatasets / "fleet.csv");
  ASSERT_EQ(requests.size(), 300u);
  absl::Status status;
  const std::vector<v1::CalibrateResponse> responses = Batch(requests, &status);
  ASSERT_TRUE(status.ok()) << status;
  int ok = 0;
  for (size_t i = 0; i < requests.size(); ++i) {
    const v1::Result local = SolveProblem(requests[i].problem());
    EXPECT_TRUE(MessageDifferencer::Equals(local, responses[i].result()))
        << "problem " << i;
    ok += responses[i].result().status() == v1::STATUS_OK;
  }
  EXPECT_EQ(ok, 300);
}

TEST_F(ServerTest, ResultsStreamBackBeforeTheStreamEnds) {
  // Each request is sent only after the previous one is answered, which
  // deadlocks (and times out) if the server held results until the end.
  config_.limits.batch_window = 4;
  Start();
  const std::vector<v1::CalibrateRequest> requests =
      Requests(kDatasets / "fleet.csv");
  std::mutex mu;
  std::condition_variable answered;
  int64_t last_answered = -1;
  size_t next = 0;
  bool stalled = false;
  StreamOptions options;
  options.chunk_size = 1;
  options.timeout = std::chrono::milliseconds(60000);
  const absl::Status status = client_->CalibrateStream(
      [&](v1::CalibrateRequest* request) {
        if (next == 20) return false;
        std::unique_lock<std::mutex> lock(mu);
        if (!answered.wait_for(lock, std::chrono::seconds(20), [&] {
              return last_answered + 1 == static_cast<int64_t>(next);
            })) {
          stalled = true;
          return false;
        }
        *request = requests[next++];
        return true;
      },
      [&](int64_t index, v1::CalibrateResponse&&) {
        std::lock_guard<std::mutex> lock(mu);
        last_answered = std::max(last_answered, index);
        answered.notify_all();
      },
      options);
  EXPECT_TRUE(status.ok()) << status;
  EXPECT_FALSE(stalled);
  EXPECT_EQ(last_answered, 19);
}

TEST_F(ServerTest, ALongStreamWithASmallWindowAnswersEverything) {
  config_.limits.batch_window = 16;
  Start();
  const std::vector<v1::CalibrateRequest> fleet =
      Requests(kDatasets / "fleet.csv");
  std::vector<v1::CalibrateRequest> requests;
  for (int i = 0; i < 3000; ++i) requests.push_back(fleet[i % fleet.size()]);
  StreamOptions options;
  options.max_in_flight = 64;
  absl::Status status;
  const std::vector<v1::CalibrateResponse> responses =
      Batch(requests, &status, options);
  ASSERT_TRUE(status.ok()) << status;
  for (size_t i = 0; i < requests.size(); ++i) {
    EXPECT_EQ(responses[i].result().tool(), requests[i].problem().tool());
  }
}

TEST_F(ServerTest, InvalidProblemsAreInvalidArgumentNamingTheField) {
  Start();
  absl::StatusOr<v1::CalibrateResponse> empty =
      client_->Calibrate(v1::CalibrateRequest());
  EXPECT_EQ(empty.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(empty.status().message().find("poses"), std::string::npos)
      << empty.status();

  v1::CalibrateRequest nan = Named(kDatasets / "four_point.csv", "r", "t");
  nan.mutable_problem()->mutable_poses(2)->mutable_position()->set_y(NAN);
  absl::StatusOr<v1::CalibrateResponse> bad = client_->Calibrate(nan);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("poses[2].position"), std::string::npos)
      << bad.status();

  v1::CalibrateRequest rotation = Named(kDatasets / "four_point.csv", "r", "t");
  rotation.mutable_problem()->mutable_poses(1)->mutable_quaternion()->set_w(3);
  bad = client_->Calibrate(rotation);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.status().message().find("poses[1].quaternion"),
            std::string::npos)
      << bad.status();
}

// Calibrate and CalibrateBatch are registered raw, so that bytes that are
// not a request get INVALID_ARGUMENT with a message (typed handlers answer
// UNIMPLEMENTED with none). Sent here through a generic stub, as bytes.
grpc::ByteBuffer Bytes(const std::string& bytes) {
  grpc::Slice slice(bytes);
  return grpc::ByteBuffer(&slice, 1);
}

// Not a protobuf message: field 31, wire type 7 (there is none).
const char kJunk[] = "\xff\xff\xff\xff\x0f\x12";

// Waits for the next event of cq, which must be tag's.
bool Await(grpc::CompletionQueue* cq, void* tag) {
  void* got = nullptr;
  bool ok = false;
  EXPECT_TRUE(cq->Next(&got, &ok));
  EXPECT_EQ(got, tag);
  return ok;
}

TEST_F(ServerTest, CalibrateBytesThatDoNotParseAreInvalidArgument) {
  Start();
  grpc::GenericStub stub(grpc::CreateChannel(
      server_->address(), grpc::InsecureChannelCredentials()));
  grpc::CompletionQueue cq;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(30));
  auto call = stub.PrepareUnaryCall(
      &context, "/tcpcal.v1.CalibrationService/Calibrate", Bytes(kJunk), &cq);
  call->StartCall();
  grpc::ByteBuffer response;
  grpc::Status status;
  call->Finish(&response, &status, call.get());
  Await(&cq, call.get());
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(),
            "request: 6 bytes that do not parse as a "
            "tcpcal.v1.CalibrateRequest (a client of another API version, or "
            "a corrupt message?)");
}

TEST_F(ServerTest, AStreamMessageThatDoesNotParseEndsTheStreamAfterTheRest) {
  Start();
  v1::BatchRequestChunk good;
  *good.add_requests() = Requests(kDatasets / "four_point.csv").at(0);
  grpc::GenericStub stub(grpc::CreateChannel(
      server_->address(), grpc::InsecureChannelCredentials()));
  grpc::CompletionQueue cq;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(30));
  auto call = stub.PrepareCall(
      &context, "/tcpcal.v1.CalibrationService/CalibrateBatch", &cq);
  void* const tag = call.get();
  call->StartCall(tag);
  ASSERT_TRUE(Await(&cq, tag));
  for (const std::string& message :
       {good.SerializeAsString(), std::string(kJunk)}) {
    call->Write(Bytes(message), tag);
    ASSERT_TRUE(Await(&cq, tag));
  }
  call->WritesDone(tag);
  Await(&cq, tag);
  std::vector<int64_t> answered;
  for (;;) {
    grpc::ByteBuffer bytes;
    call->Read(&bytes, tag);
    if (!Await(&cq, tag)) break;
    v1::BatchResponseChunk chunk;
    std::vector<grpc::Slice> slices;
    ASSERT_TRUE(bytes.Dump(&slices).ok());
    std::string serialized;
    for (const grpc::Slice& slice : slices) {
      serialized.append(reinterpret_cast<const char*>(slice.begin()),
                        slice.size());
    }
    ASSERT_TRUE(chunk.ParseFromString(serialized));
    for (const v1::BatchResultItem& item : chunk.items()) {
      answered.push_back(item.index());
      EXPECT_EQ(item.response().result().status(), v1::STATUS_OK);
    }
  }
  grpc::Status status;
  call->Finish(&status, tag);
  Await(&cq, tag);
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(status.error_message(),
            "message 2 of the stream (after 1 requests): bytes that do not "
            "parse as a tcpcal.v1.BatchRequestChunk");
  // The good message before it is answered.
  EXPECT_EQ(answered, std::vector<int64_t>{0});
}

TEST_F(ServerTest, UnderdeterminedIsANormalResponse) {
  Start();
  v1::CalibrateRequest request = Named(kDatasets / "four_point.csv", "r", "t");
  for (int i = 1; i < request.problem().poses_size(); ++i) {
    *request.mutable_problem()->mutable_poses(i) = request.problem().poses(0);
  }
  absl::StatusOr<v1::CalibrateResponse> response = client_->Calibrate(request);
  ASSERT_TRUE(response.ok()) << response.status();
  EXPECT_EQ(response->result().status(), v1::STATUS_UNDERDETERMINED);
  EXPECT_FALSE(response->result().has_tcp());
}

TEST_F(ServerTest, OneBadProblemInABatchFailsOnlyItself) {
  Start();
  std::vector<v1::CalibrateRequest> requests =
      Requests(kDatasets / "fleet.csv");
  requests.resize(10);
  requests[3].mutable_problem()->mutable_poses(0)->mutable_position()->set_x(
      INFINITY);
  requests[6].clear_problem();
  absl::Status status;
  const std::vector<v1::CalibrateResponse> responses = Batch(requests, &status);
  ASSERT_TRUE(status.ok()) << status;
  for (size_t i = 0; i < requests.size(); ++i) {
    const v1::Status expected =
        i == 3 || i == 6 ? v1::STATUS_INVALID_INPUT : v1::STATUS_OK;
    EXPECT_EQ(responses[i].result().status(), expected) << i;
  }
  EXPECT_NE(responses[3].result().message().find("poses[0].position"),
            std::string::npos)
      << responses[3].result().message();
}

TEST_F(ServerTest, LimitsAreResourceExhausted) {
  config_.max_message_bytes = 256 << 10;
  config_.limits.max_poses_per_problem = 1000;
  config_.limits.max_problems_per_chunk = 50;
  Start();
  // Over the message size: gRPC itself refuses it.
  absl::StatusOr<v1::CalibrateResponse> big = client_->Calibrate(Heavy(1));
  EXPECT_EQ(big.status().code(), absl::StatusCode::kResourceExhausted)
      << big.status();
  // Within the size, over the pose limit.
  v1::CalibrateRequest many = Heavy(1);
  many.mutable_problem()->mutable_poses()->DeleteSubrange(1500, 18500);
  absl::StatusOr<v1::CalibrateResponse> poses = client_->Calibrate(many);
  EXPECT_EQ(poses.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_NE(poses.status().message().find("1500 poses"), std::string::npos)
      << poses.status();
  // Inside a batch the same problem is answered on its own.
  std::vector<v1::CalibrateRequest> requests = {
      many, Requests(kDatasets / "four_point.csv")[0]};
  absl::Status status;
  std::vector<v1::CalibrateResponse> responses = Batch(requests, &status);
  ASSERT_TRUE(status.ok()) << status;
  EXPECT_EQ(responses[0].result().status(), v1::STATUS_INVALID_INPUT);
  EXPECT_EQ(responses[1].result().status(), v1::STATUS_OK);
  // A message of more requests than allowed fails the stream.
  std::vector<v1::CalibrateRequest> fleet = Requests(kDatasets / "fleet.csv");
  fleet.resize(100);
  StreamOptions chunky;
  chunky.chunk_size = 100;
  Batch(fleet, &status, chunky);
  EXPECT_EQ(status.code(), absl::StatusCode::kResourceExhausted) << status;
  EXPECT_NE(status.message().find("limit of 50"), std::string::npos) << status;
}

TEST_F(ServerTest, AFullSolverPoolRefusesAtOnce) {
  config_.threads = 1;
  config_.max_queued = 0;
  Start();
  const v1::CalibrateRequest heavy = Heavy(5);
  std::vector<absl::StatusCode> codes(6);
  std::vector<std::thread> callers;
  std::atomic<int> ready{0};
  for (size_t i = 0; i < codes.size(); ++i) {
    callers.emplace_back([&, i] {
      ready.fetch_add(1);
      while (ready.load() < static_cast<int>(codes.size())) {
        std::this_thread::yield();
      }
      codes[i] = client_->Calibrate(heavy).status().code();
    });
  }
  for (std::thread& t : callers) t.join();
  const int ok = std::count(codes.begin(), codes.end(), absl::StatusCode::kOk);
  const int refused = std::count(codes.begin(), codes.end(),
                                 absl::StatusCode::kResourceExhausted);
  EXPECT_GE(ok, 1);
  EXPECT_GE(refused, 1);
  EXPECT_EQ(ok + refused, static_cast<int>(codes.size()));
}

TEST_F(ServerTest, AShortDeadlineEndsTheSolveAndTheServerStaysHealthy) {
  Start();
  ClientOptions hurried = client_->options();
  hurried.timeout = std::chrono::milliseconds(5);
  hurried.max_attempts = 1;
  Client client(hurried);
  absl::StatusOr<v1::CalibrateResponse> response = client.Calibrate(Heavy(5));
  EXPECT_EQ(response.status().code(), absl::StatusCode::kDeadlineExceeded)
      << response.status();
  EXPECT_EQ(Health(), grpc::health::v1::HealthCheckResponse::SERVING);
  // The pool is free again: a normal call goes through.
  absl::StatusOr<v1::CalibrateResponse> next =
      client_->Calibrate(Requests(kDatasets / "four_point.csv")[0]);
  ASSERT_TRUE(next.ok()) << next.status();
  EXPECT_EQ(next->result().status(), v1::STATUS_OK);
}

TEST_F(ServerTest, SavesKeepHistoryAndReportDrift) {
  Start();
  v1::CalibrateRequest request =
      Named(kDatasets / "twelve_noisy.csv", "r7", "gun");
  request.mutable_save()->set_save(true);
  request.mutable_save()->set_note("first");
  request.set_request_id("req-1");
  absl::StatusOr<v1::CalibrateResponse> first = client_->Calibrate(request);
  ASSERT_TRUE(first.ok()) << first.status();
  ASSERT_TRUE(first->save().saved()) << first->save().reason();
  EXPECT_EQ(first->save().record().revision(), 1);
  EXPECT_FALSE(first->save().record().drift().has_previous());
  EXPECT_EQ(first->request_id(), "req-1");

  // The tool moved by 2 mm along x (saved as a measured TCP): a drift over
  // the 1 mm default limit.
  v1::SaveToolRequest cad;
  v1::ToolRecord* record = cad.mutable_record();
  record->set_robot("r7");
  record->set_tool("gun");
  record->set_kind(v1::RECORD_KIND_CAD);
  *record->mutable_tcp() = first->result().tcp();
  record->mutable_tcp()->set_x(record->tcp().x() + 2.0);
  record->set_note("after crash");
  absl::StatusOr<v1::ToolRecord> second = client_->SaveTool(cad);
  ASSERT_TRUE(second.ok()) << second.status();
  EXPECT_EQ(second->revision(), 2);
  EXPECT_TRUE(second->drift().has_previous());
  EXPECT_NEAR(second->drift().distance_mm(), 2.0, 1e-9);
  EXPECT_TRUE(second->drift().exceeds_limit());

  // Acceptance limits: an RMS limit below the result's is not saved.
  v1::CalibrateRequest strict = request;
  strict.mutable_save()->set_max_rms_mm(1e-6);
  absl::StatusOr<v1::CalibrateResponse> refused = client_->Calibrate(strict);
  ASSERT_TRUE(refused.ok()) << refused.status();
  EXPECT_EQ(refused->result().status(), v1::STATUS_OK);
  EXPECT_FALSE(refused->save().saved());
  EXPECT_NE(refused->save().reason().find("RMS"), std::string::npos)
      << refused->save().reason();

  // The same request again (its id req-1) is a retry: the first save's
  // record comes back and nothing is added.
  absl::StatusOr<v1::CalibrateResponse> retried = client_->Calibrate(request);
  ASSERT_TRUE(retried.ok() && retried->save().saved());
  EXPECT_TRUE(MessageDifferencer::Equals(retried->save().record(),
                                         first->save().record()));

  v1::CalibrateRequest recalibrated = request;
  recalibrated.set_request_id("req-3");
  absl::StatusOr<v1::CalibrateResponse> third =
      client_->Calibrate(recalibrated);
  ASSERT_TRUE(third.ok() && third->save().saved());
  EXPECT_EQ(third->save().record().revision(), 3);
  EXPECT_NEAR(third->save().record().drift().distance_mm(), 2.0, 1e-9);

  absl::StatusOr<v1::ToolRecord> current = client_->GetTool("r7", "gun");
  ASSERT_TRUE(current.ok()) << current.status();
  EXPECT_EQ(current->revision(), 3);
  EXPECT_TRUE(
      MessageDifferencer::Equals(current->tcp(), first->result().tcp()));
  EXPECT_EQ(current->pose_count(), first->result().pose_count());
  EXPECT_EQ(current->request_id(), "req-3");

  absl::StatusOr<v1::ToolRecord> deleted =
      client_->DeleteTool("r7", "gun", "scrapped");
  ASSERT_TRUE(deleted.ok()) << deleted.status();
  EXPECT_EQ(deleted->kind(), v1::RECORD_KIND_DELETION);
  EXPECT_EQ(client_->GetTool("r7", "gun").status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(client_->DeleteTool("r7", "gun").status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(client_->GetTool("r7", "nothing").status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(client_->ToolHistory("r7", "nothing").status().code(),
            absl::StatusCode::kNotFound);

  // Everything survives a restart.
  Restart();
  absl::StatusOr<std::vector<v1::ToolRecord>> history =
      client_->ToolHistory("r7", "gun");
  ASSERT_TRUE(history.ok()) << history.status();
  ASSERT_EQ(history->size(), 4u);
  std::vector<std::string> notes;
  for (size_t i = 0; i < history->size(); ++i) {
    EXPECT_EQ((*history)[i].revision(), static_cast<int64_t>(i + 1));
    notes.push_back((*history)[i].note());
  }
  EXPECT_EQ(notes, (std::vector<std::string>{"first", "after crash", "first",
                                             "scrapped"}));
  EXPECT_EQ((*history)[3].kind(), v1::RECORD_KIND_DELETION);
  absl::StatusOr<std::vector<v1::ToolRecord>> listed = client_->ListTools("r7");
  ASSERT_TRUE(listed.ok());
  EXPECT_TRUE(listed->empty());
}

TEST_F(ServerTest, ListToolsByRobotAndFleet) {
  Start();
  for (const auto& [robot, tool] :
       std::vector<std::pair<std::string, std::string>>{
           {"b", "t2"}, {"a", "t1"}, {"b", "t1"}}) {
    v1::CalibrateRequest request =
        Named(kDatasets / "four_point.csv", robot, tool);
    request.mutable_save()->set_save(true);
    absl::StatusOr<v1::CalibrateResponse> response =
        client_->Calibrate(request);
    ASSERT_TRUE(response.ok() && response->save().saved());
  }
  absl::StatusOr<std::vector<v1::ToolRecord>> fleet = client_->ListTools();
  ASSERT_TRUE(fleet.ok()) << fleet.status();
  std::vector<std::string> names;
  for (const v1::ToolRecord& r : *fleet) {
    names.push_back(r.robot() + "/" + r.tool());
  }
  EXPECT_EQ(names, (std::vector<std::string>{"a/t1", "b/t1", "b/t2"}));
  absl::StatusOr<std::vector<v1::ToolRecord>> b = client_->ListTools("b");
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(b->size(), 2u);
}

TEST_F(ServerTest, ConcurrentSavesFromEightClientsLoseNothing) {
  Start();
  constexpr int kClients = 8;
  constexpr int kSavesEach = 15;
  const v1::CalibrateRequest base = Named(kDatasets / "four_point.csv", "", "");
  std::vector<std::thread> threads;
  std::atomic<int> acknowledged{0};
  for (int c = 0; c < kClients; ++c) {
    threads.emplace_back([&, c] {
      Client client(client_->options());  // a channel of its own
      for (int i = 0; i < kSavesEach; ++i) {
        v1::CalibrateRequest request = base;
        request.mutable_problem()->set_robot("cell");
        // Two tools shared by all clients, so saves of one tool contend.
        request.mutable_problem()->set_tool(i % 2 == 0 ? "even" : "odd");
        request.mutable_save()->set_save(true);
        request.set_request_id("c" + std::to_string(c) + "-" +
                               std::to_string(i));
        absl::StatusOr<v1::CalibrateResponse> response =
            client.Calibrate(request);
        ASSERT_TRUE(response.ok()) << response.status();
        ASSERT_TRUE(response->save().saved()) << response->save().reason();
        acknowledged.fetch_add(1);
      }
    });
  }
  for (std::thread& t : threads) t.join();
  ASSERT_EQ(acknowledged.load(), kClients * kSavesEach);
  std::set<std::string> ids;
  for (const std::string tool : {"even", "odd"}) {
    absl::StatusOr<std::vector<v1::ToolRecord>> history =
        client_->ToolHistory("cell", tool);
    ASSERT_TRUE(history.ok()) << history.status();
    for (size_t i = 0; i < history->size(); ++i) {
      EXPECT_EQ((*history)[i].revision(), static_cast<int64_t>(i + 1));
      ids.insert((*history)[i].request_id());
    }
  }
  EXPECT_EQ(ids.size(), static_cast<size_t>(kClients * kSavesEach));
}

TEST_F(ServerTest, EchoReturnsTheRequest) {
  config_.echo = true;
  Start();
  const v1::CalibrateRequest request =
      Named(kDatasets / "four_point.csv", "r", "t");
  absl::StatusOr<v1::CalibrateRequest> echoed = client_->Echo(request);
  ASSERT_TRUE(echoed.ok()) << echoed.status();
  EXPECT_TRUE(MessageDifferencer::Equals(request, *echoed));
}

// A joint-angle log and its robot model from datasets/joints.
struct JointLog {
  std::vector<v1::CalibrateRequest> requests;
  v1::RobotModel model;
};

JointLog ReadJointLog(const std::string& log, const std::string& model) {
  JointLog out;
  out.requests = Requests(kDatasets / "joints" / log);
  absl::StatusOr<v1::RobotModel> read =
      ReadRobotModelFile((kDatasets / "joints" / "robots" / model).string());
  EXPECT_TRUE(read.ok()) << read.status();
  if (read.ok()) out.model = *read;
  return out;
}

TEST_F(ServerTest, JointLogsByModelNameGiveTheInlineModelsResult) {
  Start();
  for (const auto& [log, model] :
       std::vector<std::pair<std::string, std::string>>{
           {"joints_ur5e.csv", "ur5e.dh.json"},
           {"joints_kr6.csv", "kr6r900sixx.urdf"}}) {
    JointLog joints = ReadJointLog(log, model);
    ASSERT_FALSE(joints.requests.empty());
    absl::StatusOr<v1::RobotModelRecord> saved =
        client_->SaveRobotModel("cell-" + model, joints.model, "bundled");
    ASSERT_TRUE(saved.ok()) << saved.status();
    EXPECT_EQ(saved->revision(), 1);
    for (v1::CalibrateRequest request : joints.requests) {
      v1::Problem inline_model = request.problem();
      *inline_model.mutable_robot_model() = joints.model;
      const v1::Result local = SolveProblem(inline_model);
      ASSERT_EQ(local.status(), v1::STATUS_OK) << local.message();
      request.mutable_problem()->set_robot_model_name("cell-" + model);
      absl::StatusOr<v1::CalibrateResponse> remote =
          client_->Calibrate(request);
      ASSERT_TRUE(remote.ok()) << remote.status();
      EXPECT_TRUE(MessageDifferencer::Equals(local, remote->result())) << log;
    }
  }
  absl::StatusOr<std::vector<v1::RobotModelRecord>> listed =
      client_->ListRobotModels();
  ASSERT_TRUE(listed.ok()) << listed.status();
  ASSERT_EQ(listed->size(), 2u);
  EXPECT_EQ((*listed)[0].name(), "cell-kr6r900sixx.urdf");
  EXPECT_EQ((*listed)[0].model().joints_size(), 6);
}

TEST_F(ServerTest, RobotModelLibraryKeepsHistoryAndRefusesBadModels) {
  Start();
  JointLog joints = ReadJointLog("joints_ur5e.csv", "ur5e.dh.json");
  ASSERT_TRUE(client_->SaveRobotModel("ur", joints.model, "first").ok());
  v1::RobotModel bad = joints.model;
  bad.mutable_joints(2)->set_axis_x(0);
  bad.mutable_joints(2)->set_axis_y(0);
  bad.mutable_joints(2)->set_axis_z(0);
  absl::StatusOr<v1::RobotModelRecord> refused =
      client_->SaveRobotModel("ur", bad);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(refused.status().message().find("joints[2]"), std::string::npos)
      << refused.status();
  EXPECT_EQ(client_->SaveRobotModel("", joints.model).status().code(),
            absl::StatusCode::kInvalidArgument);
  ASSERT_TRUE(client_->SaveRobotModel("ur", joints.model, "second").ok());
  // Solving by name caches the model; deleting it must still take effect.
  v1::CalibrateRequest by_name = joints.requests.at(0);
  by_name.mutable_problem()->set_robot_model_name("ur");
  absl::StatusOr<v1::CalibrateResponse> solved = client_->Calibrate(by_name);
  ASSERT_TRUE(solved.ok()) << solved.status();
  EXPECT_EQ(solved->result().status(), v1::STATUS_OK);
  absl::StatusOr<v1::RobotModelRecord> deleted =
      client_->DeleteRobotModel("ur", "retired");
  ASSERT_TRUE(deleted.ok()) << deleted.status();
  EXPECT_TRUE(deleted->deleted());
  EXPECT_EQ(client_->GetRobotModel("ur").status().code(),
            absl::StatusCode::kNotFound);
  absl::StatusOr<std::vector<v1::RobotModelRecord>> history =
      client_->RobotModelHistory("ur");
  ASSERT_TRUE(history.ok()) << history.status();
  ASSERT_EQ(history->size(), 3u);
  EXPECT_EQ((*history)[0].note(), "first");
  EXPECT_EQ((*history)[1].note(), "second");
  EXPECT_TRUE((*history)[2].deleted());

  // A problem naming a model the library does not have.
  v1::CalibrateRequest request = joints.requests.at(0);
  request.mutable_problem()->set_robot_model_name("ur");
  absl::StatusOr<v1::CalibrateResponse> unknown = client_->Calibrate(request);
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(unknown.status().message().find("robot_model_name"),
            std::string::npos)
      << unknown.status();
  absl::Status status;
  std::vector<v1::CalibrateResponse> batch =
      Batch({request, Requests(kDatasets / "four_point.csv")[0]}, &status);
  ASSERT_TRUE(status.ok()) << status;
  EXPECT_EQ(batch[0].result().status(), v1::STATUS_INVALID_INPUT);
  EXPECT_EQ(batch[1].result().status(), v1::STATUS_OK);
}

TEST_F(ServerTest, ASavedModelRevisionIsUsedAtOnce) {
  Start();
  JointLog joints = ReadJointLog("joints_ur5e.csv", "ur5e.dh.json");
  ASSERT_TRUE(client_->SaveRobotModel("ur", joints.model, "first").ok());
  v1::CalibrateRequest by_name = joints.requests.at(0);
  by_name.mutable_problem()->set_robot_model_name("ur");
  // Solving by name caches the first revision.
  absl::StatusOr<v1::CalibrateResponse> first = client_->Calibrate(by_name);
  ASSERT_TRUE(first.ok()) << first.status();
  ASSERT_EQ(first->result().status(), v1::STATUS_OK);

  // The flange 10 mm further out: a corrected model, saved through the
  // same server, must give its own answer from the next call on.
  v1::RobotModel corrected = joints.model;
  v1::RigidTransform* flange = corrected.mutable_joint_from_flange();
  flange->set_z_mm(flange->z_mm() + 10.0);
  ASSERT_TRUE(client_->SaveRobotModel("ur", corrected, "second").ok());
  absl::StatusOr<v1::CalibrateResponse> second = client_->Calibrate(by_name);
  ASSERT_TRUE(second.ok()) << second.status();
  v1::Problem inline_model = joints.requests.at(0).problem();
  *inline_model.mutable_robot_model() = corrected;
  const v1::Result expected = SolveProblem(inline_model);
  ASSERT_EQ(expected.status(), v1::STATUS_OK) << expected.message();
  EXPECT_TRUE(MessageDifferencer::Equals(expected, second->result()))
      << "expected TCP " << expected.tcp().ShortDebugString() << ", got "
      << second->result().tcp().ShortDebugString();
}

TEST(ServerStart, AnUnopenableDatabaseIsAClearError) {
  const testing::ScopedTempDir tmp("tcpcal-server-test-unopenable");
  ASSERT_TRUE(tmp.ok()) << tmp.error();
  const fs::path& dir = tmp.path();
  const fs::path file = dir / "file";
  { std::ofstream(file) << "x"; }
  ServerConfig config;
  config.listen = "127.0.0.1:0";
  config.db_path = (file / "tools.db").string();  // under a regular file
  absl::StatusOr<std::unique_ptr<Server>> server = Server::Start(config);
  EXPECT_FALSE(server.ok());
  EXPECT_NE(server.status().message().find(config.db_path), std::string::npos)
      << server.status();
}

TEST(ServerStart, RetriesReachAServerThatComesUpLate) {
  const testing::ScopedTempDir tmp("tcpcal-server-test-late");
  ASSERT_TRUE(tmp.ok()) << tmp.error();
  const fs::path& dir = tmp.path();
  ServerConfig config;
  config.listen = "127.0.0.1:0";
  config.db_path = (dir / "tools.db").string();
  // Find a free port, then free it again.
  int port = 0;
  {
    absl::StatusOr<std::unique_ptr<Server>> probe = Server::Start(config);
    ASSERT_TRUE(probe.ok()) << probe.status();
    port = (*probe)->port();
  }
  config.listen = "127.0.0.1:" + std::to_string(port);
  ClientOptions options;
  options.address = config.listen;
  options.initial_backoff = std::chrono::milliseconds(50);
  options.max_attempts = 8;  // 50 + 100 + ... + 2000 ms: over 4 s of retries
  Client client(options);
  const v1::CalibrateRequest request =
      Requests(kDatasets / "four_point.csv").at(0);
  std::unique_ptr<Server> server;
  std::thread starter([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    absl::StatusOr<std::unique_ptr<Server>> started = Server::Start(config);
    ASSERT_TRUE(started.ok()) << started.status();
    server = *std::move(started);
  });
  absl::StatusOr<v1::CalibrateResponse> unary = client.Calibrate(request);
  starter.join();
  ASSERT_TRUE(unary.ok()) << unary.status();
  EXPECT_EQ(unary->result().status(), v1::STATUS_OK);
  server.reset();

  // The same for a batch stream.
  Client batch_client(options);
  std::thread restarter([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    absl::StatusOr<std::unique_ptr<Server>> started = Server::Start(config);
    ASSERT_TRUE(started.ok()) << started.status();
    server = *std::move(started);
  });
  int answered = 0;
  const absl::Status stream = batch_client.CalibrateBatch(
      {request, request},
      [&](int64_t, v1::CalibrateResponse&&) { ++answered; });
  restarter.join();
  EXPECT_TRUE(stream.ok()) << stream;
  EXPECT_EQ(answered, 2);
  server.reset();
}

TEST(ServerStart, AnUnreachableServerIsAStatusNotACrash) {
  ClientOptions options;
  options.address = "127.0.0.1:1";  // nothing listens on port 1
  options.timeout = std::chrono::milliseconds(2000);
  options.max_attempts = 2;
  options.initial_backoff = std::chrono::milliseconds(10);
  Client client(options);
  absl::StatusOr<std::vector<v1::ToolRecord>> tools = client.ListTools();
  EXPECT_EQ(tools.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_NE(tools.status().message().find("127.0.0.1:1"), std::string::npos)
      << tools.status();
  absl::Status stream = client.CalibrateBatch(
      {v1::CalibrateRequest()}, [](int64_t, v1::CalibrateResponse&&) {});
  EXPECT_EQ(stream.code(), absl::StatusCode::kUnavailable) << stream;
}

}  // namespace
}  // namespace tcpcal
