// tcpcal::Client, the thin C++ client of tcpcal-server. A cell program
// calibrates a log in a few lines:
//
//   tcpcal::ClientOptions options;
//   options.address = "127.0.0.1:50051";
//   tcpcal::Client client(options);
//   absl::StatusOr<tcpcal::v1::BatchResponse> results =
//       client.CalibrateFile("approaches.csv");
//   if (!results.ok()) { /* unreadable file, server unreachable, ... */ }
//   for (const auto& r : results->results()) { /* r.status(), r.tcp() */ }
//
// (client/examples/calibrate_file.cc is this as a program.)
//
// Every call has a deadline; transport errors come back as a status, never
// as an exception or a crash; UNAVAILABLE is retried with exponential
// backoff for calls that are safe to repeat: solves, reads, and saves and
// deletions of tools, which carry a request id (the client makes one when
// the caller gives none) so that a retry of a save that did happen returns
// its record instead of saving twice. Robot-model saves and deletions are
// not retried.
//
// Several servers: address may list them ("10.0.0.5:50051,10.0.0.6:50051")
// or be a DNS name with several addresses. Calls are spread over them with
// gRPC's round_robin, and the servers' health service is watched, so that
// a server that stops, or reports NOT_SERVING (its tool library
// unreachable, or shutting down), gets no calls until it is back; a retry
// goes to another server.
//
// A Client is safe to use from several threads at once.
#ifndef TCPCAL_CLIENT_CLIENT_H_
#define TCPCAL_CLIENT_CLIENT_H_

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "io/approach_log.h"
#include "tcpcal/v1/service.grpc.pb.h"

namespace tcpcal {

struct ClientOptions {
  // tcpcal-server: HOST:PORT; several, comma-separated (host names among
  // them are resolved once, here; every entry must have an address of the
  // same family, IPv4 or IPv6); a DNS name (one HOST:PORT) with several
  // addresses, which gRPC resolves again as they change; or any gRPC target
  // with a scheme (dns:///NAME:PORT, ipv4:A:P,B:P, unix:PATH).
  std::string address = "127.0.0.1:50051";
  // true: round_robin over the addresses with client-side health checking
  // (see above). false: pick_first, no health checking: a single server
  // then also gets calls while it reports NOT_SERVING (e.g. solves while
  // its database is down).
  bool balance = true;
  // Deadline of each unary call (each attempt).
  std::chrono::milliseconds timeout{30000};
  // Attempts of a call that is safe to repeat, when the server is
  // UNAVAILABLE; the wait doubles from initial_backoff up to max_backoff.
  int max_attempts = 4;
  std::chrono::milliseconds initial_backoff{100};
  std::chrono::milliseconds max_backoff{2000};
  // Largest response accepted (the residuals of a 100,000-pose problem are
  // a few MiB).
  int max_receive_bytes = 256 << 20;

  // TLS: on when tls is set or any tls_* file is given. tls_ca_file: the CA
  // certificates (PEM) that the server's certificate must chain to; empty:
  // the system's. tls_cert_file and tls_key_file (PEM, both or neither):
  // this client's certificate, for a server that requires one (mutual
  // TLS). tls_server_name: the name the server's certificate must carry
  // when it is not the address's host.
  bool tls = false;
  std::string tls_ca_file;
  std::string tls_cert_file;
  std::string tls_key_file;
  std::string tls_server_name;
  // A bearer token, sent with every call as "authorization: Bearer TOKEN"
  // (a server with --auth_tokens needs one); empty: none.
  std::string token;
};

// The options' token read from a file (its first line, blanks trimmed), or
// from the environment variable TCPCAL_TOKEN when path is empty. An empty
// file, an unreadable one or a token with blanks inside is refused, naming
// the file; neither given is an empty token.
absl::StatusOr<std::string> ReadToken(const std::string& path);

struct StreamOptions {
  // Requests sent but not yet answered; the client stops sending at this
  // many, so memory is bounded on both sides.
  int max_in_flight = 1024;
  // Requests packed into one stream message.
  int chunk_size = 16;
  // Deadline of the whole stream; 0: 60 s plus 10 ms per request for the
  // vector forms, none for the generator form.
  std::chrono::milliseconds timeout{0};
};

// A log read into calibration requests, one per problem, in file order.
struct LogRequests {
  std::vector<v1::CalibrateRequest> requests;
  // Parallel to requests: the problem's bad-row messages, joined by "; ".
  // A problem with bad rows is not sent; it is answered INVALID_INPUT with
  // this message, as the local solve does.
  std::vector<std::string> row_errors;
};

// Reads an approach log (see approach_log.h) into requests. A file refused
// as a whole gives its status.
absl::StatusOr<LogRequests> ReadLogRequests(const std::string& path);

// The gRPC target for ClientOptions::address: a single HOST:PORT or a
// target with a scheme as it is; a list as "ipv4:A:P,B:P" (or "ipv6:..."),
// host names resolved. INVALID_ARGUMENT naming the entry for a malformed
// list; UNAVAILABLE for a host name that does not resolve.
absl::StatusOr<std::string> ChannelTarget(const std::string& address);

// A fresh random request id (a version 4 UUID, 36 characters).
std::string NewRequestId();

class Client {
 public:
  explicit Client(ClientOptions options);

