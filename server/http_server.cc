#include "server/http_server.h"

#include <sys/socket.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "glog/logging.h"
#include "server/handler_util.h"
#include "server/http_api.h"
#include "server/http_lib.h"
#include "tcpcal/v1/service.grpc.pb.h"
#include "web/assets.h"

namespace tcpcal {
namespace {

// cpp-httplib's task queue, bounded: threads workers, at most max_queued
// connections waiting for one. httplib hands every accepted connection to
// enqueue() and has no way to refuse one (in 0.11), so a connection beyond
// the bound is served on the listener's own thread: accepting pauses until
// it is done, and further connections wait in the kernel's backlog.
class BoundedTaskQueue final : public httplib::TaskQueue {
 public:
  BoundedTaskQueue(int threads, int max_queued) : max_queued_(max_queued) {
    for (int i = 0; i < threads; ++i) workers_.emplace_back([this] { Work(); });
  }

  void enqueue(std::function<void()> fn) override {
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (static_cast<int>(queue_.size()) < max_queued_) {
        queue_.push_back(std::move(fn));
        ready_.notify_one();
        return;
      }
    }
    fn();
  }

  void shutdown() override {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stopping_ = true;
    }
    ready_.notify_all();
    for (std::thread& worker : workers_) worker.join();
  }

 private:
  void Work() {
    for (;;) {
      std::function<void()> fn;
      {
        std::unique_lock<std::mutex> lock(mu_);
        ready_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
        if (queue_.empty()) return;  // stopping, nothing left
        fn = std::move(queue_.front());
        queue_.pop_front();
      }
      fn();
    }
  }

  const int max_queued_;
  std::mutex mu_;
  std::condition_variable ready_;
  std::deque<std::function<void()>> queue_;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

// The HTTP statuses counted one by one; any other is counted as "other".
constexpr int kCountedStatuses[] = {200, 304, 400, 401, 403, 404, 405, 409,
                                    413, 414, 429, 499, 500, 501, 503, 504};
constexpr int kCountedStatusCount =
    sizeof kCountedStatuses / sizeof kCountedStatuses[0];

enum Handler { kApi, kMetrics, kPage, kHandlerCount };
constexpr const char* kHandlerNames[] = {"api", "metrics", "page"};

// Bodies from this size up are worth compressing (about one packet).
constexpr size_t kCompressFrom = 1400;

// Whether the request's Accept-Encoding takes gzip (and not with q=0).
bool AcceptsGzip(const httplib::Request& req) {
  for (absl::string_view item :
       absl::StrSplit(req.get_header_value("Accept-Encoding"), ',')) {
    std::vector<absl::string_view> parts = absl::StrSplit(item, ';');
    if (absl::StripAsciiWhitespace(parts[0]) != "gzip") continue;
    for (size_t i = 1; i < parts.size(); ++i) {
      absl::string_view q = absl::StripAsciiWhitespace(parts[i]);
      if (absl::ConsumePrefix(&q, "q=")) {
        double value = 1.0;
        if (absl::SimpleAtod(q, &value) && value <= 0.0) return false;
      }
    }
    return true;
  }
  return false;
}

// text in gzip format at level; nullptr if zlib fails.
std::shared_ptr<const std::string> Gzip(const std::string& text, int level) {
  z_stream stream{};
  // 15 + 16: the largest window, with gzip's header and trailer.
  if (deflateInit2(&stream, level, Z_DEFLATED, 15 + 16, 8,
                   Z_DEFAULT_STRATEGY) != Z_OK) {
    return nullptr;
  }
  auto out = std::make_shared<std::string>();
  out->resize(deflateBound(&stream, text.size()));
  stream.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(text.data()));
  stream.avail_in = static_cast<uInt>(text.size());
  stream.next_out = reinterpret_cast<Bytef*>(out->data());
  stream.avail_out = static_cast<uInt>(out->size());
  const int result = deflate(&stream, Z_FINISH);
  deflateEnd(&stream);
  if (result != Z_STREAM_END) return nullptr;
  out->resize(stream.total_out);
  return out;
}

