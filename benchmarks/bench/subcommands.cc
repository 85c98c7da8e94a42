#include "benchmarks/bench/subcommands.h"

#include <iostream>

namespace tcpcal::bench {

std::optional<int> ParseSubcommandFlags(const char* name, FlagSet& flags,
                                        const std::vector<std::string>& args,
                                        std::vector<std::string>* positional) {
  std::vector<std::string> rest;
  std::string error;
  if (!flags.Parse(args, &rest, &error)) {
    std::cerr << "tcpcal-bench " << name << ": " << error << "\n";
    return 2;
  }
  if (flags.help_requested()) {
    std::cout << flags.Help();
    return 0;
  }
  if (positional == nullptr && !rest.empty()) {
    std::cerr << "tcpcal-bench " << name << ": unexpected argument '" << rest[0]
              << "'\n";
    return 2;
  }
  if (positional != nullptr) *positional = std::move(rest);
  return std::nullopt;
}

}  // namespace tcpcal::bench
