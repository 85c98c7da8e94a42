// The drawing stage of `tcpcal-bench generate` (generate.h).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>

#include "benchmarks/bench/generate.h"
#include "benchmarks/bench/report.h"
#include "tests/support/synthetic.h"

namespace tcpcal::bench {

bool ParseGeometry(const std::string& name, testing::Geometry* geometry) {
  if (name == "tilted") {
    *geometry = testing::Geometry::kTilted;
  } else if (name == "spin_only") {
    *geometry = testing::Geometry::kSpinOnly;
  } else if (name == "two_approaches") {
    *geometry = testing::Geometry::kTwoApproaches;
  } else if (name == "identical") {
    *geometry = testing::Geometry::kIdentical;
  } else {
    return false;
  }
  return true;
}

bool Generate(const GenerateOptions& options, GenerateRun* run,
              std::string* error) {
  std::mt19937_64 rng(static_cast<uint64_t>(options.seed));
  run->drawn.clear();
  run->drawn.reserve(options.problems);
  Progress progress("generate", options.problems);
  for (int i = 0; i < options.problems; ++i) {
    run->drawn.push_back(testing::MakeSynthetic(options.spec, rng));
    progress.Update(i + 1);
  }
  progress.Finish();
  run->robots.assign(options.problems, "");
  std::vector<testing::LabeledSynthetic> labeled;
  for (int i = 0; i < options.problems; ++i) {
    char label[32];
    std::snprintf(label, sizeof(label), "gen%03d", i);
    run->robots[i] = label;
    labeled.push_back({run->robots[i], "tool", &run->drawn[i]});
  }
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(options.out, ec);
  const fs::path csv = fs::path(options.out) / (options.name + ".csv");
  const fs::path truth = fs::path(options.out) / (options.name + ".truth.json");
  run->csv_path = csv.string();
  run->truth_path = truth.string();
  {
    std::ofstream f(csv);
    testing::WriteApproachLogCsv(labeled, f);
    f.close();
    if (!f) {
      *error = "cannot write " + csv.string();
      return false;
    }
  }
  {
    std::ofstream f(truth);
    testing::WriteTruthJson(labeled, f);
    f.close();
    if (!f) {
      *error = "cannot write " + truth.string();
      return false;
    }
  }
  std::cerr << "wrote " << run->csv_path << "\nwrote " << run->truth_path
            << "\n";
  return true;
}

}  // namespace tcpcal::bench
