// Per-subcommand command-line flags for tcpcal-bench: --name=value or
// --name value, booleans as --name / --noname / --name=true|false, "--" ends
// the flags; everything else is positional. Each subcommand declares its own
// flags, so its --help lists exactly what it accepts, with the defaults.
#ifndef TCPCAL_BENCHMARKS_BENCH_FLAGS_H_
#define TCPCAL_BENCHMARKS_BENCH_FLAGS_H_

#include <functional>
#include <string>
#include <vector>

namespace tcpcal::bench {

class FlagSet {
 public:
  // usage: e.g. "tcpcal-bench accuracy [flags] DIR_OR_CSV..."; description:
  // a paragraph printed under it.
  FlagSet(std::string usage, std::string description);

  void AddString(const std::string& name, std::string* value,
                 const std::string& help);
  void AddBool(const std::string& name, bool* value, const std::string& help);
  // Integers and doubles are range-checked (inclusive).
  void AddInt(const std::string& name, int* value, int min, int max,
              const std::string& help);
  void AddDouble(const std::string& name, double* value, double min, double max,
                 const std::string& help);
  // Comma-separated doubles, each in [min, max], at least one.
  void AddDoubleList(const std::string& name, std::vector<double>* value,
                     double min, double max, const std::string& help);

  // Parses args (without the program and subcommand names). Returns false
  // with *error on an unknown flag, a missing or malformed value. --help
  // sets help_requested() and stops parsing.
  bool Parse(const std::vector<std::string>& args,
             std::vector<std::string>* positional, std::string* error);
  bool help_requested() const { return help_requested_; }
  std::string Help() const;

 private:
  struct Flag {
    std::string name;
    std::string help;
    std::string default_text;
    bool is_bool = false;
    std::function<bool(const std::string&, std::string*)> set;
  };
  Flag* Find(const std::string& name);

  std::string usage_;
  std::string description_;
  std::vector<Flag> flags_;
  bool help_requested_ = false;
};

// "1,2.5,3" -> doubles; false on a malformed or non-finite number.
bool ParseDoubleList(const std::string& text, std::vector<double>* values);

}  // namespace tcpcal::bench

#endif  // TCPCAL_BENCHMARKS_BENCH_FLAGS_H_
