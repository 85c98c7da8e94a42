// The one conversion between the proto API and the solver's types, used by
// the local CLI and the gRPC service alike (so both give identical results).
#ifndef TCPCAL_SERVER_CONVERT_H_
#define TCPCAL_SERVER_CONVERT_H_

#include <atomic>
#include <string>

#include "absl/status/status.h"
#include "proto/result_util.h"  // InvalidInputResult
#include "solver/calibration.h"
#include "tcpcal/v1/calibration.pb.h"

namespace tcpcal {

// Validates and converts a proto problem. On bad input returns
// INVALID_ARGUMENT with a message naming the field, e.g.
// "poses[3].quaternion: quaternion norm 1.5, expected 1 (four_point.csv:5)".
// The method is resolved here when unspecified (see v1::Method).
absl::Status FromProto(const v1::Problem& proto, Problem* problem,
                       SolveOptions* options);

// The proto result of a solve: robot, tool and source echoed, every pose's
// residual with its id.
v1::Result ToProto(const v1::Problem& proto, const SolveResult& result);

// Validate, convert, solve, convert back. Never throws; an invalid problem
// gives an INVALID_INPUT result. cancel (optional) aborts the refinement.
v1::Result SolveProblem(const v1::Problem& proto,
                        const std::atomic<bool>* cancel = nullptr);

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_CONVERT_H_
