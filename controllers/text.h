// Text helpers shared by the controllers' formats (internal to
// tcpcal::controllers).
#ifndef TCPCAL_CONTROLLERS_TEXT_H_
#define TCPCAL_CONTROLLERS_TEXT_H_

#include <string>
#include <string_view>
#include <vector>

#include "controllers/tool_data.h"

namespace tcpcal {
namespace controllers {

// value with `decimals` digits after the point; never "-0.000".
std::string FormatFixed(double value, int decimals);
// The same without trailing zeros: "97.4", "0", "-0.5".
std::string FormatShort(double value, int decimals);

// A whole token as a finite number: "12", "-0.5", "6.2E-05", ".2", "0.",
// "+3". Surrounding blanks are not allowed (trim first).
bool ParseNumber(std::string_view token, double* value);

// A whole token as an integer (digits only, optional sign).
bool ParseInt(std::string_view token, int* value);

std::string_view Trim(std::string_view text);
bool EqualsIgnoreCase(std::string_view a, std::string_view b);
bool StartsWithIgnoreCase(std::string_view text, std::string_view prefix);
std::string ToUpper(std::string_view text);

// The line up to its comment (`comment` outside double quotes).
std::string_view StripComment(std::string_view line, char comment);

// Splits text into lines (without their "\n" or "\r\n").
std::vector<std::string_view> SplitLines(std::string_view text);

// Text safe inside a one-line comment: control characters become blanks,
// and each character of `forbidden` becomes '_'.
std::string CommentSafe(std::string_view text, std::string_view forbidden);

// "tool 'gripper', robot 'r1', revision 3, log run.csv, calibrated
// 2024-05-02T10:00:00Z, RMS 0.042 mm"; only the fields that are set.
std::string ProvenanceText(const Provenance& source);

// A short form of a value for messages: at most 40 characters.
std::string Quote(std::string_view text);

// The tools to export with their numbers resolved (0: 1, 2, ... in order),
// or a status if a number is outside [min_number, max_number] or used twice.
// controller_slot names the slot in messages, e.g. "TOOL_DATA".
absl::StatusOr<std::vector<ToolData>> NumberTools(
    const std::vector<ToolData>& tools, int min_number, int max_number,
    std::string_view controller_slot);

// True when an imported tool's TCP and rotation are finite (a value near
// the double's limit can overflow in the unit conversion or the rotation).
bool FiniteFrame(const ToolData& tool);

// A status if a tool's TCP, rotation or load is not finite, or its rotation
// is not a unit quaternion within 1e-6.
absl::Status CheckFinite(const ToolData& tool, int index);

}  // namespace controllers
}  // namespace tcpcal

#endif  // TCPCAL_CONTROLLERS_TEXT_H_
