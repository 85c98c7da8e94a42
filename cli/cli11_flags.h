// The command-line conventions of tcpcal and tcpcal-bench, on CLI11 (Debian's
// libcli11-dev): what the two programs share on top of the library.
//
// A program builds its commands as a CLI::App tree (NewApp, then
// add_subcommand, add_option, add_flag as CLI11 documents them, or the typed
// Add* helpers below) and hands the arguments to Parse(), which applies the
// house rules:
//   - help is generated from the definitions (HelpFormatter): usage, the
//     description, each flag with its value's name (its unit, e.g. MM), its
//     help text and its default, grouped under the option groups; then the
//     footer. A subcommand's description's first line is its summary in
//     its parent's list. `PROG help [COMMAND...]`, `--help` and `-h` print
//     it on stdout.
//   - spelling: kebab-case (--batch-size). An option's first long name is its
//     spelling; any further long names are hidden aliases (old spellings
//     scripts may still use, e.g. "--batch-size,--batch_size"): accepted,
//     never shown in help or suggestions.
//   - errors: "PROG SUB: WHAT" and "Run `PROG SUB --help` for usage." on
//     stderr, exit status 2, for
//       unknown option --lsos; did you mean --loss?
//       unknown command 'slove'; did you mean 'solve'?   (subcommand deeper)
//       --loss needs a value
//       --loss: 'x' is not one of none, huber, cauchy, soft_l1, tukey
//       missing TOOL (usage: tcpcal tools show [flags] ROBOT TOOL)
//       unexpected argument 'x'
//     and the bare program (no arguments) prints its help on stderr, exit 2.
//   - values are parsed here, not by CLI11's converters: numbers as strtod
//     does (CLI11 goes through long double, which can round differently),
//     finite only, with their range in the message.
//   - a flag given twice: the last one counts. Flags may come before, between
//     or after the positional arguments; "--" ends the flags.
//
// Plain C++ and CLI11: no gRPC, no protobuf.
#ifndef TCPCAL_CLI_CLI11_FLAGS_H_
#define TCPCAL_CLI_CLI11_FLAGS_H_

#include <CLI/CLI.hpp>
#include <cstddef>
#include <limits>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

namespace tcpcal::flags {

// Process exit status for bad usage.
inline constexpr int kExitUsage = 2;

// The numbers a flag accepts, always finite: [min, max], or (min, max] when
// min_exclusive. The defaults accept any finite number.
struct Range {
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  bool min_exclusive = false;

  // [min, inf): e.g. a scale or a standard deviation, AtLeast(0).
  static Range AtLeast(double min) { return {min, Range().max, false}; }
  // (min, inf): e.g. a timeout, Above(0).
  static Range Above(double min) { return {min, Range().max, true}; }

