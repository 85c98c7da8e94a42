// tcpcal-server: the calibration service and tool library over gRPC.
#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "gflags/gflags.h"
#include "glog/logging.h"
#include "server/server.h"

DEFINE_string(listen, "127.0.0.1:50051",
              "HOST:PORT to serve on; port 0 picks a free port (printed on "
              "stdout). A port already in use is refused. An address other "
              "machines can reach (0.0.0.0:PORT, a LAN address) needs "
              "--tls-cert/--tls-key, and should have --auth-tokens: it is "
              "refused without TLS unless --allow-insecure-remote");
DEFINE_string(tls_cert, "",
              "TLS: the server's certificate chain, PEM (with --tls-key)");
DEFINE_string(tls_key, "", "TLS: the server's private key, PEM");
DEFINE_string(tls_client_ca, "",
              "mutual TLS: require client certificates signed by these CA "
              "certificates (PEM); a certificate's subject becomes saved_by "
              "when the caller's token has no name");
DEFINE_string(auth_tokens, "",
              "bearer tokens: a file of lines 'TOKEN ROLE NAME' (ROLE reader, "
              "operator or admin; NAME is recorded as saved_by), mode 600; "
              "every call then needs 'authorization: Bearer TOKEN'. Without "
              "it every caller is admin (for a loopback-only server)");
DEFINE_bool(allow_insecure_remote, false,
            "serve a non-loopback --listen address without TLS (tokens and "
            "tool data in the clear; only on a network you trust)");
DEFINE_string(db, "var/tcpcal.db",
              "the tool library: an SQLite file (created when missing; its "
              "folder must exist, except for the default var/), or a "
              "PostgreSQL URI "
              "postgresql://USER[:PASSWORD]@HOST[:PORT]/DATABASE[?sslmode=...] "
              "that several servers can share (its tables are created; "
              "health is NOT_SERVING while it is unreachable)");
DEFINE_int32(db_connections, 4,
             "PostgreSQL: connections to the database (the pool's bound)");
DEFINE_int32(threads, 0, "solver threads; 0: one per core");
DEFINE_int32(max_queued, -1,
             "Calibrate calls waiting for a solver thread before new ones "
             "get RESOURCE_EXHAUSTED; -1: 4 per solver thread");
DEFINE_int32(max_poses, 100000, "poses per problem");
DEFINE_int32(max_batch_problems, 10000,
             "requests per CalibrateBatch message (a stream may carry any "
             "number of messages)");
DEFINE_int32(max_message_mb, 16, "largest request message, MiB");
DEFINE_int32(batch_window, 1024,
             "problems of one CalibrateBatch stream read but not yet "
             "answered; bounds a stream's memory");
DEFINE_int32(max_streams, 64, "concurrent CalibrateBatch streams");
DEFINE_int32(stream_budget_mb, 64,
             "estimated memory of the parsed requests one CalibrateBatch "
             "stream may hold at once, MiB (the stream is read ahead only "
             "while they fit)");
DEFINE_int32(server_budget_mb, 256,
             "the same over all Calibrate and CalibrateBatch calls at once, "
             "MiB; a call that does not fit gets RESOURCE_EXHAUSTED");
DEFINE_int32(grpc_memory_mb, 256,
             "gRPC's own memory for connections and read buffers, MiB");
DEFINE_int32(stream_idle_timeout_s, 60,
             "end a CalibrateBatch stream that sends nothing for this long "
             "while none of its problems is in flight, freeing its slot "
             "(0: never)");
DEFINE_double(drift_max_mm, 1.0,
              "flag a save whose TCP moved more than this from the tool's "
              "previous calibration (mm; 0: off)");
DEFINE_double(drift_max_sigmas, 5.0,
              "flag a save whose drift exceeds this many standard deviations "
              "of the combined uncertainty (0: off)");
DEFINE_int32(shutdown_grace_ms, 5000,
             "on SIGINT/SIGTERM, how long calls in flight may finish before "
             "they are cancelled");
DEFINE_bool(echo, false,
            "serve tcpcal.v1.EchoService (bare gRPC cost, for benchmarks; "
            "tcpcal-bench load turns it on)");
DEFINE_string(http, "",
              "HOST:PORT to serve the tool library's web page (/), its "
              "read-only JSON API (/api/v1/tools...) and Prometheus metrics "
              "(/metrics) on; off when empty. Like --listen: a loopback "
              "address (127.0.0.1:8080) unless TLS is on, over TLS with "
              "--tls_cert/--tls_key (and client certificates with "
              "--tls_client_ca), the API and /metrics needing a reader token "
              "with --auth_tokens; port 0 picks a free port (printed on "
              "stdout)");
DEFINE_int32(http_threads, 4,
             "HTTP connections served at once (each kept-alive connection "
             "holds one)");