// What every response of the page's and the API's carries.
void SecurityHeaders(httplib::Response& res) {
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_header("Referrer-Policy", "no-referrer");
  res.set_header("X-Frame-Options", "DENY");
}

// A plain server, or a TLS one with config's certificate and key (and,
// for mutual TLS, the client CAs whose certificates it requires and
// verifies). A TLS server whose files do not load is not is_valid().
std::unique_ptr<httplib::Server> MakeServer(const HttpConfig& config) {
  if (config.tls_cert_file.empty()) return std::make_unique<httplib::Server>();
  return std::make_unique<httplib::SSLServer>(
      config.tls_cert_file.c_str(), config.tls_key_file.c_str(),
      config.tls_client_ca_file.empty() ? nullptr
                                        : config.tls_client_ca_file.c_str());
}

}  // namespace

class HttpServer::Impl {
 public:
  Impl(const HttpConfig& config, std::shared_ptr<grpc::Channel> channel,
       metrics::Registry* registry, const Authenticator* auth)
      : config_(config),
        stub_(v1::CalibrationService::NewStub(channel)),
        registry_(registry),
        auth_(auth),
        server_(MakeServer(config)) {
    for (int h = 0; h < kHandlerCount; ++h) {
      for (int s = 0; s <= kCountedStatusCount; ++s) {
        requests_[h][s] = registry_->AddCounter(
            "tcpcal_http_requests_total",
            "HTTP requests answered, by handler (api, metrics, page) and "
            "status.",
            {{"handler", kHandlerNames[h]},
             {"code", s < kCountedStatusCount
                          ? absl::StrCat(kCountedStatuses[s])
                          : std::string("other")}},
            /*hide_when_zero=*/true);
      }
    }
    server_->new_task_queue = [this] {
      return new BoundedTaskQueue(config_.threads,
                                  config_.max_queued_connections);
    };
    // SO_REUSEADDR only: httplib's default also sets SO_REUSEPORT, which
    // would let a second server bind the same port beside this one.
    server_->set_socket_options([](socket_t sock) {
      int yes = 1;
      setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
    });
    server_->set_tcp_nodelay(true);
    server_->set_read_timeout(config_.io_timeout);
    server_->set_write_timeout(config_.io_timeout);
    server_->set_keep_alive_timeout(config_.keep_alive_timeout.count());
    server_->set_keep_alive_max_count(100);
    server_->set_payload_max_length(config_.max_request_bytes);

    const std::string any = R"([\s\S]*)";
    server_->Get("/metrics",
                 [this](const httplib::Request& req, httplib::Response& res) {
                   Metrics(req, res);
                 });
    server_->Get("/api" + any,
                 [this](const httplib::Request& req, httplib::Response& res) {
                   Api(req, res);
                 });
    server_->Get("/" + any, [this](const httplib::Request& req,
                                   httplib::Response& res) { Page(req, res); });
    const auto read_only = [](const httplib::Request& req,
                              httplib::Response& res) {
      res.set_header("Allow", "GET, HEAD");
      Error(req, res, 405,
            grpc::Status(grpc::StatusCode::UNIMPLEMENTED,
                         absl::StrCat(req.method, " ", req.path,
                                      ": the HTTP API is read-only (GET); "
                                      "change the tool library over gRPC "
                                      "(tcpcal tools ...)")));
    };
    server_->Post("/" + any, read_only);
    server_->Put("/" + any, read_only);
    server_->Patch("/" + any, read_only);
    server_->Delete("/" + any, read_only);
    server_->Options("/" + any, read_only);
    // httplib's own answers (no route, a malformed request, a body over
    // the limit) get a body saying what happened; answers with a body of
    // ours are left alone.
    server_->set_error_handler(httplib::Server::HandlerWithResponse(
        [](const httplib::Request& req, httplib::Response& res) {
          if (!res.body.empty() || res.has_header("Content-Type"))
            return httplib::Server::HandlerResponse::Unhandled;
          Error(req, res, res.status,
                grpc::Status(res.status == 404
                                 ? grpc::StatusCode::NOT_FOUND
                                 : grpc::StatusCode::INVALID_ARGUMENT,
                             absl::StrCat("HTTP ", res.status, " for ",
                                          req.method, " ", req.path)));
          return httplib::Server::HandlerResponse::Handled;
        }));
    server_->set_exception_handler([](const httplib::Request& req,
                                      httplib::Response& res,
                                      std::exception_ptr exception) {
      std::string what = "unknown exception";
      try {
        std::rethrow_exception(exception);
      } catch (const std::exception& e) {
        what = e.what();
      } catch (...) {
      }
      LOG(ERROR) << "HTTP " << req.method << " " << req.path << ": " << what;
      Error(req, res, 500,
            grpc::Status(grpc::StatusCode::INTERNAL,
                         "internal error; the server's log has the details"));
    });
    server_->set_logger(
        [this](const httplib::Request& req, const httplib::Response& res) {
          Count(req, res);
        });
  }

