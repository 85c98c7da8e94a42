#include "cli/output.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "cli/json.h"
#include "cli/table.h"
#include "engine/batch.h"

namespace tcpcal {

std::string ToJson(const google::protobuf::Message& message) {
  std::string json;
  if (AppendJson(message, 0, &json)) {
    json += '\n';
    return json;
  }
  std::string error;
  json = ProtobufJson(message, &error);
  if (!error.empty()) {
    // Only non-UTF-8 strings can fail here; say so rather than print junk.
    return absl::StrCat("{\"error\": \"cannot print JSON: ", error, "\"}\n");
  }
  if (json.empty() || json.back() != '\n') json += '\n';
  return json;
}

namespace {

// Below this many results one thread is as fast.
constexpr int kParallelFrom = 1024;

}  // namespace

void PrintBatchJson(const v1::BatchResponse& response, int threads,
                    std::ostream& out) {
  if (response.results_size() < kParallelFrom && WriteJson(response, out)) {
    return;
  }
  const std::string json = BatchToJson(response, threads);
  out.write(json.data(), static_cast<std::streamsize>(json.size()));
}

std::string BatchToJson(const v1::BatchResponse& response, int threads) {
  // The pieces are put together as the JSON of a message whose only field
  // is `results`; should BatchResponse get another, the one-piece path
  // prints it.
  const int count = response.results_size();
  if (count < kParallelFrom || response.GetDescriptor()->field_count() != 1 ||
      !FastJsonSupports(response.GetDescriptor())) {
    return ToJson(response);
  }
  std::vector<std::string> parts(count);
  std::vector<char> ok(count, 1);
  BatchOptions options;
  options.threads = threads;
  ParallelFor(count, options, [&](int i) {
    // {"results": [...]}: each result two levels deep.
    ok[i] = AppendJson(response.results(i), 2, &parts[i]);
  });
  if (std::find(ok.begin(), ok.end(), 0) != ok.end()) return ToJson(response);
  size_t size = 32;
  for (const std::string& part : parts) size += part.size() + 4;
  std::string json;
  json.reserve(size);
  json += "{\n \"results\": [";
  for (int i = 0; i < count; ++i) {
    json += i > 0 ? ",\n  " : "\n  ";
    json += parts[i];
  }
  json += "\n ]\n}\n";
  return json;
}

namespace {

// At most this many entries (a pose or a run of consecutive poses) on the
// table's outlier line; --format json has them all.
constexpr int kOutlierEntries = 12;

std::string OutlierLine(const v1::Result& r) {
  std::string list;
  int entries = 0, shown = 0;
  const int n = r.outliers_size();
  for (int i = 0; i < n && entries < kOutlierEntries; ++entries) {
    int j = i;
    while (j + 1 < n && r.outliers(j + 1) == r.outliers(j) + 1) ++j;
    absl::StrAppend(&list, entries > 0 ? ", " : "", r.outliers(i));
    if (j > i) absl::StrAppend(&list, j == i + 1 ? ", " : "-", r.outliers(j));
    shown += j - i + 1;
    i = j + 1;
  }
  if (shown < n) {
    absl::StrAppend(&list, ", ... (", n - shown,
                    " more; --format json lists every one)");
  }
  return absl::StrCat("  outlier poses (", n, "): ", list, "\n");
}

// The tool frames of the results that have one, as a second table: the
// rotation as KUKA A, B, C and its standard deviations about the tool's
// axes ("free" about an unobservable one).
std::string FrameTable(const v1::BatchResponse& response) {
  using Align = cli::TextTable::Align;
  using cli::Fixed;
  cli::TextTable table;
  table.AddColumn("robot", Align::kLeft);
  table.AddColumn("tool", Align::kLeft);
  table.AddColumn("frame", Align::kLeft);
  for (const char* header : {"A [deg]", "B [deg]", "C [deg]", "sd rx [deg]",
                             "sd ry [deg]", "sd rz [deg]"}) {
    table.AddColumn(header, Align::kRight);
  }
  bool any = false;
  for (const v1::Result& r : response.results()) {
    if (!r.has_tool_frame()) continue;
    any = true;
    const v1::ToolFrame& f = r.tool_frame();
    std::vector<std::string> row = {r.robot(), r.tool(),
                                    StatusName(f.status())};
    if (!f.has_rotation()) {
      row.insert(row.end(), {"-", "-", "-", "-", "-", "-"});
      table.AddRow(std::move(row));
      continue;
    }
    row.insert(row.end(),
               {Fixed(f.kuka_abc().a(), 4), Fixed(f.kuka_abc().b(), 4),
                Fixed(f.kuka_abc().c(), 4)});
    for (int k = 0; k < 3; ++k) {
      bool free = false;
      for (const v1::Vector3& u : f.unobservable_rotation_axes()) {
        const double c[3] = {u.x(), u.y(), u.z()};
        free |= std::abs(c[k]) > 0.999;
      }
      row.push_back(free ? "free"
                    : f.rotation_stddev_deg_size() == 3
                        ? Fixed(f.rotation_stddev_deg(k), 4)
                        : "-");
    }
    table.AddRow(std::move(row));
  }
  if (!any) return "";
  return "\n" + table.Render() +
         "(frame: the rotation flange -> tool as KUKA A, B, C; sd rx, ry, rz: "
         "standard\ndeviation of the rotation about the tool's x, y, z axes; "
         "free: not determined,\nfixed by the convention)\n";
}

}  // namespace

std::string ToTable(const v1::BatchResponse& response) {
  using Align = cli::TextTable::Align;
  using cli::Fixed;
  cli::TextTable table;
  table.AddColumn("robot", Align::kLeft);
  table.AddColumn("tool", Align::kLeft);
  table.AddColumn("status", Align::kLeft);
  for (const char* header :
       {"x [mm]", "y [mm]", "z [mm]", "sd x [mm]", "sd y [mm]", "sd z [mm]",
        "rms [mm]", "max [mm]", "poses", "outliers"}) {
    table.AddColumn(header, Align::kRight);
  }
  for (const v1::Result& r : response.results()) {
    std::vector<std::string> row = {r.robot(), r.tool(),
                                    StatusName(r.status())};
    if (r.status() == v1::STATUS_OK) {
      const bool sd = r.tcp_covariance_size() == 9;
      row.insert(
          row.end(),
          {Fixed(r.tcp().x(), 4), Fixed(r.tcp().y(), 4), Fixed(r.tcp().z(), 4),
           sd ? Fixed(r.tcp_stddev_mm().x(), 4) : "-",
           sd ? Fixed(r.tcp_stddev_mm().y(), 4) : "-",
           sd ? Fixed(r.tcp_stddev_mm().z(), 4) : "-",
           Fixed(r.rms_residual_mm(), 4), Fixed(r.max_residual_mm(), 4),
           absl::StrCat(r.pose_count()), absl::StrCat(r.outliers_size())});
    } else {
      row.insert(row.end(), {"-", "-", "-", "-", "-", "-", "-", "-",
                             absl::StrCat(r.pose_count()), "-"});
    }
    table.AddRow(std::move(row));
  }
  std::string out = table.Render();
  out +=
      "(sd: standard deviation from the covariance; rms, max: RMS and largest "
      "3D tip\nmiss over the inlier poses; outliers: poses flagged as "
      "outliers)\n";
  out += FrameTable(response);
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
        absl::StrAppend(&out, "  rotation not determined about (",
                        Fixed(u.x(), 4), ", ", Fixed(u.y(), 4), ", ",
                        Fixed(u.z(), 4), ") (tool frame)\n");
      }
    }
    if (r.outliers_size() > 0) out += OutlierLine(r);
    if (r.group_estimates_size() > 0) {
      for (const v1::GroupEstimate& g : r.group_estimates()) {
        if (g.observable()) {
          absl::StrAppend(&out, "  group ", g.group(), " alone (",
                          g.pose_count(), " poses): ", Fixed(g.tcp().x(), 4),
                          " ", Fixed(g.tcp().y(), 4), " ",
                          Fixed(g.tcp().z(), 4), " mm\n");
        } else {
          absl::StrAppendFormat(&out,
                                "  group %d alone (%d poses): not determined\n",
                                g.group(), g.pose_count());
        }
      }
      absl::StrAppend(&out, "  spread of the group estimates: ",
                      Fixed(r.group_spread_mm(), 4), " mm RMS\n");
    }
  }
  return out;
}

}  // namespace tcpcal
