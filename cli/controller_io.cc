#include "cli/controller_io.h"

#include <cmath>
#include <fstream>
#include <optional>
#include <set>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "cli/solve.h"
#include "controllers/conventions.h"
#include "proto/result_util.h"

namespace tcpcal::cli {
namespace {

std::string Iso8601(absl::Time time) {
  return absl::FormatTime("%Y-%m-%dT%H:%M:%SZ", time, absl::UTCTimeZone());
}

Eigen::Vector3d ToEigen(const v1::Vector3& v) { return {v.x(), v.y(), v.z()}; }

// The tool's calibrated orientation (flange_from_tool), the one place it is
// taken from, for results and records alike (Result.tool_frame,
// ToolRecord.tool_frame): nullopt when there is no tool frame, and the
// export writes the flange's orientation and says so. A tool frame that is
// not OK (an UNDERDETERMINED spin, a failed stage 2) or holds no usable
// rotation is an error saying why: exporting it would hand the controller
// an orientation the poses did not determine.
template <typename ResultOrRecord>
absl::StatusOr<std::optional<Eigen::Quaterniond>> ToolOrientation(
    const ResultOrRecord& result_or_record) {
  if (!result_or_record.has_tool_frame()) {
    return std::optional<Eigen::Quaterniond>();
  }
  const v1::ToolFrame& frame = result_or_record.tool_frame();
  if (frame.status() != v1::STATUS_OK) {
    return absl::FailedPreconditionError(
        absl::StrCat("its tool frame is ", StatusName(frame.status()),
                     frame.message().empty() ? "" : ": ", frame.message()));
  }
  const v1::Quaternion& q = frame.rotation();
  const Eigen::Quaterniond rotation(q.w(), q.x(), q.y(), q.z());
  const double norm = rotation.norm();
  if (!frame.has_rotation() || !std::isfinite(norm) ||
      std::abs(norm - 1.0) > 1e-6) {
    return absl::FailedPreconditionError(
        "its tool frame has no unit rotation quaternion");
  }
  return std::optional<Eigen::Quaterniond>(rotation.normalized());
}

void SetOrientation(const std::optional<Eigen::Quaterniond>& orientation,
                    controllers::ToolData* tool) {
  tool->orientation_taught = orientation.has_value();
  tool->flange_from_tool =
      orientation ? orientation->normalized() : Eigen::Quaterniond::Identity();
}

}  // namespace

controllers::Controller ToController(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::kAbb:
      return controllers::Controller::kAbb;
    case ControllerKind::kFanuc:
      return controllers::Controller::kFanuc;
    case ControllerKind::kUr:
      return controllers::Controller::kUr;
    case ControllerKind::kKuka:
    case ControllerKind::kNone:
      break;
  }
  return controllers::Controller::kKuka;
}

std::string NowIso8601() { return Iso8601(absl::Now()); }

absl::StatusOr<controllers::ToolData> ToolDataFromResult(
    const v1::Result& result, const std::string& calibrated_at) {
  absl::StatusOr<std::optional<Eigen::Quaterniond>> orientation =
      ToolOrientation(result);
  if (!orientation.ok()) return orientation.status();
  controllers::ToolData tool;
  tool.tcp_mm = ToEigen(result.tcp());
  SetOrientation(*orientation, &tool);
  tool.source.tool = result.tool();
  tool.source.robot = result.robot();
  tool.source.log_file = result.source();
  tool.source.time = calibrated_at;
  // A CAD TCP taken as given has no residuals to speak of.
  if (result.method() != v1::METHOD_DIRECT_CAD) {
    tool.source.rms_mm = result.rms_residual_mm();
  }
  return tool;
}

absl::StatusOr<controllers::ToolData> ToolDataFromRecord(
    const v1::ToolRecord& record) {
  absl::StatusOr<std::optional<Eigen::Quaterniond>> orientation =
      ToolOrientation(record);
  if (!orientation.ok()) return orientation.status();
  controllers::ToolData tool;
  tool.tcp_mm = ToEigen(record.tcp());
  SetOrientation(*orientation, &tool);
  tool.source.tool = record.tool();
  tool.source.robot = record.robot();
  tool.source.revision = static_cast<int>(record.revision());
  tool.source.log_file = record.source();
  // An imported record's save time is not when the tool was calibrated.
  if (record.kind() != v1::RECORD_KIND_IMPORTED) {
    tool.source.time = Iso8601(absl::FromUnixMicros(record.saved_at_us()));
  }
  if (record.kind() == v1::RECORD_KIND_CALIBRATION) {
    tool.source.rms_mm = record.rms_residual_mm();
  }
  return tool;
}

