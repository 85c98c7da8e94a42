#include "proto/result_util.h"

namespace tcpcal {

v1::Result InvalidInputResult(const v1::Problem& proto,
                              const std::string& message) {
  v1::Result result;
  result.set_robot(proto.robot());
  result.set_tool(proto.tool());
  result.set_source(proto.source());
  result.set_status(v1::STATUS_INVALID_INPUT);
  result.set_message(message);
  result.set_pose_count(proto.poses_size());
  return result;
}

std::string StatusName(v1::Status status) {
  std::string name = v1::Status_Name(status);
  const std::string prefix = "STATUS_";
  if (name.compare(0, prefix.size(), prefix) == 0) name.erase(0, prefix.size());
  return name;
}

}  // namespace tcpcal
