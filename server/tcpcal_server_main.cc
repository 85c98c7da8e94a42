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
              "stdout). Use 0.0.0.0:PORT to serve other machines");
DEFINE_string(db, "var/tcpcal.db",
              "the tool library: an SQLite file (created, with its folder, "
              "when missing), or a PostgreSQL URI "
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
DEFINE_double(drift_max_mm, 1.0,
              "flag a save whose TCP moved more than this from the tool's "
              "previous calibration (mm; 0: off)");
DEFINE_double(drift_max_sigmas, 5.0,
              "flag a save whose drift exceeds this many standard deviations "
              "of the combined uncertainty (0: off)");
DEFINE_int32(shutdown_grace_ms, 5000,
             "on SIGINT/SIGTERM, how long calls in flight may finish before "
             "they are cancelled");
DEFINE_bool(echo, true,
            "serve tcpcal.v1.EchoService (bare gRPC cost, for benchmarks)");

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
      FLAGS_max_message_mb > 2047 || FLAGS_threads < 0) {
    if (FLAGS_max_message_mb > 2047 || FLAGS_threads < 0) {
      std::cerr << "tcpcal-server: --max-message-mb must be < 2048 and "
                   "--threads >= 0\n";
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
  config.echo = FLAGS_echo;

  absl::StatusOr<std::unique_ptr<tcpcal::Server>> server =
      tcpcal::Server::Start(config);
  if (!server.ok()) {
    std::cerr << "tcpcal-server: " << server.status().message() << "\n";
    return 1;
  }
  // The one line on stdout: scripts and tests read the bound address here.
  std::printf("tcpcal-server listening on %s\n", (*server)->address().c_str());
  std::fflush(stdout);

  int signal_number = 0;
  sigwait(&signals, &signal_number);
  LOG(INFO) << "received " << (signal_number == SIGINT ? "SIGINT" : "SIGTERM");
  (*server)->Shutdown(std::chrono::milliseconds(FLAGS_shutdown_grace_ms));
  server->reset();
  google::ShutdownGoogleLogging();
  return 0;
}
