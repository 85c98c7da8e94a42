// The tcpcal command line in process: `tcpcal solve FILE...` and friends.
// The `tcpcal` program itself is three binaries (helpers.h); RunCli is what
// each runs after its command line is parsed, and what benchmarks and tests
// call to run the CLI without a process.
#ifndef TCPCAL_CLI_CLI_H_
#define TCPCAL_CLI_CLI_H_

#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/solve.h"

namespace tcpcal {

// Exit codes of every command (commands.h).
inline constexpr int kExitOk = cli::kExitOk;
inline constexpr int kExitNotOk = cli::kExitNotOk;
inline constexpr int kExitRefused = cli::kExitRefused;
inline constexpr int kExitUnavailable = cli::kExitUnavailable;

// Runs the commands that talk to tcpcal-server (CommandLine::remote()).
// Returns the exit code.
using RemoteRunner = std::function<int(const cli::CommandLine& command_line,
                                       std::ostream& out, std::ostream& err)>;

// Runs the CLI on args (without the program name). Results go to out,
// diagnostics and progress to err. Returns the exit code. Remote commands
// go to remote; without one they are refused (exit 3). A binary that exits
// right after passes Cleanup::kLeaveToExit (solve.h).
int RunCli(const std::vector<std::string>& args, std::ostream& out,
           std::ostream& err, const RemoteRunner& remote = nullptr,
           cli::Cleanup cleanup = cli::Cleanup::kFree);

}  // namespace tcpcal

#endif  // TCPCAL_CLI_CLI_H_
