#include "cli/library_output.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/time/time.h"
#include "cli/table.h"
#include "proto/result_util.h"

namespace tcpcal::cli {
namespace {

using Align = TextTable::Align;

std::string Kind(v1::RecordKind kind) {
  switch (kind) {
    case v1::RECORD_KIND_CALIBRATION:
      return "calibration";
    case v1::RECORD_KIND_CAD:
      return "cad";
    case v1::RECORD_KIND_DELETION:
      return "deleted";
    case v1::RECORD_KIND_IMPORTED:
      return "imported";
    default:
      return "?";
  }
}

std::string Time(int64_t us) {
  return absl::FormatTime("%Y-%m-%d %H:%M:%S", absl::FromUnixMicros(us),
                          absl::UTCTimeZone());
}

double Stddev(const v1::ToolRecord& r, int axis) {
  return std::sqrt(std::max(0.0, r.tcp_covariance(4 * axis)));
}

// The largest standard deviation over the three axes, or "-".
std::string MaxStddev(const v1::ToolRecord& r) {
  if (r.tcp_covariance_size() != 9) return "-";
  return Fixed(std::max({Stddev(r, 0), Stddev(r, 1), Stddev(r, 2)}), 4);
}

std::string DriftCell(const v1::ToolRecord& r) {
  const v1::Drift& d = r.drift();
  if (r.kind() == v1::RECORD_KIND_DELETION || !d.has_previous()) return "-";
  std::string cell =
      absl::StrCat(Fixed(d.distance_mm(), 3), " mm, ", Fixed(d.sigmas(), 1),
                   " sigma", d.exceeds_limit() ? " (over the limit)" : "");
  if (d.has_rotation()) {
    absl::StrAppend(&cell, "; ", Fixed(d.rotation().angle_deg(), 3), " deg, ",
                    Fixed(d.rotation().sigmas(), 1), " sigma");
  }
  return cell;
}

}  // namespace

std::string DriftText(const v1::Drift& drift) {
  if (!drift.has_previous()) return "";
  std::string text = absl::StrCat(
      Fixed(drift.distance_mm(), 3), " mm, ", Fixed(drift.sigmas(), 1),
      " sigma from revision ", drift.previous_revision());
  if (drift.has_rotation()) {
    absl::StrAppend(&text, ", turned ", Fixed(drift.rotation().angle_deg(), 3),
                    " deg (", Fixed(drift.rotation().sigmas(), 1), " sigma)");
  }
  return text;
}

std::string ToolTable(const std::vector<v1::ToolRecord>& records,
                      bool with_drift) {
  TextTable table;
  table.AddColumn("robot", Align::kLeft);
  table.AddColumn("tool", Align::kLeft);
  table.AddColumn("rev", Align::kRight);
  table.AddColumn("kind", Align::kLeft);
  for (const char* header :
       {"x [mm]", "y [mm]", "z [mm]", "max sd [mm]", "rms [mm]", "poses"}) {
    table.AddColumn(header, Align::kRight);
  }
  table.AddColumn("saved (UTC)", Align::kLeft);
  if (with_drift) table.AddColumn("drift", Align::kLeft);
  table.AddColumn("note", Align::kLeft);
  for (const v1::ToolRecord& r : records) {
    std::vector<std::string> row = {r.robot(), r.tool(),
                                    absl::StrCat(r.revision()), Kind(r.kind())};
    if (r.kind() == v1::RECORD_KIND_DELETION) {
      row.insert(row.end(), {"-", "-", "-", "-", "-", "-"});
    } else {
      row.insert(row.end(),
                 {Fixed(r.tcp().x(), 4), Fixed(r.tcp().y(), 4),
                  Fixed(r.tcp().z(), 4), MaxStddev(r),
                  Fixed(r.rms_residual_mm(), 4), absl::StrCat(r.pose_count())});
    }
    row.push_back(Time(r.saved_at_us()));
    if (with_drift) row.push_back(DriftCell(r));
    row.push_back(r.note());
    table.AddRow(std::move(row));
  }
  std::string out = table.Render();
  out +=
      "(max sd: the largest of the TCP's standard deviations along x, y, z; "
      "rms: RMS\n3D tip miss over the inlier poses";
  if (with_drift) {
    out +=
        "; drift: the TCP's move from the previous revision,\nin mm and in "
        "standard deviations (sigma) of the two revisions' combined\n"
        "uncertainty along the move, then the tool frame's turn in degrees "
        "and sigma\nwhere both revisions have one";
  }
  out += ")\n";
  return out;
}

std::string ToolDetails(const v1::ToolRecord& r) {
  std::string out =
      absl::StrCat("robot      ", r.robot(), "\ntool       ", r.tool(),
                   "\nrevision   ", r.revision(), " (", Kind(r.kind()),
                   ")\nsaved      ", Time(r.saved_at_us()), " UTC\n");
  if (r.kind() != v1::RECORD_KIND_DELETION) {
    absl::StrAppend(&out, "tcp        ", Fixed(r.tcp().x(), 4), " ",
                    Fixed(r.tcp().y(), 4), " ", Fixed(r.tcp().z(), 4),
                    " mm (x, y, z in the flange frame)\n");
    if (r.tcp_covariance_size() == 9) {
      absl::StrAppend(&out, "stddev     ", Fixed(Stddev(r, 0), 4), " ",
                      Fixed(Stddev(r, 1), 4), " ", Fixed(Stddev(r, 2), 4),
                      " mm (x, y, z)\n");
    }
    absl::StrAppend(
        &out, "method     ", v1::Method_Name(r.method()), "\nposes      ",
        r.pose_count(), " (", r.inlier_count(), " inliers)\nresiduals  rms ",
        Fixed(r.rms_residual_mm(), 4), ", mean ",
        Fixed(r.mean_residual_mm(), 4), ", max ", Fixed(r.max_residual_mm(), 4),
        " mm (3D tip miss over the inliers)\nspread     ",
        Fixed(r.max_orientation_spread_deg(), 1),
        " deg (the largest angle between two approach orientations)\n");
    if (r.has_tool_frame() && r.tool_frame().has_rotation()) {
      const v1::ToolFrame& f = r.tool_frame();
      absl::StrAppend(&out, "frame      ", Fixed(f.kuka_abc().a(), 4), " ",
                      Fixed(f.kuka_abc().b(), 4), " ",
                      Fixed(f.kuka_abc().c(), 4),
                      " deg (KUKA A, B, C, flange -> tool), ",
                      StatusName(f.status()), "\n");
      if (f.rotation_stddev_deg_size() == 3) {
        absl::StrAppend(&out, "frame sd   ", Fixed(f.rotation_stddev_deg(0), 4),
                        " ", Fixed(f.rotation_stddev_deg(1), 4), " ",
                        Fixed(f.rotation_stddev_deg(2), 4),
                        " deg (about the tool's x, y, z)\n");
      }
    }
    const std::string drift = DriftText(r.drift());
    absl::StrAppend(&out, "drift      ", drift.empty() ? "-" : drift,
                    r.drift().exceeds_limit() ? " (over the limit)" : "", "\n");
  }
  if (!r.source().empty()) {
    absl::StrAppend(&out, "source     ", r.source(), "\n");
  }
  if (!r.note().empty()) absl::StrAppend(&out, "note       ", r.note(), "\n");
  if (!r.request_id().empty()) {
    absl::StrAppend(&out, "request    ", r.request_id(), "\n");
  }
  return out;
}

std::string ModelTable(const std::vector<v1::RobotModelRecord>& records) {
  TextTable table;
  table.AddColumn("name", Align::kLeft);
  table.AddColumn("rev", Align::kRight);
  table.AddColumn("state", Align::kLeft);
  table.AddColumn("joints", Align::kRight);
  table.AddColumn("saved (UTC)", Align::kLeft);
  table.AddColumn("source / note", Align::kLeft);
  for (const v1::RobotModelRecord& r : records) {
    table.AddRow(
        {r.name(), absl::StrCat(r.revision()),
         r.deleted() ? "deleted" : "current",
         r.deleted() ? std::string("-") : absl::StrCat(r.model().joints_size()),
         Time(r.saved_at_us()),
         absl::StrCat(
             r.model().source(),
             r.note().empty() || r.model().source().empty() ? "" : " / ",
             r.note())});
  }
  return table.Render();
}

std::string ModelDetails(const v1::RobotModelRecord& r) {
  std::string out =
      absl::StrCat("name       ", r.name(), "\nrevision   ", r.revision(),
                   r.deleted() ? " (deleted)" : "", "\nsaved      ",
                   Time(r.saved_at_us()), " UTC\n");
  if (!r.note().empty()) absl::StrAppend(&out, "note       ", r.note(), "\n");
  if (r.deleted()) return out;
  const v1::RobotModel& m = r.model();
  absl::StrAppend(&out, "source     ", m.source(), "\nbase link  ",
                  m.base_link().empty() ? "-" : m.base_link(), "\nflange     ",
                  m.flange_link().empty() ? "-" : m.flange_link(),
                  "\njoints     ", m.joints_size(),
                  m.couplings_size() > 0
                      ? absl::StrCat(", ", m.couplings_size(), " coupling(s)")
                      : "",
                  "\n");
  TextTable joints;
  joints.AddColumn("  #", Align::kRight);
  joints.AddColumn("joint", Align::kLeft);
  joints.AddColumn("axis x", Align::kRight);
  joints.AddColumn("axis y", Align::kRight);
  joints.AddColumn("axis z", Align::kRight);
  joints.AddColumn("lower [deg]", Align::kRight);
  joints.AddColumn("upper [deg]", Align::kRight);
  for (int i = 0; i < m.joints_size(); ++i) {
    const v1::RobotJoint& j = m.joints(i);
    const bool limits = j.has_limits();
    joints.AddRow(
        {absl::StrCat(i + 1), j.name(), Fixed(j.axis_x(), 4),
         Fixed(j.axis_y(), 4), Fixed(j.axis_z(), 4),
         limits ? Fixed(j.limits().lower_rad() * 180.0 / M_PI, 1) : "-",
         limits ? Fixed(j.limits().upper_rad() * 180.0 / M_PI, 1) : "-"});
  }
  if (m.joints_size() > 0) {
    out += joints.Render();
    out +=
        "(axis: the joint's axis in its own frame; lower, upper: its limits, "
        "- for none)\n";
  }
  return out;
}

}  // namespace tcpcal::cli
