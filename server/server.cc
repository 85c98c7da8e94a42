#include "server/server.h"

#include <arpa/inet.h>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/resource_quota.h>
#include <grpcpp/security/server_credentials.h>

#include <fstream>
#include <sstream>
#include <thread>
#include <utility>

#include "absl/strings/str_cat.h"
#include "glog/logging.h"
#include "server/observed_store.h"
#include "store/open_store.h"

namespace tcpcal {

namespace {

absl::StatusOr<std::string> ReadPem(const char* flag, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return absl::NotFoundError(
        absl::StrCat("--", flag, " ", path, ": cannot read the file"));
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (text.str().find("-----BEGIN ") == std::string::npos) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--", flag, " ", path, ": not a PEM file (no -----BEGIN line)"));
  }
  return text.str();
}

// The gRPC credentials of the listening port.
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> Credentials(
    const ServerConfig& config) {
  const bool tls =
      !config.tls_cert_file.empty() || !config.tls_key_file.empty();
  if (!config.tls_client_ca_file.empty() && !tls) {
    return absl::InvalidArgumentError(
        "--tls-client-ca needs --tls-cert and --tls-key: client "
        "certificates are verified only over TLS");
  }
  if (!tls) return grpc::InsecureServerCredentials();
  if (config.tls_cert_file.empty() || config.tls_key_file.empty()) {
    return absl::InvalidArgumentError(
        "TLS needs both --tls-cert (the server's certificate chain) and "
        "--tls-key (its private key)");
  }
  absl::StatusOr<std::string> cert = ReadPem("tls_cert", config.tls_cert_file);
  if (!cert.ok()) return cert.status();
  absl::StatusOr<std::string> key = ReadPem("tls_key", config.tls_key_file);
  if (!key.ok()) return key.status();
  grpc::SslServerCredentialsOptions options;
  options.pem_key_cert_pairs.push_back({*std::move(key), *std::move(cert)});
  if (!config.tls_client_ca_file.empty()) {
    absl::StatusOr<std::string> ca =
        ReadPem("tls_client_ca", config.tls_client_ca_file);
    if (!ca.ok()) return ca.status();
    options.pem_root_certs = *std::move(ca);
    options.client_certificate_request =
        GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY;
  }
  return grpc::SslServerCredentials(options);
}

}  // namespace

bool IsLoopbackListen(const std::string& listen) {
  const size_t colon = listen.rfind(':');
  std::string host =
      colon == std::string::npos ? listen : listen.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  if (host == "localhost" || host == "::1" || host == "ip6-localhost") {
    return true;
  }
  struct in_addr v4;
  if (inet_pton(AF_INET, host.c_str(), &v4) == 1) {
    return (ntohl(v4.s_addr) >> 24) == 127;
  }
  return false;
}

