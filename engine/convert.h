// The one conversion between the proto API and the solver's types, used by
// the local CLI and the gRPC service alike (so both give identical results).
#ifndef TCPCAL_ENGINE_CONVERT_H_
#define TCPCAL_ENGINE_CONVERT_H_

#include <Eigen/Core>
#include <atomic>
#include <string>

#include "absl/status/status.h"
#include "absl/types/span.h"
#include "proto/result_util.h"  // InvalidInputResult
#include "solver/calibration.h"
#include "solver/kinematics.h"
#include "tcpcal/v1/calibration.pb.h"
#include "tcpcal/v1/robot_model.pb.h"

namespace tcpcal {

// The world_from_flange rotation of each pose of a problem, already
// converted from the poses' orientations and checked by the caller: the
// approach-log reader does so for every row it reads
// (LogProblem::world_from_flange_rotations), so that the local path
// converts each rotation once. One per pose, in pose order, each exactly
// what FromProto would convert from that pose's orientation; any other size
// (e.g. empty) and FromProto converts the orientations itself. Never for
// what a remote client sent: the server converts and checks that.
using PoseRotations = absl::Span<const Eigen::Matrix3d>;

// Validates and converts a proto problem. On bad input returns
// INVALID_ARGUMENT with a message naming the field, e.g.
// "poses[3].quaternion: quaternion norm 1.5, expected 1 (four_point.csv:5)".
// Every magnitude is checked against the physical ranges of solver/limits.h
// (positions and pins within 100 m, TCPs within 10 m, sigmas, loss scales,
// thresholds, angles, covariances symmetric positive semi-definite), e.g.
// "poses[3].position.x: 1e+20 mm is beyond +-100000 mm (...)".
// The method is resolved here when unspecified (see v1::Method).
// Poses given as joints are turned into flange poses with the problem's
// robot_model (forward kinematics), after checking the joint count against
// the model, that every value is finite and within the model's limits, e.g.
// "poses[3].joints[2]: 200 deg (3.49066 rad) is outside the limits [-170, 170]
// deg of joint 3 ('joint_3') (joints.csv:5)". model, when given, is the
// chain to use instead of the problem's robot_model (the server's library
// converts a named model once, not per problem). A robot_model_name without
// a robot_model or a model is refused: names are resolved by the server.
// rotations, when given (see PoseRotations), are taken for the flange
// poses' rotations instead of converting their orientations.
absl::Status FromProto(const v1::Problem& proto, Problem* problem,
                       SolveOptions* options,
                       const KinematicChain* model = nullptr,
                       PoseRotations rotations = {});

// The kinematic chain of a proto robot model (lengths mm, angles rad, as
// the proto has them). INVALID_ARGUMENT naming the field, e.g.
// "robot_model.joints[2].axis: zero vector (ur5e.dh.json)".
absl::Status ChainFromProto(const v1::RobotModel& model, KinematicChain* chain);

// The proto result of a solve: robot, tool and source echoed, every pose's
// residual with its id.
v1::Result ToProto(const v1::Problem& proto, const SolveResult& result);

// Validate, convert, solve, convert back. Never throws; an invalid problem
// gives an INVALID_INPUT result. cancel (optional) aborts the refinement;
// model (optional) as for FromProto.
v1::Result SolveProblem(const v1::Problem& proto,
                        const std::atomic<bool>* cancel = nullptr,
                        const KinematicChain* model = nullptr);

// The same for a problem whose rotations the caller has converted already
// (see PoseRotations): the local solve of a log the reader has read.
v1::Result SolveProblem(const v1::Problem& proto, PoseRotations rotations);

}  // namespace tcpcal

#endif  // TCPCAL_ENGINE_CONVERT_H_
