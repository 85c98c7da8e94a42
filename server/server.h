// tcpcal's gRPC server as an object: the store, the pools, the services, the
// health and reflection services, and an orderly shutdown. tcpcal-server's
// main and the integration tests both run it.
#ifndef TCPCAL_SERVER_SERVER_H_
#define TCPCAL_SERVER_SERVER_H_

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "absl/status/statusor.h"
#include "server/admission.h"
#include "server/auth.h"
#include "server/echo_service.h"
#include "server/http_server.h"
#include "server/metrics.h"
#include "server/service.h"
#include "server/service_metrics.h"

namespace grpc {
class Server;
}

namespace tcpcal {

struct ServerConfig {
  // HOST:PORT; port 0 picks a free one (see Server::port()).
  std::string listen = "127.0.0.1:50051";
  // The tool library: an SQLite file (missing folders are created), or a
  // postgresql:// URI (see store/postgres_store.h), which replicas share.
  std::string db_path = "var/tcpcal.db";
  // PostgreSQL: connections in the store's pool, and threads serving the
  // library calls. (SQLite: 2 threads; it has one writer anyway.)
  int db_connections = 4;
  // How often the store is pinged; health is NOT_SERVING while it fails.
  std::chrono::milliseconds health_interval{250};
  // Solver threads; 0: one per hardware thread.
  int threads = 0;
  // Unary solves waiting for a solver thread before RESOURCE_EXHAUSTED;
  // negative: 4 per solver thread.
  int max_queued = -1;
  // Largest request message; bigger ones are RESOURCE_EXHAUSTED.
  int max_message_bytes = 16 << 20;
  ServiceLimits limits;
  // The EchoService, for measuring bare gRPC cost beside the real calls.
  bool echo = false;

  // TLS: the server's certificate chain and private key (PEM files). Both
  // or neither; without them the port is plaintext.
  std::string tls_cert_file;
  std::string tls_key_file;
  // Mutual TLS: client certificates are required and verified against
  // these CA certificates (PEM); needs tls_cert_file.
  std::string tls_client_ca_file;
  // Bearer tokens and their roles (auth.h); empty: no tokens, every caller
  // is admin. A file others can read is refused.
  std::string auth_tokens_file;
  // Serve a non-loopback address without TLS (refused otherwise: tokens
  // and tool data would cross the network in the clear).
  bool allow_insecure_remote = false;
  // gRPC's own memory for the server's connections (its read buffers);
  // <= 0: gRPC's default (unbounded).
  int64_t grpc_memory_bytes = int64_t{256} << 20;

  // The HTTP front end (http_server.h): the JSON API, /metrics and the web
  // page; off while http.listen is empty. Its TLS files and
  // allow_insecure_remote are the ones above (Start copies them).
  HttpConfig http;
};

// Whether a --listen address is a loopback one: 127.0.0.0/8, [::1],
// localhost. Anything else (0.0.0.0, [::], a host name, an address of this
// machine's network) is reachable from other machines.
bool IsLoopbackListen(const std::string& listen);

class Server {
 public:
  // Checks the configuration (TLS files, the tokens file, a non-loopback
  // address without TLS), opens the store, then binds and starts serving.
  // Fails with the reason (a bad file, database unopenable or unreachable,
  // the port in use by another process or server, ...). While
  // serving, health (grpc.health.v1, service "") follows the store: SERVING
  // while it answers, NOT_SERVING while it does not, so that balancing
  // clients avoid this server until its database is back.
  static absl::StatusOr<std::unique_ptr<Server>> Start(
      const ServerConfig& config);
  ~Server();

  int port() const { return port_; }
  // HOST:PORT actually bound.
  const std::string& address() const { return address_; }
  // The HTTP front end's http://HOST:PORT/, or empty without one.
  std::string http_url() const { return http_ ? http_->url() : ""; }

  // The server's metrics, as /metrics renders them.
  const metrics::Registry& metrics() const { return registry_; }

  // Health turns NOT_SERVING (for good), new calls are refused, calls in flight
  // get until grace to finish and are then cancelled (their solves stop), the
  // pools drain and the database is closed. Idempotent.
  void Shutdown(std::chrono::milliseconds grace);

 private:
  Server() = default;
  // The gauges read at each scrape: pools, streams, memory.
  void AddGauges();
  // The health thread: pings the store every interval, sets health.
  void WatchStore(std::chrono::milliseconds interval);

  // Declared first, so that it outlives everything that counts into it.
  metrics::Registry registry_;
  std::unique_ptr<ServiceMetrics> service_metrics_;
  std::unique_ptr<Store> store_;
  std::unique_ptr<Authenticator> auth_;
  std::unique_ptr<Admission> admission_;
  std::unique_ptr<WorkPool> solver_;
  std::unique_ptr<WorkPool> library_reads_;
  std::unique_ptr<WorkPool> library_writes_;
  std::unique_ptr<CalibrationServiceImpl> calibration_;
  std::unique_ptr<EchoServiceImpl> echo_;
  std::unique_ptr<grpc::Server> server_;
  // After server_: its in-process channel reaches server_.
  std::unique_ptr<HttpServer> http_;
  int port_ = 0;
  std::string address_;
  bool shut_down_ = false;

  std::thread health_;
  std::mutex health_mu_;
  std::condition_variable health_wake_;
  bool health_stop_ = false;  // under health_mu_
};

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_SERVER_H_