  httplib::Server& server() { return *server_; }

 private:
  // The one place where a request's credentials are checked: OK, or the
  // status to answer (UNAUTHENTICATED: 401, PERMISSION_DENIED: 403). With
  // tokens (--auth_tokens) the API and /metrics need one of role reader or
  // above, as "Authorization: Bearer TOKEN"; the page's own files need
  // none (they hold no data; the page asks for a token when the API wants
  // one). The API's calls also carry the header to their RPC (see Call),
  // whose admission applies the RPC's own rule. Client certificates, with
  // mutual TLS, are verified by the TLS handshake itself.
  grpc::Status Authorize(const httplib::Request& req) const {
    if (auth_ == nullptr || !auth_->enabled()) return grpc::Status::OK;
    const std::string what =
        absl::StrCat("GET ", req.path == "/metrics" ? "/metrics" : "/api/v1");
    const std::string authorization = req.get_header_value("Authorization");
    const absl::Status status =
        BearerToken(authorization).empty()
            ? absl::UnauthenticatedError(absl::StrCat(
                  what,
                  " needs a bearer token of role reader or above (header "
                  "'Authorization: Bearer TOKEN')"))
            : auth_->Check(authorization, "", Role::kReader, what, nullptr);
    if (status.ok()) return grpc::Status::OK;
    LOG(WARNING) << "denied " << what << " from " << LogText(req.remote_addr)
                 << ": " << absl::StatusCodeToString(status.code()) << ": "
                 << LogText(status.message());
    return grpc::Status(static_cast<grpc::StatusCode>(status.code()),
                        std::string(status.message()));
  }

  // An error answer: JSON for the API (and /metrics), plain text for the
  // page's paths.
  static void Error(const httplib::Request& req, httplib::Response& res,
                    int http_status, const grpc::Status& status) {
    res.status = http_status;
    SecurityHeaders(res);
    res.set_header("Cache-Control", "no-store");
    if (status.error_code() == grpc::StatusCode::UNAUTHENTICATED) {
      res.set_header("WWW-Authenticate", "Bearer realm=\"tcpcal\"");
    }
    if (absl::StartsWith(req.path, "/api") || req.path == "/metrics" ||
        req.method != "GET") {
      Send(req, res, ErrorJson(status) + "\n", "application/json");
    } else {
      Send(req, res, status.error_message() + "\n",
           "text/plain; charset=utf-8");
    }
  }

  static void Error(const httplib::Request& req, httplib::Response& res,
                    const grpc::Status& status) {
    Error(req, res, HttpStatusOf(status.error_code()), status);
  }

  // Sends body, the whole answer, through a sized content provider, which
  // httplib sends as it is: its own compression of a body set directly
  // picks brotli at quality 11 for any client that accepts it, seconds for
  // a large fleet's JSON. Compressed here with gzip instead (at zlib's
  // fastest level, or gzipped when the caller has it already) when the
  // client accepts gzip and the body is worth it.
  static void Send(const httplib::Request& req, httplib::Response& res,
                   std::string body, const std::string& content_type,
                   std::shared_ptr<const std::string> gzipped = nullptr) {
    auto content = std::make_shared<std::string>(std::move(body));
    if (content->size() >= kCompressFrom) {
      res.set_header("Vary", "Accept-Encoding");
      if (AcceptsGzip(req)) {
        if (!gzipped) gzipped = Gzip(*content, Z_BEST_SPEED);
        if (gzipped) {
          res.set_header("Content-Encoding", "gzip");
          content = std::make_shared<std::string>(*gzipped);
        }
      }
    }
    const size_t size = content->size();
    if (size == 0) {
      res.set_header("Content-Type", content_type);
      return;
    }
    res.set_content_provider(
        size, content_type,
        [content](size_t offset, size_t length, httplib::DataSink& sink) {
          return sink.write(content->data() + offset, length);
        });
  }

