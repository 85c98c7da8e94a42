// tcpcal-remote: tcpcal's commands that talk to tcpcal-server (cli/helpers.h),
// and local solves too, so that it can stand in for tcpcal on its own.
#include <glog/logging.h>

#include <iostream>
#include <string>
#include <vector>

#include "cli/cli.h"
#include "cli/remote.h"

int main(int argc, char** argv) {
  google::InitGoogleLogging(argv[0]);
  // Diagnostics of the libraries (Ceres, gRPC) only when they matter.
  FLAGS_minloglevel = google::GLOG_ERROR;
  FLAGS_logtostderr = true;
  std::ios::sync_with_stdio(false);
  const std::vector<std::string> args(argv + 1, argv + argc);
  const int code =
      tcpcal::RunCli(args, std::cout, std::cerr, tcpcal::cli::RunRemote);
  std::cout.flush();
  return code;
}
