#include "controllers/kuka.h"

#include <cmath>
#include <map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "controllers/conventions.h"
#include "controllers/text.h"
#include "solver/rotation.h"

namespace tcpcal {
namespace controllers {
namespace {

// Digits after the point: 0.00005 mm and 0.00005 degree of rounding, far
// inside 0.001 (KRL's REAL is a float: 7 significant digits).
constexpr int kDecimals = 4;

// Skips an optional leading keyword (case-insensitive) and the blanks after.
bool SkipKeyword(std::string_view* text, std::string_view keyword) {
  if (!StartsWithIgnoreCase(*text, keyword)) return false;
  const std::string_view rest = text->substr(keyword.size());
  if (!rest.empty() && rest[0] != ' ' && rest[0] != '\t') return false;
  *text = Trim(rest);
  return true;
}

// "NAME[" ... "]": the inside of the brackets, and *text after them.
bool TakeIndex(std::string_view* text, std::string_view name,
               std::string_view* inside) {
  if (!StartsWithIgnoreCase(*text, name)) return false;
  std::string_view rest = Trim(text->substr(name.size()));
  if (rest.empty() || rest[0] != '[') return false;
  const size_t close = rest.find(']');
  if (close == std::string_view::npos) return false;
  *inside = Trim(rest.substr(1, close - 1));
  *text = Trim(rest.substr(close + 1));
  return true;
}

struct KukaTool {
  int line = 0;
  ToolData tool;
};

class KukaReader {
 public:
  KukaReader(std::string_view file_name, ImportResult* result)
      : file_(file_name), result_(result) {}

  void Line(int line_number, std::string_view raw) {
    std::string_view line = Trim(StripComment(raw, ';'));
    if (line.empty()) return;
    if (SkipKeyword(&line, "DECL")) {
      SkipKeyword(&line, "GLOBAL");
      if (!SkipKeyword(&line, "FRAME")) SkipKeyword(&line, "CHAR");
    } else {
      SkipKeyword(&line, "GLOBAL");
    }
    if (!line.empty() && line[0] == '$') line.remove_prefix(1);
    std::string_view index;
    std::string_view rest = line;
    if (TakeIndex(&rest, "TOOL_DATA", &index)) {
      ToolDataLine(line_number, index, rest);
    } else if (TakeIndex(&rest, "TOOL_NAME", &index)) {
      ToolNameLine(line_number, index, rest);
    }
  }

  void Finish() {
    for (auto& [number, entry] : tools_) {
      auto name = names_.find(number);
      std::string tool_name =
          name == names_.end() ? "" : std::string(Trim(name->second));
      entry.tool.name =
          tool_name.empty() ? absl::StrCat("tool", number) : tool_name;
    }
    // File order.
    std::multimap<int, ToolData> by_line;
    for (auto& [number, entry] : tools_) {
      by_line.emplace(entry.line, std::move(entry.tool));
    }
    for (auto& [line, tool] : by_line)
      result_->tools.push_back(std::move(tool));
  }

 private:
  void Error(int line, std::string message) {
    result_->errors.push_back({std::string(file_), line, std::move(message)});
  }

