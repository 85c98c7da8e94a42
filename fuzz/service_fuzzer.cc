// libFuzzer target: raw request bytes into the service's handlers, in
// process and without a network: CalibrationServiceImpl (server/service.h)
// on a gRPC server with no port, called through the server's in-process
// channel, its tool and robot-model libraries in an SQLite file of a
// temporary folder (under /dev/shm where there is one: saves commit with
// fsync).
//
// Input: the first byte picks the RPC, one of the 12 of
// tcpcal.v1.CalibrationService (kMethods); the rest is the request's bytes,
// sent as they are. For CalibrateBatch the rest is a sequence of messages,
// each a 2-byte little-endian length and that many bytes (at most
// kMaxStreamMessages); the stream then half-closes and reads every answer.
//
// Checks: no crash, no sanitizer report, no call that hangs (each has a
// deadline; DEADLINE_EXCEEDED is a failure); Calibrate and CalibrateBatch
// end every refusal with a message, and every answer they give parses as a
// CalibrateResponse (a stream's as a BatchResponseChunk) whose results meet
// fuzz_checks.h's contracts.
#include <grpcpp/grpcpp.h>
#include <grpcpp/impl/client_unary_call.h>
#include <grpcpp/impl/rpc_method.h>
#include <grpcpp/support/sync_stream.h>
#include <stdlib.h>
#include <unistd.h>

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "fuzz/fuzz_checks.h"
#include "server/service.h"
#include "server/work_pool.h"
#include "store/open_store.h"
#include "tcpcal/v1/service.grpc.pb.h"

namespace tcpcal::fuzz {
namespace {

namespace fs = std::filesystem;

struct Method {
  const char* name;
  bool stream;
};

constexpr Method kMethods[] = {
    {"Calibrate", false},         {"CalibrateBatch", true},
    {"SaveTool", false},          {"GetTool", false},
    {"ListTools", false},         {"ToolHistory", false},
    {"DeleteTool", false},        {"SaveRobotModel", false},
    {"GetRobotModel", false},     {"ListRobotModels", false},
    {"RobotModelHistory", false}, {"DeleteRobotModel", false},
};
constexpr int kMethodCount = sizeof(kMethods) / sizeof(kMethods[0]);
constexpr int kMaxStreamMessages = 16;
// A fresh library after this many inputs, so that saves do not grow the
// database for the whole run.
constexpr int kInputsPerLibrary = 20000;
constexpr auto kDeadline = std::chrono::seconds(30);

// The service on an in-process server, and its folder.
class InProcessService {
 public:
  InProcessService() {
    const char* shm = "/dev/shm";
    std::string base =
        access(shm, W_OK) == 0 ? shm : fs::temp_directory_path().string();
    std::string pattern = base + "/tcpcal-fuzz-XXXXXX";
    if (mkdtemp(pattern.data()) == nullptr) Fail("mkdtemp " + pattern);
    dir_ = pattern;
    absl::StatusOr<std::unique_ptr<Store>> store =
        OpenStore((fs::path(dir_) / "tools.db").string());
    if (!store.ok()) Fail(std::string(store.status().message()));
    store_ = *std::move(store);
    solver_ = std::make_unique<WorkPool>("solver", 1, 4);
    library_ = std::make_unique<WorkPool>("library", 2, 256);
    ServiceLimits limits;
    limits.max_poses_per_problem = 2000;
    limits.batch_window = 64;
    service_ = std::make_unique<CalibrationServiceImpl>(
        solver_.get(), library_.get(), store_.get(), store_.get(), limits);
    grpc::ServerBuilder builder;
    builder.RegisterService(service_.get());
    server_ = builder.BuildAndStart();
    if (!server_) Fail("the in-process server did not start");
    channel_ = server_->InProcessChannel(grpc::ChannelArguments());
  }

  ~InProcessService() {
    server_->Shutdown(std::chrono::system_clock::now() +
                      std::chrono::seconds(5));
    server_->Wait();
    solver_.reset();
    library_.reset();
    store_.reset();
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }

  grpc::Channel* channel() const { return channel_.get(); }

