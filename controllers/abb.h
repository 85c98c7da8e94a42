// ABB RAPID tooldata:
//   PERS tooldata name:=[robhold,[[x,y,z],[q1,q2,q3,q4]],
//                        [mass,[cx,cy,cz],[a1,a2,a3,a4],ix,iy,iz]];
// tframe: the TCP in the wrist (flange) frame, mm, and the tool's rotation
// as a unit quaternion, scalar first; tload: mass kg, centre of gravity mm,
// axes of moment, inertia kgm^2. RAPID is case-insensitive and free-form (a
// declaration may span lines up to its ';'); a comment runs from '!' to the
// end of the line.
#ifndef TCPCAL_CONTROLLERS_ABB_H_
#define TCPCAL_CONTROLLERS_ABB_H_

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "controllers/tool_data.h"

namespace tcpcal {
namespace controllers {

// A RAPID identifier has at most 32 characters.
inline constexpr int kAbbNameLength = 32;

// Every tool needs a load with a positive mass: ABB controllers refuse a
// tool without one.
absl::StatusOr<std::string> ExportAbb(const std::vector<ToolData>& tools,
                                      const ExportOptions& options);
// Reads PERS / TASK PERS / LOCAL PERS / CONST / VAR tooldata declarations
// of a module or system file.
ImportResult ImportAbb(std::string_view text, std::string_view file_name);

// True for RAPID's reserved words (case-insensitive).
bool IsRapidReservedWord(std::string_view word);

}  // namespace controllers
}  // namespace tcpcal

#endif  // TCPCAL_CONTROLLERS_ABB_H_
