// libFuzzer target: the request validator and the solver. Bytes that parse
// as a tcpcal.v1.Problem go through the engine edge (FromProto: every field
// and magnitude checked), Solve and ToProto, exactly as a Calibrate request
// does on the server (engine/convert.h's SolveProblem); a problem with poses
// given as joints carries its robot model inline.
//
// Checks: no crash, no Ceres CHECK, no sanitizer report; every result within
// fuzz_checks.h's contracts (no number that is not finite, whatever the
// status).
#include <cstddef>
#include <cstdint>

#include "engine/convert.h"
#include "fuzz/fuzz_checks.h"
#include "tcpcal/v1/calibration.pb.h"

namespace {

// Bigger problems are skipped: they cost time, not coverage (the server's
// own limit is 100,000 poses).
constexpr int kMaxPoses = 2000;

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  tcpcal::fuzz::QuietLibraries();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  tcpcal::v1::Problem problem;
  if (!problem.ParseFromArray(data, static_cast<int>(size))) return 0;
  if (problem.poses_size() > kMaxPoses) return 0;
  tcpcal::fuzz::CheckResult(tcpcal::SolveProblem(problem));
  return 0;
}
