#include "benchmarks/bench/load_server.h"

#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <iostream>

#include "absl/status/status.h"
#include "benchmarks/bench/load.h"

namespace tcpcal::bench {
namespace {

std::atomic<int> interrupt_signal{0};
static_assert(std::atomic<int>::is_always_lock_free,
              "the handler's store must be async-signal-safe");

void NoteInterrupt(int signal) {
  interrupt_signal.store(signal, std::memory_order_relaxed);
}

}  // namespace

InterruptHandlers::InterruptHandlers() {
  interrupt_signal.store(0);
  struct sigaction action = {};
  action.sa_handler = NoteInterrupt;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART | SA_RESETHAND;
  sigaction(SIGINT, &action, &old_int_);
  sigaction(SIGTERM, &action, &old_term_);
}

InterruptHandlers::~InterruptHandlers() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
}

bool Interrupted() {
  return interrupt_signal.load(std::memory_order_relaxed) != 0;
}

int InterruptSignal() { return interrupt_signal.load(); }

absl::StatusOr<std::string> DefaultServerBinary() {
  std::error_code ec;
  const std::filesystem::path self =
      std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) {
    return absl::FailedPreconditionError("cannot find this binary's directory");
  }
  return (self.parent_path() / ".." / "server" / "tcpcal-server").string();
}

absl::StatusOr<std::unique_ptr<LoadServer>> LoadServer::Start(
    const std::string& binary, const std::vector<std::string>& flags) {
  struct stat st;
  if (stat(binary.c_str(), &st) != 0 || !S_ISREG(st.st_mode) ||
      access(binary.c_str(), X_OK) != 0) {
    return absl::NotFoundError(
        "no tcpcal-server at " + binary +
        " (build it: cmake --build build --target tcpcal_server; or give "
        "--server-binary PATH, or --server HOST:PORT)");
  }
  std::unique_ptr<LoadServer> server(new LoadServer());
  server->dir_ = std::make_unique<testing::ScopedTempDir>("tcpcal-bench-load");
  if (!server->dir_->ok()) {
    return absl::InternalError(server->dir_->error());
  }
  testing::ServerProcessOptions options;
  options.cancelled = Interrupted;
  // Echo is off unless asked for; the comparisons need it (a flag in
  // --server-flags still overrides it).
  std::vector<std::string> with_echo = {"--echo"};
  with_echo.insert(with_echo.end(), flags.begin(), flags.end());
  server->process_ = std::make_unique<testing::ServerProcess>(
      binary, server->dir_->path(), with_echo, options);
  testing::ServerProcess& process = *server->process_;
  if (!process.started()) {
    process.Stop();
    if (Interrupted()) return absl::CancelledError("interrupted");
    return absl::UnavailableError(process.error());
  }
  server->address_ = process.address();
  server->pid_ = process.pid();
  server->command_ = process.command();
  std::cerr << "tcpcal-bench load: started " << server->command_ << " (pid "
            << server->pid_ << ") on " << server->address_ << "\n";
  return server;
}

std::unique_ptr<LoadServer> LoadServer::Attach(const std::string& address,
                                               int pid) {
  std::unique_ptr<LoadServer> server(new LoadServer());
  server->address_ = address;
  server->pid_ = pid;
  return server;
}

std::optional<int64_t> LoadServer::MemoryKb(const std::string& field) const {
  if (pid_ <= 0) return std::nullopt;
  return ProcStatusKb(pid_, field);
}

std::optional<testing::ProcessExit> LoadServer::Stop(bool show_log) {
  if (!process_) return std::nullopt;
  const testing::ProcessExit exit = process_->Stop();
  if (show_log && (exit.signal != 0 || exit.code != 0)) {
    const std::string tail = process_->LogTail();
    std::cerr << "tcpcal-bench load: the server did not exit cleanly ("
              << exit.how << ")" << (tail.empty() ? "" : "; its log:\n") << tail
              << "\n";
  }
  return exit;
}

}  // namespace tcpcal::bench
