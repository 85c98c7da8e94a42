// Small helpers on the proto messages that need no solver, shared by the
// engine, the client library and the CLI.
#ifndef TCPCAL_PROTO_RESULT_UTIL_H_
#define TCPCAL_PROTO_RESULT_UTIL_H_

#include <string>

#include "tcpcal/v1/calibration.pb.h"

namespace tcpcal {

// A result with status INVALID_INPUT and the given message; robot, tool,
// source and pose count echoed from the problem.
v1::Result InvalidInputResult(const v1::Problem& proto,
                              const std::string& message);

// "OK", "UNDERDETERMINED", ... without the enum prefix.
std::string StatusName(v1::Status status);

}  // namespace tcpcal

#endif  // TCPCAL_PROTO_RESULT_UTIL_H_
