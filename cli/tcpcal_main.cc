// tcpcal: the command line. Answers help, --version and bad usage itself,
// and hands every command to the helper that runs it (cli/helpers.h).
#include <iostream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/helpers.h"

int main(int argc, char** argv) {
  std::ios::sync_with_stdio(false);
  tcpcal::cli::CommandLine command_line;
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (std::optional<int> done =
          command_line.Parse(args, std::cout, std::cerr)) {
    std::cout.flush();
    return *done;
  }
  return tcpcal::cli::ExecHelper(command_line.remote()
                                     ? tcpcal::cli::kRemoteHelper
                                     : tcpcal::cli::kSolveHelper,
                                 argv, std::cerr);
}
