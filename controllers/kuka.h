// KUKA KR C ($config.dat): TOOL_DATA[n]={X x,Y y,Z z,A a,B b,C c} with
// TOOL_NAME[n,]="name". X, Y, Z: the TCP in the flange frame, mm; A, B, C:
// degrees, R = Rz(A) Ry(B) Rx(C) (R: tool to flange). KRL is
// case-insensitive, a comment runs from ';' to the end of the line, and a
// declaration is one line.
#ifndef TCPCAL_CONTROLLERS_KUKA_H_
#define TCPCAL_CONTROLLERS_KUKA_H_

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "controllers/tool_data.h"

namespace tcpcal {
namespace controllers {

// TOOL_DATA has 16 slots in $config.dat.
inline constexpr int kKukaMaxTools = 16;
// TOOL_NAME is DECL CHAR TOOL_NAME[16,24].
inline constexpr int kKukaNameLength = 24;

absl::StatusOr<std::string> ExportKuka(const std::vector<ToolData>& tools,
                                       const ExportOptions& options);
ImportResult ImportKuka(std::string_view text, std::string_view file_name);

}  // namespace controllers
}  // namespace tcpcal

#endif  // TCPCAL_CONTROLLERS_KUKA_H_