  void ToolDataLine(int line, std::string_view index_text,
                    std::string_view rest) {
    if (rest.empty()) return;  // DECL FRAME TOOL_DATA[16]: the array
    int number = 0;
    if (!ParseInt(index_text, &number) || number < 1) {
      Error(line,
            absl::StrCat("TOOL_DATA[", Quote(index_text),
                         "]: the index is not a tool number (1, 2, ...)"));
      return;
    }
    const std::string what = absl::StrCat("TOOL_DATA[", number, "]");
    if (rest[0] != '=') {
      Error(line, what + ": expected '=' after the index");
      return;
    }
    rest = Trim(rest.substr(1));
    if (rest.empty() || rest[0] != '{') {
      Error(line, what +
                      ": the value is not a literal frame {X x,Y y,Z z,A "
                      "a,B b,C c}");
      return;
    }
    const size_t close = rest.find('}');
    if (close == std::string_view::npos) {
      Error(line, what +
                      ": the frame has no closing '}' on this line (a KRL "
                      "declaration is one line: the declaration is "
                      "truncated or split across lines)");
      return;
    }
    if (!Trim(rest.substr(close + 1)).empty()) {
      Error(line, absl::StrCat(what, ": unexpected text after the frame: '",
                               Quote(Trim(rest.substr(close + 1))), "'"));
      return;
    }
    std::string_view body = Trim(rest.substr(1, close - 1));
    if (StartsWithIgnoreCase(body, "FRAME")) {
      std::string_view after = Trim(body.substr(5));
      if (!after.empty() && after[0] == ':') body = Trim(after.substr(1));
    }
    constexpr char kFields[] = "XYZABC";
    double values[6] = {0, 0, 0, 0, 0, 0};
    bool seen[6] = {false, false, false, false, false, false};
    size_t start = 0;
    while (start <= body.size()) {
      size_t comma = body.find(',', start);
      if (comma == std::string_view::npos) comma = body.size();
      const std::string_view item = Trim(body.substr(start, comma - start));
      start = comma + 1;
      if (item.empty()) {
        Error(line, what +
                        ": an empty field (two commas, or a comma at an "
                        "end)");
        return;
      }
      const size_t blank = item.find_first_of(" \t");
      const std::string_view field = item.substr(0, blank);
      const std::string_view value =
          blank == std::string_view::npos ? "" : Trim(item.substr(blank));
      const std::string upper = ToUpper(field);
      const size_t k = upper.size() == 1
                           ? std::string_view(kFields).find(upper[0])
                           : std::string_view::npos;
      if (k == std::string_view::npos) {
        Error(line, absl::StrCat(what, ": field '", Quote(field),
                                 "' is not one of X, Y, Z, A, B, C"));
        return;
      }
      if (seen[k]) {
        Error(line, absl::StrCat(what, ": ", upper, " is given twice"));
        return;
      }
      if (value.empty()) {
        Error(line, absl::StrCat(what, ": ", upper, " has no value"));
        return;
      }
      if (!ParseNumber(value, &values[k])) {
        Error(line, absl::StrCat(what, ": ", upper, " is '", Quote(value),
                                 "', not a number"));
        return;
      }
      seen[k] = true;
      if (comma == body.size()) break;
    }
    for (int k = 0; k < 6; ++k) {
      if (!seen[k]) {
        Error(line, absl::StrCat(what, ": ", std::string(1, kFields[k]),
                                 " is missing (a tool frame needs X, Y, Z, A, "
                                 "B, C)"));
        return;
      }
    }
    if (auto it = tools_.find(number); it != tools_.end()) {
      Error(line, absl::StrCat(what, " is declared again (first at line ",
                               it->second.line, "); the first is kept"));
      return;
    }
    bool all_zero = true;
    for (double v : values) all_zero = all_zero && v == 0.0;
    if (all_zero) {
      result_->skipped.push_back(
          {std::string(file_), line, what + ": unused tool slot (all zero)"});
      return;
    }
    Eigen::Matrix3d rotation;
    std::string error;
    // Finite values cannot fail; kept for the contract of the conversion.
    if (!RotationFromKukaAbc(values[3], values[4], values[5], &rotation,
                             &error)) {
      Error(line, absl::StrCat(what, ": ", error));
      return;
    }
    KukaTool entry;
    entry.line = line;
    entry.tool.number = number;
    entry.tool.tcp_mm = Eigen::Vector3d(values[0], values[1], values[2]);
    entry.tool.flange_from_tool = Eigen::Quaterniond(rotation).normalized();
    entry.tool.orientation_taught =
        values[3] != 0.0 || values[4] != 0.0 || values[5] != 0.0;
    if (!FiniteFrame(entry.tool)) {
      Error(line, what +
                      ": the frame is not finite (a value is too large to be a "
                      "tool frame)");
      return;
    }
    entry.tool.source.log_file = absl::StrCat(std::string(file_), ":", line);
    tools_.emplace(number, std::move(entry));
  }

