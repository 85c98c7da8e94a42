#include "client/client.h"

#include <arpa/inet.h>
#include <grpcpp/grpcpp.h>
#include <netdb.h>
#include <sys/socket.h>

#include <algorithm>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <numeric>
#include <random>
#include <sstream>
#include <thread>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "proto/result_util.h"

namespace tcpcal {
namespace {

using Clock = std::chrono::system_clock;

// round_robin over every address, each subchannel watching the server's
// health service (service "": the server as a whole): a NOT_SERVING or
// unreachable server is left out of the rotation until it is back.
constexpr char kBalancedServiceConfig[] =
    R"({"loadBalancingConfig":[{"round_robin":{}}],)"
    R"("healthCheckConfig":{"serviceName":""}})";

// HOST:PORT (HOST may be [IPV6]) -> host, port; false when it is not one.
bool SplitHostPort(const std::string& entry, std::string* host,
                   std::string* port) {
  size_t colon = std::string::npos;
  if (!entry.empty() && entry[0] == '[') {
    const size_t close = entry.find(']');
    if (close == std::string::npos || close + 1 >= entry.size() ||
        entry[close + 1] != ':') {
      return false;
    }
    *host = entry.substr(1, close - 1);
    colon = close + 1;
  } else {
    colon = entry.rfind(':');
    if (colon == std::string::npos) return false;
    *host = entry.substr(0, colon);
    if (host->find(':') != std::string::npos) return false;  // bare IPv6
  }
  *port = entry.substr(colon + 1);
  int number = 0;
  return !host->empty() && absl::SimpleAtoi(*port, &number) && number > 0 &&
         number < 65536;
}

absl::Status ToAbsl(const grpc::Status& status, const std::string& address,
                    const char* method) {
  if (status.ok()) return absl::OkStatus();
  const auto code = static_cast<absl::StatusCode>(status.error_code());
  std::string message = status.error_message();
  // Say who could not be reached; the server's own messages speak for
  // themselves.
  if (code == absl::StatusCode::kUnavailable ||
      code == absl::StatusCode::kDeadlineExceeded) {
    message = absl::StrCat(method, " to tcpcal-server at ", address, ": ",
                           message.empty() ? "no answer" : message);
  }
  return absl::Status(code, message);
}

// Drives one bidirectional stream of BatchRequestChunk: a writer thread
// sends while fewer than the window are unanswered; this thread reads, and
// answered(response) handles a response message and returns how many
// requests it answers.
template <typename Response, typename Answered>
absl::Status RunStream(
    grpc::ClientReaderWriter<v1::BatchRequestChunk, Response>* stream,
    const std::function<bool(v1::CalibrateRequest*)>& next,
    const StreamOptions& options, const std::string& address,
    const char* method, Answered answered_by) {
  const int64_t window = std::max(1, options.max_in_flight);
  const int chunk_size = std::max(1, options.chunk_size);
  std::mutex mu;
  std::condition_variable room;
  int64_t sent = 0;
  int64_t answered = 0;
  bool reading_over = false;
  bool write_failed = false;

  std::thread writer([&] {
    v1::BatchRequestChunk chunk;
    bool more = true;
    while (more) {
      int64_t free = 0;
      {
        std::unique_lock<std::mutex> lock(mu);
        room.wait(lock,
                  [&] { return reading_over || sent - answered < window; });
        if (reading_over) break;
        free = window - (sent - answered);
      }
      const int count = static_cast<int>(std::min<int64_t>(chunk_size, free));
      for (int i = 0; i < count; ++i) {
        if (!next(chunk.add_requests())) {
          chunk.mutable_requests()->RemoveLast();
          more = false;
          break;
        }
      }
      if (chunk.requests_size() == 0) break;
      {
        std::lock_guard<std::mutex> lock(mu);
        sent += chunk.requests_size();
      }
      if (!stream->Write(chunk)) {
        std::lock_guard<std::mutex> lock(mu);
        write_failed = true;
        break;
      }
      chunk.Clear();
    }
    stream->WritesDone();
  });

  Response response;
  while (stream->Read(&response)) {
    const int64_t count = answered_by(response);
    {
      std::lock_guard<std::mutex> lock(mu);
      answered += count;
    }
    room.notify_one();
  }
  {
    std::lock_guard<std::mutex> lock(mu);
    reading_over = true;
  }
  room.notify_one();
  writer.join();
  const grpc::Status status = stream->Finish();
  if (!status.ok()) return ToAbsl(status, address, method);
  if (answered != sent || write_failed) {
    return absl::InternalError(absl::StrCat(method, ": the server answered ",
                                            answered, " of ", sent,
                                            " requests and closed the stream"));
  }
  return absl::OkStatus();
}

// Deadline of a stream of count requests: the given one, or 60 s plus 10 ms
// a request.
std::chrono::milliseconds StreamTimeout(const StreamOptions& options,
                                        size_t count) {
  return options.timeout.count() > 0
             ? options.timeout
             : std::chrono::milliseconds(60000 + 10 * count);
}

std::function<bool(v1::CalibrateRequest*)> FromVector(
    const std::vector<v1::CalibrateRequest>& requests, size_t* next) {
  return [&requests, next](v1::CalibrateRequest* request) {
    if (*next == requests.size()) return false;
    *request = requests[(*next)++];
    return true;
  };
}

}  // namespace

absl::StatusOr<std::string> ChannelTarget(const std::string& address) {
  const std::string trimmed(absl::StripAsciiWhitespace(address));
  if (trimmed.empty()) {
    return absl::InvalidArgumentError("server address: empty");
  }
  for (const char* scheme :
       {"dns:", "ipv4:", "ipv6:", "unix:", "unix-abstract:", "vsock:"}) {
    if (absl::StartsWith(trimmed, scheme)) return trimmed;
  }
  const std::vector<std::string> entries = absl::StrSplit(trimmed, ',');
  if (entries.size() == 1) return trimmed;
  // gRPC resolves a list only of IP literals of one family (ipv4:A,B or
  // ipv6:[A]:P,[B]:P): host names are resolved here, once.
  std::vector<std::string> v4;
  std::vector<std::string> v6;
  bool all_v4 = true;
  bool all_v6 = true;
  for (size_t i = 0; i < entries.size(); ++i) {
    const std::string entry(absl::StripAsciiWhitespace(entries[i]));
    const std::string where = absl::StrCat("server address '", trimmed, "': ");
    std::string host;
    std::string port;
    if (entry.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, "entry ", i + 1, " is empty"));
    }
    if (!SplitHostPort(entry, &host, &port)) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, "'", entry,
                       "' is not HOST:PORT (an IPv6 address as [ADDR]:PORT)"));
    }
    addrinfo hints{};
    hints.ai_family = AF_UNSPEC;
    hints.ai_socktype = SOCK_STREAM;
    hints.ai_flags = AI_NUMERICSERV;
    addrinfo* found = nullptr;
    const int rc = getaddrinfo(host.c_str(), port.c_str(), &hints, &found);
    if (rc != 0) {
      return absl::UnavailableError(absl::StrCat(
          where, "cannot resolve '", host, "': ", gai_strerror(rc)));
    }
    bool has_v4 = false;
    bool has_v6 = false;
    for (const addrinfo* a = found; a != nullptr; a = a->ai_next) {
      char text[INET6_ADDRSTRLEN] = {0};
      if (a->ai_family == AF_INET) {
        const auto* in = reinterpret_cast<const sockaddr_in*>(a->ai_addr);
        inet_ntop(AF_INET, &in->sin_addr, text, sizeof text);
        const std::string target = absl::StrCat(text, ":", port);
        if (std::find(v4.begin(), v4.end(), target) == v4.end()) {
          v4.push_back(target);
        }
        has_v4 = true;
      } else if (a->ai_family == AF_INET6) {
        const auto* in = reinterpret_cast<const sockaddr_in6*>(a->ai_addr);
        inet_ntop(AF_INET6, &in->sin6_addr, text, sizeof text);
        const std::string target = absl::StrCat("[", text, "]:", port);
        if (std::find(v6.begin(), v6.end(), target) == v6.end()) {
          v6.push_back(target);
        }
        has_v6 = true;
      }
    }
    freeaddrinfo(found);
    all_v4 = all_v4 && has_v4;
    all_v6 = all_v6 && has_v6;
  }
  if (all_v4) return absl::StrCat("ipv4:", absl::StrJoin(v4, ","));
  if (all_v6) return absl::StrCat("ipv6:", absl::StrJoin(v6, ","));
  return absl::InvalidArgumentError(absl::StrCat(
      "server address '", trimmed,
      "': some hosts have only IPv4 addresses and others only IPv6; gRPC "
      "balances over addresses of one family"));
}

