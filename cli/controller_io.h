// `tcpcal export`, `tcpcal tools export` and `tcpcal tools import`: tcpcal's
// results and tool records as the controllers' tool data (tcpcal::
// controllers) and back, and the writing of an export. The tool's
// orientation comes from one place, ToolOrientation (controller_io.cc).
#ifndef TCPCAL_CLI_CONTROLLER_IO_H_
#define TCPCAL_CLI_CONTROLLER_IO_H_

#include <ostream>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "cli/commands.h"
#include "controllers/tool_data.h"
#include "tcpcal/v1/calibration.pb.h"
#include "tcpcal/v1/tool_library.pb.h"

namespace tcpcal::cli {

controllers::Controller ToController(ControllerKind kind);

// An OK result as a controller's tool: its TCP, its orientation where one
// was calibrated (tool_frame; else the flange's, orientation_taught false),
// and its source (tool, robot, log, time calibrated_at, RMS). A result
// whose tool frame is not OK is an error saying why (FAILED_PRECONDITION).
absl::StatusOr<controllers::ToolData> ToolDataFromResult(
    const v1::Result& result, const std::string& calibrated_at);

// A tool library record as a controller's tool, its source naming the
// record's revision, source and save time; its orientation from its
// tool_frame, refused likewise when that frame is not OK.
absl::StatusOr<controllers::ToolData> ToolDataFromRecord(
    const v1::ToolRecord& record);

// The record that `tools import` saves for a tool read from file: kind
// IMPORTED, method DIRECT_CAD (direct input), tool the file's name of it,
// the file as source, and for a rotated tool (orientation_taught) its
// rotation as tool_frame (status OK, no covariance).
v1::ToolRecord RecordFromToolData(const controllers::ToolData& tool,
                                  const std::string& robot,
                                  const std::string& file,
                                  const std::string& note);

// Whether a record made by RecordFromToolData keeps the tool's rotation.
bool KeepsOrientation(const v1::ToolRecord& record);

// Applies the flags (numbers, --name, ABB's load, FANUC's register) to
// tools, exports them and writes the text to --out or out. command names
// the command in messages ("tcpcal export"). The exit code: 0, or 2 with
// the reason on err (an export the controller would refuse, an unwritable
// --out).
int WriteExport(const ControllerFlags& flags,
                std::vector<controllers::ToolData> tools,
                const std::string& command, std::ostream& out,
                std::ostream& err);

// `tcpcal export`: solves the logs here and exports each OK tool; a tool
// that is not OK is named with its status on err, and the exit code is 1.
int RunLocalExport(const SolveFlags& solve, const ControllerFlags& flags,
                   std::ostream& out, std::ostream& err);

// Now, UTC, ISO 8601 to the second ("2026-12-16T19:30:00Z").
std::string NowIso8601();

}  // namespace tcpcal::cli

#endif  // TCPCAL_CLI_CONTROLLER_IO_H_
