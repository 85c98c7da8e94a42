#include "tests/support/server_process.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <thread>

#include "tests/support/command.h"

extern char** environ;

namespace tcpcal {
namespace testing {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

std::string DurationText(std::chrono::milliseconds d) {
  if (d.count() % 1000 == 0) return std::to_string(d.count() / 1000) + " s";
  char text[32];
  std::snprintf(text, sizeof(text), "%.3g s", d.count() / 1000.0);
  return text;
}

std::string DescribeWaitStatus(int status) {
  if (WIFEXITED(status)) {
    return "exit status " + std::to_string(WEXITSTATUS(status));
  }
  if (WIFSIGNALED(status)) {
    return "killed by signal " + std::to_string(WTERMSIG(status));
  }
  return "wait status " + std::to_string(status);
}

// The spawn's file actions and attributes, destroyed with it.
struct SpawnSetup {
  posix_spawn_file_actions_t actions;
  posix_spawnattr_t attributes;
  SpawnSetup() {
    posix_spawn_file_actions_init(&actions);
    posix_spawnattr_init(&attributes);
  }
  ~SpawnSetup() {
    posix_spawnattr_destroy(&attributes);
    posix_spawn_file_actions_destroy(&actions);
  }
};

// A descriptor closed when this goes.
struct ClosedAtEnd {
  int fd;
  ~ClosedAtEnd() { close(fd); }
};

}  // namespace

std::string ParseListeningLine(const std::string& line) {
  const std::string prefix = "tcpcal-server listening on ";
  if (line.compare(0, prefix.size(), prefix) != 0) return "";
  std::string address = line.substr(prefix.size());
  // ", http://HOST:PORT/" after the address when the server serves HTTP.
  const size_t comma = address.find(", ");
  if (comma != std::string::npos) address.erase(comma);
  while (!address.empty() &&
         (address.back() == '\n' || address.back() == '\r' ||
          address.back() == ' ')) {
    address.pop_back();
  }
  return address.find(':') == std::string::npos ? "" : address;
}

std::string ParseHttpUrl(const std::string& line) {
  if (ParseListeningLine(line).empty()) return "";
  const size_t comma = line.find(", ");
  if (comma == std::string::npos) return "";
  std::string url = line.substr(comma + 2);
  while (!url.empty() &&
         (url.back() == '\n' || url.back() == '\r' || url.back() == ' ')) {
    url.pop_back();
  }
  const bool http =
      url.compare(0, 7, "http://") == 0 || url.compare(0, 8, "https://") == 0;
  return http ? url : "";
}

ServerProcess::ServerProcess(const std::string& binary, const fs::path& dir,
                             const std::vector<std::string>& flags,
                             const ServerProcessOptions& options)
    : log_path_(dir / "server.log") {
  Start(binary, dir, flags, options);
}

ServerProcess::~ServerProcess() {
  if (pid_ <= 0 || reaped_) return;
  kill(pid_, SIGKILL);
  while (waitpid(pid_, nullptr, 0) < 0 && errno == EINTR) {
  }
}

void ServerProcess::Start(const std::string& binary, const fs::path& dir,
                          const std::vector<std::string>& flags,
                          const ServerProcessOptions& options) {
  std::vector<std::string> words = {binary, "--listen=127.0.0.1:0",
                                    "--db=" + (dir / "tools.db").string()};
  words.insert(words.end(), flags.begin(), flags.end());
  for (const std::string& w : words) {
    command_ += (command_.empty() ? "" : " ") + w;
  }
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);

