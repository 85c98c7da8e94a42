// tcpcal-server as a child process, for the tests of the server binary and
// for tcpcal-bench load.
#ifndef TCPCAL_TESTS_SUPPORT_SERVER_PROCESS_H_
#define TCPCAL_TESTS_SUPPORT_SERVER_PROCESS_H_

#include <sys/types.h>

#include <chrono>
#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace tcpcal {
namespace testing {

// "tcpcal-server listening on HOST:PORT" (trailing blanks and line end
// allowed) -> "HOST:PORT"; "" for any other line.
// The line may go on with ", http://HOST:PORT/" (a server with --http).
std::string ParseListeningLine(const std::string& line);

// The listening line's "http://HOST:PORT/" (or https://), "" when it has
// none.
std::string ParseHttpUrl(const std::string& line);

struct ServerProcessOptions {
  // How long the server has to print its listening line.
  std::chrono::milliseconds listen_timeout = std::chrono::seconds(30);
  // When set, asked about every 100 ms while waiting for that line: true
  // gives the wait up (e.g. on the caller's own SIGINT).
  std::function<bool()> cancelled;
};

// How a child ended.
struct ProcessExit {
  // The exit status, or 128 + N when killed by signal N; -1 when it has not
  // exited (or never started).
  int code = -1;
  // N when killed by signal N, else 0.
  int signal = 0;
  // "exit status 0", "killed by signal 9", or from Stop() "did not exit
  // within 30 s of SIGTERM; killed".
  std::string how = "not exited";
};

// A tcpcal-server started (posix_spawn) as
//   BINARY --listen=127.0.0.1:0 --db=DIR/tools.db FLAGS...
// (a flag in FLAGS overrides these, e.g. another --db) with stdin from
// /dev/null, stdout a pipe read for its one line
// "tcpcal-server listening on HOST:PORT" and closed after it (later output
// there is lost), stderr (its log) into DIR/server.log (truncated), SIGINT
// and SIGTERM at their default actions, no signal blocked, and no other
// descriptor of this process (so concurrent starts never hold each other's
// pipe ends). DIR must exist. The constructor returns once that line was
// read or the start failed; the destructor SIGKILLs a child still running
// and reaps it. Not thread-safe.
class ServerProcess {
 public:
  ServerProcess(const std::string& binary, const std::filesystem::path& dir,
                const std::vector<std::string>& flags = {},
                const ServerProcessOptions& options = {});
  ~ServerProcess();
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  // True when the listening line was read. Otherwise error() says why: the
  // binary cannot start, it exited before listening (and how), no line
  // within the timeout, an unexpected first line, or the wait was cancelled;
  // then "; its log:\n" and LogTail() when the log is not empty. A child
  // that has not exited is left running (Signal, Wait, Stop still work).
  bool started() const { return !address_.empty(); }
  const std::string& error() const { return error_; }

  // HOST:PORT from the listening line; empty unless started().
  const std::string& address() const { return address_; }
  // http://HOST:PORT/ from the listening line of a server given --http;
  // empty otherwise.
  const std::string& http_url() const { return http_url_; }
  // The child's pid; -1 when it could not be spawned.
  pid_t pid() const { return pid_; }
  // The command line, its words joined by spaces (for reports, unquoted).
  const std::string& command() const { return command_; }

  // The child's stderr: the path, the whole text (empty when unreadable),
  // and its last max_bytes bytes ("..." in front when cut).
  const std::filesystem::path& log_path() const { return log_path_; }
  std::string log() const;
  std::string LogTail(size_t max_bytes = 2000) const;

  // Sends the signal; false when there is no child to send it to (never
  // spawned, or already reaped).
  bool Signal(int signal);

  // Waits up to timeout for the child to exit, and reaps it: ProcessExit's
  // code (the exit status, 128 + N when killed by signal N), or -1 when it
  // has not exited. Once reaped, the same code at once.
  int Wait(std::chrono::milliseconds timeout);

  // SIGTERM, a Wait of up to timeout, then SIGKILL if still running: how it
  // ended (at once if it already had).
  ProcessExit Stop(
      std::chrono::milliseconds timeout = std::chrono::seconds(30));

 private:
  void Start(const std::string& binary, const std::filesystem::path& dir,
             const std::vector<std::string>& flags,
             const ServerProcessOptions& options);
  void Fail(const std::string& message);
  void Reaped(int wait_status);

  pid_t pid_ = -1;
  bool reaped_ = false;
  ProcessExit exit_;
  std::filesystem::path log_path_;
  std::string command_;
  std::string address_;
  std::string http_url_;
  std::string error_;
};

}  // namespace testing
}  // namespace tcpcal

#endif  // TCPCAL_TESTS_SUPPORT_SERVER_PROCESS_H_
