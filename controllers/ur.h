// Universal Robots URScript: set_tcp(p[x, y, z, rx, ry, rz]): the TCP in the
// tool flange frame in metres, the rotation as a rotation vector (axis *
// angle) in radians; the e-Series also take a name, set_tcp(p[...],
// "name"). A comment runs from '#' to the end of the line.
#ifndef TCPCAL_CONTROLLERS_UR_H_
#define TCPCAL_CONTROLLERS_UR_H_

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "controllers/tool_data.h"

namespace tcpcal {
namespace controllers {

inline constexpr int kUrNameLength = 32;

// One set_tcp line per tool (each replaces the active TCP when run).
absl::StatusOr<std::string> ExportUr(const std::vector<ToolData>& tools,
                                     const ExportOptions& options);
// Reads every set_tcp(p[...]) call with a literal pose; the name comes from
// the call's second argument or from a "# tcp N: NAME" comment just before
// it (as exported).
ImportResult ImportUr(std::string_view text, std::string_view file_name);

}  // namespace controllers
}  // namespace tcpcal

#endif  // TCPCAL_CONTROLLERS_UR_H_
