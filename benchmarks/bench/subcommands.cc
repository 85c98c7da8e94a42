#include "benchmarks/bench/subcommands.h"

#include <iostream>
#include <memory>
#include <optional>

namespace tcpcal::bench {

CLI::Option* AddOutFlag(CLI::App* app, std::string* out) {
  return flags::AddText(app, "--out", out,
                        "folder of the report (created if missing)")
      ->type_name("DIR")
      ->group("output");
}

int BenchMain(const std::vector<std::string>& args, std::ostream& out,
              std::ostream& err) {
  std::unique_ptr<CLI::App> program = flags::NewApp(
      "tcpcal-bench",
      "Benchmarks of the tcpcal engine and server. Every command writes "
      "COMMAND.json (every figure), COMMAND.md (summary tables) and SVG plots "
      "into --out DIR (default bench-out), with progress on stderr for runs "
      "longer than two seconds.");
  // The program's commands, in the order of its help.
  const Subcommand subcommands[] = {
      AddAccuracy(program.get()), AddSweep(program.get()),
      AddGenerate(program.get()), AddSpeed(program.get()),
      AddLoad(program.get()),
  };
  // After the commands, which would inherit it.
  program->footer("'tcpcal-bench COMMAND --help' lists its flags.");
  if (std::optional<int> done = flags::Parse(*program, args, out, err)) {
    return *done;
  }
  for (const Subcommand& s : subcommands) {
    if (s.app->parsed()) return s.run();
  }
  err << flags::Help(*program);  // Parse has refused a missing command
  return flags::kExitUsage;
}

int Failure(const CLI::App& app, const std::string& what) {
  std::cerr << flags::CommandPath(app) << ": " << what << "\n";
  return flags::kExitUsage;
}

}  // namespace tcpcal::bench