namespace {

constexpr char kUsage[] =
    "usage: tcpcal-server [flags]\n"
    "\n"
    "TCP calibration and the tool library over gRPC "
    "(tcpcal.v1.CalibrationService; health and reflection on). SIGINT and "
    "SIGTERM shut it down gracefully. Logs go to stderr; --log-dir DIR writes "
    "them to files instead.\n"
    "\n"
    "Flags are written --max-streams=8 or --max-streams 8; gflags' spelling "
    "--max_streams=8 works too, and --no-echo turns a switch off. "
    "--helpfull also lists the flags of the libraries (glog).\n";

// The value each flag takes, for the help: its unit where it has one.
const std::map<std::string, std::string> kValueNames = {
    {"listen", "HOST:PORT"},
    {"db", "PATH"},
    {"threads", "N"},
    {"max_queued", "N"},
    {"max_poses", "N"},
    {"max_batch_problems", "N"},
    {"max_message_mb", "MIB"},
    {"batch_window", "N"},
    {"max_streams", "N"},
    {"drift_max_mm", "MM"},
    {"drift_max_sigmas", "SIGMA"},
    {"shutdown_grace_ms", "MS"},
    {"tls_cert", "FILE"},
    {"tls_key", "FILE"},
    {"tls_client_ca", "FILE"},
    {"auth_tokens", "FILE"},
    {"db_connections", "N"},
    {"stream_budget_mb", "MIB"},
    {"server_budget_mb", "MIB"},
    {"grpc_memory_mb", "MIB"},
    {"stream_idle_timeout_s", "S"},
    {"http", "HOST:PORT"},
    {"http_threads", "N"},
};

std::string Kebab(std::string name) {
  std::replace(name.begin(), name.end(), '_', '-');
  return name;
}

// Appends text wrapped at 80 columns, each line indented by indent.
void Wrap(const std::string& text, size_t indent, std::string* out) {
  std::istringstream words(text);
  std::string word;
  size_t column = 0;
  while (words >> word) {
    if (column > 0 && column + 1 + word.size() > 80) {
      *out += "\n";
      column = 0;
    }
    if (column == 0) {
      *out += std::string(indent, ' ');
      column = indent;
    } else {
      *out += ' ';
      ++column;
    }
    *out += word;
    column += word.size();
  }
  *out += "\n";
}

// tcpcal-server's own flags (those defined in this file) in kebab-case,
// each with its value's name, help and default. gflags' own --help would
// print "Flags from" and the build's source path.
std::string Help() {
  std::string out;
  std::istringstream paragraphs(kUsage);
  for (std::string line; std::getline(paragraphs, line);) {
    if (line.empty()) {
      out += "\n";
    } else {
      Wrap(line, 0, &out);
    }
  }
  out += "\nflags:\n";
  std::vector<gflags::CommandLineFlagInfo> flags;
  gflags::GetAllFlags(&flags);
  for (const gflags::CommandLineFlagInfo& flag : flags) {
    if (flag.filename.find("tcpcal_server_main") == std::string::npos) continue;
    std::string name = "  --" + Kebab(flag.name);
    if (flag.type == "bool") {
      name += ", --no-" + Kebab(flag.name);
    } else {
      const auto value = kValueNames.find(flag.name);
      name += " " + (value != kValueNames.end() ? value->second : "VALUE");
    }
    std::string help =
        flag.description + " (default: " +
        (flag.default_value.empty() ? "\"\"" : flag.default_value) + ")";
    out += name + "\n";
    Wrap(help, 6, &out);
  }
  out += "  -h, --help\n      this text\n";
  return out;
}

// gflags knows flags by their snake_case names: --max-streams=8 becomes
// --max_streams=8 and --no-echo --noecho before it parses, for the flags it
// knows (tcpcal-server's and the libraries'). A flag's separate value
// (--db my-file) and everything after "--" are left alone.
void AcceptKebabCase(int argc, char** argv, std::vector<std::string>* storage) {
  storage->reserve(argc);
  bool value_next = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (value_next) {
      value_next = false;
      continue;
    }
    if (arg == "--") break;
    if (arg.size() < 2 || arg[0] != '-') continue;
    const size_t dashes = arg.compare(0, 2, "--") == 0 ? 2 : 1;
    const size_t eq = arg.find('=');
    std::string name = arg.substr(
        dashes, eq == std::string::npos ? std::string::npos : eq - dashes);
    std::replace(name.begin(), name.end(), '-', '_');
    gflags::CommandLineFlagInfo info;
    std::string flag = name;
    if (!gflags::GetCommandLineFlagInfo(flag.c_str(), &info) &&
        name.compare(0, 3, "no_") == 0 &&
        gflags::GetCommandLineFlagInfo(name.substr(3).c_str(), &info) &&
        info.type == "bool") {
      flag = "no" + name.substr(3);
    } else if (!gflags::GetCommandLineFlagInfo(flag.c_str(), &info)) {
      continue;  // gflags will say it does not know it
    }
    value_next = eq == std::string::npos && info.type != "bool";
    storage->push_back(std::string(dashes, '-') + flag +
                       (eq == std::string::npos ? "" : arg.substr(eq)));
    argv[i] = storage->back().data();
  }
}