  // Answers body with its entity tag: 304 when the client has it already.
  static void Reply(const httplib::Request& req, httplib::Response& res,
                    const std::string& etag, std::string body,
                    const std::string& content_type,
                    std::shared_ptr<const std::string> gzipped = nullptr) {
    SecurityHeaders(res);
    res.set_header("ETag", etag);
    if (req.get_header_value("If-None-Match") == etag) {
      res.status = 304;
      return;
    }
    res.status = 200;
    Send(req, res, std::move(body), content_type, std::move(gzipped));
  }

  void Metrics(const httplib::Request& req, httplib::Response& res) {
    if (grpc::Status denied = Authorize(req); !denied.ok()) {
      return Error(req, res, denied);
    }
    SecurityHeaders(res);
    res.set_header("Cache-Control", "no-store");
    Send(req, res, registry_->Render(),
         "text/plain; version=0.0.4; charset=utf-8");
  }

  // The page's file, gzipped once and kept.
  std::shared_ptr<const std::string> GzippedAsset(const web::Asset* asset) {
    std::lock_guard<std::mutex> lock(assets_mu_);
    std::shared_ptr<const std::string>& gzipped = gzipped_assets_[asset];
    if (!gzipped) gzipped = Gzip(std::string(asset->body), Z_BEST_COMPRESSION);
    return gzipped;
  }

  void Page(const httplib::Request& req, httplib::Response& res) {
    const web::Asset* asset = web::FindAsset(req.path);
    if (asset == nullptr) {
      return Error(req, res,
                   grpc::Status(grpc::StatusCode::NOT_FOUND,
                                absl::StrCat("no page at ", req.path,
                                             "; the tool library's page is "
                                             "at /, its API under /api/v1/")));
    }
    // The page's own files only: no inline script, no other origin.
    res.set_header("Content-Security-Policy",
                   "default-src 'none'; script-src 'self'; style-src 'self'; "
                   "img-src 'self' data:; connect-src 'self'; "
                   "base-uri 'none'; form-action 'self'; "
                   "frame-ancestors 'none'");
    res.set_header("Cache-Control", "no-cache");
    Reply(req, res, std::string(asset->etag), std::string(asset->body),
          std::string(asset->content_type),
          AcceptsGzip(req) ? GzippedAsset(asset) : nullptr);
  }

  void Api(const httplib::Request& req, httplib::Response& res) {
    if (grpc::Status denied = Authorize(req); !denied.ok()) {
      return Error(req, res, denied);
    }
    const std::string path = req.target.substr(0, req.target.find('?'));
    absl::StatusOr<ApiRoute> route = RouteApiPath(path);
    if (!route.ok()) {
      return Error(
          req, res,
          grpc::Status(static_cast<grpc::StatusCode>(route.status().code()),
                       std::string(route.status().message())));
    }
    switch (route->call) {
      case ApiCall::kListTools: {
        v1::ListToolsRequest request;
        return Call(req, res, {}, &request,
                    &v1::CalibrationService::Stub::ListTools,
                    v1::ListToolsResponse(), "tools");
      }
      case ApiCall::kGetTool: {
        v1::GetToolRequest request;
        request.set_robot(route->robot);
        request.set_tool(route->tool);
        return Call(req, res, {"robot", "tool"}, &request,
                    &v1::CalibrationService::Stub::GetTool, v1::ToolRecord(),
                    "");
      }
      case ApiCall::kToolHistory: {
        v1::ToolHistoryRequest request;
        request.set_robot(route->robot);
        request.set_tool(route->tool);
        return Call(req, res, {"robot", "tool"}, &request,
                    &v1::CalibrationService::Stub::ToolHistory,
                    v1::ToolHistoryResponse(), "records");
      }
    }
  }