 private:
  std::string dir_;
  std::unique_ptr<Store> store_;
  std::unique_ptr<WorkPool> solver_;
  std::unique_ptr<WorkPool> library_;
  std::unique_ptr<CalibrationServiceImpl> service_;
  std::unique_ptr<grpc::Server> server_;
  std::shared_ptr<grpc::Channel> channel_;
};

std::string Path(const Method& method) {
  return absl::StrCat("/tcpcal.v1.CalibrationService/", method.name);
}

grpc::ByteBuffer Bytes(const uint8_t* data, size_t size) {
  grpc::Slice slice(data, size);
  return grpc::ByteBuffer(&slice, 1);
}

std::string Flatten(const grpc::ByteBuffer& answer) {
  std::vector<grpc::Slice> slices;
  if (!answer.Dump(&slices).ok()) Fail("an answer that cannot be read");
  std::string bytes;
  for (const grpc::Slice& s : slices) {
    bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  }
  return bytes;
}

void CheckCalibrateAnswer(const grpc::ByteBuffer& answer) {
  v1::CalibrateResponse response;
  if (!response.ParseFromString(Flatten(answer))) {
    Fail("an answer that does not parse as a CalibrateResponse");
  }
  CheckResult(response.result());
}

void CheckBatchAnswer(const grpc::ByteBuffer& answer) {
  v1::BatchResponseChunk chunk;
  if (!chunk.ParseFromString(Flatten(answer))) {
    Fail("a stream answer that does not parse as a BatchResponseChunk");
  }
  for (const v1::BatchResultItem& item : chunk.items()) {
    CheckResult(item.response().result());
  }
}

void CheckEnded(const Method& method, const grpc::Status& status) {
  if (status.error_code() == grpc::StatusCode::DEADLINE_EXCEEDED) {
    Fail(absl::StrCat(method.name, " did not answer within the deadline"));
  }
  const bool calibration =
      method.stream || std::string(method.name) == "Calibrate";
  if (calibration && !status.ok() && status.error_message().empty()) {
    Fail(absl::StrCat(method.name, " refused with code ", status.error_code(),
                      " and no message"));
  }
}

void CallUnary(grpc::Channel* channel, const Method& method,
               const uint8_t* data, size_t size) {
  const std::string path = Path(method);
  const grpc::internal::RpcMethod rpc(path.c_str(),
                                      grpc::internal::RpcMethod::NORMAL_RPC);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + kDeadline);
  grpc::ByteBuffer answer;
  const grpc::Status status =
      grpc::internal::BlockingUnaryCall<grpc::ByteBuffer, grpc::ByteBuffer>(
          channel, rpc, &context, Bytes(data, size), &answer);
  CheckEnded(method, status);
  if (status.ok() && std::string(method.name) == "Calibrate") {
    CheckCalibrateAnswer(answer);
  }
}

void CallStream(grpc::Channel* channel, const Method& method,
                const uint8_t* data, size_t size) {
  const std::string path = Path(method);
  const grpc::internal::RpcMethod rpc(
      path.c_str(), grpc::internal::RpcMethod::BIDI_STREAMING);
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + kDeadline);
  std::unique_ptr<grpc::ClientReaderWriter<grpc::ByteBuffer, grpc::ByteBuffer>>
      stream(grpc::internal::ClientReaderWriterFactory<
             grpc::ByteBuffer, grpc::ByteBuffer>::Create(channel, rpc,
                                                         &context));
  // Answers are read while the requests are written, as a client must: the
  // server stops reading a stream whose answers are not read (its memory is
  // bounded), so a client that writes everything first can wait forever.
  std::thread reader([&stream] {
    grpc::ByteBuffer answer;
    while (stream->Read(&answer)) CheckBatchAnswer(answer);
  });
  size_t at = 0;
  for (int k = 0; k < kMaxStreamMessages && at + 2 <= size; ++k) {
    const size_t length = data[at] | (static_cast<size_t>(data[at + 1]) << 8);
    at += 2;
    const size_t n = std::min(length, size - at);
    if (!stream->Write(Bytes(data + at, n))) break;  // The server ended it.
    at += n;
  }
  stream->WritesDone();
  reader.join();
  CheckEnded(method, stream->Finish());
}

InProcessService* service = nullptr;
int inputs = 0;

}  // namespace
}  // namespace tcpcal::fuzz

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  tcpcal::fuzz::QuietLibraries();
  tcpcal::fuzz::service = new tcpcal::fuzz::InProcessService();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace tcpcal::fuzz;
  if (size == 0) return 0;
  if (++inputs % kInputsPerLibrary == 0) {
    delete service;
    service = new InProcessService();
  }
  const Method& method = kMethods[data[0] % kMethodCount];
  if (method.stream) {
    CallStream(service->channel(), method, data + 1, size - 1);
  } else {
    CallUnary(service->channel(), method, data + 1, size - 1);
  }
  return 0;
}