v1::ToolRecord RecordFromToolData(const controllers::ToolData& tool,
                                  const std::string& robot,
                                  const std::string& file,
                                  const std::string& note) {
  v1::ToolRecord record;
  record.set_robot(robot);
  record.set_tool(tool.name);
  record.set_kind(v1::RECORD_KIND_IMPORTED);
  record.set_method(v1::METHOD_DIRECT_CAD);
  record.mutable_tcp()->set_x(tool.tcp_mm.x());
  record.mutable_tcp()->set_y(tool.tcp_mm.y());
  record.mutable_tcp()->set_z(tool.tcp_mm.z());
  record.set_source(file);
  record.set_note(note);
  // A rotated tool keeps its rotation as the record's tool frame, in every
  // convention the solver's frames carry; it was given, not estimated, so
  // there is no covariance.
  if (tool.orientation_taught) {
    const Eigen::Matrix3d r = tool.flange_from_tool.normalized().matrix();
    v1::ToolFrame* frame = record.mutable_tool_frame();
    frame->set_status(v1::STATUS_OK);
    frame->set_message("imported from the controller's tool data");
    const Eigen::Quaterniond q = controllers::CanonicalQuaternion(r);
    frame->mutable_rotation()->set_w(q.w());
    frame->mutable_rotation()->set_x(q.x());
    frame->mutable_rotation()->set_y(q.y());
    frame->mutable_rotation()->set_z(q.z());
    const controllers::EulerZyxDeg e = controllers::EulerZyxDegFromRotation(r);
    frame->mutable_kuka_abc()->set_a(e.z);
    frame->mutable_kuka_abc()->set_b(e.y);
    frame->mutable_kuka_abc()->set_c(e.x);
    frame->mutable_fanuc_wpr()->set_w(e.x);
    frame->mutable_fanuc_wpr()->set_p(e.y);
    frame->mutable_fanuc_wpr()->set_r(e.z);
    const Eigen::Vector3d v = controllers::RotationVectorFromRotation(r);
    frame->mutable_rotation_vector()->set_x(v.x());
    frame->mutable_rotation_vector()->set_y(v.y());
    frame->mutable_rotation_vector()->set_z(v.z());
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) frame->mutable_matrix()->add_m(r(i, j));
    }
  }
  return record;
}

bool KeepsOrientation(const v1::ToolRecord& record) {
  absl::StatusOr<std::optional<Eigen::Quaterniond>> orientation =
      ToolOrientation(record);
  return orientation.ok() && orientation->has_value();
}

int WriteExport(const ControllerFlags& flags,
                std::vector<controllers::ToolData> tools,
                const std::string& command, std::ostream& out,
                std::ostream& err) {
  if (!flags.name.empty() && tools.size() != 1) {
    err << command << ": --name names one tool, and " << tools.size()
        << " are exported; leave --name out (each tool gets its own name) "
           "or export one tool\n";
    return kExitRefused;
  }
  if (flags.controller == ControllerKind::kAbb && tools.size() != 1) {
    err << command << ": --mass and --cog are one tool's load, and "
        << tools.size()
        << " tools would all get it; export ABB tools one at a time\n";
    return kExitRefused;
  }
  for (size_t i = 0; i < tools.size(); ++i) {
    controllers::ToolData& tool = tools[i];
    if (flags.number > 0) tool.number = flags.number + static_cast<int>(i);
    if (!flags.name.empty()) tool.name = flags.name;
    if (flags.controller == ControllerKind::kAbb) {
      controllers::Load load;
      load.mass_kg = flags.mass_kg;
      load.cog_mm = {flags.cog_mm[0], flags.cog_mm[1], flags.cog_mm[2]};
      tool.load = load;
    }
  }
  controllers::ExportOptions options;
  options.generated_at = NowIso8601();
  if (flags.fanuc_register > 0) options.fanuc_register = flags.fanuc_register;
  absl::StatusOr<std::string> text =
      controllers::Export(ToController(flags.controller), tools, options);
  if (!text.ok()) {
    err << command << ": " << text.status().message() << "\n";
    return kExitRefused;
  }
  if (flags.out.empty()) {
    out << *text;
    return kExitOk;
  }
  std::ofstream file(flags.out, std::ios::binary | std::ios::trunc);
  file << *text;
  file.close();
  if (!file) {
    err << command << ": --out " << flags.out
        << ": cannot be written; check the path and its permissions\n";
    return kExitRefused;
  }
  err << command << ": wrote " << tools.size()
      << (tools.size() == 1 ? " tool" : " tools") << " to " << flags.out
      << "\n";
  return kExitOk;
}

int RunLocalExport(const SolveFlags& solve, const ControllerFlags& flags,
                   std::ostream& out, std::ostream& err) {
  const std::string command = "tcpcal export";
  const SolveInput input = ReadProblems(solve, err, command);
  v1::BatchResponse response;
  SolveHere(solve, input, err, &response);
  const std::string calibrated_at = NowIso8601();
  std::vector<controllers::ToolData> tools;
  bool not_ok = false;
  for (const v1::Result& result : response.results()) {
    if (result.status() == v1::STATUS_OK) {
      absl::StatusOr<controllers::ToolData> tool =
          ToolDataFromResult(result, calibrated_at);
      if (tool.ok()) {
        tools.push_back(*std::move(tool));
        continue;
      }
      // The TCP is OK, its orientation is not: not exported either.
      not_ok = true;
      err << command << ": " << result.robot() << "/" << result.tool();
      if (!result.source().empty()) err << " (" << result.source() << ")";
      err << ": not exported, " << tool.status().message() << "\n";
      continue;
    }
    not_ok = true;
    err << command << ": " << result.robot() << "/" << result.tool();
    if (!result.source().empty()) err << " (" << result.source() << ")";
    err << ": " << StatusName(result.status()) << ", not exported";
    if (!result.message().empty()) err << ": " << result.message();
    err << "\n";
  }
  if (input.refused) return kExitRefused;
  // A controller's file is one robot's: the tools of several robots in one
  // would overwrite each other's slots when loaded.
  std::set<std::string> robots;
  for (const controllers::ToolData& tool : tools) {
    robots.insert(tool.source.robot);
  }
  if (robots.size() > 1) {
    err << command << ": the logs hold tools of " << robots.size()
        << " robots ('" << *robots.begin() << "', '" << *++robots.begin() << "'"
        << (robots.size() > 2 ? ", ..." : "")
        << "), and a controller's file is one robot's; export one robot's "
           "logs at a time\n";
    return kExitRefused;
  }
  if (tools.empty()) {
    if (!not_ok) err << command << ": no problem to export\n";
    return kExitNotOk;
  }
  const int code = WriteExport(flags, std::move(tools), command, out, err);
  if (code != kExitOk) return code;
  return not_ok ? kExitNotOk : kExitOk;
}

}  // namespace tcpcal::cli