  // The RPC method of stub_ with request (its query parameters filled in),
  // answered as JSON; the elements of the response's repeated field
  // records (if not empty) through the JSON cache.
  template <typename Request, typename Response, typename Method>
  void Call(const httplib::Request& req, httplib::Response& res,
            const std::vector<std::string>& path_fields, Request* request,
            Method method, Response response, const std::string& records) {
    if (grpc::Status bad = FillFromQuery(req.params, path_fields, request);
        !bad.ok()) {
      return Error(req, res, bad);
    }
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() +
                         config_.call_timeout);
    if (req.has_header("Authorization")) {
      context.AddMetadata("authorization",
                          req.get_header_value("Authorization"));
    }
    const grpc::Status status =
        ((*stub_).*method)(&context, *request, &response);
    if (!status.ok()) return Error(req, res, status);
    absl::StatusOr<std::string> json =
        records.empty() ? ToApiJson(response)
                        : json_cache_.ToJson(response, records);
    if (!json.ok()) {
      LOG(ERROR) << "HTTP " << req.path << ": " << json.status().message();
      return Error(req, res,
                   grpc::Status(grpc::StatusCode::INTERNAL,
                                std::string(json.status().message())));
    }
    // Revalidated on every use (the page polls); a 304 saves sending it.
    res.set_header("Cache-Control", "private, no-cache");
    const std::string etag = EntityTag(*json);
    Reply(req, res, etag, *std::move(json), "application/json");
  }

  void Count(const httplib::Request& req, const httplib::Response& res) {
    const Handler handler = absl::StartsWith(req.path, "/api") ? kApi
                            : req.path == "/metrics"           ? kMetrics
                                                               : kPage;
    int index = kCountedStatusCount;
    for (int s = 0; s < kCountedStatusCount; ++s) {
      if (kCountedStatuses[s] == res.status) index = s;
    }
    requests_[handler][index]->Increment();
  }

  const HttpConfig config_;
  JsonCache json_cache_;
  std::mutex assets_mu_;
  std::map<const web::Asset*, std::shared_ptr<const std::string>>
      gzipped_assets_;  // under assets_mu_
  const std::unique_ptr<v1::CalibrationService::Stub> stub_;
  metrics::Registry* const registry_;
  const Authenticator* const auth_;  // null: no tokens
  metrics::Counter* requests_[kHandlerCount][kCountedStatusCount + 1];
  // An httplib::SSLServer when config_ has a certificate.
  const std::unique_ptr<httplib::Server> server_;
};

bool IsLoopbackHost(const std::string& host) {
  std::string h = absl::AsciiStrToLower(host);
  if (h.size() >= 2 && h.front() == '[' && h.back() == ']') {
    h = h.substr(1, h.size() - 2);
  }
  if (h == "localhost" || h == "::1" || h == "0:0:0:0:0:0:0:1") return true;
  // 127.0.0.0/8 in dotted quad.
  std::vector<std::string> parts;
  size_t start = 0;
  for (size_t dot = h.find('.'); dot != std::string::npos;
       dot = h.find('.', start)) {
    parts.push_back(h.substr(start, dot - start));
    start = dot + 1;
  }
  parts.push_back(h.substr(start));
  if (parts.size() != 4) return false;
  for (const std::string& part : parts) {
    int value = 0;
    if (part.empty() || part.size() > 3 ||
        !std::all_of(part.begin(), part.end(), absl::ascii_isdigit) ||
        !absl::SimpleAtoi(part, &value) || value > 255) {
      return false;
    }
  }
  return parts[0] == "127";
}

