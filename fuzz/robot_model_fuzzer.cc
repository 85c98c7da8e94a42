// libFuzzer target: the robot-model readers (io/robot_model_file.h), URDF
// through urdfdom and DH tables through protobuf's JSON parser, the kind
// told by the content; then the edge's conversion of the model into a
// kinematic chain (engine/convert.h's ChainFromProto) and forward kinematics
// at a few joint values within the model's limits.
//
// Checks: no crash or sanitizer report; a refusal names the file; a chain
// the edge accepts gives a finite flange pose with a proper rotation for
// every joint value it accepts.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "absl/strings/str_cat.h"
#include "engine/convert.h"
#include "fuzz/fuzz_checks.h"
#include "io/robot_model_file.h"
#include "solver/kinematics.h"

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  tcpcal::fuzz::QuietLibraries();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace tcpcal;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  absl::StatusOr<v1::RobotModel> model = ParseRobotModel(text, "fuzz.model");
  if (!model.ok()) {
    if (model.status().message().find("fuzz.model") == std::string::npos) {
      fuzz::Fail("a refusal that does not name the file: " +
                 std::string(model.status().message()));
    }
    return 0;
  }
  KinematicChain chain;
  if (!ChainFromProto(*model, &chain).ok()) return 0;
  const int n = static_cast<int>(chain.joints.size());
  // Zero, the limits' middles and ends, and a turn and a half.
  std::vector<std::vector<double>> samples(4, std::vector<double>(n, 0.0));
  for (int j = 0; j < n; ++j) {
    const KinematicJoint& joint = chain.joints[j];
    if (joint.has_limits) {
      samples[1][j] = 0.5 * joint.lower_rad + 0.5 * joint.upper_rad;
      samples[2][j] = joint.lower_rad;
      samples[3][j] = joint.upper_rad;
    } else {
      samples[1][j] = 3.0 * M_PI;
      samples[2][j] = -1.0;
      samples[3][j] = 2.0;
    }
  }
  std::vector<double> q(n);
  for (const std::vector<double>& logged : samples) {
    if (!ModelJointValues(chain, logged.data(), n, q.data())) continue;
    Eigen::Matrix3d rotation;
    Eigen::Vector3d position;
    ForwardKinematics(chain, q.data(), &rotation, &position);
    fuzz::CheckPose(rotation, position, "forward kinematics");
  }
  return 0;
}
