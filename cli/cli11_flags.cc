#include "cli/cli11_flags.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace tcpcal::flags {
namespace {

constexpr size_t kWidth = 80;
// Help lines: "  --name TYPE" in the first kNameColumn columns, the text
// after it (on the next line when the name is longer).
constexpr size_t kNameColumn = 23;

std::string DoubleText(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string Quoted(const std::string& text) { return "'" + text + "'"; }

bool IsInterval(const Range& range) {
  return std::isfinite(range.min) && std::isfinite(range.max);
}

// What an error says a number should have been: "a number in [0, 1]",
// "a number > 0", "a finite number".
std::string NumberWhat(const Range& range) {
  const std::string text = range.Text();
  if (text.empty()) return "a finite number";
  return (IsInterval(range) ? "a number in " : "a number ") + text;
}

// The range as help appends it: " [0, 1]", " (> 0)".
std::string RangeHelp(const Range& range) {
  const std::string text = range.Text();
  if (text.empty()) return "";
  return IsInterval(range) ? " " + text : " (" + text + ")";
}

// Appends text to *out wrapped at kWidth, every line indented by indent
// except the first, which starts at column `column` of a line already begun.
// Explicit newlines in text are kept.
void Wrap(const std::string& text, size_t column, size_t indent,
          std::string* out) {
  std::istringstream lines(text);
  std::string line;
  bool first_line = true;
  while (std::getline(lines, line)) {
    if (!first_line) {
      *out += "\n" + std::string(indent, ' ');
      column = indent;
    }
    first_line = false;
    // Leading spaces of a line are kept (indented lists).
    const size_t lead = line.find_first_not_of(' ');
    if (lead == std::string::npos) continue;
    *out += line.substr(0, lead);
    column += lead;
    const size_t line_indent = column;
    std::istringstream words(line.substr(lead));
    std::string word;
    bool first_word = true;
    while (words >> word) {
      if (!first_word && column + 1 + word.size() > kWidth) {
        *out += "\n" + std::string(line_indent, ' ');
        column = line_indent;
      } else if (!first_word) {
        *out += ' ';
        ++column;
      }
      *out += word;
      column += word.size();
      first_word = false;
    }
  }
  *out += "\n";
}

bool IsHelpCommand(const CLI::App* app) {
  return app->get_parent() != nullptr &&
         app->get_parent()->get_parent() == nullptr &&
         app->get_name() == "help";
}

// The subcommands of app, `help` last.
std::vector<const CLI::App*> Subcommands(const CLI::App& app) {
  std::vector<const CLI::App*> subs =
      app.get_subcommands([](const CLI::App* sub) {
        return !sub->get_name().empty() && !sub->get_disabled();
      });
  std::stable_partition(subs.begin(), subs.end(), [](const CLI::App* sub) {
    return !IsHelpCommand(sub);
  });
  return subs;
}

// The names an option is shown with: its first short name, its first long
// name, and the first of its negations (--no-plot); the other long names
// are hidden aliases.
std::string ShownNames(const CLI::Option& opt) {
  std::vector<std::string> names;
  if (!opt.get_snames().empty()) names.push_back("-" + opt.get_snames()[0]);
  const std::vector<std::string>& fnames = opt.get_fnames();
  auto negated = [&](const std::string& lname) {
    return std::find(fnames.begin(), fnames.end(), lname) != fnames.end() &&
           opt.get_flag_value(lname, "") != "true";
  };
  bool have_name = false, have_negation = false;
  for (const std::string& lname : opt.get_lnames()) {
    const bool is_negation = negated(lname);
    if (is_negation && !have_negation) {
      names.push_back("--" + lname);
      have_negation = true;
    } else if (!is_negation && !have_name) {
      names.push_back("--" + lname);
      have_name = true;
    }
  }
  std::string text;
  for (size_t i = 0; i < names.size(); ++i) text += (i ? ", " : "") + names[i];
  return text;
}

bool TakesValue(const CLI::Option& opt) {
  return opt.get_type_size() != 0 && opt.get_expected_max() > 0;
}

std::string OptionHelp(const CLI::Option& opt) {
  std::string name = "  " + ShownNames(opt);
  if (TakesValue(opt) && !opt.get_type_name().empty()) {
    name += " " + opt.get_type_name();
  }
  std::string text = opt.get_description();
  if (TakesValue(opt) && !opt.get_default_str().empty()) {
    // "(>= 0)" and the default become "(>= 0; default: 1)".
    if (!text.empty() && text.back() == ')') {
      text.back() = ';';
      text += " default: " + opt.get_default_str() + ")";
    } else {
      text += (text.empty() ? "" : " ") + std::string("(default: ") +
              opt.get_default_str() + ")";
    }
  }
  std::string out = name;
  if (text.empty()) return out + "\n";
  if (name.size() + 1 >= kNameColumn) {
    out += "\n" + std::string(kNameColumn, ' ');
  } else {
    out += std::string(kNameColumn - name.size(), ' ');
  }
  Wrap(text, kNameColumn, kNameColumn, &out);
  return out;
}

std::vector<const CLI::Option*> Positionals(const CLI::App& app) {
  return app.get_options([](const CLI::Option* opt) {
    return opt->get_positional() && !opt->get_group().empty();
  });
}

// "ROBOT TOOL", "[ROBOT]", "[FILE...]".
std::string PositionalUsage(const CLI::App& app) {
  std::string out;
  for (const CLI::Option* opt : Positionals(app)) {
    std::string name = opt->get_name(true, false);
    if (opt->get_expected_max() > 1) name += "...";
    if (!opt->get_required()) name = "[" + name + "]";
    out += (out.empty() ? "" : " ") + name;
  }
  return out;
}

// "tcpcal tools show [flags] ROBOT TOOL", "tcpcal COMMAND ...".
std::string UsageLine(const CLI::App& app) {
  auto has_flags = [](const CLI::App& a) {
    return !a.get_options([&a](const CLI::Option* opt) {
               return opt->nonpositional() && !opt->get_group().empty() &&
                      opt != a.get_help_ptr();
             }).empty();
  };
  std::string usage = CommandPath(app);
  const bool subs = !Subcommands(app).empty();
  if (subs) usage += app.get_parent() == nullptr ? " COMMAND" : " SUBCOMMAND";
  if (has_flags(app) || (app.get_fallthrough() && app.get_parent() != nullptr &&
                         has_flags(*app.get_parent()))) {
    usage += " [flags]";
  }
  if (subs) usage += " ...";
  const std::string positionals = PositionalUsage(app);
  if (!positionals.empty()) usage += " " + positionals;
  return usage;
}

// Options shown under the groups of app (not the positionals, not the
// hidden ones); skip_help leaves out app's -h/--help.
// -h/--help last.
std::vector<const CLI::Option*> ShownOptions(const CLI::App& app,
                                             const std::string& group,
                                             bool skip_help) {
  std::vector<const CLI::Option*> opts =
      app.get_options([&](const CLI::Option* opt) {
        return opt->get_group() == group && opt->nonpositional() &&
               !(skip_help && opt == app.get_help_ptr());
      });
  std::stable_partition(
      opts.begin(), opts.end(),
      [&app](const CLI::Option* opt) { return opt != app.get_help_ptr(); });
  return opts;
}

std::string GroupLabel(const std::string& group) {
  return group == "Options" ? "flags" : group;
}

// The groups of app, each as "GROUP:\n" and its options; CLI11's default
// group ("Options", where -h/--help is) last, as "flags".
std::string Groups(const CLI::App& app, bool skip_help) {
  std::vector<std::string> groups = app.get_groups();
  std::stable_partition(groups.begin(), groups.end(),
                        [](const std::string& g) { return g != "Options"; });
  std::string out;
  for (const std::string& group : groups) {
    if (group.empty()) continue;
    const std::vector<const CLI::Option*> opts =
        ShownOptions(app, group, skip_help);
    if (opts.empty()) continue;
    out += "\n";
    Wrap(GroupLabel(group) + ":", 0, 2, &out);
    for (const CLI::Option* opt : opts) out += OptionHelp(*opt);
  }
  return out;
}

// The parsed subcommand chain's last app.
CLI::App& Deepest(CLI::App& app) {
  CLI::App* a = &app;
  while (!a->get_subcommands().empty()) a = a->get_subcommands().front();
  return *a;
}

void AllowExtras(CLI::App& app) {
  app.allow_extras(true);
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) {
    AllowExtras(*sub);
  }
}

int Fail(const CLI::App& where, const std::string& what, std::ostream& err) {
  return UsageError(where, what, err);
}

// The names a misspelt flag of app may have meant: its options' and those
// of the parents whose flags it takes.
std::vector<std::string> FlagNames(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::App* a = &app; a != nullptr; a = a->get_parent()) {
    for (const CLI::Option* opt : a->get_options()) {
      if (opt->get_group().empty() || !opt->nonpositional()) continue;
      if (!opt->get_lnames().empty()) {
        names.push_back("--" + opt->get_lnames().front());
      }
      for (const std::string& f : opt->get_fnames()) {
        if (opt->get_flag_value(f, "") != "true") {
          names.push_back("--" + f);
          break;
        }
      }
    }
    if (!a->get_fallthrough()) break;
  }
  return names;
}

