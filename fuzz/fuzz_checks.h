// What every fuzz target checks beyond "no crash": the contracts of a
// result that a sanitizer cannot see. A broken contract aborts, which
// libFuzzer reports as a crash and keeps the input of (crash-<sha1>).
#ifndef TCPCAL_FUZZ_FUZZ_CHECKS_H_
#define TCPCAL_FUZZ_FUZZ_CHECKS_H_

#include <Eigen/Core>
#include <string>

#include "google/protobuf/message.h"
#include "tcpcal/v1/calibration.pb.h"

namespace tcpcal::fuzz {

// Silences the libraries' own logging (protobuf's complaints about invalid
// UTF-8 in a parsed string, glog's log lines of the handlers), which would
// cost more than an input and drown libFuzzer's output. Call once, from
// LLVMFuzzerInitialize.
void QuietLibraries();

// Prints what and aborts.
[[noreturn]] void Fail(const std::string& what);

// The first double of message (recursively, repeated fields too) that is not
// finite, as "tcp.x = nan"; empty when all are.
std::string FirstNonFiniteField(const google::protobuf::Message& message);

// A result of SolveProblem: every number finite (whatever the status), an
// OK result with a TCP, a message for every status but OK, a status that is
// one of the enum's.
void CheckResult(const v1::Result& result);

// A rotation matrix (orthonormal, det +1 within 1e-6) and a finite position.
void CheckPose(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& position,
               const std::string& what);

}  // namespace tcpcal::fuzz

#endif  // TCPCAL_FUZZ_FUZZ_CHECKS_H_
