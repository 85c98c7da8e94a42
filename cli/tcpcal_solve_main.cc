// tcpcal-solve: tcpcal's local solves (cli/helpers.h); the commands that
// talk to tcpcal-server go on to tcpcal-remote.
#include <glog/logging.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "cli/cli.h"
#include "cli/helpers.h"

int main(int argc, char** argv) {
  google::InitGoogleLogging(argv[0]);
  // Diagnostics of the libraries (Ceres) only when they matter.
  FLAGS_minloglevel = google::GLOG_ERROR;
  FLAGS_logtostderr = true;
  std::ios::sync_with_stdio(false);
  const std::vector<std::string> args(argv + 1, argv + argc);
  const int code = tcpcal::RunCli(
      args, std::cout, std::cerr,
      [argv](const tcpcal::cli::CommandLine&, std::ostream&,
             std::ostream& err) {
        return tcpcal::cli::ExecHelper(tcpcal::cli::kRemoteHelper, argv, err);
      },
      tcpcal::cli::Cleanup::kLeaveToExit);
  // The output flushed, the process ends without its exit handlers and
  // destructors (the libraries' registries): nothing of theirs is left to
  // write.
  std::cout.flush();
  std::fflush(nullptr);
  std::_Exit(code);
}