std::string NewRequestId() {
  thread_local std::random_device random;
  uint32_t words[4];
  for (uint32_t& w : words) w = random();
  words[1] = (words[1] & 0xffff0fffu) | 0x00004000u;  // version 4
  words[2] = (words[2] & 0x3fffffffu) | 0x80000000u;  // RFC 4122 variant
  char text[37];
  std::snprintf(text, sizeof text, "%08x-%04x-%04x-%04x-%04x%08x", words[0],
                words[1] >> 16, words[1] & 0xffff, words[2] >> 16,
                words[2] & 0xffff, words[3]);
  return text;
}

absl::StatusOr<LogRequests> ReadLogRequests(const std::string& path) {
  absl::StatusOr<ApproachLog> log = ReadApproachLog(path);
  if (!log.ok()) return log.status();
  LogRequests out;
  for (LogProblem& problem : log->problems) {
    v1::CalibrateRequest& request = out.requests.emplace_back();
    *request.mutable_problem() = std::move(problem.problem);
    out.row_errors.push_back(absl::StrJoin(problem.errors, "; "));
  }
  return out;
}

namespace {

absl::StatusOr<std::string> ReadFileText(const char* what,
                                         const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return absl::NotFoundError(
        absl::StrCat(what, " ", path, ": cannot read the file"));
  }
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The channel's credentials for options: plaintext, or TLS with the CA
// and client certificate files read.
absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> ChannelCredentials(
    const ClientOptions& options) {
  const bool tls = options.tls || !options.tls_ca_file.empty() ||
                   !options.tls_cert_file.empty() ||
                   !options.tls_key_file.empty();
  if (!tls) return grpc::InsecureChannelCredentials();
  if (options.tls_cert_file.empty() != options.tls_key_file.empty()) {
    return absl::InvalidArgumentError(
        "a client certificate needs both --tls-cert and --tls-key");
  }
  grpc::SslCredentialsOptions ssl;
  if (!options.tls_ca_file.empty()) {
    absl::StatusOr<std::string> ca =
        ReadFileText("--tls-ca", options.tls_ca_file);
    if (!ca.ok()) return ca.status();
    ssl.pem_root_certs = *std::move(ca);
  }
  if (!options.tls_cert_file.empty()) {
    absl::StatusOr<std::string> cert =
        ReadFileText("--tls-cert", options.tls_cert_file);
    if (!cert.ok()) return cert.status();
    absl::StatusOr<std::string> key =
        ReadFileText("--tls-key", options.tls_key_file);
    if (!key.ok()) return key.status();
    ssl.pem_cert_chain = *std::move(cert);
    ssl.pem_private_key = *std::move(key);
  }
  return grpc::SslCredentials(ssl);
}

}  // namespace

