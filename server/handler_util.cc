#include "server/handler_util.h"

#include "absl/strings/str_cat.h"

namespace tcpcal {

std::string Outcome(const grpc::Status& status) {
  if (status.ok()) return "OK";
  return absl::StrCat(absl::StatusCodeToString(
                          static_cast<absl::StatusCode>(status.error_code())),
                      ": ", status.error_message());
}

std::string ToolName(const std::string& robot, const std::string& tool) {
  return absl::StrCat(robot.empty() ? "-" : robot, "/",
                      tool.empty() ? "-" : tool);
}

grpc::Status ToGrpcStatus(const absl::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(status.code()),
                      std::string(status.message()));
}

}  // namespace tcpcal
