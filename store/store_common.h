// What both stores share: the checks of a record before it is saved, and
// the messages callers see, so that the two implementations answer alike.
#ifndef TCPCAL_STORE_STORE_COMMON_H_
#define TCPCAL_STORE_STORE_COMMON_H_

#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "tcpcal/v1/tool_library.pb.h"

namespace tcpcal {
namespace store_internal {

// INVALID_ARGUMENT naming the field for a record Save must refuse (see
// ToolStore::Save), else OK.
absl::Status ValidateRecord(const v1::ToolRecord& record);

// UTC, microseconds since the epoch.
int64_t NowMicros();

// 's' -> "'s'".
std::string Quoted(const std::string& s);

// NOT_FOUND: "no tool 'T' on robot 'R'".
absl::Status NoTool(const std::string& robot, const std::string& tool);
// NOT_FOUND: "tool 'T' on robot 'R' was deleted at revision N".
absl::Status DeletedTool(const std::string& robot, const std::string& tool,
                         int64_t revision);
// NOT_FOUND: "tool 'T' on robot 'R' was already deleted at revision N".
absl::Status AlreadyDeletedTool(const std::string& robot,
                                const std::string& tool, int64_t revision);
// ALREADY_EXISTS: the request id of a save is held by a deletion of the
// tool, or that of a deletion by a save.
absl::Status RequestIdTaken(const v1::ToolRecord& holder, bool for_deletion);

// NOT_FOUND: "no robot model 'N'".
absl::Status NoModel(const std::string& name);
// NOT_FOUND: "robot model 'N' was deleted at revision R".
absl::Status DeletedModel(const std::string& name, int64_t revision);
// NOT_FOUND: "robot model 'N' was already deleted at revision R".
absl::Status AlreadyDeletedModel(const std::string& name, int64_t revision);

}  // namespace store_internal
}  // namespace tcpcal

#endif  // TCPCAL_STORE_STORE_COMMON_H_
