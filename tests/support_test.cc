// The test support library's process and folder helpers (tcpcal::testing),
// with small shell scripts standing in for tcpcal-server, so that every way
// a start can fail is seen quickly.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <thread>

#include "tests/support/command.h"
#include "tests/support/server_process.h"
#include "tests/support/temp_dir.h"

namespace tcpcal {
namespace {

namespace fs = std::filesystem;
using std::chrono::milliseconds;
using testing::ParseHttpUrl;
using testing::ParseListeningLine;
using testing::ProcessExit;
using testing::ScopedTempDir;
using testing::ServerProcess;
using testing::ServerProcessOptions;

bool StartsWith(const std::string& s, const std::string& prefix) {
  return s.compare(0, prefix.size(), prefix) == 0;
}

// An executable /bin/sh script DIR/NAME with the given body.
std::string Script(const fs::path& dir, const std::string& name,
                   const std::string& body) {
  const fs::path path = dir / name;
  std::ofstream(path) << "#!/bin/sh\n" << body << "\n";
  fs::permissions(path, fs::perms::owner_all);
  return path.string();
}

constexpr char kListening[] = "echo 'tcpcal-server listening on 127.0.0.1:1'";

TEST(ParseListeningLine, TakesTheAddressOfTheServersLineOnly) {
  EXPECT_EQ(ParseListeningLine("tcpcal-server listening on 127.0.0.1:4567\n"),
            "127.0.0.1:4567");
  EXPECT_EQ(ParseListeningLine("tcpcal-server listening on [::1]:80 \r\n"),
            "[::1]:80");
  EXPECT_EQ(ParseListeningLine("tcpcal-server listening on \n"), "");
  EXPECT_EQ(ParseListeningLine("E1213 something else"), "");
  EXPECT_EQ(ParseListeningLine("x tcpcal-server listening on 127.0.0.1:1"), "");
}

TEST(ParseListeningLine, TakesTheHttpUrlAfterTheAddress) {
  const std::string line =
      "tcpcal-server listening on 127.0.0.1:4567, http://127.0.0.1:8080/\n";
  EXPECT_EQ(ParseListeningLine(line), "127.0.0.1:4567");
  EXPECT_EQ(ParseHttpUrl(line), "http://127.0.0.1:8080/");
  EXPECT_EQ(ParseHttpUrl("tcpcal-server listening on 127.0.0.1:1, "
                         "https://[::1]:443/"),
            "https://[::1]:443/");
  EXPECT_EQ(ParseHttpUrl("tcpcal-server listening on 127.0.0.1:4567\n"), "");
  EXPECT_EQ(ParseHttpUrl("tcpcal-server listening on 127.0.0.1:1, ftp://x/"),
            "");
  EXPECT_EQ(ParseHttpUrl("E1213 something, http://x/"), "");
}

TEST(ScopedTempDir, IsFreshUniqueAndRemovedWithItsContents) {
  fs::path first, second;
  {
    ScopedTempDir a("tcpcal-support-test");
    ScopedTempDir b("tcpcal-support-test");
    ASSERT_TRUE(a.ok()) << a.error();
    ASSERT_TRUE(b.ok()) << b.error();
    first = a.path();
    second = b.path();
    EXPECT_NE(first, second);
    EXPECT_TRUE(first.is_absolute());
    EXPECT_EQ(first.parent_path(), fs::temp_directory_path());
    EXPECT_TRUE(StartsWith(first.filename().string(), "tcpcal-support-test-"))
        << first;
    EXPECT_TRUE(fs::is_directory(first));
    EXPECT_TRUE(fs::is_empty(first));
    fs::create_directories(first / "sub" / "deeper");
    std::ofstream(first / "sub" / "deeper" / "file") << "x";
  }
  EXPECT_FALSE(fs::exists(first));
  EXPECT_FALSE(fs::exists(second));
}

TEST(ScopedTempDir, KeepLeavesTheFolderAndOddPrefixesAreTamed) {
  fs::path kept;
  {
    ScopedTempDir dir("odd name/with:marks");
    ASSERT_TRUE(dir.ok()) << dir.error();
    kept = dir.path();
    EXPECT_TRUE(StartsWith(kept.filename().string(), "odd_name_with_marks-"))
        << kept;
    dir.Keep();
  }
  EXPECT_TRUE(fs::is_directory(kept));
  fs::remove_all(kept);
}

TEST(ServerProcess, ABinaryThatCannotStartIsAClearError) {
  ScopedTempDir dir("tcpcal-support-test");
  ASSERT_TRUE(dir.ok()) << dir.error();
  ServerProcess server("/nonexistent/tcpcal-server", dir.path());
  EXPECT_FALSE(server.started());
  EXPECT_EQ(server.error(),
            "cannot start /nonexistent/tcpcal-server: No such file or "
            "directory");
  EXPECT_EQ(server.pid(), -1);
  EXPECT_FALSE(server.Signal(SIGTERM));
  EXPECT_EQ(server.Wait(milliseconds(0)), -1);
  EXPECT_EQ(server.Stop().code, -1);
}

TEST(ServerProcess, StartsWithItsFlagsAndStopsOnSigterm) {
  ScopedTempDir dir("tcpcal-support-test");
  ASSERT_TRUE(dir.ok()) << dir.error();
  const std::string binary =
      Script(dir.path(), "server",
             "echo \"$@\" >&2\n" + std::string(kListening) + "\nexec sleep 30");
  ServerProcess server(binary, dir.path(), {"--threads=2"});
  ASSERT_TRUE(server.started()) << server.error();
  EXPECT_EQ(server.address(), "127.0.0.1:1");
  EXPECT_GT(server.pid(), 0);
  const std::string flags =
      "--listen=127.0.0.1:0 --db=" + (dir.path() / "tools.db").string() +
      " --threads=2";
  EXPECT_EQ(server.command(), binary + " " + flags);
  EXPECT_EQ(server.log_path(), dir.path() / "server.log");
  EXPECT_EQ(server.log(), flags + "\n");
  EXPECT_EQ(server.LogTail(5), "...ds=2\n");
  EXPECT_EQ(server.Wait(milliseconds(0)), -1);  // running
  const ProcessExit exit = server.Stop();
  EXPECT_EQ(exit.code, 128 + SIGTERM);
  EXPECT_EQ(exit.signal, SIGTERM);
  EXPECT_EQ(exit.how, "killed by signal 15");
  EXPECT_EQ(server.Wait(milliseconds(0)), 128 + SIGTERM);
  EXPECT_FALSE(server.Signal(SIGTERM));  // reaped
}

TEST(ServerProcess, StopKillsAServerThatIgnoresSigterm) {
  ScopedTempDir dir("tcpcal-support-test");
  ASSERT_TRUE(dir.ok()) << dir.error();
  ServerProcess server(
      Script(dir.path(), "server",
             "trap '' TERM\n" + std::string(kListening) + "\nexec sleep 30"),
      dir.path());
  ASSERT_TRUE(server.started()) << server.error();
  const ProcessExit exit = server.Stop(milliseconds(200));
  EXPECT_EQ(exit.code, 128 + SIGKILL);
  EXPECT_EQ(exit.signal, SIGKILL);
  EXPECT_EQ(exit.how, "did not exit within 0.2 s of SIGTERM; killed");
  EXPECT_EQ(server.Stop().how, exit.how);  // at once, the same
}

TEST(ServerProcess, ExitCodesAndSignalsAsWaitTellsThem) {
  ScopedTempDir dir("tcpcal-support-test");
  ASSERT_TRUE(dir.ok()) << dir.error();
  ServerProcess server(Script(dir.path(), "server",
                              std::string(kListening) + "\nread line\nexit 7"),
                       dir.path());
  ASSERT_TRUE(server.started()) << server.error();
  // stdin is /dev/null: `read` ends at once, exit 7.
  EXPECT_EQ(server.Wait(std::chrono::seconds(30)), 7);
  EXPECT_EQ(server.Stop().how, "exit status 7");
}

TEST(ServerProcess, EveryFailureToListenIsNamedWithTheLogTail) {
  ScopedTempDir dir("tcpcal-support-test");
  ASSERT_TRUE(dir.ok()) << dir.error();
  {
    ServerProcess server(
        Script(dir.path(), "exits", "echo 'bad flag' >&2\nexit 2"), dir.path());
    EXPECT_FALSE(server.started());
    EXPECT_EQ(server.error(),
              "tcpcal-server exited before listening (exit status 2); its "
              "log:\nbad flag\n");
    EXPECT_EQ(server.Wait(milliseconds(0)), 2);
  }
  {
    // The log is written before the line, so the error has it.
    ServerProcess server(Script(dir.path(), "chatty",
                                "echo 'an error' >&2\necho hello\n"
                                "exec sleep 30"),
                         dir.path());
    EXPECT_FALSE(server.started());
    EXPECT_EQ(server.error(),
              "unexpected first line from tcpcal-server: 'hello'; its log:\n"
              "an error\n");
    EXPECT_GT(server.pid(), 0);
    EXPECT_EQ(server.Wait(milliseconds(0)), -1);  // left running
  }
  {
    ServerProcessOptions options;
    options.listen_timeout = milliseconds(300);
    ServerProcess server(Script(dir.path(), "silent", "exec sleep 30"),
                         dir.path(), {}, options);
    EXPECT_FALSE(server.started());
    EXPECT_EQ(server.error(),
              "tcpcal-server printed no listening line within 0.3 s");
  }
  {
    ServerProcessOptions options;
    std::atomic<int> asked{0};
    options.cancelled = [&asked] { return asked.fetch_add(1) >= 2; };
    const auto start = std::chrono::steady_clock::now();
    ServerProcess server(Script(dir.path(), "silent", "exec sleep 30"),
                         dir.path(), {}, options);
    EXPECT_FALSE(server.started());
    EXPECT_EQ(server.error(),
              "interrupted while waiting for tcpcal-server to listen");
    EXPECT_LT(std::chrono::steady_clock::now() - start,
              std::chrono::seconds(10));
  }
}

// The child gets stdin (/dev/null), stdout (its pipe) and stderr (the log)
// only: no other descriptor of this process, not even a pipe's end without
// close-on-exec.
TEST(ServerProcess, TheChildInheritsNoOtherDescriptor) {
  ScopedTempDir dir("tcpcal-support-test");
  ASSERT_TRUE(dir.ok()) << dir.error();
  int leaky[2];
  ASSERT_EQ(pipe(leaky), 0);
  std::error_code ec;
  const std::string leaky_link =
      fs::read_symlink("/proc/self/fd/" + std::to_string(leaky[0]), ec);
  ServerProcess server(
      Script(dir.path(), "server", std::string(kListening) + "\nexec sleep 30"),
      dir.path());
  close(leaky[0]);
  close(leaky[1]);
  ASSERT_TRUE(server.started()) << server.error();
  // The script's own descriptors go with its exec of sleep.
  const fs::path proc = "/proc/" + std::to_string(server.pid());
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (fs::read_symlink(proc / "exe", ec).filename() != "sleep" &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(milliseconds(5));
  }
  ASSERT_EQ(fs::read_symlink(proc / "exe", ec).filename(), "sleep");
  std::map<std::string, std::string> fds;
  for (const auto& entry : fs::directory_iterator(proc / "fd")) {
    fds[entry.path().filename().string()] =
        fs::read_symlink(entry.path(), ec).string();
  }
  // (sleep itself may have a library or locale file open for a moment.)
  EXPECT_EQ(fds["0"], "/dev/null");
  EXPECT_TRUE(StartsWith(fds["1"], "pipe:")) << fds["1"];
  EXPECT_NE(fds["1"], leaky_link);
  EXPECT_EQ(fds["2"], (dir.path() / "server.log").string());
  for (const auto& [fd, link] : fds) {
    if (fd == "0" || fd == "1" || fd == "2") continue;
    EXPECT_FALSE(StartsWith(link, "pipe:") || StartsWith(link, "socket:"))
        << fd << " -> " << link;
  }
}

// SIGTERM ignored here (as under some launchers) is at its default in the
// child, so Stop() works.
TEST(ServerProcess, SignalsIgnoredHereAreDefaultInTheChild) {
  ScopedTempDir dir("tcpcal-support-test");
  ASSERT_TRUE(dir.ok()) << dir.error();
  struct sigaction ignore = {}, old = {};
  ignore.sa_handler = SIG_IGN;
  sigaction(SIGTERM, &ignore, &old);
  ServerProcess server(
      Script(dir.path(), "server", std::string(kListening) + "\nexec sleep 30"),
      dir.path());
  sigaction(SIGTERM, &old, nullptr);
  ASSERT_TRUE(server.started()) << server.error();
  EXPECT_EQ(server.Stop(std::chrono::seconds(10)).how, "killed by signal 15");
}

}  // namespace
}  // namespace tcpcal