absl::StatusOr<std::unique_ptr<Server>> Server::Start(
    const ServerConfig& config) {
  std::unique_ptr<Server> server(new Server());
  const bool tls = !config.tls_cert_file.empty();
  if (!tls && !config.allow_insecure_remote &&
      !IsLoopbackListen(config.listen)) {
    return absl::FailedPreconditionError(absl::StrCat(
        "refusing to serve ", config.listen,
        " without TLS: other machines could reach it, and tokens, tool "
        "data and saves would cross the network in the clear. Give "
        "--tls-cert and --tls-key (and --tls-client-ca for client "
        "certificates), listen on 127.0.0.1, or accept the risk with "
        "--allow-insecure-remote"));
  }
  absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> credentials =
      Credentials(config);
  if (!credentials.ok()) return credentials.status();
  if (!config.auth_tokens_file.empty()) {
    absl::StatusOr<TokenTable> tokens =
        TokenTable::ReadFile(config.auth_tokens_file);
    if (!tokens.ok()) return tokens.status();
    server->auth_ = std::make_unique<Authenticator>(*std::move(tokens));
  } else {
    server->auth_ = std::make_unique<Authenticator>();
  }
  server->admission_ = std::make_unique<Admission>(
      server->auth_.get(), !config.tls_client_ca_file.empty());

  const bool postgres = IsPostgresUri(config.db_path);
  OpenStoreOptions store_options;
  store_options.postgres.connections = config.db_connections;
  // Only the default's folder is made: a mistyped --db names no folder
  // that then appears.
  store_options.create_parent_directories =
      config.db_path == ServerConfig().db_path;
  absl::StatusOr<std::unique_ptr<Store>> store =
      OpenStore(config.db_path, store_options);
  if (!store.ok()) return store.status();
  server->store_ =
      std::make_unique<ObservedStore>(*std::move(store), &server->registry_);
  server->service_metrics_ =
      std::make_unique<ServiceMetrics>(&server->registry_);

  const int threads =
      config.threads > 0
          ? config.threads
          : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  const int max_queued =
      config.max_queued >= 0 ? config.max_queued : 4 * threads;
  server->solver_ = std::make_unique<WorkPool>("solver", threads, max_queued);
  // Reads and writes have pools of their own, so that a read never waits
  // behind saves that wait for a locked database. SQLite serialises
  // writers anyway; two threads each. PostgreSQL: as many as the store has
  // connections.
  const int library_threads = postgres ? std::max(1, config.db_connections) : 2;
  server->library_reads_ =
      std::make_unique<WorkPool>("library-reads", library_threads, 256);
  server->library_writes_ =
      std::make_unique<WorkPool>("library-writes", library_threads, 256);
  server->calibration_ = std::make_unique<CalibrationServiceImpl>(
      server->solver_.get(), server->library_reads_.get(),
      server->library_writes_.get(), server->store_.get(), server->store_.get(),
      config.limits, server->admission_.get(), server->service_metrics_.get());
  server->AddGauges();

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  grpc::ServerBuilder builder;
  builder.AddListeningPort(config.listen, *credentials, &server->port_);
  // gRPC sets SO_REUSEPORT by default: a second server on the same port
  // would start beside this one and take half of its calls (to another
  // database). Without it the second bind fails.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.SetMaxReceiveMessageSize(config.max_message_bytes);
  if (config.grpc_memory_bytes > 0) {
    grpc::ResourceQuota quota("tcpcal-server");
    quota.Resize(static_cast<size_t>(config.grpc_memory_bytes));
    builder.SetResourceQuota(quota);
  }
  builder.RegisterService(server->calibration_.get());
  if (config.echo) {
    server->echo_ = std::make_unique<EchoServiceImpl>(server->admission_.get());
    builder.RegisterService(server->echo_.get());
  }
  server->server_ = builder.BuildAndStart();
  if (!server->server_ || server->port_ == 0) {
    const size_t colon = config.listen.rfind(':');
    const std::string port = colon == std::string::npos
                                 ? config.listen
                                 : config.listen.substr(colon + 1);
    return absl::UnavailableError(absl::StrCat(
        "cannot listen on ", config.listen, ": port ", port,
        " is in use (another tcpcal-server, or another program: `ss -ltnp "
        "sport = :",
        port, "` names it), or ", config.listen.substr(0, colon),
        " is not an address of this machine"));
  }
  const size_t colon = config.listen.rfind(':');
  server->address_ =
      absl::StrCat(config.listen.substr(0, colon), ":", server->port_);
  if (!config.http.listen.empty()) {
    grpc::ChannelArguments args;
    // The API answers what the RPC answers, however big.
    args.SetMaxReceiveMessageSize(-1);
    // Served like the gRPC port: with its certificate, client CAs and
    // tokens.
    HttpConfig http_config = config.http;
    http_config.tls_cert_file = config.tls_cert_file;
    http_config.tls_key_file = config.tls_key_file;
    http_config.tls_client_ca_file = config.tls_client_ca_file;
    http_config.allow_insecure_remote = config.allow_insecure_remote;
    absl::StatusOr<std::unique_ptr<HttpServer>> http =
        HttpServer::Start(http_config, server->server_->InProcessChannel(args),
                          &server->registry_, server->auth_.get());
    if (!http.ok()) return http.status();  // ~Server stops the rest
    server->http_ = *std::move(http);
  }
  server->server_->GetHealthCheckService()->SetServingStatus(true);
  Server* const s = server.get();
  const std::chrono::milliseconds interval = config.health_interval;
  server->health_ = std::thread([s, interval] { s->WatchStore(interval); });
  LOG(INFO) << "tcpcal-server listening on " << server->address_ << " ("
            << (tls ? (config.tls_client_ca_file.empty() ? "TLS" : "mutual TLS")
                    : "plaintext")
            << ", "
            << (config.auth_tokens_file.empty()
                    ? std::string("no tokens: every caller is admin")
                    : absl::StrCat("bearer tokens from ",
                                   config.auth_tokens_file))
            << "), " << threads << " solver threads, tool library "
            << server->store_->Describe();
  if (server->http_) {
    LOG(INFO) << "HTTP (API, /metrics, the page) on " << server->http_url();
  }
  if (!tls && !IsLoopbackListen(config.listen)) {
    LOG(WARNING) << "serving " << server->address_
                 << " without TLS (--allow-insecure-remote): tokens and "
                    "tool data cross the network in the clear";
  }
  return server;
}

