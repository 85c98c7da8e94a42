// libFuzzer target: the approach-log reader (io/approach_log.h), and each
// problem it reads through the local solve the CLI runs (the reader's
// rotations, engine/convert.h's SolveProblem), compared with the remote
// path's (the rotations converted from the poses' orientations, as the
// server does): the two must give the same bytes.
//
// Checks: no crash or sanitizer report; the reader's contract (one rotation
// per pose of a pose log, a proper rotation each, finite positions; row
// errors naming the file); every result within fuzz_checks.h's contracts.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "absl/strings/str_cat.h"
#include "engine/convert.h"
#include "fuzz/fuzz_checks.h"
#include "io/approach_log.h"

namespace {

// Problems up to this many poses are solved (a bigger one costs more time
// than it finds).
constexpr int kMaxSolvedPoses = 64;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  tcpcal::fuzz::QuietLibraries();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace tcpcal;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  absl::StatusOr<ApproachLog> log = ParseApproachLog(text, "fuzz.csv");
  if (!log.ok()) {
    if (log.status().message().empty())
      fuzz::Fail("a refusal without a message");
    return 0;
  }
  for (const LogProblem& problem : log->problems) {
    const v1::Problem& proto = problem.problem;
    const bool joint_log = log->joint_count > 0;
    if (!joint_log &&
        static_cast<int>(problem.world_from_flange_rotations.size()) !=
            proto.poses_size()) {
      fuzz::Fail(absl::StrCat(proto.poses_size(), " poses but ",
                              problem.world_from_flange_rotations.size(),
                              " rotations"));
    }
    for (int i = 0; i < proto.poses_size() && !joint_log; ++i) {
      const v1::Vector3& p = proto.poses(i).position();
      const Eigen::Vector3d position(p.x(), p.y(), p.z());
      fuzz::CheckPose(problem.world_from_flange_rotations[i], position,
                      proto.poses(i).source());
    }
    // Each row error starts with FILE:LINE; the last may be the summary
    // "... and N more bad rows in FILE" (io/approach_log.h).
    for (const std::string& error : problem.errors) {
      const bool names_file =
          error.rfind("fuzz.csv", 0) == 0 ||
          (error.rfind("... and ", 0) == 0 && error.size() >= 12 &&
           error.compare(error.size() - 12, 12, " in fuzz.csv") == 0);
      if (!names_file) {
        fuzz::Fail("a row error that does not name the file: " + error);
      }
    }
    if (!problem.errors.empty() || joint_log ||
        proto.poses_size() > kMaxSolvedPoses) {
      continue;
    }
    const v1::Result local =
        SolveProblem(proto, problem.world_from_flange_rotations);
    fuzz::CheckResult(local);
    const v1::Result remote = SolveProblem(proto);
    if (local.SerializeAsString() != remote.SerializeAsString()) {
      fuzz::Fail("the local and the remote path differ:\n" +
                 local.DebugString() + "\n" + remote.DebugString());
    }
  }
  return 0;
}