absl::StatusOr<std::string> ReadToken(const std::string& path) {
  std::string token;
  std::string where = "TCPCAL_TOKEN";
  if (path.empty()) {
    const char* env = std::getenv("TCPCAL_TOKEN");
    if (env == nullptr) return std::string();
    token = env;
  } else {
    where = absl::StrCat("--token-file ", path);
    absl::StatusOr<std::string> text = ReadFileText("--token-file", path);
    if (!text.ok()) return text.status();
    token = text->substr(0, text->find('\n'));
  }
  token = std::string(absl::StripAsciiWhitespace(token));
  if (token.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, ": empty; it should hold the bearer token"));
  }
  for (const char c : token) {
    if (c < 0x21 || c > 0x7e) {
      return absl::InvalidArgumentError(
          absl::StrCat(where,
                       ": the token has a blank or a character that is not "
                       "printable ASCII"));
    }
  }
  return token;
}

Client::Client(ClientOptions options)
    : options_(std::move(options)),
      authorization_(options_.token.empty()
                         ? std::string()
                         : absl::StrCat("Bearer ", options_.token)) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(options_.max_receive_bytes);
  // Reconnect on the same schedule as the retries below, not gRPC's own
  // (1 s and up), which would fail every retry of a server that is just
  // coming up. GRPC_ARG_MIN_RECONNECT_BACKOFF_MS is left alone: gRPC's
  // subchannel takes it as the minimum time a connection attempt gets
  // (20 s by default), and at the retries' 100 ms an attempt on a busy
  // machine was cut off mid-handshake ("tcp handshaker shutdown").
  const int initial = static_cast<int>(options_.initial_backoff.count());
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, initial);
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS,
              static_cast<int>(options_.max_backoff.count()));
  if (options_.balance) {
    args.SetServiceConfigJSON(kBalancedServiceConfig);
    // Ours, not one a DNS TXT record might carry.
    args.SetInt(GRPC_ARG_SERVICE_CONFIG_DISABLE_RESOLUTION, 1);
  }
  if (!options_.tls_server_name.empty()) {
    args.SetSslTargetNameOverride(options_.tls_server_name);
  }
  absl::StatusOr<std::string> target = ChannelTarget(options_.address);
  if (!target.ok()) target_status_ = target.status();
  absl::StatusOr<std::shared_ptr<grpc::ChannelCredentials>> credentials =
      ChannelCredentials(options_);
  if (!credentials.ok()) target_status_ = credentials.status();
  channel_ = grpc::CreateCustomChannel(
      target.ok() ? *target : options_.address,
      credentials.ok() ? *credentials : grpc::InsecureChannelCredentials(),
      args);
  calibration_ = v1::CalibrationService::NewStub(channel_);
  echo_ = v1::EchoService::NewStub(channel_);
}

