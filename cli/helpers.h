// The binaries behind the one `tcpcal` command, so that each run loads only
// what it needs:
//   tcpcal         the command line: help, --version and bad usage are
//                  answered here (no protobuf, Ceres or gRPC is loaded);
//                  everything else is handed, with the same arguments, to
//   tcpcal-solve   local solves (`solve` without --server): the readers,
//                  the engine and Ceres, no gRPC;
//   tcpcal-remote  the commands that talk to tcpcal-server (solve --server,
//                  tools, models), with the client library and gRPC.
// Each one parses the same command line (commands.h), and each can be run
// on its own. The helpers live beside tcpcal (the build tree) or in
// ../libexec/tcpcal/ relative to it (an installed tree), found from the
// running binary's own path, so that a copy or a symbolic link of the tree
// works wherever it is.
#ifndef TCPCAL_CLI_HELPERS_H_
#define TCPCAL_CLI_HELPERS_H_

#include <ostream>
#include <string>
#include <vector>

namespace tcpcal::cli {

inline constexpr char kSolveHelper[] = "tcpcal-solve";
inline constexpr char kRemoteHelper[] = "tcpcal-remote";

// The exit status when a helper cannot be run (as a shell's "command not
// found").
inline constexpr int kExitNoHelper = 127;

// Where the helper `name` may be, in the order tried.
std::vector<std::string> HelperPaths(const std::string& name);

// The GLIBC_TUNABLES a helper runs with: inherited (the caller's value,
// nullptr when unset) plus malloc settings for a short batch process (see
// helpers.cc), each unless inherited sets it already.
std::string HelperTunables(const char* inherited);

// Replaces this process with the helper `name`, given argv (argv[0] is
// replaced by the helper's path) and this environment with
// GLIBC_TUNABLES=HelperTunables(...). Returns only when no helper could be
// run, after saying so on err: kExitNoHelper.
int ExecHelper(const std::string& name, char** argv, std::ostream& err);

}  // namespace tcpcal::cli

#endif  // TCPCAL_CLI_HELPERS_H_