std::string DidYouMean(const std::string& word,
                       const std::vector<std::string>& candidates) {
  const std::string suggestion = Suggest(word, candidates);
  return suggestion.empty() ? "" : "; did you mean " + suggestion + "?";
}

// Reports the first argument the parse left over (an unknown flag, an
// unknown subcommand, one positional too many), if any. False after
// reporting.
bool ReportExtras(CLI::App& app, std::ostream& err) {
  CLI::App& deepest = Deepest(app);
  for (CLI::App* a = &app;; a = a->get_subcommands().front()) {
    std::vector<std::string> left = a->remaining(false);
    // CLI11 keeps the "--" that ended the flags among the extras.
    left.erase(std::remove(left.begin(), left.end(), "--"), left.end());
    if (!left.empty()) {
      const std::string& arg = left.front();
      if (arg.size() > 1 && arg[0] == '-') {
        const std::string name = arg.substr(0, arg.find('='));
        Fail(deepest,
             "unknown option " + name + DidYouMean(name, FlagNames(deepest)),
             err);
      } else if (!Subcommands(*a).empty() && a->get_subcommands().empty()) {
        std::vector<std::string> names;
        for (const CLI::App* sub : Subcommands(*a)) {
          names.push_back(sub->get_name());
        }
        std::string suggestion = Suggest(arg, names);
        Fail(*a,
             std::string(a->get_parent() == nullptr ? "unknown command "
                                                    : "unknown subcommand ") +
                 Quoted(arg) +
                 (suggestion.empty()
                      ? ""
                      : "; did you mean " + Quoted(suggestion) + "?"),
             err);
      } else {
        Fail(deepest, "unexpected argument " + Quoted(arg), err);
      }
      return false;
    }
    if (a->get_subcommands().empty()) break;
  }
  return true;
}

