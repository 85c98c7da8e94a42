#include "cli/output.h"

#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "engine/batch.h"

namespace tcpcal {

std::string ToJson(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.add_whitespace = true;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = true;
  std::string json;
  const auto status =
      google::protobuf::util::MessageToJsonString(message, &json, options);
  if (!status.ok()) {
    // Only non-UTF-8 strings can fail here; say so rather than print junk.
    return absl::StrCat("{\"error\": \"cannot print JSON: ",
                        std::string(status.message()), "\"}\n");
  }
  if (json.empty() || json.back() != '\n') json += '\n';
  return json;
}

std::string BatchToJson(const v1::BatchResponse& response, int threads) {
  // Below this, one call is as fast and certainly the same.
  constexpr int kParallelFrom = 64;
  const int count = response.results_size();
  if (count < kParallelFrom) return ToJson(response);
  std::vector<std::string> parts(count);
  BatchOptions options;
  options.threads = threads;
  ParallelFor(count, options, [&](int i) {
    // {"results": [...]} nests each result two levels deep: protobuf
    // indents one space a level, so its lines get two more.
    const std::string alone = ToJson(response.results(i));
    std::string& part = parts[i];
    part.reserve(alone.size() + alone.size() / 16);
    size_t start = 0;
    while (start < alone.size()) {
      size_t end = alone.find('\n', start);
      if (end == std::string::npos) end = alone.size();
      if (end > start)
        absl::StrAppend(&part, "  ", alone.substr(start, end - start));
      start = end + 1;
      if (start < alone.size()) part += '\n';
    }
  });
  size_t size = 32;
  for (const std::string& part : parts) size += part.size() + 2;
  std::string json;
  json.reserve(size);
  json += "{\n \"results\": [\n";
  for (int i = 0; i < count; ++i) {
    json += parts[i];
    json += i + 1 < count ? ",\n" : "\n";
  }
  json += " ]\n}\n";
  return json;
}

namespace {

// The tool frames of the results that have one, as a second table.
void AppendFrameTable(const v1::BatchResponse& response, int rw, int tw,
                      std::string* out) {
  bool any = false;
  for (const v1::Result& r : response.results()) any |= r.has_tool_frame();
  if (!any) return;
  absl::StrAppendFormat(out,
                        "\n%-*s  %-*s  %-15s %10s %10s %10s  %7s %7s %7s\n", rw,
                        "robot", tw, "tool", "frame", "A [deg]", "B [deg]",
                        "C [deg]", "sd rx", "sd ry", "sd rz");
  for (const v1::Result& r : response.results()) {
    if (!r.has_tool_frame()) continue;
    const v1::ToolFrame& f = r.tool_frame();
    absl::StrAppendFormat(out, "%-*s  %-*s  %-15s ", rw, r.robot(), tw,
                          r.tool(), StatusName(f.status()));
    if (!f.has_rotation()) {
      absl::StrAppendFormat(out, "%10s %10s %10s  %7s %7s %7s\n", "-", "-", "-",
                            "-", "-", "-");
      continue;
    }
    absl::StrAppendFormat(out, "%10.4f %10.4f %10.4f  ", f.kuka_abc().a(),
                          f.kuka_abc().b(), f.kuka_abc().c());
    if (f.rotation_stddev_deg_size() == 3) {
      std::string sd[3];
      for (int k = 0; k < 3; ++k) {
        bool free = false;
        for (const v1::Vector3& u : f.unobservable_rotation_axes()) {
          const double c[3] = {u.x(), u.y(), u.z()};
          free |= std::abs(c[k]) > 0.999;
        }
        sd[k] =
            free ? "free" : absl::StrFormat("%.4f", f.rotation_stddev_deg(k));
      }
      absl::StrAppendFormat(out, "%7s %7s %7s\n", sd[0], sd[1], sd[2]);
    } else {
      absl::StrAppendFormat(out, "%7s %7s %7s\n", "-", "-", "-");
    }
  }
  *out +=
      "(frame: the rotation flange -> tool as KUKA A, B, C; sd rx/ry/rz: "
      "standard deviation of the rotation about the tool's x, y, z axes, "
      "degrees; free: not determined, fixed by the convention)\n";
}

}  // namespace

std::string ToTable(const v1::BatchResponse& response) {
  std::string out;
  size_t robot_width = 5, tool_width = 4;
  for (const v1::Result& r : response.results()) {
    robot_width = std::max(robot_width, r.robot().size());
    tool_width = std::max(tool_width, r.tool().size());
  }
  const int rw = static_cast<int>(robot_width);
  const int tw = static_cast<int>(tool_width);
  absl::StrAppendFormat(
      &out, "%-*s  %-*s  %-15s %10s %10s %10s  %7s %7s %7s  %7s %7s %5s %5s\n",
      rw, "robot", tw, "tool", "status", "x [mm]", "y [mm]", "z [mm]", "sd x",
      "sd y", "sd z", "rms", "max", "poses", "outl");
  for (const v1::Result& r : response.results()) {
    absl::StrAppendFormat(&out, "%-*s  %-*s  %-15s ", rw, r.robot(), tw,
                          r.tool(), StatusName(r.status()));
    if (r.status() == v1::STATUS_OK) {
      absl::StrAppendFormat(&out, "%10.4f %10.4f %10.4f  ", r.tcp().x(),
                            r.tcp().y(), r.tcp().z());
      if (r.tcp_covariance_size() == 9) {
        absl::StrAppendFormat(&out, "%7.4f %7.4f %7.4f  ",
                              r.tcp_stddev_mm().x(), r.tcp_stddev_mm().y(),
                              r.tcp_stddev_mm().z());
      } else {
        absl::StrAppendFormat(&out, "%7s %7s %7s  ", "-", "-", "-");
      }
      absl::StrAppendFormat(&out, "%7.4f %7.4f %5d %5d\n", r.rms_residual_mm(),
                            r.max_residual_mm(), r.pose_count(),
                            r.outliers_size());
    } else {
      absl::StrAppendFormat(
          &out, "%10s %10s %10s  %7s %7s %7s  %7s %7s %5d %5s\n", "-", "-", "-",
          "-", "-", "-", "-", "-", r.pose_count(), "-");
    }
  }
  out +=
      "(sd: standard deviation from the covariance; rms / max: RMS and "
      "maximum 3D tip miss over the inlier poses; outl: poses flagged as "
      "outliers)\n";
  AppendFrameTable(response, rw, tw, &out);
  for (const v1::Result& r : response.results()) {
    const std::string who = r.robot().empty() && r.tool().empty()
                                ? r.source()
                                : absl::StrCat(r.robot(), "/", r.tool());
    const bool say_frame =
        r.has_tool_frame() &&
        (r.tool_frame().status() != v1::STATUS_OK ||
         r.tool_frame().unobservable_rotation_axes_size() > 0);
    const bool say_message = r.status() != v1::STATUS_OK ||
                             r.warnings_size() > 0 || r.outliers_size() > 0 ||
                             r.group_estimates_size() > 0 || say_frame;
    if (!say_message) continue;
    absl::StrAppendFormat(&out, "\n%s: %s: %s\n", who, StatusName(r.status()),
                          r.message());
    for (const std::string& w : r.warnings()) {
      absl::StrAppendFormat(&out, "  warning: %s\n", w);
    }
    if (say_frame) {
      absl::StrAppendFormat(&out, "  tool frame: %s: %s\n",
                            StatusName(r.tool_frame().status()),
                            r.tool_frame().message());
      for (const v1::Vector3& u : r.tool_frame().unobservable_rotation_axes()) {
        absl::StrAppendFormat(
            &out,
            "  rotation not determined about (%.4f, %.4f, %.4f) (tool "
            "frame)\n",
            u.x(), u.y(), u.z());
      }
    }
    if (r.outliers_size() > 0) {
      std::string list;
      for (int i = 0; i < r.outliers_size(); ++i) {
        absl::StrAppend(&list, i ? ", " : "", r.outliers(i));
      }
      absl::StrAppendFormat(&out, "  outlier poses: %s\n", list);
    }
    if (r.group_estimates_size() > 0) {
      for (const v1::GroupEstimate& g : r.group_estimates()) {
        if (g.observable()) {
          absl::StrAppendFormat(
              &out, "  group %d alone (%d poses): %.4f %.4f %.4f\n", g.group(),
              g.pose_count(), g.tcp().x(), g.tcp().y(), g.tcp().z());
        } else {
          absl::StrAppendFormat(&out,
                                "  group %d alone (%d poses): not determined\n",
                                g.group(), g.pose_count());
        }
      }
      absl::StrAppendFormat(&out,
                            "  spread of the group estimates: %.4f mm RMS\n",
                            r.group_spread_mm());
    }
  }
  return out;
}

}  // namespace tcpcal
