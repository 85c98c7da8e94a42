// tcpcal-server's HTTP front end (--http HOST:PORT), read-only, from the
// same process and store as gRPC:
//
//   /api/v1/...   the JSON API (http_api.h): each request is the RPC itself,
//                 made over the gRPC server's in-process channel, so it
//                 passes the same Admit, handlers, library pool and limits,
//                 and its JSON is the mapping of the very message gRPC
//                 answers
//   /metrics      the registry (metrics.h) in the Prometheus text format
//   / and files   the web page (web/), embedded in the binary
//
// Served by cpp-httplib (Debian's libcpp-httplib) on a bounded pool of
// threads, with read and write timeouts and a limit on request size. Bound
// like the gRPC port: over TLS (and mutual TLS) with the same certificate
// when the server has one, otherwise to a loopback address only.
#ifndef TCPCAL_SERVER_HTTP_SERVER_H_
#define TCPCAL_SERVER_HTTP_SERVER_H_

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <memory>
#include <string>
#include <thread>

#include "absl/status/statusor.h"
#include "server/auth.h"
#include "server/metrics.h"

namespace httplib {
class Server;
struct Request;
struct Response;
}  // namespace httplib

namespace tcpcal {

struct HttpConfig {
  // HOST:PORT ([::1]:PORT for IPv6); port 0 picks a free one. Empty: no
  // HTTP.
  std::string listen;
  // Connections served at once; a connection holds its thread while it is
  // kept alive (up to keep_alive_timeout between requests).
  int threads = 4;
  // Accepted connections waiting for a thread; beyond them the listener
  // serves the next connection itself, so accepting pauses and the kernel's
  // backlog holds (then refuses) the rest: nothing queues without bound.
  int max_queued_connections = 64;
  // A request must arrive, and an answer leave, within this.
  std::chrono::seconds io_timeout{5};
  std::chrono::seconds keep_alive_timeout{2};
  // Largest request body (the API reads none; a body is refused).
  size_t max_request_bytes = 64 << 10;
  // Each API call's deadline on the in-process channel.
  std::chrono::milliseconds call_timeout{10000};

  // TLS: the certificate chain and private key (PEM files), the gRPC
  // port's own. Both or neither; without them HTTP is plaintext and bound
  // to loopback only (unless allow_insecure_remote).
  std::string tls_cert_file;
  std::string tls_key_file;
  // Mutual TLS: client certificates are required and verified against
  // these CA certificates (PEM); needs tls_cert_file.
  std::string tls_client_ca_file;
  // Serve a non-loopback address without TLS.
  bool allow_insecure_remote = false;
};

// Whether host names this machine's loopback interface: localhost,
// 127.0.0.0/8, ::1 (brackets allowed).
bool IsLoopbackHost(const std::string& host);

// HOST:PORT -> host (without IPv6 brackets) and port; INVALID_ARGUMENT with
// what is wrong otherwise.
absl::Status SplitHostPort(const std::string& address, std::string* host,
                           int* port);

class HttpServer {
 public:
  // Binds config.listen and starts serving: the API through channel (the
  // gRPC server's in-process channel), /metrics from registry. Neither
  // registry nor what channel reaches is owned; both must outlive the
  // server. INVALID_ARGUMENT for a bad address, a non-loopback one without
  // TLS (or allow_insecure_remote), TLS files that do not load,
  // UNAVAILABLE when it cannot be bound (e.g. the port is in use: two
  // servers on one port are refused, SO_REUSEPORT is not set).
  //
  // auth (optional, not owned, outliving the server): the gRPC port's
  // tokens; with them /metrics needs a reader token too, as the API's RPCs
  // do (the request's Authorization header goes with each).
  static absl::StatusOr<std::unique_ptr<HttpServer>> Start(
      const HttpConfig& config, std::shared_ptr<grpc::Channel> channel,
      metrics::Registry* registry, const Authenticator* auth = nullptr);
  ~HttpServer();

  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  int port() const { return port_; }
  // HOST:PORT actually bound.
  const std::string& address() const { return address_; }
  // http://HOST:PORT/, or https:// with TLS.
  std::string url() const;
  bool tls() const { return tls_; }

  // Stops accepting, lets requests in progress finish (each within the I/O
  // timeout and its call's deadline), joins the threads. Idempotent.
  void Stop();

 private:
  class Impl;
  explicit HttpServer(std::unique_ptr<Impl> impl);

  std::unique_ptr<Impl> impl_;
  int port_ = 0;
  bool tls_ = false;
  std::string address_;
  std::thread listener_;
};

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_HTTP_SERVER_H_
