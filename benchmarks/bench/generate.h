// tcpcal-bench generate: seeded synthetic approach logs written as the
// datasets' CSV with their .truth.json (datasets/FORMAT.md), so users can
// make their own stored datasets and feed them to `accuracy`.
//
// Two stages: Generate draws the problems and writes the log and its truth
// file (generate_measure.cc), GenerateReport writes generate.json and
// generate.md about what was drawn (generate_report.cc); RunGenerate
// (generate.cc) parses the flags.
#ifndef TCPCAL_BENCHMARKS_BENCH_GENERATE_H_
#define TCPCAL_BENCHMARKS_BENCH_GENERATE_H_

#include <string>
#include <vector>

#include "benchmarks/bench/report.h"
#include "tests/support/synthetic.h"

namespace tcpcal::bench {

struct GenerateOptions {
  std::string out = "bench-out";   // folder of the log and its truth
  std::string name = "generated";  // file stem, no '/'
  int problems = 1;
  // The problems' spec; its geometry's name for the report.
  testing::SyntheticSpec spec;
  std::string geometry = "tilted";
  int seed = 1;

  GenerateOptions() {
    spec.poses_per_group = 8;
    spec.sigma_mm = 0.1;
  }
};

// "tilted", "spin_only", "two_approaches", "identical" -> the geometry;
// false for any other name.
bool ParseGeometry(const std::string& name, testing::Geometry* geometry);

struct GenerateRun {
  std::string csv_path, truth_path;
  std::vector<std::string> robots;  // gen000, gen001, ...
  std::vector<testing::SyntheticProblem> drawn;
};

// Draws the problems and writes NAME.csv and NAME.truth.json into
// options.out. False with *error when a file cannot be written.
bool Generate(const GenerateOptions& options, GenerateRun* run,
              std::string* error);

Report GenerateReport(const GenerateOptions& options, const GenerateRun& run);

}  // namespace tcpcal::bench

#endif  // TCPCAL_BENCHMARKS_BENCH_GENERATE_H_