  const ClientOptions& options() const { return options_; }

  // Waits up to timeout for the channel to connect; UNAVAILABLE otherwise.
  absl::Status WaitForReady(std::chrono::milliseconds timeout);

  // One problem. An invalid problem is INVALID_ARGUMENT (the message names
  // the field); an underdetermined one is OK with that status inside. A
  // request that saves without a request_id gets a new one. A save the
  // server could not make for its tool library being down is UNAVAILABLE
  // (after the retries).
  absl::StatusOr<v1::CalibrateResponse> Calibrate(
      const v1::CalibrateRequest& request);
  absl::StatusOr<v1::CalibrateResponse> Calibrate(const v1::Problem& problem);

  // Streams requests through CalibrateBatch. on_result(index, response) is
  // called on this thread for each answer as it arrives (not in request
  // order), once per request. OK when every request was answered;
  // otherwise the stream's error, after the answers that did arrive. A
  // stream that ends UNAVAILABLE (its server stopped, or its tool library
  // is down) is continued on a new stream, usually another server's, with
  // the requests not yet answered: saves included, under request ids given
  // here to those without one. Up to max_attempts streams in a row that
  // answer nothing.
  using ResultCallback =
      std::function<void(int64_t index, v1::CalibrateResponse&& response)>;
  absl::Status CalibrateBatch(const std::vector<v1::CalibrateRequest>& requests,
                              const ResultCallback& on_result,
                              const StreamOptions& options = {});
  // The same for requests made on the fly: next(&request) fills the next
  // one and returns false at the end. Called on a thread of the client's.
  absl::Status CalibrateStream(
      const std::function<bool(v1::CalibrateRequest*)>& next,
      const ResultCallback& on_result, const StreamOptions& options = {});

  // Every problem of a log file; results in file order. save applies to
  // every request.
  absl::StatusOr<v1::BatchResponse> CalibrateFile(
      const std::string& path, const v1::SaveRequest& save = {},
      const StreamOptions& options = {});

  // The tool library. Unknown tools are NOT_FOUND. A save without
  // record.request_id gets a new one.
  absl::StatusOr<v1::ToolRecord> SaveTool(const v1::SaveToolRequest& request);
  absl::StatusOr<v1::ToolRecord> GetTool(const std::string& robot,
                                         const std::string& tool);
  // Empty robot: the whole fleet. The server answers by pages; this asks
  // for every page (page_size records each, 0: the server's default) and
  // returns them together.
  absl::StatusOr<std::vector<v1::ToolRecord>> ListTools(
      const std::string& robot = "", int page_size = 0);
  // Oldest first, deletions included; every page, as ListTools.
  absl::StatusOr<std::vector<v1::ToolRecord>> ToolHistory(
      const std::string& robot, const std::string& tool, int page_size = 0);
  // request_id: empty makes a new one.
  absl::StatusOr<v1::ToolRecord> DeleteTool(const std::string& robot,
                                            const std::string& tool,
                                            const std::string& note = "",
                                            const std::string& request_id = "");

  // The robot-model library. Unknown names are NOT_FOUND; a model the
  // server cannot use is INVALID_ARGUMENT naming the field.
  absl::StatusOr<v1::RobotModelRecord> SaveRobotModel(
      const std::string& name, const v1::RobotModel& model,
      const std::string& note = "");
  absl::StatusOr<v1::RobotModelRecord> GetRobotModel(const std::string& name);
  absl::StatusOr<std::vector<v1::RobotModelRecord>> ListRobotModels();
  absl::StatusOr<std::vector<v1::RobotModelRecord>> RobotModelHistory(
      const std::string& name);
  absl::StatusOr<v1::RobotModelRecord> DeleteRobotModel(
      const std::string& name, const std::string& note = "");

  // EchoService (benchmarks): the request back, unchanged; the stream form
  // returns once every request came back.
  absl::StatusOr<v1::CalibrateRequest> Echo(
      const v1::CalibrateRequest& request);
  absl::Status EchoBatch(const std::vector<v1::CalibrateRequest>& requests,
                         const StreamOptions& options = {});

 private:
  // The token's metadata on context.
  void Authorize(grpc::ClientContext* context) const;
  // Runs call(context) with a fresh context and deadline, retrying
  // UNAVAILABLE when safe is true.
  template <typename Call>
  absl::Status Run(const char* method, bool safe, Call call);
  absl::Status Stream(const std::function<bool(v1::CalibrateRequest*)>& next,
                      const ResultCallback& on_result,
                      const StreamOptions& options,
                      std::chrono::milliseconds timeout);

  const ClientOptions options_;
  const std::string authorization_;  // "Bearer TOKEN", or empty
  // Why address (or a TLS file) is unusable (then every call fails with
  // it), or OK.
  absl::Status target_status_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::CalibrationService::Stub> calibration_;
  std::unique_ptr<v1::EchoService::Stub> echo_;
};

}  // namespace tcpcal

#endif  // TCPCAL_CLIENT_CLIENT_H_
