#include "controllers/fanuc.h"

#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "controllers/conventions.h"
#include "controllers/text.h"
#include "solver/rotation.h"

namespace tcpcal {
namespace controllers {
namespace {

// 0.00005 mm / degree of rounding (a PR element is a float).
constexpr int kDecimals = 4;
constexpr const char* kElementNames[] = {"X", "Y", "Z", "W", "P", "R"};

// Splits text into remarks of at most `width` characters at blanks.
std::vector<std::string> Wrap(std::string_view text, size_t width) {
  std::vector<std::string> lines;
  std::string current;
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find(' ', start);
    if (end == std::string_view::npos) end = text.size();
    std::string word(text.substr(start, end - start));
    start = end + 1;
    while (word.size() > width) {
      if (!current.empty()) lines.push_back(std::move(current));
      current.clear();
      lines.push_back(word.substr(0, width));
      word.erase(0, width);
    }
    if (word.empty()) continue;
    if (current.size() + (current.empty() ? 0 : 1) + word.size() > width) {
      lines.push_back(std::move(current));
      current.clear();
    }
    if (!current.empty()) current += ' ';
    current += word;
  }
  if (!current.empty()) lines.push_back(std::move(current));
  return lines;
}

// "DATE 24-05-02  TIME 10:00:00" from "2024-05-02T10:00:00...".
std::string AttrDate(const std::string& iso) {
  int y, mo, d, h, mi, s;
  if (std::sscanf(iso.c_str(), "%4d-%2d-%2dT%2d:%2d:%2d", &y, &mo, &d, &h, &mi,
                  &s) == 6) {
    return absl::StrFormat("DATE %02d-%02d-%02d  TIME %02d:%02d:%02d", y % 100,
                           mo, d, h, mi, s);
  }
  return "DATE 00-01-01  TIME 00:00:00";
}

bool ValidProgramName(const std::string& name) {
  if (name.empty() || name.size() > 8 ||
      !std::isupper(static_cast<unsigned char>(name[0]))) {
    return false;
  }
  for (char c : name) {
    if (!std::isupper(static_cast<unsigned char>(c)) &&
        !std::isdigit(static_cast<unsigned char>(c)) && c != '_') {
      return false;
    }
  }
  return true;
}

// "PR[" [GPn:] r [:comment] [, k] "]" at the start of *text.
struct PrRef {
  int reg = 0;
  std::optional<int> element;
};
bool TakePr(std::string_view* text, PrRef* ref, std::string* error) {
  if (!StartsWithIgnoreCase(*text, "PR[")) return false;
  const size_t close = text->find(']');
  if (close == std::string_view::npos) {
    *error = "PR[ has no closing ']'";
    return true;
  }
  std::string_view inside = Trim(text->substr(3, close - 3));
  *text = Trim(text->substr(close + 1));
  if (StartsWithIgnoreCase(inside, "GP")) {
    const size_t colon = inside.find(':');
    if (colon != std::string_view::npos)
      inside = Trim(inside.substr(colon + 1));
  }
  std::string_view reg = inside;
  std::string_view element;
  if (const size_t comma = inside.find(','); comma != std::string_view::npos) {
    reg = Trim(inside.substr(0, comma));
    element = Trim(inside.substr(comma + 1));
  }
  if (const size_t colon = reg.find(':'); colon != std::string_view::npos) {
    reg = Trim(reg.substr(0, colon));  // PR[50:comment]
  }
  if (!ParseInt(reg, &ref->reg) || ref->reg < 1) {
    *error = absl::StrCat("PR[", Quote(inside), "]: '", Quote(reg),
                          "' is not a register number");
    return true;
  }
  if (!element.empty()) {
    int k = 0;
    if (!ParseInt(element, &k) || k < 1 || k > 9) {
      *error = absl::StrCat("PR[", ref->reg, ",", Quote(element),
                            "]: the element is not 1..6 (X, Y, Z, W, P, R)");
      return true;
    }
    ref->element = k;
  }
  return true;
}

struct Register {
  std::array<std::optional<double>, 6> values;
  std::array<int, 6> lines = {0, 0, 0, 0, 0, 0};
};

}  // namespace

absl::StatusOr<std::string> ExportFanuc(const std::vector<ToolData>& tools,
                                        const ExportOptions& options) {
  absl::StatusOr<std::vector<ToolData>> numbered =
      NumberTools(tools, 1, kFanucMaxTools, "UTOOL");
  if (!numbered.ok()) return numbered.status();
  const int reg = options.fanuc_register;
  if (reg < 1 || reg > kFanucMaxRegister) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "position register %d is outside PR[1..%d]; give a free register "
        "(--register R)",
        reg, kFanucMaxRegister));
  }
  if (!ValidProgramName(options.fanuc_program)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "program name '%s': a FANUC program name is 1-8 characters A-Z, "
        "0-9, _ and starts with a letter",
        options.fanuc_program));
  }
  std::vector<std::string> mn;
  auto remark = [&mn](std::string_view text) {
    for (const std::string& line :
         Wrap(CommentSafe(text, ";"), kFanucRemarkLength)) {
      mn.push_back("!" + line);
    }
  };
  remark("tcpcal tool data");
  if (!options.generated_at.empty()) remark("exported " + options.generated_at);
  remark(absl::StrCat("PR[", reg, "] is overwritten"));
  remark("X,Y,Z mm, W,P,R deg");
  for (size_t i = 0; i < numbered->size(); ++i) {
    const ToolData& tool = (*numbered)[i];
    if (absl::Status s = CheckFinite(tool, static_cast<int>(i)); !s.ok()) {
      return s;
    }
    const std::string name = LegalName(
        Controller::kFanuc, tool.name.empty() ? tool.source.tool : tool.name,
        tool.number);
    mn.push_back(absl::StrCat("!UTOOL[", tool.number, "] ", name));
    remark(ProvenanceText(tool.source));
    EulerZyxDeg wpr;
    if (tool.orientation_taught) {
      const Eigen::Matrix3d r = tool.flange_from_tool.toRotationMatrix();
      wpr = EulerZyxDegFromRotation(r);
      if (std::hypot(r(0, 0), r(1, 0)) <= kEulerSingularCosine) {
        remark(absl::StrCat("P = ", FormatFixed(wpr.y, 0),
                            ": W and R turn about one axis, W is set to 0"));
      }
    } else {
      remark("orientation not calibrated: W,P,R are the flange's 0,0,0");
    }
    const double values[6] = {tool.tcp_mm.x(), tool.tcp_mm.y(), tool.tcp_mm.z(),
                              wpr.x,           wpr.y,           wpr.z};
    mn.push_back(absl::StrCat("PR[", reg, "]=LPOS-LPOS"));
    for (int k = 0; k < 6; ++k) {
      mn.push_back(absl::StrCat("PR[", reg, ",", k + 1,
                                "]=", FormatFixed(values[k], kDecimals)));
    }
    mn.push_back(absl::StrCat("UTOOL[", tool.number, "]=PR[", reg, "]"));
  }
  const std::string date = AttrDate(options.generated_at);
  std::string out = absl::StrCat("/PROG  ", options.fanuc_program, "\n");
  absl::StrAppend(&out, "/ATTR\n", "OWNER\t\t= MNEDITOR;\n",
                  "COMMENT\t\t= \"tcpcal tools\";\n", "PROG_SIZE\t= 0;\n",
                  "CREATE\t\t= ", date, ";\n", "MODIFIED\t= ", date, ";\n",
                  "FILE_NAME\t= ;\n", "VERSION\t\t= 0;\n",
                  "LINE_COUNT\t= ", mn.size(), ";\n", "MEMORY_SIZE\t= 0;\n",
                  "PROTECT\t\t= READ_WRITE;\n",
                  "TCD:  STACK_SIZE\t= 0,\n      TASK_PRIORITY\t= 50,\n"
                  "      TIME_SLICE\t= 0,\n      BUSY_LAMP_OFF\t= 0,\n"
                  "      ABORT_REQUEST\t= 0,\n      PAUSE_REQUEST\t= 0;\n",
                  "DEFAULT_GROUP\t= 1,*,*,*,*;\n",
                  "CONTROL_CODE\t= 00000000 00000000;\n", "/MN\n");
  for (size_t i = 0; i < mn.size(); ++i) {
    absl::StrAppend(&out, absl::StrFormat("%4d:  %s ;\n", i + 1, mn[i]));
  }
  absl::StrAppend(&out, "/POS\n/END\n");
  return out;
}