// CLI11's messages, in the words of the ones above.
std::string Message(const CLI::ParseError& e, const CLI::App& where) {
  const std::string what = e.what();
  if (dynamic_cast<const CLI::ArgumentMismatch*>(&e) != nullptr) {
    // "--loss: 1 required NAME missing"
    const size_t colon = what.find(':');
    if (colon != std::string::npos &&
        what.find(" missing", colon) != std::string::npos) {
      return what.substr(0, colon) + " needs a value";
    }
  }
  if (dynamic_cast<const CLI::ConversionError*>(&e) != nullptr) {
    // "Could not convert: --quiet = x": only flags reach CLI11's converters.
    const std::string prefix = "Could not convert: ";
    const size_t eq = what.find(" = ");
    if (what.compare(0, prefix.size(), prefix) == 0 &&
        eq != std::string::npos) {
      return what.substr(prefix.size(), eq - prefix.size()) + ": " +
             Quoted(what.substr(eq + 3)) + " is not true or false";
    }
  }
  if (dynamic_cast<const CLI::RequiredError*>(&e) != nullptr) {
    for (const CLI::Option* opt : Positionals(where)) {
      if (opt->get_required() && opt->count() == 0) {
        return "missing " + opt->get_name(true, false) +
               " (usage: " + UsageLine(where) + ")";
      }
    }
  }
  return what;
}

