#include "controllers/text.h"

#include <cctype>
#include <charconv>
#include <cmath>
#include <set>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace tcpcal {
namespace controllers {

std::string FormatFixed(double value, int decimals) {
  std::string text = absl::StrFormat("%.*f", decimals, value);
  // A value that rounds to zero prints as 0, not -0.
  if (text[0] == '-' && text.find_first_not_of("-0.") == std::string::npos) {
    text.erase(0, 1);
  }
  return text;
}

std::string FormatShort(double value, int decimals) {
  std::string text = FormatFixed(value, decimals);
  if (text.find('.') != std::string::npos) {
    while (text.back() == '0') text.pop_back();
    if (text.back() == '.') text.pop_back();
  }
  return text;
}

bool ParseNumber(std::string_view token, double* value) {
  if (token.empty()) return false;
  if (token[0] == '+') token.remove_prefix(1);
  if (token.empty() || token[0] == '+' || token[0] == ' ') return false;
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, *value);
  return ec == std::errc() && ptr == end && std::isfinite(*value);
}

bool ParseInt(std::string_view token, int* value) {
  if (token.empty()) return false;
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, *value);
  return ec == std::errc() && ptr == end;
}

std::string_view Trim(std::string_view text) {
  const auto first = text.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = text.find_last_not_of(" \t\r\n");
  return text.substr(first, last - first + 1);
}

bool EqualsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    if (std::toupper(static_cast<unsigned char>(a[i])) !=
        std::toupper(static_cast<unsigned char>(b[i]))) {
      return false;
    }
  }
  return true;
}

bool StartsWithIgnoreCase(std::string_view text, std::string_view prefix) {
  return text.size() >= prefix.size() &&
         EqualsIgnoreCase(text.substr(0, prefix.size()), prefix);
}

std::string ToUpper(std::string_view text) {
  std::string upper(text);
  for (char& c : upper) c = std::toupper(static_cast<unsigned char>(c));
  return upper;
}

std::string_view StripComment(std::string_view line, char comment) {
  bool in_string = false;
  for (size_t i = 0; i < line.size(); ++i) {
    if (line[i] == '"') in_string = !in_string;
    if (!in_string && line[i] == comment) return line.substr(0, i);
  }
  return line;
}

std::vector<std::string_view> SplitLines(std::string_view text) {
  std::vector<std::string_view> lines;
  size_t start = 0;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string_view::npos) {
      if (start < text.size()) lines.push_back(text.substr(start));
      break;
    }
    std::string_view line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back(line);
    start = end + 1;
  }
  return lines;
}

std::string CommentSafe(std::string_view text, std::string_view forbidden) {
  std::string safe(text);
  for (char& c : safe) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = ' ';
    if (forbidden.find(c) != std::string_view::npos) c = '_';
  }
  return safe;
}

std::string ProvenanceText(const Provenance& source) {
  std::vector<std::string> parts;
  if (!source.tool.empty())
    parts.push_back(absl::StrCat("tool '", source.tool, "'"));
  if (!source.robot.empty()) {
    parts.push_back(absl::StrCat("robot '", source.robot, "'"));
  }
  if (source.revision > 0) {
    parts.push_back(absl::StrCat("revision ", source.revision));
  }
  if (!source.log_file.empty()) parts.push_back("log " + source.log_file);
  if (!source.time.empty()) parts.push_back("calibrated " + source.time);
  if (source.rms_mm.has_value()) {
    parts.push_back(absl::StrFormat("RMS %.4f mm", *source.rms_mm));
  }
  if (parts.empty()) return "source not recorded";
  std::string text = parts[0];
  for (size_t i = 1; i < parts.size(); ++i)
    absl::StrAppend(&text, ", ", parts[i]);
  return text;
}

std::string Quote(std::string_view text) {
  if (text.size() > 40)
    return absl::StrCat(std::string(text.substr(0, 37)), "...");
  return std::string(text);
}

absl::StatusOr<std::vector<ToolData>> NumberTools(
    const std::vector<ToolData>& tools, int min_number, int max_number,
    std::string_view controller_slot) {
  std::vector<ToolData> numbered = tools;
  std::set<int> used;
  for (size_t i = 0; i < numbered.size(); ++i) {
    ToolData& tool = numbered[i];
    if (tool.number == 0) tool.number = static_cast<int>(i) + 1;
    if (tool.number < min_number || tool.number > max_number) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "tool %d ('%s'): number %d is outside %s[%d..%d]; give a number "
          "in that range",
          i + 1, tool.source.tool, tool.number, controller_slot, min_number,
          max_number));
    }
    if (!used.insert(tool.number).second) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "tool %d ('%s'): %s[%d] is already taken by an earlier tool; give "
          "each tool its own number",
          i + 1, tool.source.tool, controller_slot, tool.number));
    }
  }
  return numbered;
}

bool FiniteFrame(const ToolData& tool) {
  return tool.tcp_mm.allFinite() && tool.flange_from_tool.coeffs().allFinite();
}

absl::Status CheckFinite(const ToolData& tool, int index) {
  const std::string which =
      absl::StrFormat("tool %d ('%s')", index + 1,
                      tool.source.tool.empty() ? tool.name : tool.source.tool);
  if (!tool.tcp_mm.allFinite()) {
    return absl::InvalidArgumentError(which + ": the TCP is not finite");
  }
  const double norm = tool.flange_from_tool.coeffs().norm();
  if (!tool.flange_from_tool.coeffs().allFinite() ||
      std::abs(norm - 1.0) > 1e-6) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s: the rotation is not a unit quaternion (norm %g)", which, norm));
  }
  if (tool.load.has_value() &&
      (!std::isfinite(tool.load->mass_kg) || !tool.load->cog_mm.allFinite())) {
    return absl::InvalidArgumentError(which + ": the load is not finite");
  }
  return absl::OkStatus();
}

}  // namespace controllers
}  // namespace tcpcal