bool Positive(const char* flag, int value) {
  if (value > 0) return true;
  std::cerr << "tcpcal-server: --" << Kebab(flag) << " must be > 0, got "
            << value << "\n";
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  gflags::SetUsageMessage(kUsage);
  // --help shows tcpcal-server's own flags, not every library's.
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--") break;
    if (arg == "--help" || arg == "-help" || arg == "-h") {
      std::cout << Help();
      return 0;
    }
  }
  std::vector<std::string> kebab_storage;
  AcceptKebabCase(argc, argv, &kebab_storage);
  gflags::SetVersionString("0.1.0");
  // glibc re-reads the zone file's status on every localtime() while TZ is
  // unset: a stat(2) per log line, i.e. per call. Name the zone once.
  setenv("TZ", ":/etc/localtime", /*overwrite=*/0);
  tzset();
  // Logs go to stderr unless --log_dir is given.
  FLAGS_logtostderr = true;
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  if (!FLAGS_log_dir.empty()) FLAGS_logtostderr = false;
  google::InitGoogleLogging(argv[0]);
  if (argc > 1) {
    std::cerr << "tcpcal-server: unexpected argument '" << argv[1]
              << "' (flags are --name=value; see --help)\n";
    return 2;
  }
  if (!Positive("max_poses", FLAGS_max_poses) ||
      !Positive("max_batch_problems", FLAGS_max_batch_problems) ||
      !Positive("max_message_mb", FLAGS_max_message_mb) ||
      !Positive("batch_window", FLAGS_batch_window) ||
      !Positive("max_streams", FLAGS_max_streams) ||
      !Positive("db_connections", FLAGS_db_connections) ||
      !Positive("http_threads", FLAGS_http_threads) ||
      !Positive("stream_budget_mb", FLAGS_stream_budget_mb) ||
      !Positive("server_budget_mb", FLAGS_server_budget_mb) ||
      !Positive("grpc_memory_mb", FLAGS_grpc_memory_mb) ||
      FLAGS_stream_idle_timeout_s < 0 || FLAGS_max_message_mb > 2047 ||
      FLAGS_threads < 0) {
    if (FLAGS_max_message_mb > 2047 || FLAGS_threads < 0 ||
        FLAGS_stream_idle_timeout_s < 0) {
      std::cerr << "tcpcal-server: --max-message-mb must be < 2048, "
                   "--threads >= 0 and --stream-idle-timeout-s >= 0\n";
    }
    return 2;
  }

  // Signals are taken by this thread alone (sigwait below): block them
  // before any other thread exists so that every thread inherits the mask.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  tcpcal::ServerConfig config;
  config.listen = FLAGS_listen;
  config.db_path = FLAGS_db;
  config.db_connections = FLAGS_db_connections;
  config.threads = FLAGS_threads;
  config.max_queued = FLAGS_max_queued;
  config.max_message_bytes = FLAGS_max_message_mb << 20;
  config.limits.max_poses_per_problem = FLAGS_max_poses;
  config.limits.max_problems_per_chunk = FLAGS_max_batch_problems;
  config.limits.batch_window = FLAGS_batch_window;
  config.limits.max_streams = FLAGS_max_streams;
  config.limits.drift_limit.max_mm = FLAGS_drift_max_mm;
  config.limits.drift_limit.max_sigmas = FLAGS_drift_max_sigmas;
  config.limits.stream_budget_bytes = int64_t{FLAGS_stream_budget_mb} << 20;
  config.limits.server_budget_bytes = int64_t{FLAGS_server_budget_mb} << 20;
  config.limits.stream_idle_timeout_s = FLAGS_stream_idle_timeout_s;
  config.grpc_memory_bytes = int64_t{FLAGS_grpc_memory_mb} << 20;
  config.echo = FLAGS_echo;
  config.tls_cert_file = FLAGS_tls_cert;
  config.tls_key_file = FLAGS_tls_key;
  config.tls_client_ca_file = FLAGS_tls_client_ca;
  config.auth_tokens_file = FLAGS_auth_tokens;
  config.allow_insecure_remote = FLAGS_allow_insecure_remote;
  config.http.listen = FLAGS_http;
  config.http.threads = FLAGS_http_threads;

  absl::StatusOr<std::unique_ptr<tcpcal::Server>> server =
      tcpcal::Server::Start(config);
  if (!server.ok()) {
    std::cerr << "tcpcal-server: " << server.status().message() << "\n";
    return 1;
  }
  // The one line on stdout: scripts and tests read the bound address here,
  // and the HTTP front end's URL after it when there is one.
  const std::string http_url = (*server)->http_url();
  std::printf("tcpcal-server listening on %s%s%s\n",
              (*server)->address().c_str(), http_url.empty() ? "" : ", ",
              http_url.c_str());
  std::fflush(stdout);

  int signal_number = 0;
  sigwait(&signals, &signal_number);
  LOG(INFO) << "received " << (signal_number == SIGINT ? "SIGINT" : "SIGTERM");
  (*server)->Shutdown(std::chrono::milliseconds(FLAGS_shutdown_grace_ms));
  server->reset();
  google::ShutdownGoogleLogging();
  return 0;
}
