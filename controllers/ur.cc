#include "controllers/ur.h"

#include <cctype>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "controllers/conventions.h"
#include "controllers/text.h"
#include "solver/rotation.h"

namespace tcpcal {
namespace controllers {
namespace {

// Metres and radians to 1e-7: 0.0001 mm and 0.00001 degree of rounding.
constexpr int kDecimals = 7;
constexpr const char* kPoseNames[] = {"x", "y", "z", "rx", "ry", "rz"};

}  // namespace

absl::StatusOr<std::string> ExportUr(const std::vector<ToolData>& tools,
                                     const ExportOptions& options) {
  std::string out = "# tcpcal tool data for Universal Robots (URScript)";
  if (!options.generated_at.empty()) {
    absl::StrAppend(&out, ", exported ", options.generated_at);
  }
  absl::StrAppend(&out,
                  "\n# set_tcp(p[x, y, z, rx, ry, rz]): TCP in the tool flange "
                  "frame, m; rotation vector, rad\n");
  if (tools.size() > 1) {
    absl::StrAppend(&out,
                    "# each set_tcp replaces the active TCP: run the one of "
                    "the tool in use\n");
  }
  std::set<std::string> names;
  for (size_t i = 0; i < tools.size(); ++i) {
    const ToolData& tool = tools[i];
    if (absl::Status s = CheckFinite(tool, static_cast<int>(i)); !s.ok()) {
      return s;
    }
    const int number = tool.number > 0 ? tool.number : static_cast<int>(i) + 1;
    const std::string name =
        LegalName(Controller::kUr,
                  tool.name.empty() ? tool.source.tool : tool.name, number);
    if (options.ur_tcp_name && !names.insert(name).second) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "tool %d ('%s'): an earlier tool has the same TCP name; give each "
          "tool its own name (--name)",
          i + 1, name));
    }
    absl::StrAppend(&out, "# tcp ", number, ": ", name, "\n# ",
                    CommentSafe(ProvenanceText(tool.source), ""), "\n");
    Eigen::Vector3d rotation_vector = Eigen::Vector3d::Zero();
    if (tool.orientation_taught) {
      rotation_vector =
          RotationVectorFromRotation(tool.flange_from_tool.toRotationMatrix());
    } else {
      absl::StrAppend(&out,
                      "# orientation not calibrated: the rotation is the "
                      "flange's (0, 0, 0)\n");
    }
    const Eigen::Vector3d tcp_m = tool.tcp_mm / 1000.0;
    const auto f = [](double v) { return FormatShort(v, kDecimals); };
    absl::StrAppend(&out, "set_tcp(p[", f(tcp_m.x()), ", ", f(tcp_m.y()), ", ",
                    f(tcp_m.z()), ", ", f(rotation_vector.x()), ", ",
                    f(rotation_vector.y()), ", ", f(rotation_vector.z()), "]");
    if (options.ur_tcp_name) absl::StrAppend(&out, ", \"", name, "\"");
    absl::StrAppend(&out, ")\n");
  }
  return out;
}

