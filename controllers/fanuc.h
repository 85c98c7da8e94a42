// FANUC TP: each tool frame is written into a position register and
// assigned, inside a complete /PROG ... /END listing (the ASCII form that a
// controller with the ASCII upload option loads):
//   PR[R]=LPOS-LPOS ;   (zeroes the register as a Cartesian position)
//   PR[R,1]=x ; ... PR[R,6]=r ;   (X, Y, Z mm; W, P, R degrees)
//   UTOOL[N]=PR[R] ;
// with R = Rz(r) Ry(p) Rx(w) (R: tool to flange). Remarks are '!' lines.
#ifndef TCPCAL_CONTROLLERS_FANUC_H_
#define TCPCAL_CONTROLLERS_FANUC_H_

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "controllers/tool_data.h"

namespace tcpcal {
namespace controllers {

// UTOOL[1..10] (R-30iA/iB: ten user tool frames).
inline constexpr int kFanucMaxTools = 10;
// PR[1..kFanucMaxRegister].
inline constexpr int kFanucMaxRegister = 2000;
// A TP remark ('!') holds 32 characters; a tool frame's comment 16.
inline constexpr int kFanucRemarkLength = 32;
inline constexpr int kFanucNameLength = 16;

absl::StatusOr<std::string> ExportFanuc(const std::vector<ToolData>& tools,
                                        const ExportOptions& options);
// Reads UTOOL[n]=PR[r] assignments and the PR[r,k] (and PR[r]=LPOS-LPOS)
// lines before them, as exported above; a listing's line numbers ("  3:")
// are optional.
ImportResult ImportFanuc(std::string_view text, std::string_view file_name);

}  // namespace controllers
}  // namespace tcpcal

#endif  // TCPCAL_CONTROLLERS_FANUC_H_