absl::Status Client::WaitForReady(std::chrono::milliseconds timeout) {
  if (!target_status_.ok()) return target_status_;
  if (channel_->WaitForConnected(Clock::now() + timeout)) {
    return absl::OkStatus();
  }
  return absl::UnavailableError(
      absl::StrCat("cannot connect to tcpcal-server at ", options_.address,
                   " within ", timeout.count(), " ms"));
}

void Client::Authorize(grpc::ClientContext* context) const {
  if (!authorization_.empty()) {
    context->AddMetadata("authorization", authorization_);
  }
}

template <typename Call>
absl::Status Client::Run(const char* method, bool safe, Call call) {
  if (!target_status_.ok()) return target_status_;
  std::chrono::milliseconds backoff = options_.initial_backoff;
  thread_local std::minstd_rand jitter(std::random_device{}());
  for (int attempt = 1;; ++attempt) {
    grpc::ClientContext context;
    context.set_deadline(Clock::now() + options_.timeout);
    Authorize(&context);
    const grpc::Status status = call(&context);
    if (status.error_code() != grpc::StatusCode::UNAVAILABLE || !safe ||
        attempt >= options_.max_attempts) {
      return ToAbsl(status, options_.address, method);
    }
    // Full jitter keeps many clients from retrying in step.
    std::uniform_int_distribution<int64_t> wait(backoff.count() / 2,
                                                backoff.count());
    std::this_thread::sleep_for(std::chrono::milliseconds(wait(jitter)));
    backoff = std::min(options_.max_backoff, 2 * backoff);
  }
}

absl::StatusOr<v1::CalibrateResponse> Client::Calibrate(
    const v1::CalibrateRequest& request) {
  v1::CalibrateResponse response;
  // A solve is safe to repeat, and so is a save under a request id.
  const v1::CalibrateRequest* sent = &request;
  v1::CalibrateRequest named;
  if (request.save().save() && request.request_id().empty()) {
    named = request;
    named.set_request_id(NewRequestId());
    sent = &named;
  }
  const absl::Status status =
      Run("Calibrate", true, [&](grpc::ClientContext* c) {
        return calibration_->Calibrate(c, *sent, &response);
      });
  if (!status.ok()) return status;
  return response;
}