ImportResult ImportUr(std::string_view text, std::string_view file_name) {
  ImportResult result;
  const std::string file(file_name);
  auto error = [&](int line, std::string message) {
    result.errors.push_back({file, line, std::move(message)});
  };
  std::string pending_name;  // from "# tcp N: NAME" on the line before
  int count = 0;
  const std::vector<std::string_view> lines = SplitLines(text);
  for (size_t i = 0; i < lines.size(); ++i) {
    const int line_number = static_cast<int>(i) + 1;
    const std::string_view raw = Trim(lines[i]);
    if (!raw.empty() && raw[0] == '#') {
      std::string_view comment = Trim(raw.substr(1));
      if (StartsWithIgnoreCase(comment, "tcp ")) {
        const size_t colon = comment.find(':');
        int n = 0;
        if (colon != std::string_view::npos &&
            ParseInt(Trim(comment.substr(4, colon - 4)), &n)) {
          pending_name = std::string(Trim(comment.substr(colon + 1)));
        }
      }
      continue;
    }
    std::string_view line = StripComment(raw, '#');
    size_t at = 0;
    bool any = false;
    while ((at = line.find("set_tcp", at)) != std::string_view::npos) {
      // Not a part of a longer name (get_set_tcp...).
      const bool word_start =
          at == 0 || !(std::isalnum(static_cast<unsigned char>(line[at - 1])) ||
                       line[at - 1] == '_');
      std::string_view rest = Trim(line.substr(at + 7));
      at += 7;
      if (!word_start || rest.empty() || rest[0] != '(') continue;
      any = true;
      const size_t close = rest.find(')');
      if (close == std::string_view::npos) {
        error(line_number,
              "set_tcp: no closing ')' on this line (the call "
              "is truncated or split across lines)");
        continue;
      }
      std::string_view args = Trim(rest.substr(1, close - 1));
      if (!StartsWithIgnoreCase(args, "p[")) {
        error(line_number,
              absl::StrCat("set_tcp(", Quote(args),
                           "): the argument is not a literal pose p[x, y, z, "
                           "rx, ry, rz]"));
        continue;
      }
      const size_t bracket = args.find(']');
      if (bracket == std::string_view::npos) {
        error(line_number, "set_tcp: the pose has no closing ']'");
        continue;
      }
      std::vector<std::string_view> items;
      const std::string_view pose = args.substr(2, bracket - 2);
      for (size_t from = 0;;) {
        const size_t comma = pose.find(',', from);
        items.push_back(pose.substr(from, comma - from));
        if (comma == std::string_view::npos) break;
        from = comma + 1;
      }
      if (items.size() != 6) {
        error(line_number,
              absl::StrFormat("set_tcp: the pose has %d values, not 6 (x, y, "
                              "z in m, rx, ry, rz in rad)",
                              items.size()));
        continue;
      }
      double v[6];
      bool ok = true;
      for (int k = 0; k < 6 && ok; ++k) {
        const std::string_view item = Trim(items[k]);
        if (!ParseNumber(item, &v[k])) {
          error(line_number, absl::StrCat("set_tcp: ", kPoseNames[k], " is '",
                                          Quote(item), "', not a number"));
          ok = false;
        }
      }
      if (!ok) continue;
      std::string name;
      std::string_view tail = Trim(args.substr(bracket + 1));
      if (!tail.empty()) {
        if (tail[0] == ',') tail = Trim(tail.substr(1));
        if (StartsWithIgnoreCase(tail, "tcp_name")) {
          tail = Trim(tail.substr(8));
          if (!tail.empty() && tail[0] == '=') tail = Trim(tail.substr(1));
        }
        if (tail.size() >= 2 && tail.front() == '"' && tail.back() == '"') {
          name = std::string(tail.substr(1, tail.size() - 2));
        } else {
          error(line_number, absl::StrCat("set_tcp: the name '", Quote(tail),
                                          "' is not a quoted string"));
          continue;
        }
      }
      if (name.empty()) name = pending_name;
      ++count;
      if (v[0] == 0 && v[1] == 0 && v[2] == 0 && v[3] == 0 && v[4] == 0 &&
          v[5] == 0) {
        result.skipped.push_back(
            {file, line_number, "set_tcp: the flange itself (all zero)"});
        continue;
      }
      Eigen::Matrix3d rotation;
      std::string rotation_error;
      if (!RotationFromRotationVector(v[3], v[4], v[5], &rotation,
                                      &rotation_error)) {
        error(line_number, "set_tcp: " + rotation_error);
        continue;
      }
      ToolData tool;
      tool.number = count;
      tool.name = name.empty() ? absl::StrCat("tool", count) : name;
      tool.tcp_mm = Eigen::Vector3d(v[0], v[1], v[2]) * 1000.0;
      tool.flange_from_tool = Eigen::Quaterniond(rotation).normalized();
      tool.orientation_taught = v[3] != 0 || v[4] != 0 || v[5] != 0;
      if (!FiniteFrame(tool)) {
        error(line_number, std::string("set_tcp") +
                               ": the frame is not finite (a value is too "
                               "large to be a tool frame)");
        continue;
      }
      tool.source.log_file =
          absl::StrCat(std::string(file_name), ":", line_number);
      result.tools.push_back(std::move(tool));
    }
    if (any || !Trim(line).empty()) pending_name.clear();
  }
  return result;
}

}  // namespace controllers
}  // namespace tcpcal
