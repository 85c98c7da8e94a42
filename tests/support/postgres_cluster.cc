#include "tests/support/postgres_cluster.h"

#include <fcntl.h>
#include <grp.h>
#include <libpq-fe.h>
#include <pwd.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>
#include <thread>

namespace tcpcal {
namespace testing {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

constexpr char kUser[] = "tcpcal";
constexpr char kPort[] = "5432";

bool HasServerBinaries(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / "initdb", ec) &&
         fs::is_regular_file(dir / "postgres", ec);
}

// The stdout of `command` (through /bin/sh), without its trailing newline;
// empty when it fails.
std::string CommandOutput(const std::string& command) {
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return "";
  std::string out;
  char buffer[512];
  size_t n = 0;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) out.append(buffer, n);
  if (pclose(pipe) != 0) return "";
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) {
    out.pop_back();
  }
  return out;
}

// Forks and execs argv with stdin from /dev/null, stdout and stderr
// appended to log, no other descriptor, no signal blocked; as uid/gid when
// drop is set; with SIGQUIT as its parent-death signal. -1 when fork fails.
// Everything the child needs is prepared before the fork: between fork and
// exec it only makes system calls.
pid_t Spawn(const std::vector<std::string>& argv, const fs::path& log,
            bool drop, uid_t uid, gid_t gid) {
  std::vector<char*> args;
  for (const std::string& a : argv)
    args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const std::string log_path = log.string();
  const pid_t parent = getpid();
  sigset_t none;
  sigemptyset(&none);
  const pid_t pid = fork();
  if (pid != 0) return pid;
  // The child.
  const int in = open("/dev/null", O_RDONLY);
  const int out = open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (in < 0 || out < 0) _exit(126);
  dup2(in, 0);
  dup2(out, 1);
  dup2(out, 2);
  closefrom(3);
  sigprocmask(SIG_SETMASK, &none, nullptr);
  if (drop) {
    if (setgroups(0, nullptr) != 0 || setresgid(gid, gid, gid) != 0 ||
        setresuid(uid, uid, uid) != 0) {
      static const char message[] = "cannot drop privileges\n";
      (void)!write(2, message, sizeof message - 1);
      _exit(126);
    }
  }
  // After the credentials change, which clears it.
  prctl(PR_SET_PDEATHSIG, SIGQUIT);
  if (getppid() != parent) _exit(125);  // the parent is already gone
  execv(args[0], args.data());
  static const char message[] = "cannot execute the program\n";
  (void)!write(2, message, sizeof message - 1);
  _exit(127);
}

// Waits up to timeout for pid; its wait status, or -1 when still running.
int WaitFor(pid_t pid, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (true) {
    int status = 0;
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) return status;
    if (r < 0 && errno != EINTR) return 0;  // not our child any more
    if (Clock::now() >= deadline) return -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

std::string Describe(int status) {
  if (WIFEXITED(status)) {
    return "exit status " + std::to_string(WEXITSTATUS(status));
  }
  if (WIFSIGNALED(status)) {
    return "killed by signal " + std::to_string(WTERMSIG(status));
  }
  return "wait status " + std::to_string(status);
}

// libpq's keyword/value form of a connection to dir's socket.
PGconn* Connect(const fs::path& dir, const char* connect_timeout) {
  const std::string host = dir.string();
  const char* keywords[] = {"host", "port", "user", "dbname", "connect_timeout",
                            nullptr};
  const char* values[] = {host.c_str(), kPort,           kUser,
                          "postgres",   connect_timeout, nullptr};
  return PQconnectdbParams(keywords, values, 0);
}

}  // namespace

