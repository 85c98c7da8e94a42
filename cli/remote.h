// The commands that talk to tcpcal-server: `solve --server`, `tools ...`
// and `models ...`. Only tcpcal-remote links this (and so gRPC).
#ifndef TCPCAL_CLI_REMOTE_H_
#define TCPCAL_CLI_REMOTE_H_

#include <ostream>

#include "cli/commands.h"

namespace tcpcal::cli {

// Runs command_line.command() (CommandLine::remote() is true); the exit
// code.
int RunRemote(const CommandLine& command_line, std::ostream& out,
              std::ostream& err);

}  // namespace tcpcal::cli

#endif  // TCPCAL_CLI_REMOTE_H_
