#include "benchmarks/bench/flags.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace tcpcal::bench {
namespace {

bool ParseDouble(const std::string& text, double* value) {
  if (text.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (errno != 0 || end != text.c_str() + text.size() || !std::isfinite(v)) {
    return false;
  }
  *value = v;
  return true;
}

bool ParseInt(const std::string& text, long* value) {
  if (text.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (errno != 0 || end != text.c_str() + text.size()) return false;
  *value = v;
  return true;
}

std::string DoubleText(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

bool ParseDoubleList(const std::string& text, std::vector<double>* values) {
  values->clear();
  std::string item;
  std::istringstream in(text);
  while (std::getline(in, item, ',')) {
    double v = 0;
    if (!ParseDouble(item, &v)) return false;
    values->push_back(v);
  }
  return !values->empty() && text.back() != ',';
}

FlagSet::FlagSet(std::string usage, std::string description)
    : usage_(std::move(usage)), description_(std::move(description)) {}

void FlagSet::AddString(const std::string& name, std::string* value,
                        const std::string& help) {
  Flag f{name, help, *value, false, nullptr};
  f.set = [value](const std::string& text, std::string*) {
    *value = text;
    return true;
  };
  flags_.push_back(std::move(f));
}

void FlagSet::AddBool(const std::string& name, bool* value,
                      const std::string& help) {
  Flag f{name, help, *value ? "true" : "false", true, nullptr};
  f.set = [value](const std::string& text, std::string* error) {
    if (text == "true" || text == "1") {
      *value = true;
    } else if (text == "false" || text == "0") {
      *value = false;
    } else {
      *error = "expected true or false, got '" + text + "'";
      return false;
    }
    return true;
  };
  flags_.push_back(std::move(f));
}

void FlagSet::AddInt(const std::string& name, int* value, int min, int max,
                     const std::string& help) {
  Flag f{name,
         help + " [" + std::to_string(min) + ", " + std::to_string(max) + "]",
         std::to_string(*value), false, nullptr};
  f.set = [value, min, max](const std::string& text, std::string* error) {
    long v = 0;
    if (!ParseInt(text, &v) || v < min || v > max) {
      *error = "expected an integer in [" + std::to_string(min) + ", " +
               std::to_string(max) + "], got '" + text + "'";
      return false;
    }
    *value = static_cast<int>(v);
    return true;
  };
  flags_.push_back(std::move(f));
}

void FlagSet::AddDouble(const std::string& name, double* value, double min,
                        double max, const std::string& help) {
  Flag f{name, help + " [" + DoubleText(min) + ", " + DoubleText(max) + "]",
         DoubleText(*value), false, nullptr};
  f.set = [value, min, max](const std::string& text, std::string* error) {
    double v = 0;
    if (!ParseDouble(text, &v) || v < min || v > max) {
      *error = "expected a number in [" + DoubleText(min) + ", " +
               DoubleText(max) + "], got '" + text + "'";
      return false;
    }
    *value = v;
    return true;
  };
  flags_.push_back(std::move(f));
}

void FlagSet::AddDoubleList(const std::string& name, std::vector<double>* value,
                            double min, double max, const std::string& help) {
  std::string text;
  for (size_t i = 0; i < value->size(); ++i) {
    text += (i ? "," : "") + DoubleText((*value)[i]);
  }
  Flag f{name,
         help + " (comma-separated, each in [" + DoubleText(min) + ", " +
             DoubleText(max) + "])",
         text, false, nullptr};
  f.set = [value, min, max](const std::string& t, std::string* error) {
    std::vector<double> v;
    bool ok = ParseDoubleList(t, &v);
    for (double x : v) ok = ok && x >= min && x <= max;
    if (!ok) {
      *error = "expected comma-separated numbers in [" + DoubleText(min) +
               ", " + DoubleText(max) + "], got '" + t + "'";
      return false;
    }
    *value = v;
    return true;
  };
  flags_.push_back(std::move(f));
}

FlagSet::Flag* FlagSet::Find(const std::string& name) {
  for (Flag& f : flags_) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

bool FlagSet::Parse(const std::vector<std::string>& args,
                    std::vector<std::string>* positional, std::string* error) {
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "--") {
      positional->insert(positional->end(), args.begin() + i + 1, args.end());
      return true;
    }
    if (arg.size() < 2 || arg.compare(0, 2, "--") != 0) {
      positional->push_back(arg);
      continue;
    }
    if (arg == "--help" || arg == "-h") {
      help_requested_ = true;
      return true;
    }
    std::string name = arg.substr(2);
    std::string value;
    const size_t eq = name.find('=');
    const bool has_value = eq != std::string::npos;
    if (has_value) {
      value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    Flag* flag = Find(name);
    if (flag == nullptr && !has_value && name.compare(0, 2, "no") == 0) {
      Flag* negated = Find(name.substr(2));
      if (negated != nullptr && negated->is_bool) {
        std::string ignored;
        negated->set("false", &ignored);
        continue;
      }
    }
    if (flag == nullptr) {
      *error = "unknown flag --" + name + " (see --help)";
      return false;
    }
    if (!has_value) {
      if (flag->is_bool) {
        value = "true";
      } else if (i + 1 < args.size()) {
        value = args[++i];
      } else {
        *error = "flag --" + name + " needs a value";
        return false;
      }
    }
    std::string why;
    if (!flag->set(value, &why)) {
      *error = "flag --" + name + ": " + why;
      return false;
    }
  }
  return true;
}

std::string FlagSet::Help() const {
  std::string s = "usage: " + usage_ + "\n\n" + description_ + "\n";
  if (!flags_.empty()) s += "\nflags:\n";
  for (const Flag& f : flags_) {
    s += "  --" + f.name + (f.is_bool ? "" : "=VALUE") + "\n      " + f.help +
         "\n      default: " +
         (f.default_text.empty() ? "\"\"" : f.default_text) + "\n";
  }
  s += "  --help\n      this text\n";
  return s;
}

}  // namespace tcpcal::bench