  int out[2];
  if (pipe2(out, O_CLOEXEC) != 0) {
    error_ = std::string("cannot make a pipe: ") + std::strerror(errno);
    return;
  }
  int rc = 0;
  {
    SpawnSetup setup;
    posix_spawn_file_actions_addopen(&setup.actions, STDIN_FILENO, "/dev/null",
                                     O_RDONLY, 0);
    // dup2 clears close-on-exec on the copy only.
    posix_spawn_file_actions_adddup2(&setup.actions, out[1], STDOUT_FILENO);
    posix_spawn_file_actions_addopen(&setup.actions, STDERR_FILENO,
                                     log_path_.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    // Nor any other descriptor, close-on-exec or not (glibc 2.34).
    posix_spawn_file_actions_addclosefrom_np(&setup.actions, STDERR_FILENO + 1);
    sigset_t none, defaults;
    sigemptyset(&none);
    sigemptyset(&defaults);
    sigaddset(&defaults, SIGINT);
    sigaddset(&defaults, SIGTERM);
    posix_spawnattr_setsigmask(&setup.attributes, &none);
    posix_spawnattr_setsigdefault(&setup.attributes, &defaults);
    posix_spawnattr_setflags(&setup.attributes,
                             POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
    pid_t pid = -1;
    rc = posix_spawn(&pid, binary.c_str(), &setup.actions, &setup.attributes,
                     argv.data(), environ);
    if (rc == 0) pid_ = pid;
  }
  close(out[1]);
  const ClosedAtEnd reader{out[0]};
  if (rc != 0) {
    error_ = "cannot start " + binary + ": " + std::strerror(rc);
    return;
  }

  // The one stdout line.
  std::string line;
  const Clock::time_point deadline = Clock::now() + options.listen_timeout;
  while (line.find('\n') == std::string::npos) {
    if (options.cancelled && options.cancelled()) {
      Fail("interrupted while waiting for tcpcal-server to listen");
      return;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - Clock::now());
    if (left.count() <= 0) {
      Fail("tcpcal-server printed no listening line within " +
           DurationText(options.listen_timeout));
      return;
    }
    pollfd p{reader.fd, POLLIN, 0};
    const int ready =
        poll(&p, 1, static_cast<int>(std::min<int64_t>(left.count(), 100)));
    if (ready <= 0) continue;  // nothing yet, or EINTR
    char buffer[256];
    const ssize_t n = read(reader.fd, buffer, sizeof(buffer));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const auto rest = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - Clock::now());
      if (Wait(std::max<std::chrono::milliseconds>(
              rest, std::chrono::seconds(1))) >= 0) {
        Fail("tcpcal-server exited before listening (" + exit_.how + ")");
      } else {
        Fail("tcpcal-server closed its stdout before listening");
      }
      return;
    }
    line.append(buffer, static_cast<size_t>(n));
  }
  const std::string first = line.substr(0, line.find('\n'));
  address_ = ParseListeningLine(first);
  http_url_ = ParseHttpUrl(first);
  if (address_.empty()) {
    Fail("unexpected first line from tcpcal-server: '" + first + "'");
  }
}

void ServerProcess::Fail(const std::string& message) {
  const std::string tail = LogTail();
  error_ = message + (tail.empty() ? "" : "; its log:\n" + tail);
}

std::string ServerProcess::log() const { return ReadFile(log_path_); }

std::string ServerProcess::LogTail(size_t max_bytes) const {
  const std::string text = log();
  if (text.size() <= max_bytes) return text;
  return "..." + text.substr(text.size() - max_bytes);
}

bool ServerProcess::Signal(int signal) {
  if (pid_ <= 0 || reaped_) return false;
  return kill(pid_, signal) == 0;
}

void ServerProcess::Reaped(int wait_status) {
  reaped_ = true;
  exit_.signal = WIFSIGNALED(wait_status) ? WTERMSIG(wait_status) : 0;
  exit_.code =
      WIFEXITED(wait_status) ? WEXITSTATUS(wait_status) : 128 + exit_.signal;
  exit_.how = DescribeWaitStatus(wait_status);
}

int ServerProcess::Wait(std::chrono::milliseconds timeout) {
  if (reaped_) return exit_.code;
  if (pid_ <= 0) return -1;
  const Clock::time_point deadline = Clock::now() + timeout;
  while (true) {
    int status = 0;
    const pid_t done = waitpid(pid_, &status, WNOHANG);
    if (done == pid_) {
      Reaped(status);
      return exit_.code;
    }
    if (done < 0 && errno != EINTR) return -1;
    if (Clock::now() >= deadline) return -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

ProcessExit ServerProcess::Stop(std::chrono::milliseconds timeout) {
  if (pid_ <= 0) {
    ProcessExit never;
    never.how = "never started";
    return never;
  }
  if (reaped_) return exit_;
  kill(pid_, SIGTERM);
  if (Wait(timeout) >= 0) return exit_;
  kill(pid_, SIGKILL);
  int status = 0;
  while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
  Reaped(status);
  exit_.how =
      "did not exit within " + DurationText(timeout) + " of SIGTERM; killed";
  return exit_;
}

}  // namespace testing
}  // namespace tcpcal