std::string FindPostgresBinDir(std::string* error) {
  const std::string configured =
      CommandOutput("pg_config --bindir 2>/dev/null");
  if (!configured.empty() && HasServerBinaries(configured)) return configured;
  // Debian installs each major version under /usr/lib/postgresql/N.
  std::vector<std::pair<int, fs::path>> found;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator("/usr/lib/postgresql", ec)) {
    const std::string name = entry.path().filename().string();
    if (name.empty() || !std::all_of(name.begin(), name.end(), ::isdigit)) {
      continue;
    }
    if (HasServerBinaries(entry.path() / "bin")) {
      found.emplace_back(std::stoi(name), entry.path() / "bin");
    }
  }
  if (found.empty()) {
    *error =
        "no PostgreSQL server binaries (initdb, postgres): neither "
        "`pg_config --bindir` nor /usr/lib/postgresql/*/bin has them; "
        "install the postgresql package (scripts/dev.sh setup)";
    return "";
  }
  std::sort(found.begin(), found.end());
  return found.back().second.string();
}

PostgresCluster::PostgresCluster(const PostgresClusterOptions& options)
    : options_(options) {
  bin_ = FindPostgresBinDir(&error_);
  if (bin_.empty()) return;
  std::error_code ec;
  const fs::path tmp = fs::temp_directory_path(ec);
  if (ec) {
    Fail("no temporary directory: " + ec.message());
    return;
  }
  std::string pattern = (tmp / "tcpcal-pg-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) {
    Fail("cannot create a temporary folder " + pattern + ": " +
         std::strerror(errno));
    return;
  }
  dir_ = pattern;
  // The socket's path must fit sockaddr_un (107 bytes).
  if ((dir_ / ".s.PGSQL.5432.lock").string().size() > 100) {
    Fail("the temporary folder's path " + dir_.string() +
         " is too long for a Unix socket; set TMPDIR to a shorter one");
    return;
  }
  if (geteuid() == 0) {
    drop_privileges_ = true;
    uid_ = 65534;
    gid_ = 65534;
    if (const passwd* nobody = getpwnam("nobody")) {
      uid_ = nobody->pw_uid;
      gid_ = nobody->pw_gid;
    }
    if (chown(dir_.c_str(), uid_, gid_) != 0) {
      Fail("cannot give " + dir_.string() +
           " to user nobody: " + std::strerror(errno));
      return;
    }
  }
  const auto start = Clock::now();
  const pid_t initdb =
      Spawn({bin_ + "/initdb", "--pgdata=" + (dir_ / "data").string(),
             std::string("--username=") + kUser, "--auth=trust",
             "--encoding=UTF8", "--locale=C", "--no-sync", "--no-instructions"},
            dir_ / "initdb.log", drop_privileges_, uid_, gid_);
  if (initdb < 0) {
    Fail(std::string("cannot fork for initdb: ") + std::strerror(errno));
    return;
  }
  const int status = WaitFor(initdb, options_.start_timeout);
  if (status == -1) {
    kill(initdb, SIGKILL);
    waitpid(initdb, nullptr, 0);
    Fail("initdb did not finish within the start timeout");
    return;
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::ifstream log(dir_ / "initdb.log");
    std::stringstream text;
    text << log.rdbuf();
    Fail("initdb failed (" + Describe(status) + "): " + text.str());
    return;
  }
  options_.start_timeout =
      std::max(std::chrono::milliseconds(10000),
               options_.start_timeout -
                   std::chrono::duration_cast<std::chrono::milliseconds>(
                       Clock::now() - start));
  ok_ = Start();
}

PostgresCluster::~PostgresCluster() {
  Stop();
  if (dir_.empty()) return;
  if (keep_) {
    std::fprintf(stderr, "kept the PostgreSQL cluster's folder %s\n",
                 dir_.c_str());
    return;
  }
  std::error_code ignored;
  fs::remove_all(dir_, ignored);
}

bool PostgresCluster::Fail(const std::string& message) {
  error_ = message;
  const std::string tail = LogTail();
  if (!tail.empty()) error_ += "; the server's log:\n" + tail;
  return false;
}