  void ToolNameLine(int line, std::string_view index_text,
                    std::string_view rest) {
    // TOOL_NAME[n,]="name": the index is "n," (the second dimension open).
    std::string_view n = index_text;
    if (rest.empty()) return;  // DECL CHAR TOOL_NAME[16,24]: the array
    if (!n.empty() && n.back() == ',') n = Trim(n.substr(0, n.size() - 1));
    int number = 0;
    if (!ParseInt(n, &number) || number < 1) {
      Error(line,
            absl::StrCat("TOOL_NAME[", Quote(index_text),
                         "]: the index is not a tool number (1, 2, ...)"));
      return;
    }
    const std::string what = absl::StrCat("TOOL_NAME[", number, ",]");
    if (rest[0] != '=') {
      Error(line, what + ": expected '=' after the index");
      return;
    }
    rest = Trim(rest.substr(1));
    if (rest.size() < 2 || rest[0] != '"' ||
        rest.find('"', 1) != rest.size() - 1) {
      Error(line, what + ": the name is not one quoted string (\"...\")");
      return;
    }
    names_[number] = std::string(rest.substr(1, rest.size() - 2));
  }

  std::string_view file_;
  ImportResult* result_;
  std::map<int, KukaTool> tools_;
  std::map<int, std::string> names_;
};

}  // namespace

absl::StatusOr<std::string> ExportKuka(const std::vector<ToolData>& tools,
                                       const ExportOptions& options) {
  absl::StatusOr<std::vector<ToolData>> numbered =
      NumberTools(tools, 1, kKukaMaxTools, "TOOL_DATA");
  if (!numbered.ok()) return numbered.status();
  std::string out = "; tcpcal tool data for KUKA KR C ($config.dat)";
  if (!options.generated_at.empty()) {
    absl::StrAppend(&out, ", exported ", options.generated_at);
  }
  absl::StrAppend(&out,
                  "\n; X, Y, Z: TCP in the flange frame, mm; A, B, C: degrees, "
                  "R = Rz(A) Ry(B) Rx(C)\n");
  for (size_t i = 0; i < numbered->size(); ++i) {
    const ToolData& tool = (*numbered)[i];
    if (absl::Status s = CheckFinite(tool, static_cast<int>(i)); !s.ok()) {
      return s;
    }
    const std::string name = LegalName(
        Controller::kKuka, tool.name.empty() ? tool.source.tool : tool.name,
        tool.number);
    absl::StrAppend(&out, "; TOOL_DATA[", tool.number, "] ",
                    CommentSafe(name, ""), ": ",
                    CommentSafe(ProvenanceText(tool.source), ""), "\n");
    EulerZyxDeg abc;
    if (tool.orientation_taught) {
      abc = EulerZyxDegFromRotation(tool.flange_from_tool.toRotationMatrix());
      const Eigen::Matrix3d r = tool.flange_from_tool.toRotationMatrix();
      if (std::hypot(r(0, 0), r(1, 0)) <= kEulerSingularCosine) {
        absl::StrAppend(&out, "; B = ", FormatFixed(abc.y, 0),
                        ": A and C turn about one axis, C is set to 0\n");
      }
    } else {
      absl::StrAppend(&out,
                      "; orientation not calibrated: A, B, C are the flange's "
                      "(0, 0, 0)\n");
    }
    absl::StrAppend(&out, "TOOL_DATA[", tool.number, "]={X ",
                    FormatFixed(tool.tcp_mm.x(), kDecimals), ",Y ",
                    FormatFixed(tool.tcp_mm.y(), kDecimals), ",Z ",
                    FormatFixed(tool.tcp_mm.z(), kDecimals), ",A ",
                    FormatFixed(abc.z, kDecimals), ",B ",
                    FormatFixed(abc.y, kDecimals), ",C ",
                    FormatFixed(abc.x, kDecimals), "}\n");
    absl::StrAppend(&out, "TOOL_NAME[", tool.number, ",]=\"", name, "\"\n");
  }
  return out;
}

ImportResult ImportKuka(std::string_view text, std::string_view file_name) {
  ImportResult result;
  KukaReader reader(file_name, &result);
  const std::vector<std::string_view> lines = SplitLines(text);
  for (size_t i = 0; i < lines.size(); ++i) {
    reader.Line(static_cast<int>(i) + 1, lines[i]);
  }
  reader.Finish();
  return result;
}

}  // namespace controllers
}  // namespace tcpcal