ImportResult ImportFanuc(std::string_view text, std::string_view file_name) {
  ImportResult result;
  const std::string file(file_name);
  auto error = [&](int line, std::string message) {
    result.errors.push_back({file, line, std::move(message)});
  };
  std::map<int, Register> registers;
  std::map<int, std::string> names;  // from "!UTOOL[n] name" remarks
  std::map<int, size_t> tool_index;  // UTOOL number -> index in tools
  const std::vector<std::string_view> lines = SplitLines(text);
  for (size_t i = 0; i < lines.size(); ++i) {
    const int line_number = static_cast<int>(i) + 1;
    std::string_view line = Trim(lines[i]);
    // An optional listing line number: "  12:".
    size_t digits = 0;
    while (digits < line.size() &&
           std::isdigit(static_cast<unsigned char>(line[digits]))) {
      ++digits;
    }
    if (digits > 0 && digits < line.size() && line[digits] == ':') {
      line = Trim(line.substr(digits + 1));
    }
    if (line.empty() || line[0] == '/') continue;
    const bool has_semicolon = line.back() == ';';
    if (has_semicolon) line = Trim(line.substr(0, line.size() - 1));
    if (line.empty()) continue;
    if (line[0] == '!') {
      std::string_view remark = Trim(line.substr(1));
      if (StartsWithIgnoreCase(remark, "UTOOL[")) {
        const size_t close = remark.find(']');
        int n = 0;
        if (close != std::string_view::npos &&
            ParseInt(Trim(remark.substr(6, close - 6)), &n)) {
          names[n] = std::string(Trim(remark.substr(close + 1)));
        }
      }
      continue;
    }
    std::string_view rest = line;
    PrRef pr;
    std::string pr_error;
    if (TakePr(&rest, &pr, &pr_error)) {
      if (!pr_error.empty()) {
        error(line_number, pr_error);
        continue;
      }
      if (rest.empty() || rest[0] != '=') continue;  // not an assignment
      const std::string what =
          pr.element ? absl::StrCat("PR[", pr.reg, ",", *pr.element, "]")
                     : absl::StrCat("PR[", pr.reg, "]");
      std::string_view value = Trim(rest.substr(1));
      Register& reg = registers[pr.reg];
      if (!pr.element) {
        // PR[r]=LPOS-LPOS zeroes the register; any other whole-register
        // value is not known here.
        std::string compact;
        for (char c : value) {
          if (c != ' ') compact += c;
        }
        const bool zero = EqualsIgnoreCase(compact, "LPOS-LPOS");
        for (int k = 0; k < 6; ++k) {
          reg.values[k] = zero ? std::optional<double>(0.0) : std::nullopt;
          reg.lines[k] = line_number;
        }
        continue;
      }
      if (*pr.element > 6) continue;  // configuration / extended axes
      const int k = *pr.element - 1;
      reg.lines[k] = line_number;
      reg.values[k].reset();
      if (value.empty()) {
        error(line_number,
              what +
                  ": no value (the line is truncated or split across "
                  "lines)");
        continue;
      }
      if (!has_semicolon) {
        error(line_number, what +
                               ": the line does not end with ';' (a TP "
                               "line is one instruction)");
        continue;
      }
      double v = 0.0;
      if (!ParseNumber(value, &v)) {
        error(line_number, absl::StrCat(what, " (", kElementNames[k], ") is '",
                                        Quote(value), "', not a number"));
        continue;
      }
      reg.values[k] = v;
      continue;
    }
    if (!StartsWithIgnoreCase(line, "UTOOL[")) continue;
    const size_t close = line.find(']');
    int n = 0;
    if (close == std::string_view::npos ||
        !ParseInt(Trim(line.substr(6, close - 6)), &n) || n < 1) {
      error(line_number, absl::StrCat("'", Quote(line),
                                      "': not a tool frame number UTOOL[n]"));
      continue;
    }
    const std::string what = absl::StrCat("UTOOL[", n, "]");
    rest = Trim(line.substr(close + 1));
    if (rest.empty() || rest[0] != '=') continue;
    rest = Trim(rest.substr(1));
    const std::string_view value_text = rest;
    PrRef source;
    if (!TakePr(&rest, &source, &pr_error) || !pr_error.empty() ||
        source.element || !rest.empty()) {
      error(line_number, absl::StrCat(what, ": the value '", Quote(value_text),
                                      "' is not a position register PR[r]"));
      continue;
    }
    if (!has_semicolon) {
      error(line_number, what + ": the line does not end with ';'");
      continue;
    }
    const Register& reg = registers[source.reg];
    bool complete = true;
    double v[6];
    for (int k = 0; k < 6 && complete; ++k) {
      if (!reg.values[k].has_value()) {
        complete = false;
        error(line_number,
              reg.lines[k] == 0
                  ? absl::StrFormat("%s=PR[%d]: PR[%d,%d] (%s) is not set "
                                    "before this line",
                                    what, source.reg, source.reg, k + 1,
                                    kElementNames[k])
                  : absl::StrFormat("%s=PR[%d]: PR[%d,%d] (%s) has no "
                                    "number (line %d)",
                                    what, source.reg, source.reg, k + 1,
                                    kElementNames[k], reg.lines[k]));
      } else {
        v[k] = *reg.values[k];
      }
    }
    if (!complete) continue;
    if (v[0] == 0 && v[1] == 0 && v[2] == 0 && v[3] == 0 && v[4] == 0 &&
        v[5] == 0) {
      result.skipped.push_back(
          {file, line_number, what + ": unused tool frame (all zero)"});
      continue;
    }
    Eigen::Matrix3d rotation;
    std::string rotation_error;
    if (!RotationFromFanucWpr(v[3], v[4], v[5], &rotation, &rotation_error)) {
      error(line_number, what + ": " + rotation_error);
      continue;
    }
    ToolData tool;
    tool.number = n;
    auto name = names.find(n);
    tool.name = name != names.end() && !name->second.empty()
                    ? name->second
                    : absl::StrCat("tool", n);
    tool.tcp_mm = Eigen::Vector3d(v[0], v[1], v[2]);
    tool.flange_from_tool = Eigen::Quaterniond(rotation).normalized();
    tool.orientation_taught = v[3] != 0 || v[4] != 0 || v[5] != 0;
    if (!FiniteFrame(tool)) {
      error(line_number, what +
                             ": the frame is not finite (a value is too large "
                             "to be a tool frame)");
      continue;
    }
    tool.source.log_file =
        absl::StrCat(std::string(file_name), ":", line_number);
    // The last assignment of a UTOOL is the one that stays.
    if (auto it = tool_index.find(n); it != tool_index.end()) {
      result.tools[it->second] = std::move(tool);
    } else {
      tool_index[n] = result.tools.size();
      result.tools.push_back(std::move(tool));
    }
  }
  return result;
}

}  // namespace controllers
}  // namespace tcpcal