bool PostgresCluster::Start() {
  if (pid_ > 0) return true;
  if (bin_.empty() || dir_.empty()) return false;
  std::vector<std::string> argv = {
      bin_ + "/postgres",
      "-D",
      (dir_ / "data").string(),
      "-k",
      dir_.string(),
      "-p",
      kPort,
      "-c",
      "listen_addresses=",
      "-c",
      "max_connections=" + std::to_string(options_.max_connections),
      "-c",
      "shared_buffers=32MB",
  };
  if (!options_.durable) {
    for (const char* setting : {"fsync=off", "full_page_writes=off"}) {
      argv.push_back("-c");
      argv.push_back(setting);
    }
  }
  pid_ = Spawn(argv, dir_ / "server.log", drop_privileges_, uid_, gid_);
  if (pid_ < 0) {
    return Fail(std::string("cannot fork for postgres: ") +
                std::strerror(errno));
  }
  const auto deadline = Clock::now() + options_.start_timeout;
  while (true) {
    PGconn* conn = Connect(dir_, "2");
    const bool up = PQstatus(conn) == CONNECTION_OK;
    PQfinish(conn);
    if (up) return true;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      return Fail("postgres exited before accepting connections (" +
                  Describe(status) + ")");
    }
    if (Clock::now() >= deadline) {
      Stop();
      return Fail(
          "postgres did not accept connections within the start "
          "timeout");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

bool PostgresCluster::Stop() {
  if (pid_ <= 0) return true;
  for (const auto& [signal, wait] :
       {std::pair<int, int>{SIGINT, 30000}, {SIGQUIT, 5000}, {SIGKILL, 5000}}) {
    kill(pid_, signal);
    if (WaitFor(pid_, std::chrono::milliseconds(wait)) != -1) {
      pid_ = -1;
      return true;
    }
  }
  return false;
}

std::string PostgresCluster::Uri(const std::string& schema) const {
  std::string uri = "postgresql:///postgres?host=" + dir_.string() +
                    "&port=" + kPort + "&user=" + kUser;
  if (!schema.empty()) uri += "&options=-csearch_path%3D" + schema;
  return uri;
}

std::string PostgresCluster::CreateSchema(const std::string& prefix,
                                          std::string* error) {
  std::string name;
  for (char c : prefix) {
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    name += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  }
  if (name.empty() || std::isdigit(static_cast<unsigned char>(name[0]))) {
    name = "s_" + name;
  }
  name = name.substr(0, 48) + "_" + std::to_string(++schemas_);
  const std::string failed = Exec("CREATE SCHEMA " + name);
  if (!failed.empty()) {
    *error = failed;
    return "";
  }
  return name;
}

std::string PostgresCluster::Exec(const std::string& sql) const {
  std::string error;
  Query(sql, &error);
  return error;
}

std::string PostgresCluster::Query(const std::string& sql,
                                   std::string* error) const {
  error->clear();
  PGconn* conn = Connect(dir_, "10");
  if (PQstatus(conn) != CONNECTION_OK) {
    *error = std::string("cannot connect: ") + PQerrorMessage(conn);
    PQfinish(conn);
    return "";
  }
  PGresult* result = PQexec(conn, sql.c_str());
  std::string value;
  const ExecStatusType status = PQresultStatus(result);
  if (status == PGRES_TUPLES_OK) {
    if (PQntuples(result) > 0 && PQnfields(result) > 0) {
      value = PQgetvalue(result, 0, 0);
    }
  } else if (status != PGRES_COMMAND_OK) {
    *error = sql + ": " + PQresultErrorMessage(result);
  }
  PQclear(result);
  PQfinish(conn);
  return value;
}

std::string PostgresCluster::LogTail(size_t max_bytes) const {
  if (dir_.empty()) return "";
  std::ifstream log(dir_ / "server.log");
  std::stringstream text;
  text << log.rdbuf();
  const std::string all = text.str();
  if (all.size() <= max_bytes) return all;
  return "..." + all.substr(all.size() - max_bytes);
}

}  // namespace testing
}  // namespace tcpcal
