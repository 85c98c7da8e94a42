#include "cli/cli.h"

#include "cli/controller_io.h"
#include "cli/solve.h"

namespace tcpcal {

int RunCli(const std::vector<std::string>& args, std::ostream& out,
           std::ostream& err, const RemoteRunner& remote,
           cli::Cleanup cleanup) {
  cli::CommandLine command_line;
  if (std::optional<int> done = command_line.Parse(args, out, err)) {
    return *done;
  }
  if (command_line.remote()) {
    if (remote) return remote(command_line, out, err);
    err << command_line.command_path()
        << ": this program does not talk to tcpcal-server; run tcpcal\n";
    return kExitUnavailable;
  }
  if (command_line.command() == cli::Command::kExport) {
    return cli::RunLocalExport(command_line.solve(), command_line.controller(),
                               out, err);
  }
  return cli::RunLocalSolve(command_line.solve(), out, err, cleanup);
}

}  // namespace tcpcal