absl::StatusOr<v1::CalibrateResponse> Client::Calibrate(
    const v1::Problem& problem) {
  v1::CalibrateRequest request;
  *request.mutable_problem() = problem;
  return Calibrate(request);
}

absl::Status Client::CalibrateBatch(
    const std::vector<v1::CalibrateRequest>& requests,
    const ResultCallback& on_result, const StreamOptions& options) {
  if (!target_status_.ok()) return target_status_;
  // Saves without a request id get one now, the same in every stream that
  // carries them, so that sending one again is safe.
  std::vector<std::string> ids(requests.size());
  for (size_t i = 0; i < requests.size(); ++i) {
    if (requests[i].save().save() && requests[i].request_id().empty()) {
      ids[i] = NewRequestId();
    }
  }
  // The requests not answered yet, in order; a stream's index k is
  // pending[k].
  std::vector<size_t> pending(requests.size());
  std::iota(pending.begin(), pending.end(), size_t{0});
  std::vector<bool> answered(requests.size(), false);
  thread_local std::minstd_rand jitter(std::random_device{}());
  std::chrono::milliseconds backoff = options_.initial_backoff;
  int fruitless = 0;  // streams in a row that answered nothing
  while (true) {
    size_t next = 0;
    int64_t answered_now = 0;
    const absl::Status status = Stream(
        [&](v1::CalibrateRequest* request) {
          if (next == pending.size()) return false;
          const size_t i = pending[next++];
          *request = requests[i];
          if (!ids[i].empty()) request->set_request_id(ids[i]);
          return true;
        },
        [&](int64_t index, v1::CalibrateResponse&& response) {
          if (index < 0 || index >= static_cast<int64_t>(pending.size())) {
            return;  // not one of ours
          }
          const size_t i = pending[index];
          if (answered[i]) return;
          answered[i] = true;
          ++answered_now;
          on_result(static_cast<int64_t>(i), std::move(response));
        },
        options, StreamTimeout(options, pending.size()));
    if (status.code() != absl::StatusCode::kUnavailable) return status;
    pending.erase(std::remove_if(pending.begin(), pending.end(),
                                 [&](size_t i) { return answered[i]; }),
                  pending.end());
    if (pending.empty()) return absl::OkStatus();
    if (answered_now > 0) {
      fruitless = 0;
      backoff = options_.initial_backoff;
    } else if (++fruitless >= options_.max_attempts) {
      return status;
    }
    std::uniform_int_distribution<int64_t> wait(backoff.count() / 2,
                                                backoff.count());
    std::this_thread::sleep_for(std::chrono::milliseconds(wait(jitter)));
    backoff = std::min(options_.max_backoff, 2 * backoff);
  }
}

absl::Status Client::CalibrateStream(
    const std::function<bool(v1::CalibrateRequest*)>& next,
    const ResultCallback& on_result, const StreamOptions& options) {
  if (!target_status_.ok()) return target_status_;
  return Stream(next, on_result, options, options.timeout);
}

absl::Status Client::Stream(
    const std::function<bool(v1::CalibrateRequest*)>& next,
    const ResultCallback& on_result, const StreamOptions& options,
    std::chrono::milliseconds timeout) {
  grpc::ClientContext context;
  if (timeout.count() > 0) context.set_deadline(Clock::now() + timeout);
  Authorize(&context);
  auto stream = calibration_->CalibrateBatch(&context);
  return RunStream(
      stream.get(), next, options, options_.address, "CalibrateBatch",
      [&](v1::BatchResponseChunk& response) {
        for (v1::BatchResultItem& item : *response.mutable_items()) {
          on_result(item.index(), std::move(*item.mutable_response()));
        }
        return response.items_size();
      });
}