  bool Contains(double value) const;
  // "[0, 1]", "(0, 1]", ">= 0", "> 0", "<= 1", or "" for any finite number.
  std::string Text() const;
};

// Comma-separated numbers, "1,2.5,3": each in `each`, at least min_count and
// at most max_count of them. `form` is what a wrong count says was expected
// ("expected X,Y,Z, got '1,2'").
struct NumberList {
  Range each;
  size_t min_count = 1;
  size_t max_count = std::numeric_limits<size_t>::max();
  std::string form = "comma-separated numbers";
};

// The text as a finite number in range; false with *why ("'x' is not a
// number >= 0") otherwise.
bool ParseNumber(const std::string& text, const Range& range, double* value,
                 std::string* why);
// The text as list says; false with *why naming the first number refused or
// the count. *values is then unspecified.
bool ParseNumberList(const std::string& text, const NumberList& list,
                     std::vector<double>* values, std::string* why);

// The help of every app made by NewApp and of its subcommands (they inherit
// it): see the top of this file. Lines wrap at 80 columns.
class HelpFormatter : public CLI::Formatter {
 public:
  std::string make_help(const CLI::App* app, std::string name,
                        CLI::AppFormatMode mode) const override;
};

// A program's root: name as the user types it ("tcpcal"), description one
// paragraph. It has -h/--help, a `help [COMMAND...]` subcommand, and with a
// version ("tcpcal 0.1.0") a --version flag that prints it. Add subcommands
// and options as CLI11 does; options are TakeLast (see above).
std::unique_ptr<CLI::App> NewApp(const std::string& name,
                                 const std::string& description,
                                 const std::string& version = "");

// A subcommand whose flags may also be given to its parent's subcommands:
// for `tcpcal tools list --server X`, --server is an option of `tools`, and
// `list` (made with this) takes it anywhere on its command line; its help
// lists it too.
CLI::App* AddSubcommandWithParentFlags(CLI::App* parent,
                                       const std::string& name,
                                       const std::string& description);

// Parses args (without the program name). Returns the exit status when the
// run ends here: 0 after help on out, kExitUsage after an error (the format
// above) on err. nullopt: go on, every option has been stored and
// app.got_subcommand() tells which command was given.
std::optional<int> Parse(CLI::App& app, const std::vector<std::string>& args,
                         std::ostream& out, std::ostream& err);

// A usage error of the program's own (a combination of flags it refuses)
// in the format above: "PROG SUB: WHAT" and the pointer to the help on err.
// Returns kExitUsage.
int UsageError(const CLI::App& where, const std::string& what,
               std::ostream& err);

// What `PROG SUB --help` prints, for the program to print it elsewhere (e.g.
// on stderr with an error of its own).
std::string Help(const CLI::App& app);

// "tcpcal solve": the program and subcommand names down to app.
std::string CommandPath(const CLI::App& app);

// The closest of candidates to word (a misspelling: an edit or two, or a
// prefix), for "did you mean"; "" when none is close. Two when they tie
// ("--format or --formulation").
std::string Suggest(const std::string& word,
                    const std::vector<std::string>& candidates);

// Typed options with the messages above. Each stores into *value when the
// flag is given (the target must outlive Parse) and shows *value as the
// default in help unless default_str() is set afterwards (an empty
// default_str hides it). The value's name in help is NUMBER, N, TEXT,
// NAME...: set a unit with ->type_name("MM").

// Any text, the empty one included.
CLI::Option* AddText(CLI::App* app, const std::string& names,
                     std::string* value, const std::string& help);
// A finite number in range; its range is appended to help.
CLI::Option* AddNumber(CLI::App* app, const std::string& names, double* value,
                       Range range, const std::string& help);
// An integer in [min, max] (max INT_MAX: no upper bound).
CLI::Option* AddInt(CLI::App* app, const std::string& names, int* value,
                    int min, int max, const std::string& help);
// Comma-separated numbers (NumberList); replaces *value as a whole.
CLI::Option* AddNumberList(CLI::App* app, const std::string& names,
                           std::vector<double>* value, NumberList list,
                           const std::string& help);
// --name sets true; there is no --name=VALUE.
CLI::Option* AddSwitch(CLI::App* app, const std::string& names, bool* value,
                       const std::string& help);
// --name sets true, --no-name false (and --name=true|false). names: the
// flag's names, e.g. "--plot"; negations names the others, e.g.
// "--no-plot,--noplot" (the first shown in help).
CLI::Option* AddBool(CLI::App* app, const std::string& names,
                     const std::string& negations, bool* value,
                     const std::string& help);

// One value of a choice flag: its name, the value it stands for, and other
// spellings accepted for it (never listed in messages or help).
template <typename T>
struct Choice {
  std::string name;
  T value;
  std::vector<std::string> aliases = {};
};

// --name NAME, NAME one of choices (or of their aliases): sets *value to its
// choice's value. Help gets "(one of A, B, C)" and the default's name.
template <typename T>
CLI::Option* AddChoice(CLI::App* app, const std::string& names, T* value,
                       std::vector<Choice<T>> choices, const std::string& help);

// Anything else: a flag taking one value handed to set, which returns false
// with *why to refuse it ("--name: WHY"). type_name and default_text are for
// help.
using Setter = std::function<bool(const std::string& text, std::string* why)>;
CLI::Option* AddValue(CLI::App* app, const std::string& names, Setter set,
                      const std::string& help, const std::string& type_name,
                      const std::string& default_text);

template <typename T>
CLI::Option* AddChoice(CLI::App* app, const std::string& names, T* value,
                       std::vector<Choice<T>> choices,
                       const std::string& help) {
  std::string one_of = "one of ";
  std::string default_text;
  for (size_t i = 0; i < choices.size(); ++i) {
    one_of += (i ? ", " : "") + choices[i].name;
    if (default_text.empty() && choices[i].value == *value) {
      default_text = choices[i].name;
    }
  }
  return AddValue(
      app, names,
      [value, choices, one_of](const std::string& text, std::string* why) {
        for (const Choice<T>& choice : choices) {
          bool match = text == choice.name;
          for (const std::string& alias : choice.aliases)
            match |= text == alias;
          if (match) {
            *value = choice.value;
            return true;
          }
        }
        *why = "'" + text + "' is not " + one_of;
        return false;
      },
      help + " (" + one_of + ")", "NAME", default_text);
}

}  // namespace tcpcal::flags

#endif  // TCPCAL_CLI_CLI11_FLAGS_H_
