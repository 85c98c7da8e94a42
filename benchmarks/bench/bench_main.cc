// tcpcal-bench: accuracy and speed benchmarks of the TCP calibration engine
// on stored approach logs and on seeded synthetic ones, and load on
// tcpcal-server. See --help, and the "Benchmarks" section of README.md.
#include <iostream>
#include <string>
#include <vector>

#include "benchmarks/bench/subcommands.h"

int main(int argc, char** argv) {
  return tcpcal::bench::BenchMain(
      std::vector<std::string>(argv + 1, argv + argc), std::cout, std::cerr);
}
