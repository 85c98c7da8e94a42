#include "cli/controller_io.h"

#include <fstream>
#include <optional>
#include <set>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "cli/solve.h"
#include "proto/result_util.h"

namespace tcpcal::cli {
namespace {

std::string Iso8601(absl::Time time) {
  return absl::FormatTime("%Y-%m-%dT%H:%M:%SZ", time, absl::UTCTimeZone());
}

Eigen::Vector3d ToEigen(const v1::Vector3& v) { return {v.x(), v.y(), v.z()}; }

// The tool's calibrated orientation (flange_from_tool), the one place it is
// taken from, for results and records alike; nullopt: none calibrated, the
// export writes the flange's orientation and says so.
//
// The tool frame (issue 12: Result.tool_frame, ToolRecord.tool_frame) is
// not in this tree yet: until it is, no tool has a calibrated orientation.
template <typename ResultOrRecord>
std::optional<Eigen::Quaterniond> ToolOrientation(const ResultOrRecord&) {
  return std::nullopt;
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

controllers::ToolData ToolDataFromResult(const v1::Result& result,
                                         const std::string& calibrated_at) {
  controllers::ToolData tool;
  tool.tcp_mm = ToEigen(result.tcp());
  SetOrientation(ToolOrientation(result), &tool);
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

controllers::ToolData ToolDataFromRecord(const v1::ToolRecord& record) {
  controllers::ToolData tool;
  tool.tcp_mm = ToEigen(record.tcp());
  SetOrientation(ToolOrientation(record), &tool);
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
  return record;
}

bool KeepsOrientation(const v1::ToolRecord&) { return false; }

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
      tools.push_back(ToolDataFromResult(result, calibrated_at));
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
