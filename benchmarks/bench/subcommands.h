// tcpcal-bench's subcommands on the shared flag layer (cli/cli11_flags.h,
// CLI11). Each subcommand's file adds it to the program: its flags, bound
// to options the subcommand owns, with their help, units and defaults (the
// help is generated from them), and what runs once the arguments are
// parsed: validate what a flag alone cannot, measure, report, and return
// the process exit status: 0 when the report was written (what went wrong
// in the data, e.g. a file that failed to parse or an estimator off its
// expected status, is in the report), 2 on bad usage or when the report
// could not be written.
//
// Spelling: kebab-case (--batch-size); the snake_case spellings of earlier
// versions (--batch_size) are hidden aliases, for scripts.
//
// A new subcommand: its X.h with options and the two stages (report.h),
// X_measure.cc and X_report.cc, X.cc with AddX below, one row in
// BenchMain (subcommands.cc), and its files in tcpcal_bench_core's sources
// (benchmarks/CMakeLists.txt).
#ifndef TCPCAL_BENCHMARKS_BENCH_SUBCOMMANDS_H_
#define TCPCAL_BENCHMARKS_BENCH_SUBCOMMANDS_H_

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "cli/cli11_flags.h"

namespace tcpcal::bench {

struct Subcommand {
  CLI::App* app = nullptr;
  std::function<int()> run;  // after the parse: the exit status
};

Subcommand AddAccuracy(CLI::App* program);
Subcommand AddSweep(CLI::App* program);
Subcommand AddGenerate(CLI::App* program);
Subcommand AddSpeed(CLI::App* program);
Subcommand AddLoad(CLI::App* program);

// The whole program on args (without its name): the exit status. Help goes
// to out and the parser's messages to err; the commands' own messages and
// progress to stderr.
int BenchMain(const std::vector<std::string>& args, std::ostream& out,
              std::ostream& err);

// --out DIR, the folder every subcommand writes into, on app.
CLI::Option* AddOutFlag(CLI::App* app, std::string* out);

// An error that is not bad usage ("cannot write ..."): "tcpcal-bench SUB:
// WHAT" on stderr; returns 2.
int Failure(const CLI::App& app, const std::string& what);

// A TCP as --reference-tcp and --published give it: X,Y,Z in mm.
inline const flags::NumberList kXyz = {flags::Range(), 3, 3, "X,Y,Z"};

}  // namespace tcpcal::bench

#endif  // TCPCAL_BENCHMARKS_BENCH_SUBCOMMANDS_H_