absl::Status SplitHostPort(const std::string& address, std::string* host,
                           int* port) {
  const size_t colon = address.rfind(':');
  if (colon == std::string::npos || colon == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("'", address, "' is not HOST:PORT (e.g. 127.0.0.1:8080)"));
  }
  std::string h = address.substr(0, colon);
  if (h.front() == '[') {
    if (h.back() != ']') {
      return absl::InvalidArgumentError(
          absl::StrCat("'", address, "': an IPv6 host is written [ADDRESS]"));
    }
    h = h.substr(1, h.size() - 2);
  } else if (h.find(':') != std::string::npos) {
    return absl::InvalidArgumentError(absl::StrCat(
        "'", address, "': write an IPv6 host in brackets, e.g. [::1]:8080"));
  }
  const std::string p = address.substr(colon + 1);
  int value = -1;
  if (p.empty() || !std::all_of(p.begin(), p.end(), absl::ascii_isdigit) ||
      !absl::SimpleAtoi(p, &value) || value > 65535) {
    return absl::InvalidArgumentError(absl::StrCat(
        "'", address, "': the port must be a number from 0 to 65535"));
  }
  *host = h;
  *port = value;
  return absl::OkStatus();
}

HttpServer::HttpServer(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

absl::StatusOr<std::unique_ptr<HttpServer>> HttpServer::Start(
    const HttpConfig& config, std::shared_ptr<grpc::Channel> channel,
    metrics::Registry* registry, const Authenticator* auth) {
  std::string host;
  int port = 0;
  if (absl::Status bad = SplitHostPort(config.listen, &host, &port);
      !bad.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("--http: ", bad.message()));
  }
  const bool tls = !config.tls_cert_file.empty();
  if (tls == config.tls_key_file.empty()) {
    return absl::InvalidArgumentError(
        "--http over TLS needs both a certificate and its private key "
        "(--tls_cert and --tls_key)");
  }
  if (!tls && !config.tls_client_ca_file.empty()) {
    return absl::InvalidArgumentError(
        "--http: client certificates (--tls_client_ca) need TLS "
        "(--tls_cert and --tls_key)");
  }
  if (!IsLoopbackHost(host) && !tls && !config.allow_insecure_remote) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--http ", config.listen,
        ": not a loopback address, and no TLS. Tokens and the tool library "
        "would cross the network in the clear: give the server a "
        "certificate (--tls_cert, --tls_key), serve 127.0.0.1 and reach it "
        "through an SSH tunnel, or, on a network you trust, "
        "--allow_insecure_remote"));
  }
  if (config.threads < 1 || config.max_queued_connections < 0) {
    return absl::InvalidArgumentError("--http_threads must be >= 1");
  }
  std::unique_ptr<HttpServer> server(
      new HttpServer(std::make_unique<Impl>(config, channel, registry, auth)));
  httplib::Server& http = server->impl_->server();
  if (!http.is_valid()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--http: cannot use the TLS certificate '", config.tls_cert_file,
        "' with the key '", config.tls_key_file, "'",
        config.tls_client_ca_file.empty()
            ? std::string()
            : absl::StrCat(" and the client CAs '", config.tls_client_ca_file,
                           "'"),
        " (missing, unreadable, not PEM, or a key of another certificate)"));
  }
  server->tls_ = tls;
  if (port == 0) {
    port = http.bind_to_any_port(host);
  } else if (!http.bind_to_port(host, port)) {
    port = -1;
  }
  if (port <= 0) {
    return absl::UnavailableError(absl::StrCat(
        "--http ", config.listen,
        ": cannot listen there (the port in use, by another tcpcal-server "
        "perhaps, or not an address of this machine)"));
  }
  server->port_ = port;
  server->address_ = absl::StrCat(
      host.find(':') != std::string::npos ? absl::StrCat("[", host, "]") : host,
      ":", port);
  auto finished = std::make_shared<std::atomic<bool>>(false);
  server->listener_ = std::thread([&http, finished] {
    if (!http.listen_after_bind()) {
      LOG(ERROR) << "HTTP listener stopped: accept failed";
    }
    finished->store(true);
  });
  // Stop() only reaches a listener that runs: wait until it does (or has
  // already given up).
  while (!http.is_running() && !finished->load()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return server;
}

std::string HttpServer::url() const {
  return absl::StrCat(tls_ ? "https://" : "http://", address_, "/");
}

void HttpServer::Stop() {
  if (!listener_.joinable()) return;
  impl_->server().stop();
  listener_.join();
}

HttpServer::~HttpServer() { Stop(); }

}  // namespace tcpcal
