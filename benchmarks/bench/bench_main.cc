// tcpcal-bench: accuracy and speed benchmarks of the TCP calibration engine
// on stored approach logs and on seeded synthetic ones, and load on
// tcpcal-server. See --help, and the
// "Benchmarks" section of README.md.
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

#include "benchmarks/bench/subcommands.h"

namespace {

using tcpcal::bench::Subcommand;

// One row per subcommand (see subcommands.h).
const Subcommand kSubcommands[] = {
    {"accuracy",
     "solve stored approach logs by every estimator, judge against truth",
     tcpcal::bench::RunAccuracy},
    {"sweep", "Monte Carlo sweeps of noise, poses, tilt, outliers, repetitions",
     tcpcal::bench::RunSweep},
    {"generate", "write seeded synthetic approach logs with truth files",
     tcpcal::bench::RunGenerate},
    {"speed", "solve time against pose count, closed form vs robust",
     tcpcal::bench::RunSpeed},
    {"load", "gRPC load on tcpcal-server beside Echo: unary, streams, fleet",
     tcpcal::bench::RunLoad},
};

void Usage(std::ostream& out) {
  out << "usage: tcpcal-bench SUBCOMMAND [flags] [args]\n\n"
         "Benchmarks of the tcpcal engine and server. Every subcommand writes\n"
         "SUBCOMMAND.json (every figure), SUBCOMMAND.md (summary tables) and\n"
         "SVG plots into --out DIR (default bench-out), with progress on\n"
         "stderr for long runs.\n\nsubcommands:\n";
  for (const Subcommand& s : kSubcommands) {
    out << "  " << s.name << std::string(10 - std::strlen(s.name), ' ')
        << s.summary << "\n";
  }
  out << "\n'tcpcal-bench SUBCOMMAND --help' lists its flags.\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    Usage(std::cerr);
    return 2;
  }
  const std::string name = argv[1];
  if (name == "--help" || name == "-h" || name == "help") {
    Usage(std::cout);
    return 0;
  }
  const std::vector<std::string> args(argv + 2, argv + argc);
  for (const Subcommand& s : kSubcommands) {
    if (name == s.name) return s.run(args);
  }
  std::cerr << "tcpcal-bench: unknown subcommand '" << name << "'\n\n";
  Usage(std::cerr);
  return 2;
}