absl::Status Client::EchoBatch(
    const std::vector<v1::CalibrateRequest>& requests,
    const StreamOptions& options) {
  if (!target_status_.ok()) return target_status_;
  grpc::ClientContext context;
  context.set_deadline(Clock::now() + StreamTimeout(options, requests.size()));
  Authorize(&context);
  auto stream = echo_->EchoBatch(&context);
  size_t next = 0;
  return RunStream(
      stream.get(), FromVector(requests, &next), options, options_.address,
      "EchoBatch",
      [](v1::BatchRequestChunk& echoed) { return echoed.requests_size(); });
}

absl::StatusOr<v1::BatchResponse> Client::CalibrateFile(
    const std::string& path, const v1::SaveRequest& save,
    const StreamOptions& options) {
  absl::StatusOr<LogRequests> log = ReadLogRequests(path);
  if (!log.ok()) return log.status();
  v1::BatchResponse response;
  std::vector<v1::CalibrateRequest> requests;
  std::vector<int> slot;  // request -> result position
  for (size_t i = 0; i < log->requests.size(); ++i) {
    v1::CalibrateRequest& request = log->requests[i];
    v1::Result* result = response.add_results();
    if (!log->row_errors[i].empty()) {
      *result = InvalidInputResult(request.problem(), log->row_errors[i]);
      continue;
    }
    *request.mutable_save() = save;
    slot.push_back(static_cast<int>(i));
    requests.push_back(std::move(request));
  }
  const absl::Status status = CalibrateBatch(
      requests,
      [&](int64_t index, v1::CalibrateResponse&& answer) {
        if (index < 0 || index >= static_cast<int64_t>(slot.size())) return;
        *response.mutable_results(slot[index]) =
            std::move(*answer.mutable_result());
      },
      options);
  if (!status.ok()) return status;
  return response;
}

absl::StatusOr<v1::ToolRecord> Client::SaveTool(
    const v1::SaveToolRequest& request) {
  v1::SaveToolResponse response;
  // Safe to repeat under a request id.
  const v1::SaveToolRequest* sent = &request;
  v1::SaveToolRequest named;
  if (request.record().request_id().empty()) {
    named = request;
    named.mutable_record()->set_request_id(NewRequestId());
    sent = &named;
  }
  const absl::Status status =
      Run("SaveTool", true, [&](grpc::ClientContext* c) {
        return calibration_->SaveTool(c, *sent, &response);
      });
  if (!status.ok()) return status;
  return std::move(*response.mutable_record());
}

absl::StatusOr<v1::ToolRecord> Client::GetTool(const std::string& robot,
                                               const std::string& tool) {
  v1::GetToolRequest request;
  request.set_robot(robot);
  request.set_tool(tool);
  v1::ToolRecord response;
  const absl::Status status = Run("GetTool", true, [&](grpc::ClientContext* c) {
    return calibration_->GetTool(c, request, &response);
  });
  if (!status.ok()) return status;
  return response;
}

absl::StatusOr<std::vector<v1::ToolRecord>> Client::ListTools(
    const std::string& robot, int page_size) {
  v1::ListToolsRequest request;
  request.set_robot(robot);
  request.set_page_size(page_size);
  std::vector<v1::ToolRecord> tools;
  do {
    v1::ListToolsResponse response;
    const absl::Status status =
        Run("ListTools", true, [&](grpc::ClientContext* c) {
          return calibration_->ListTools(c, request, &response);
        });
    if (!status.ok()) return status;
    for (v1::ToolRecord& record : *response.mutable_tools()) {
      tools.push_back(std::move(record));
    }
    request.set_page_token(response.next_page_token());
  } while (!request.page_token().empty());
  return tools;
}

absl::StatusOr<std::vector<v1::ToolRecord>> Client::ToolHistory(
    const std::string& robot, const std::string& tool, int page_size) {
  v1::ToolHistoryRequest request;
  request.set_robot(robot);
  request.set_tool(tool);
  request.set_page_size(page_size);
  std::vector<v1::ToolRecord> records;
  do {
    v1::ToolHistoryResponse response;
    const absl::Status status =
        Run("ToolHistory", true, [&](grpc::ClientContext* c) {
          return calibration_->ToolHistory(c, request, &response);
        });
    if (!status.ok()) return status;
    for (v1::ToolRecord& record : *response.mutable_records()) {
      records.push_back(std::move(record));
    }
    request.set_page_token(response.next_page_token());
  } while (!request.page_token().empty());
  return records;
}

