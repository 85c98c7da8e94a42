// Forward kinematics of a serial chain of revolute joints: joint values in,
// flange pose out (the seed's eq. 1, A_0n = A_01 A_12 ... A_(n-1)n). Eigen
// only, no I/O; the robot model files are read by the client and converted
// to KinematicChain at the engine edge (engine/convert.cc).
//
// Units: lengths in millimetres, angles and joint values in radians.
//
// The chain, for joints i = 0 .. n-1 with frames J_i:
//   world_from_flange = P_0 Rot(u_0, q_0 + o_0) P_1 Rot(u_1, q_1 + o_1) ...
//                       P_(n-1) Rot(u_(n-1), q_(n-1) + o_(n-1)) F
// with P_i = parent_from_joint (fixed), u_i the unit axis in J_i, o_i the
// offset, q_i the model joint value and F = joint_from_flange. Model values
// come from the logged ones through the couplings (FANUC's J2/J3):
//   q_model[j] = q_logged[j] + sum over couplings of j: factor * q_logged[s].
#ifndef TCPCAL_SOLVER_KINEMATICS_H_
#define TCPCAL_SOLVER_KINEMATICS_H_

#include <Eigen/Core>
#include <string>
#include <vector>

namespace tcpcal {

// A rigid transform target_from_source: x_target = rotation x_source +
// translation_mm.
struct RigidMotion {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();
};

struct KinematicJoint {
  std::string name;
  // Pose of this joint's frame at zero angle in the previous joint's frame
  // (the base frame for the first joint).
  RigidMotion parent_from_joint;
  // Unit rotation axis in the joint's frame.
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  // Added to the model joint value, rad.
  double offset_rad = 0.0;
  // Limits of the model joint value, rad; checked only when has_limits.
  bool has_limits = false;
  double lower_rad = 0.0;
  double upper_rad = 0.0;
};

// q_model[joint] += factor * q_logged[source] (0-based joint indices).
struct KinematicCoupling {
  int joint = 0;
  int source = 0;
  double factor = 0.0;
};

struct KinematicChain {
  std::string name;
  std::vector<KinematicJoint> joints;
  // The flange frame in the last joint's frame.
  RigidMotion joint_from_flange;
  // Off by default (empty).
  std::vector<KinematicCoupling> couplings;

  // Structural checks, false with *error naming the joint: at least one
  // joint; finite numbers; translations within kMaxWorldCoordinateMm and
  // offsets within kMaxAngleRad (solver/limits.h); orthonormal rotations
  // (det +1, 1e-9); unit axes (1e-9); lower <= upper; coupling indices
  // within the chain and not a joint coupled to itself.
  bool IsValid(std::string* error) const;
};

// A joint value that cannot be used; joint is its 0-based index in the
// logged values, or -1 when the count is wrong.
struct JointValueError {
  int joint = -1;
  std::string message;
};

// Logged joint values -> model joint values (couplings applied), with the
// checks of the input: the count matches the chain, every value is finite,
// every model value is within kMaxAngleRad (solver/limits.h) and within its
// joint's limits (1e-9 rad slack for the
// rounding of a unit conversion). On failure returns false and fills *error
// (if given); *model is then unspecified. logged and model must not alias.
bool ModelJointValues(const KinematicChain& chain, const double* logged,
                      int count, double* model,
                      JointValueError* error = nullptr);

// The flange pose for model joint values q (chain.joints.size() of them,
// rad; not checked: use ModelJointValues first). The chain must be valid.
// world_from_flange rotation and the flange origin in the world frame, mm.
void ForwardKinematics(const KinematicChain& chain, const double* q,
                       Eigen::Matrix3d* world_from_flange_rotation,
                       Eigen::Vector3d* flange_in_world_mm);

}  // namespace tcpcal

#endif  // TCPCAL_SOLVER_KINEMATICS_H_