void Server::AddGauges() {
  // Read through the members, which Shutdown resets (0 from then on).
  for (std::unique_ptr<WorkPool>* pool :
       {&solver_, &library_reads_, &library_writes_}) {
    const std::string name = pool == &solver_          ? "solver"
                             : pool == &library_reads_ ? "library-reads"
                                                       : "library-writes";
    registry_.AddGaugeFunction(
        "tcpcal_pool_queued_tasks",
        "Tasks waiting for a thread of the server's pools (solver: solves "
        "and stream slices; library: tool- and robot-model library calls).",
        {{"pool", name}}, [pool] { return *pool ? (*pool)->queued() : 0; });
    registry_.AddGaugeFunction(
        "tcpcal_pool_running_tasks", "Tasks running on the server's pools.",
        {{"pool", name}}, [pool] { return *pool ? (*pool)->running() : 0; });
    registry_.AddGaugeFunction(
        "tcpcal_pool_threads", "Threads of the server's pools.",
        {{"pool", name}}, [pool] { return *pool ? (*pool)->threads() : 0; });
  }
  registry_.AddGaugeFunction("tcpcal_open_streams",
                             "CalibrateBatch streams being served.", {},
                             [this] { return calibration_->open_streams(); });
  registry_.AddGaugeFunction(
      "process_resident_memory_bytes",
      "Resident memory of the server process (VmRSS of /proc/self/status), "
      "bytes.",
      {}, [] { return metrics::ResidentMemoryBytes(); });
}

void Server::WatchStore(std::chrono::milliseconds interval) {
  bool serving = true;
  std::unique_lock<std::mutex> lock(health_mu_);
  while (!health_stop_) {
    lock.unlock();
    const absl::Status ping = store_->Ping();
    lock.lock();
    if (health_stop_) break;
    if (ping.ok() != serving) {
      serving = ping.ok();
      server_->GetHealthCheckService()->SetServingStatus(serving);
      if (serving) {
        LOG(INFO) << "tool library reachable again: SERVING";
      } else {
        LOG(WARNING) << "tool library unreachable, NOT_SERVING until it is "
                        "back: "
                     << ping.message();
      }
    }
    health_wake_.wait_for(lock, interval, [this] { return health_stop_; });
  }
}

void Server::Shutdown(std::chrono::milliseconds grace) {
  if (shut_down_ || !server_) return;
  shut_down_ = true;
  LOG(INFO) << "shutting down: NOT_SERVING, finishing calls in flight (up to "
            << grace.count() << " ms)";
  {
    std::lock_guard<std::mutex> lock(health_mu_);
    health_stop_ = true;
    // Under the lock: the health thread cannot set SERVING after this.
    server_->GetHealthCheckService()->SetServingStatus(false);
  }
  health_wake_.notify_all();
  if (health_.joinable()) health_.join();
  // HTTP requests arriving from here on get the RPCs' refusal (UNAVAILABLE,
  // 503); the HTTP threads are joined once the calls they made have ended.
  server_->Shutdown(std::chrono::system_clock::now() + grace);
  if (http_) http_->Stop();
  // Every call has ended, so nothing submits any more; run what is queued.
  solver_.reset();
  library_reads_.reset();
  library_writes_.reset();
  store_.reset();
  LOG(INFO) << "shut down; tool library closed";
}

Server::~Server() { Shutdown(std::chrono::milliseconds(0)); }

}  // namespace tcpcal
