// The tool data of the robot controllers, in one plain struct, and the entry
// points that write it in each controller's own syntax and read it back from
// the controllers' backups. One file per controller (kuka.h, abb.h, fanuc.h,
// ur.h) holds the format; this header is what callers need.
//
// Frames: the TCP is in the FLANGE frame, in mm; flange_from_tool is the
// rotation R that maps tool coordinates to flange coordinates, its columns
// being the tool axes in the flange frame (DESIGN.md, "Stage 2").
//
// The readers and writers are written here by hand: no Debian package
// reads or writes KRL, RAPID, TP listings or URScript.
//
// Yaskawa INFORM is not here: see README.md, "Exporting to a controller".
#ifndef TCPCAL_CONTROLLERS_TOOL_DATA_H_
#define TCPCAL_CONTROLLERS_TOOL_DATA_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"

namespace tcpcal {
namespace controllers {

enum class Controller { kKuka, kAbb, kFanuc, kUr };

// "kuka", "abb", "fanuc", "ur" (lower case, as the command line spells them).
const char* ControllerName(Controller controller);
// The inverse of ControllerName, case-insensitive; nullopt for anything else
// (including "yaskawa", which has no documented syntax here).
std::optional<Controller> ControllerFromName(std::string_view name);
// "kuka, abb, fanuc, ur": for usage messages.
std::string ControllerNames();

// The load of the tool, as ABB's tooldata tload holds it (the moments of
// inertia are left out: tcpcal does not estimate them, and an export writes
// a point load, axes of moment [1,0,0,0] and inertia 0).
struct Load {
  double mass_kg = 0.0;
  // The tool's centre of gravity in the flange frame, mm.
  Eigen::Vector3d cog_mm = Eigen::Vector3d::Zero();
};

// Where a tool's numbers came from; an export names it in a comment.
struct Provenance {
  std::string tool;      // the tool's name in tcpcal's library
  std::string robot;     // the robot's name
  int revision = 0;      // the library record's revision; 0: not from one
  std::string log_file;  // the approach log(s) solved; empty: none
  std::string time;      // when it was calibrated (ISO 8601); empty: unknown
  std::optional<double> rms_mm;  // RMS tip miss of the calibration
};

// One tool as a controller holds it.
struct ToolData {
  // The controller's tool number (KUKA TOOL_DATA[n], FANUC UTOOL[n]); 0 on
  // export: the next number in order (1, 2, ...). ABB and UR have no
  // numbers; an import numbers their tools 1, 2, ... in file order.
  int number = 0;
  // The controller's name of the tool. On export empty means the legal
  // form of source.tool (LegalName). On import: as the file names it, or
  // "tool<N>" where the file has no name for it.
  std::string name;
  // The TCP in the flange frame, mm.
  Eigen::Vector3d tcp_mm = Eigen::Vector3d::Zero();
  // R: tool coordinates to flange coordinates.
  Eigen::Quaterniond flange_from_tool = Eigen::Quaterniond::Identity();
  // False: the calibration found no orientation; the export writes the
  // flange's orientation (identity) and says so in a comment. On import:
  // true when the file's rotation is not the identity.
  bool orientation_taught = false;
  // Required by an ABB export; read from ABB's tload on import.
  std::optional<Load> load;
  Provenance source;
};

// Options of an export; every field has a working default.
struct ExportOptions {
  // When the export was made (ISO 8601), for the header comment and the
  // FANUC listing's CREATE/MODIFIED dates; empty: left out.
  std::string generated_at;
  // FANUC: the position register that carries each frame to UTOOL[n].
  int fanuc_register = 50;
  // FANUC: the program's name (/PROG); 1-8 characters A-Z, 0-9, _,
  // starting with a letter (the limit of the older controllers).
  std::string fanuc_program = "TCPTOOLS";
  // UR: also pass the tool's name as set_tcp's second argument (tcp_name,
  // in the e-Series Script Directory; older controllers refuse it).
  bool ur_tcp_name = false;
};

// Writes the tools in the controller's syntax: a text for $config.dat
// (KUKA), a RAPID module or excerpt (ABB), a complete TP listing (FANUC),
// URScript lines (UR). It begins with a comment naming each tool's source.
// Bad input (a tool number out of the controller's range or used twice, a
// non-finite value, an ABB tool without load data, two tools whose legal
// names collide) is a status naming the tool and what to do.
absl::StatusOr<std::string> Export(Controller controller,
                                   const std::vector<ToolData>& tools,
                                   const ExportOptions& options = {});

// A controller's legal name for a tool (identifier rules and length limits
// of its tool names): KUKA TOOL_NAME 24 characters; ABB a RAPID identifier
// (a letter, then letters, digits, _; 32 characters; no reserved word
// and not the predefined tool0, wobj0, load0);
// FANUC a remark of 16 characters; UR an identifier of 32. Empty input
// gives "tool<number>".
std::string LegalName(Controller controller, std::string_view name, int number);

// One remark of an import, naming the file and the line (1-based):
//   "config.dat:57: TOOL_DATA[3]: C is 'abc', not a number"
struct ImportIssue {
  std::string file;
  int line = 0;
  std::string message;
  std::string ToString() const;
};

struct ImportResult {
  // The tools read, in file order, each with its own number and name.
  std::vector<ToolData> tools;
  // Malformed declarations; the good ones of the same file are in tools.
  std::vector<ImportIssue> errors;
  // Declarations read but not imported, with why: unused (all-zero) tool
  // slots, ABB stationary tools, a frame the format cannot give as a TCP.
  std::vector<ImportIssue> skipped;
};

// Reads the tool declarations of a controller's file (text is the file's
// content, file_name names it in every issue).
ImportResult Import(Controller controller, std::string_view text,
                    std::string_view file_name);

// Import of a file on disk; an unreadable file is a status naming it.
absl::StatusOr<ImportResult> ImportFile(Controller controller,
                                        const std::string& path);

}  // namespace controllers
}  // namespace tcpcal

#endif  // TCPCAL_CONTROLLERS_TOOL_DATA_H_