size_t Distance(const std::string& a, const std::string& b) {
  // Optimal string alignment: insertions, deletions, substitutions and
  // transpositions of neighbours each cost one.
  const size_t n = a.size(), m = b.size();
  std::vector<std::vector<size_t>> d(n + 1, std::vector<size_t>(m + 1));
  for (size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (size_t i = 1; i <= n; ++i) {
    for (size_t j = 1; j <= m; ++j) {
      const size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] =
          std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[n][m];
}

// Without leading dashes, lower case, '_' as '-'.
std::string Normalized(const std::string& word) {
  std::string out =
      word.substr(std::min(word.find_first_not_of('-'), word.size()));
  for (char& c : out) {
    if (c == '_') c = '-';
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
}

}  // namespace

bool Range::Contains(double value) const {
  return std::isfinite(value) && (min_exclusive ? value > min : value >= min) &&
         value <= max;
}

std::string Range::Text() const {
  const bool low = std::isfinite(min), high = std::isfinite(max);
  if (low && high) {
    return (min_exclusive ? "(" : "[") + DoubleText(min) + ", " +
           DoubleText(max) + "]";
  }
  if (low) return (min_exclusive ? "> " : ">= ") + DoubleText(min);
  if (high) return "<= " + DoubleText(max);
  return "";
}

bool ParseNumber(const std::string& text, const Range& range, double* value,
                 std::string* why) {
  // strtod: correctly rounded, "C" locale (the programs never set another).
  char* end = nullptr;
  errno = 0;
  const double v = text.empty() ? 0.0 : std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !range.Contains(v)) {
    *why = Quoted(text) + " is not " + NumberWhat(range);
    return false;
  }
  *value = v;
  return true;
}

bool ParseNumberList(const std::string& text, const NumberList& list,
                     std::vector<double>* values, std::string* why) {
  values->clear();
  size_t start = 0;
  while (true) {
    const size_t comma = text.find(',', start);
    const std::string part = text.substr(
        start, comma == std::string::npos ? std::string::npos : comma - start);
    double v = 0.0;
    if (!ParseNumber(part, list.each, &v, why)) return false;
    values->push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  if (values->size() < list.min_count || values->size() > list.max_count) {
    *why = "expected " + list.form + ", got " + Quoted(text);
    return false;
  }
  return true;
}

std::string HelpFormatter::make_help(const CLI::App* app, std::string,
                                     CLI::AppFormatMode) const {
  const std::vector<const CLI::App*> subs = Subcommands(*app);
  const bool root = app->get_parent() == nullptr;
  std::string out = "usage: ";
  Wrap(UsageLine(*app), 7, 7, &out);
  if (!app->get_description().empty()) {
    out += "\n";
    Wrap(app->get_description(), 0, 0, &out);
  }
  if (!subs.empty()) {
    out += "\n";
    out += root ? "commands:\n" : "subcommands:\n";
    std::vector<std::string> names;
    size_t width = 0;
    for (const CLI::App* sub : subs) {
      std::string name = sub->get_name();
      const std::string operands = PositionalUsage(*sub);
      if (!operands.empty()) name += " " + operands;
      width = std::max(width, name.size());
      names.push_back(name);
    }
    width = std::min<size_t>(width, 24);
    for (size_t i = 0; i < subs.size(); ++i) {
      std::string line = "  " + names[i];
      const std::string& description = subs[i]->get_description();
      const std::string text = description.substr(0, description.find('\n'));
      if (names[i].size() > width) {
        line += "\n" + std::string(width + 4, ' ');
      } else {
        line += std::string(width + 2 - names[i].size(), ' ');
      }
      out += line;
      Wrap(text.empty() ? "" : text, width + 4, width + 4, &out);
    }
  }
  // Positionals with a description of their own.
  std::string arguments;
  for (const CLI::Option* opt : Positionals(*app)) {
    if (opt->get_description().empty()) continue;
    std::string name = "  " + opt->get_name(true, false);
    arguments += name;
    if (name.size() + 1 >= kNameColumn) {
      arguments += "\n" + std::string(kNameColumn, ' ');
    } else {
      arguments += std::string(kNameColumn - name.size(), ' ');
    }
    Wrap(opt->get_description(), kNameColumn, kNameColumn, &arguments);
  }
  if (!arguments.empty()) out += "\narguments:\n" + arguments;
  out += Groups(*app, false);
  if (app->get_fallthrough() && app->get_parent() != nullptr &&
      !IsHelpCommand(app)) {
    out += Groups(*app->get_parent(), true);
  }
  const std::string footer = app->get_footer();
  if (!footer.empty()) {
    out += "\n";
    Wrap(footer, 0, 0, &out);
  }
  return out;
}

std::unique_ptr<CLI::App> NewApp(const std::string& name,
                                 const std::string& description,
                                 const std::string& version) {
  auto app = std::make_unique<CLI::App>(description, name);
  app->formatter(std::make_shared<HelpFormatter>());
  app->set_help_flag("-h,--help", "this text");
  app->option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  app->require_subcommand(0, 1);
  CLI::App* help = app->add_subcommand(
      "help", "this text, or the help of a command and its subcommands");
  // The names are read from the option's results.
  help->add_option_function<std::vector<std::string>>(
          "COMMAND", [](const std::vector<std::string>&) {})
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  if (!version.empty()) {
    app->add_flag_callback(
           "--version", [version] { throw CLI::CallForVersion(version, 0); },
           "print the version (" + version + ") and exit")
        ->trigger_on_parse();
  }
  return app;
}

CLI::App* AddSubcommandWithParentFlags(CLI::App* parent,
                                       const std::string& name,
                                       const std::string& description) {
  CLI::App* sub = parent->add_subcommand(name, description);
  sub->fallthrough(true);
  return sub;
}

std::string CommandPath(const CLI::App& app) {
  std::string path = app.get_name();
  for (const CLI::App* a = app.get_parent(); a != nullptr;
       a = a->get_parent()) {
    path = a->get_name() + " " + path;
  }
  return path;
}

int UsageError(const CLI::App& where, const std::string& what,
               std::ostream& err) {
  const std::string path = CommandPath(where);
  err << path << ": " << what << "\nRun `" << path << " --help` for usage.\n";
  return kExitUsage;
}

std::string Help(const CLI::App& app) {
  return app.get_formatter()->make_help(&app, "", CLI::AppFormatMode::Normal);
}

std::optional<int> Parse(CLI::App& app, const std::vector<std::string>& args,
                         std::ostream& out, std::ostream& err) {
  AllowExtras(app);
  if (args.empty() && !Subcommands(app).empty()) {
    err << Help(app);
    return kExitUsage;
  }
  // CLI11 takes the arguments last first.
  std::vector<std::string> reversed(args.rbegin(), args.rend());
  try {
    app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    out << Help(Deepest(app));
    return 0;
  } catch (const CLI::CallForAllHelp&) {
    out << Help(Deepest(app));
    return 0;
  } catch (const CLI::CallForVersion& e) {
    out << e.what() << "\n";
    return 0;
  } catch (const CLI::ParseError& e) {
    // A misspelt flag is the likelier cause of what followed.
    if (!ReportExtras(app, err)) return kExitUsage;
    const CLI::App& where = Deepest(app);
    return Fail(where, Message(e, where), err);
  }
  if (!ReportExtras(app, err)) return kExitUsage;
  CLI::App& deepest = Deepest(app);
  if (IsHelpCommand(&deepest)) {
    const CLI::App* target = &app;
    for (const std::string& name : deepest.get_option("COMMAND")->results()) {
      const CLI::App* next = nullptr;
      for (const CLI::App* sub : Subcommands(*target)) {
        if (sub->get_name() == name && !IsHelpCommand(sub)) next = sub;
      }
      if (next == nullptr) {
        std::vector<std::string> names;
        for (const CLI::App* sub : Subcommands(*target)) {
          names.push_back(sub->get_name());
        }
        const std::string suggestion = Suggest(name, names);
        return Fail(deepest,
                    "no command " + Quoted(name) +
                        (target == &app ? "" : " in " + CommandPath(*target)) +
                        (suggestion.empty()
                             ? ""
                             : "; did you mean " + Quoted(suggestion) + "?"),
                    err);
      }
      target = next;
    }
    out << Help(*target);
    return 0;
  }
  if (&deepest != &app && !Subcommands(deepest).empty()) {
    std::string names;
    for (const CLI::App* sub : Subcommands(deepest)) {
      names += (names.empty() ? "" : ", ") + sub->get_name();
    }
    return Fail(deepest, "no subcommand given: one of " + names, err);
  }
  if (&deepest == &app && !Subcommands(app).empty()) {
    err << Help(app);
    return kExitUsage;
  }
  return std::nullopt;
}

std::string Suggest(const std::string& word,
                    const std::vector<std::string>& candidates) {
  const std::string w = Normalized(word);
  if (w.empty()) return "";
  const size_t limit = w.size() <= 3 ? 1 : w.size() <= 6 ? 2 : 3;
  // Scores: 0 the same but for case, dashes and underscores (--loss_scale
  // for --loss-scale), 1 a prefix (--sigm for --sigma), else the edit
  // distance + 1.
  size_t best = limit + 2;
  std::vector<std::string> found;
  for (const std::string& candidate : candidates) {
    const std::string c = Normalized(candidate);
    if (c.empty()) continue;
    size_t score;
    if (c == w) {
      score = 0;
    } else if (w.size() >= 2 && c.compare(0, w.size(), w) == 0) {
      score = 1;
    } else {
      const size_t d = Distance(w, c);
      if (d > limit || d >= c.size()) continue;
      score = d + 1;
    }
    if (score < best) {
      best = score;
      found.clear();
    }
    if (score == best &&
        std::find(found.begin(), found.end(), candidate) == found.end()) {
      found.push_back(candidate);
    }
  }
  if (found.empty() || found.size() > 2) return "";
  return found.size() == 1 ? found[0] : found[0] + " or " + found[1];
}

CLI::Option* AddValue(CLI::App* app, const std::string& names, Setter set,
                      const std::string& help, const std::string& type_name,
                      const std::string& default_text) {
  // The option's name in messages: its first long name (filled in below).
  auto name = std::make_shared<std::string>();
  CLI::Option* opt = app->add_option_function<std::string>(
      names,
      [set, name](const std::string& text) {
        std::string why;
        if (!set(text, &why)) throw CLI::ValidationError(*name, why);
      },
      help);
  *name = opt->get_name();
  opt->type_name(type_name);
  opt->default_str(default_text);
  opt->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  return opt;
}

CLI::Option* AddText(CLI::App* app, const std::string& names,
                     std::string* value, const std::string& help) {
  return AddValue(
      app, names,
      [value](const std::string& text, std::string*) {
        *value = text;
        return true;
      },
      help, "TEXT", *value);
}

CLI::Option* AddNumber(CLI::App* app, const std::string& names, double* value,
                       Range range, const std::string& help) {
  return AddValue(
      app, names,
      [value, range](const std::string& text, std::string* why) {
        return ParseNumber(text, range, value, why);
      },
      help + RangeHelp(range), "NUMBER", DoubleText(*value));
}

CLI::Option* AddInt(CLI::App* app, const std::string& names, int* value,
                    int min, int max, const std::string& help) {
  const bool unbounded = max == std::numeric_limits<int>::max();
  const std::string range =
      unbounded ? ">= " + std::to_string(min)
                : "[" + std::to_string(min) + ", " + std::to_string(max) + "]";
  return AddValue(
      app, names,
      [value, min, max, range, unbounded](const std::string& text,
                                          std::string* why) {
        char* end = nullptr;
        errno = 0;
        const long v = text.empty() ? 0 : std::strtol(text.c_str(), &end, 10);
        if (text.empty() || end != text.c_str() + text.size() ||
            errno == ERANGE || v < min || v > max) {
          *why = Quoted(text) + " is not an integer " +
                 (unbounded ? "" : "in ") + range;
          return false;
        }
        *value = static_cast<int>(v);
        return true;
      },
      help + (unbounded ? " (" + range + ")" : " " + range), "N",
      std::to_string(*value));
}

CLI::Option* AddNumberList(CLI::App* app, const std::string& names,
                           std::vector<double>* value, NumberList list,
                           const std::string& help) {
  std::string default_text;
  for (size_t i = 0; i < value->size(); ++i) {
    default_text += (i ? "," : "") + DoubleText((*value)[i]);
  }
  std::string each = list.each.Text();
  if (!each.empty()) {
    each = IsInterval(list.each) ? ", each in " + each : ", each " + each;
  }
  return AddValue(
      app, names,
      [value, list](const std::string& text, std::string* why) {
        std::vector<double> v;
        if (!ParseNumberList(text, list, &v, why)) return false;
        *value = std::move(v);
        return true;
      },
      help + " (comma-separated" + each + ")", "LIST", default_text);
}

CLI::Option* AddSwitch(CLI::App* app, const std::string& names, bool* value,
                       const std::string& help) {
  CLI::Option* opt = app->add_flag(names, *value, help);
  opt->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  return opt;
}

CLI::Option* AddBool(CLI::App* app, const std::string& names,
                     const std::string& negations, bool* value,
                     const std::string& help) {
  std::string all = names;
  size_t start = 0;
  while (start < negations.size()) {
    size_t comma = negations.find(',', start);
    if (comma == std::string::npos) comma = negations.size();
    all += ",!" + negations.substr(start, comma - start);
    start = comma + 1;
  }
  CLI::Option* opt = app->add_flag(
      all, *value,
      help + " (default: " + std::string(*value ? "true" : "false") + ")");
  opt->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  return opt;
}

}  // namespace tcpcal::flags
