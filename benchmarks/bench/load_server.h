// The server of a `tcpcal-bench load` run (load.h): one the bench starts
// and stops, or one already running; and SIGINT / SIGTERM during a run.
#ifndef TCPCAL_BENCHMARKS_BENCH_LOAD_SERVER_H_
#define TCPCAL_BENCHMARKS_BENCH_LOAD_SERVER_H_

#include <signal.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "tests/support/server_process.h"
#include "tests/support/temp_dir.h"

namespace tcpcal::bench {

// SIGINT and SIGTERM during a run: the handler only notes the signal; the
// measurements' loops, the streams' generators and the wait for a started
// server look at Interrupted(), and the run then stops the server, removes
// its folder and exits 128 + the signal's number. SA_RESETHAND: a second
// signal takes its default action at once. Installed while an object
// lives; one at a time.
class InterruptHandlers {
 public:
  InterruptHandlers();
  ~InterruptHandlers();
  InterruptHandlers(const InterruptHandlers&) = delete;
  InterruptHandlers& operator=(const InterruptHandlers&) = delete;

 private:
  struct sigaction old_int_ = {};
  struct sigaction old_term_ = {};
};

// True once SIGINT or SIGTERM came while InterruptHandlers lived.
bool Interrupted();
// The signal's number; 0 when none came.
int InterruptSignal();

// ../server/tcpcal-server beside this binary, when it is an executable
// file; otherwise an error that says how to build it or what to give.
absl::StatusOr<std::string> DefaultServerBinary();

class LoadServer {
 public:
  // Starts binary --listen=127.0.0.1:0 with a database and its log in a
  // fresh temporary folder (removed when this goes), and flags; returns
  // once it listens. CANCELLED when interrupted while waiting; otherwise a
  // status naming what went wrong (no such binary, it exited, its log).
  static absl::StatusOr<std::unique_ptr<LoadServer>> Start(
      const std::string& binary, const std::vector<std::string>& flags);
  // A server already running at address; pid 0 when unknown.
  static std::unique_ptr<LoadServer> Attach(const std::string& address,
                                            int pid);

  const std::string& address() const { return address_; }
  bool spawned() const { return process_ != nullptr; }
  int pid() const { return pid_; }                         // 0: unknown
  const std::string& command() const { return command_; }  // spawned only

  // A /proc/PID/status field of the server in kB (VmHWM, VmRSS); nullopt
  // when its pid is unknown or the file unreadable.
  std::optional<int64_t> MemoryKb(const std::string& field) const;

  // A started server: SIGTERM, and how it ended (with show_log, its log on
  // stderr when it did not exit with status 0). Nothing for one already
  // running.
  std::optional<testing::ProcessExit> Stop(bool show_log = true);

 private:
  LoadServer() = default;

  std::string address_;
  int pid_ = 0;
  std::string command_;
  // The folder outlives the process (members go in reverse order).
  std::unique_ptr<testing::ScopedTempDir> dir_;
  std::unique_ptr<testing::ServerProcess> process_;
};

}  // namespace tcpcal::bench

#endif  // TCPCAL_BENCHMARKS_BENCH_LOAD_SERVER_H_