absl::StatusOr<v1::ToolRecord> Client::DeleteTool(
    const std::string& robot, const std::string& tool, const std::string& note,
    const std::string& request_id) {
  v1::DeleteToolRequest request;
  request.set_robot(robot);
  request.set_tool(tool);
  request.set_note(note);
  // Safe to repeat under a request id.
  request.set_request_id(request_id.empty() ? NewRequestId() : request_id);
  v1::ToolRecord response;
  const absl::Status status =
      Run("DeleteTool", true, [&](grpc::ClientContext* c) {
        return calibration_->DeleteTool(c, request, &response);
      });
  if (!status.ok()) return status;
  return response;
}

absl::StatusOr<v1::RobotModelRecord> Client::SaveRobotModel(
    const std::string& name, const v1::RobotModel& model,
    const std::string& note) {
  v1::SaveRobotModelRequest request;
  request.set_name(name);
  *request.mutable_model() = model;
  request.set_note(note);
  v1::RobotModelRecord response;
  const absl::Status status =
      Run("SaveRobotModel", false, [&](grpc::ClientContext* c) {
        return calibration_->SaveRobotModel(c, request, &response);
      });
  if (!status.ok()) return status;
  return response;
}

absl::StatusOr<v1::RobotModelRecord> Client::GetRobotModel(
    const std::string& name) {
  v1::GetRobotModelRequest request;
  request.set_name(name);
  v1::RobotModelRecord response;
  const absl::Status status =
      Run("GetRobotModel", true, [&](grpc::ClientContext* c) {
        return calibration_->GetRobotModel(c, request, &response);
      });
  if (!status.ok()) return status;
  return response;
}

absl::StatusOr<std::vector<v1::RobotModelRecord>> Client::ListRobotModels() {
  v1::ListRobotModelsResponse response;
  const absl::Status status =
      Run("ListRobotModels", true, [&](grpc::ClientContext* c) {
        return calibration_->ListRobotModels(c, v1::ListRobotModelsRequest(),
                                             &response);
      });
  if (!status.ok()) return status;
  return std::vector<v1::RobotModelRecord>(
      std::make_move_iterator(response.mutable_models()->begin()),
      std::make_move_iterator(response.mutable_models()->end()));
}

absl::StatusOr<std::vector<v1::RobotModelRecord>> Client::RobotModelHistory(
    const std::string& name) {
  v1::RobotModelHistoryRequest request;
  request.set_name(name);
  v1::RobotModelHistoryResponse response;
  const absl::Status status =
      Run("RobotModelHistory", true, [&](grpc::ClientContext* c) {
        return calibration_->RobotModelHistory(c, request, &response);
      });
  if (!status.ok()) return status;
  return std::vector<v1::RobotModelRecord>(
      std::make_move_iterator(response.mutable_records()->begin()),
      std::make_move_iterator(response.mutable_records()->end()));
}

absl::StatusOr<v1::RobotModelRecord> Client::DeleteRobotModel(
    const std::string& name, const std::string& note) {
  v1::DeleteRobotModelRequest request;
  request.set_name(name);
  request.set_note(note);
  v1::RobotModelRecord response;
  const absl::Status status =
      Run("DeleteRobotModel", false, [&](grpc::ClientContext* c) {
        return calibration_->DeleteRobotModel(c, request, &response);
      });
  if (!status.ok()) return status;
  return response;
}

absl::StatusOr<v1::CalibrateRequest> Client::Echo(
    const v1::CalibrateRequest& request) {
  v1::CalibrateRequest response;
  const absl::Status status = Run("Echo", true, [&](grpc::ClientContext* c) {
    return echo_->Echo(c, request, &response);
  });
  if (!status.ok()) return status;
  return response;
}

}  // namespace tcpcal
