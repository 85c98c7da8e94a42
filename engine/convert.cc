#include "engine/convert.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "controllers/conventions.h"
#include "solver/limits.h"
#include "solver/rotation.h"

namespace tcpcal {
namespace {

absl::Status FieldError(const std::string& field, const std::string& what,
                        const std::string& source = "") {
  return absl::InvalidArgumentError(
      source.empty() ? absl::StrCat(field, ": ", what)
                     : absl::StrCat(field, ": ", what, " (", source, ")"));
}

// "poses[i]", for messages only: built when a pose is refused, not for
// every pose converted.
std::string PoseField(int i) { return absl::StrCat("poses[", i, "]"); }

bool Finite(const v1::Vector3& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

// The physical ranges of solver/limits.h, as a message says them.
struct Range {
  double limit_mm;
  const char* why;
};
constexpr Range kWorldRange = {
    kMaxWorldCoordinateMm,
    "100 m, farther than any robot cell reaches: a length unit mistake?"};
constexpr Range kTcpRange = {kMaxTcpCoordinateMm,
                             "10 m, longer than any tool on a flange"};

// "FIELD.x: 1e+20 mm is beyond +-100000 mm (...)" for the first coordinate
// of xyz out of range, or OK.
absl::Status CheckCoordinates(const double xyz[3], const std::string& field,
                              const char* const names[3], const Range& range,
                              const std::string& source) {
  for (int k = 0; k < 3; ++k) {
    if (!WithinLimit(xyz[k], range.limit_mm)) {
      return FieldError(absl::StrCat(field, ".", names[k]),
                        absl::StrFormat("%g mm is beyond +-%g mm (%s)", xyz[k],
                                        range.limit_mm, range.why),
                        source);
    }
  }
  return absl::OkStatus();
}

// A position or TCP: finite, and within its range.
absl::Status CheckVector(const v1::Vector3& v, const std::string& field,
                         const Range& range, const std::string& source = "") {
  if (!Finite(v)) return FieldError(field, "not a finite number", source);
  static const char* const kNames[3] = {"x", "y", "z"};
  const double xyz[3] = {v.x(), v.y(), v.z()};
  return CheckCoordinates(xyz, field, kNames, range, source);
}

// 0 (the default the option names) or within [low, high]; false for NaN.
bool ZeroOrWithin(double v, double low, double high) {
  return v == 0.0 || (v >= low && v <= high);
}

Eigen::Vector3d ToEigen(const v1::Vector3& v) {
  return Eigen::Vector3d(v.x(), v.y(), v.z());
}

void SetVector(const Eigen::Vector3d& v, v1::Vector3* out) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}

void SetMatrix(const Eigen::Matrix3d& m,
               google::protobuf::RepeatedField<double>* out) {
  out->Clear();
  out->Reserve(9);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out->Add(m(r, c));
  }
}

constexpr double kDegToRad = M_PI / 180.0;

// A pose's orientation role into the solver's: the tool axis and sign, the
// plane's normal.
absl::Status ToOrientationRole(const v1::Pose& in, int index, FlangePose* out) {
  const std::string field = PoseField(index);
  if (in.tool_axis() == v1::TOOL_AXIS_UNSPECIFIED ||
      !v1::ToolAxis_IsValid(in.tool_axis())) {
    return FieldError(field + ".tool_axis",
                      "an axis, plane or jog pose needs its tool axis "
                      "(TOOL_AXIS_POS_X ... TOOL_AXIS_NEG_Z)",
                      in.source());
  }
  const int axis_code = static_cast<int>(in.tool_axis()) - 1;
  out->tool_axis = axis_code / 2;
  out->axis_sign = axis_code % 2 == 0 ? 1 : -1;
  if (in.role() != v1::POSE_ROLE_PLANE) return absl::OkStatus();
  int normal = -1;
  switch (in.tool_plane()) {
    case v1::TOOL_PLANE_XY:
      normal = 2;
      break;
    case v1::TOOL_PLANE_XZ:
      normal = 1;
      break;
    case v1::TOOL_PLANE_YZ:
      normal = 0;
      break;
    default:
      return FieldError(field + ".tool_plane",
                        "a plane pose needs its plane (TOOL_PLANE_XY, _XZ "
                        "or _YZ)",
                        in.source());
  }
  if (normal == out->tool_axis) {
    return FieldError(field + ".tool_axis",
                      "the named side must be an axis of the plane",
                      in.source());
  }
  out->plane_normal_axis = normal;
  return absl::OkStatus();
}

// " (source)" of the pose a solver message starts with ("pose 5 ...",
// "poses 3 and 4 ..."), so that a refusal names the log's line.
std::string PoseSourceOf(const v1::Problem& proto, const std::string& m) {
  int a = -1, b = -1;
  if (std::sscanf(m.c_str(), "poses %d and %d", &a, &b) == 2 ||
      std::sscanf(m.c_str(), "pose %d", &a) == 1) {
    std::string out;
    for (int i : {a, b}) {
      if (i >= 0 && i < proto.poses_size() &&
          !proto.poses(i).source().empty()) {
        absl::StrAppend(&out, out.empty() ? "" : ", ", proto.poses(i).source());
      }
    }
    if (!out.empty()) return absl::StrCat(" (", out, ")");
  }
  return "";
}

v1::Status FromStatus(SolveStatus status);

void SetToolFrame(const ToolFrameResult& frame, v1::ToolFrame* out) {
  out->set_status(FromStatus(frame.status));
  out->set_message(frame.message);
  if (frame.status != SolveStatus::kOk &&
      frame.status != SolveStatus::kUnderdetermined) {
    return;
  }
  const Eigen::Matrix3d& r = frame.tool_rotation;
  const Eigen::Quaterniond q = controllers::CanonicalQuaternion(r);
  v1::Quaternion* rq = out->mutable_rotation();
  rq->set_w(q.w());
  rq->set_x(q.x());
  rq->set_y(q.y());
  rq->set_z(q.z());
  const controllers::EulerZyxDeg e = controllers::EulerZyxDegFromRotation(r);
  out->mutable_kuka_abc()->set_a(e.z);
  out->mutable_kuka_abc()->set_b(e.y);
  out->mutable_kuka_abc()->set_c(e.x);
  out->mutable_fanuc_wpr()->set_w(e.x);
  out->mutable_fanuc_wpr()->set_p(e.y);
  out->mutable_fanuc_wpr()->set_r(e.z);
  SetVector(controllers::RotationVectorFromRotation(r),
            out->mutable_rotation_vector());
  SetMatrix(r, out->mutable_matrix()->mutable_m());
  if (frame.has_covariance) {
    SetMatrix(frame.rotation_covariance_rad2,
              out->mutable_rotation_covariance());
    for (int k = 0; k < 3; ++k) {
      out->add_rotation_stddev_deg(frame.rotation_stddev_deg[k]);
    }
    for (int i = 0; i < 6; ++i) {
      for (int j = 0; j < 6; ++j) out->add_covariance(frame.covariance(i, j));
    }
  }
  for (const Eigen::Vector3d& u : frame.unobservable_axes_in_tool) {
    SetVector(u, out->add_unobservable_rotation_axes());
  }
  out->set_jog_sigma_mm(frame.jog_sigma_mm);
}

absl::Status ToRotation(const v1::Pose& pose, int index,
                        Eigen::Matrix3d* rotation) {
  std::string error;
  bool ok = false;
  const char* part = "";  // The orientation's field, for a message.
  switch (pose.orientation_case()) {
    case v1::Pose::kQuaternion: {
      const v1::Quaternion& q = pose.quaternion();
      part = "quaternion";
      ok = RotationFromQuaternion(q.w(), q.x(), q.y(), q.z(), rotation, &error);
      break;
    }
    case v1::Pose::kKukaAbc: {
      const v1::KukaAbc& e = pose.kuka_abc();
      part = "kuka_abc";
      ok = RotationFromKukaAbc(e.a(), e.b(), e.c(), rotation, &error);
      break;
    }
    case v1::Pose::kFanucWpr: {
      const v1::FanucWpr& e = pose.fanuc_wpr();
      part = "fanuc_wpr";
      ok = RotationFromFanucWpr(e.w(), e.p(), e.r(), rotation, &error);
      break;
    }
    case v1::Pose::kRotationVector: {
      const v1::Vector3& v = pose.rotation_vector();
      part = "rotation_vector";
      ok = RotationFromRotationVector(v.x(), v.y(), v.z(), rotation, &error);
      break;
    }
    case v1::Pose::kMatrix: {
      part = "matrix";
      if (pose.matrix().m_size() != 9) {
        error = absl::StrCat("has ", pose.matrix().m_size(),
                             " numbers, expected 9 (row-major 3x3)");
        break;
      }
      ok = RotationFromMatrix(pose.matrix().m().data(), rotation, &error);
      break;
    }
    case v1::Pose::ORIENTATION_NOT_SET:
      return FieldError(PoseField(index), "no orientation set", pose.source());
  }
  if (!ok) {
    return FieldError(PoseField(index) + "." + part, error, pose.source());
  }
  return absl::OkStatus();
}

absl::Status ToCovariance(const google::protobuf::RepeatedField<double>& c,
                          const std::string& field, Eigen::Matrix3d* out) {
  *out = Eigen::Matrix3d::Zero();
  if (c.empty()) return absl::OkStatus();
  if (c.size() != 9) {
    return FieldError(field, absl::StrCat("has ", c.size(),
                                          " numbers, expected 9 (row-major)"));
  }
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(c[i])) return FieldError(field, "not finite");
    if (!WithinLimit(c[i], kMaxCovarianceMm2)) {
      return FieldError(
          absl::StrCat(field, "[", i, "]"),
          absl::StrFormat("%g mm^2 is beyond +-%g mm^2 (a standard deviation "
                          "of %s)",
                          c[i], kMaxCovarianceMm2, kTcpRange.why));
    }
    (*out)(i / 3, i % 3) = c[i];
  }
  const double largest = out->cwiseAbs().maxCoeff();
  const double asymmetry = (*out - out->transpose()).cwiseAbs().maxCoeff();
  if (!(asymmetry <= 1e-9 * (1.0 + largest))) {
    return FieldError(field, absl::StrFormat("not symmetric (entries differ "
                                             "by up to %g mm^2 from their "
                                             "transposes)",
                                             asymmetry));
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
  eigen.compute(*out, Eigen::EigenvaluesOnly);
  // Rounding may leave a zero eigenvalue slightly negative.
  if (!(eigen.eigenvalues().minCoeff() >= -1e-9 * largest)) {
    return FieldError(
        field, absl::StrFormat("not positive semi-definite (an eigenvalue of "
                               "%g mm^2: no variance is negative)",
                               eigen.eigenvalues().minCoeff()));
  }
  return absl::OkStatus();
}

// The options' magnitudes, each refusal naming its field.
absl::Status CheckOptions(const v1::SolveOptions& in) {
  if (!ZeroOrWithin(in.loss_scale_mm(), kMinLossScaleMm, kMaxLossScaleMm)) {
    return FieldError(
        "options.loss_scale_mm",
        absl::StrFormat("%g mm is outside [%g, %g] mm (1 nm to the 100 m of "
                        "the world); 0 takes the scale from the data",
                        in.loss_scale_mm(), kMinLossScaleMm, kMaxLossScaleMm));
  }
  if (!ZeroOrWithin(in.sigma_mm(), kMinSigmaMm, kMaxSigmaMm)) {
    return FieldError(
        "options.sigma_mm",
        absl::StrFormat("%g mm is outside [%g, %g] mm (a touch noise from 1 "
                        "nm to 1 m); 0 estimates it from the residuals",
                        in.sigma_mm(), kMinSigmaMm, kMaxSigmaMm));
  }
  if (!ZeroOrWithin(in.outlier_threshold_sigma(), kMinOutlierThresholdSigma,
                    kMaxOutlierThresholdSigma)) {
    return FieldError(
        "options.outlier_threshold_sigma",
        absl::StrFormat("%g is outside [%g, %g] sigma (below 1 most clean "
                        "touches are outliers); 0 is the default, 4.03",
                        in.outlier_threshold_sigma(), kMinOutlierThresholdSigma,
                        kMaxOutlierThresholdSigma));
  }
  return absl::OkStatus();
}

LossType ToLoss(v1::Loss loss) {
  switch (loss) {
    case v1::LOSS_NONE:
      return LossType::kNone;
    case v1::LOSS_HUBER:
      return LossType::kHuber;
    case v1::LOSS_SOFT_L1:
      return LossType::kSoftL1;
    case v1::LOSS_TUKEY:
      return LossType::kTukey;
    default:
      return LossType::kCauchy;
  }
}

v1::Loss FromLoss(LossType loss) {
  switch (loss) {
    case LossType::kNone:
      return v1::LOSS_NONE;
    case LossType::kHuber:
      return v1::LOSS_HUBER;
    case LossType::kCauchy:
      return v1::LOSS_CAUCHY;
    case LossType::kSoftL1:
      return v1::LOSS_SOFT_L1;
    case LossType::kTukey:
      return v1::LOSS_TUKEY;
  }
  return v1::LOSS_UNSPECIFIED;
}

v1::Method FromMethod(Method method) {
  switch (method) {
    case Method::kMultiApproach:
      return v1::METHOD_MULTI_APPROACH;
    case Method::kBaseTool:
      return v1::METHOD_BASE_TOOL;
    case Method::kDirectCad:
      return v1::METHOD_DIRECT_CAD;
    case Method::kDirectMeasured:
      return v1::METHOD_DIRECT_MEASURED;
  }
  return v1::METHOD_UNSPECIFIED;
}

v1::Status FromStatus(SolveStatus status) {
  switch (status) {
    case SolveStatus::kOk:
      return v1::STATUS_OK;
    case SolveStatus::kUnderdetermined:
      return v1::STATUS_UNDERDETERMINED;
    case SolveStatus::kInvalidInput:
      return v1::STATUS_INVALID_INPUT;
    case SolveStatus::kFailed:
      return v1::STATUS_FAILED;
    case SolveStatus::kNotSolved:
      return v1::STATUS_UNSPECIFIED;
  }
  return v1::STATUS_UNSPECIFIED;
}

Method ResolveMethod(const v1::Problem& proto) {
  switch (proto.method()) {
    case v1::METHOD_MULTI_APPROACH:
      return Method::kMultiApproach;
    case v1::METHOD_BASE_TOOL:
      return Method::kBaseTool;
    case v1::METHOD_DIRECT_CAD:
      return Method::kDirectCad;
    case v1::METHOD_DIRECT_MEASURED:
      return Method::kDirectMeasured;
    default:
      break;
  }
  if (proto.has_pin()) return Method::kDirectMeasured;
  for (const v1::Pose& pose : proto.poses()) {
    if (pose.role() == v1::POSE_ROLE_REFERENCE) return Method::kBaseTool;
  }
  if (proto.poses().empty() && proto.has_cad_tcp()) return Method::kDirectCad;
  return Method::kMultiApproach;
}

absl::Status ToMotion(const v1::RigidTransform& t, const std::string& field,
                      const std::string& source, RigidMotion* out) {
  if (!std::isfinite(t.x_mm()) || !std::isfinite(t.y_mm()) ||
      !std::isfinite(t.z_mm()) || !std::isfinite(t.qw()) ||
      !std::isfinite(t.qx()) || !std::isfinite(t.qy()) ||
      !std::isfinite(t.qz())) {
    return FieldError(field, "not a finite number", source);
  }
  static const char* const kNames[3] = {"x_mm", "y_mm", "z_mm"};
  const double xyz[3] = {t.x_mm(), t.y_mm(), t.z_mm()};
  absl::Status range =
      CheckCoordinates(xyz, field, kNames, kWorldRange, source);
  if (!range.ok()) return range;
  out->translation_mm = Eigen::Vector3d(t.x_mm(), t.y_mm(), t.z_mm());
  Eigen::Quaterniond q(t.qw(), t.qx(), t.qy(), t.qz());
  if (q.coeffs().isZero(0.0)) {
    out->rotation = Eigen::Matrix3d::Identity();
    return absl::OkStatus();
  }
  if (std::abs(q.norm() - 1.0) > 1e-6) {
    return FieldError(
        field, absl::StrCat("quaternion norm ", q.norm(), ", expected 1"),
        source);
  }
  out->rotation = q.normalized().toRotationMatrix();
  return absl::OkStatus();
}

// Poses given as joints: the flange pose by forward kinematics.
absl::Status JointPose(const v1::Pose& in, int index,
                       const KinematicChain& chain, std::vector<double>* q,
                       FlangePose* out) {
  if (in.has_position() ||
      in.orientation_case() != v1::Pose::ORIENTATION_NOT_SET) {
    return FieldError(PoseField(index),
                      "has both joints and a flange position or orientation; "
                      "give one",
                      in.source());
  }
  q->resize(chain.joints.size());
  JointValueError error;
  if (!ModelJointValues(chain, in.joints().data(), in.joints_size(), q->data(),
                        &error)) {
    const std::string field = PoseField(index);
    return FieldError(error.joint < 0
                          ? field + ".joints"
                          : absl::StrCat(field, ".joints[", error.joint, "]"),
                      error.message, in.source());
  }
  ForwardKinematics(chain, q->data(), &out->world_from_flange_rotation,
                    &out->flange_in_world);
  // Each link is within the world range, but a long chain of them need not
  // be.
  const Eigen::Vector3d& p = out->flange_in_world;
  if (!out->world_from_flange_rotation.allFinite() || !p.allFinite() ||
      !(p.cwiseAbs().maxCoeff() <= kWorldRange.limit_mm)) {
    return FieldError(
        PoseField(index),
        absl::StrFormat("the robot model puts the flange at (%g, %g, %g) mm, "
                        "beyond +-%g mm (%s)",
                        p.x(), p.y(), p.z(), kWorldRange.limit_mm,
                        kWorldRange.why),
        in.source());
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ChainFromProto(const v1::RobotModel& model,
                            KinematicChain* chain) {
  *chain = KinematicChain();
  chain->name = model.name();
  const std::string& source = model.source();
  if (model.joints().empty()) {
    return FieldError("robot_model.joints", "none given", source);
  }
  chain->joints.resize(model.joints_size());
  for (int i = 0; i < model.joints_size(); ++i) {
    const v1::RobotJoint& in = model.joints(i);
    const std::string field = absl::StrCat("robot_model.joints[", i, "]");
    KinematicJoint& out = chain->joints[i];
    out.name = in.name();
    absl::Status status =
        ToMotion(in.parent_from_joint(), field + ".parent_from_joint", source,
                 &out.parent_from_joint);
    if (!status.ok()) return status;
    const Eigen::Vector3d axis(in.axis_x(), in.axis_y(), in.axis_z());
    if (!axis.allFinite() || axis.norm() < 1e-9) {
      return FieldError(field + ".axis", "zero or not finite", source);
    }
    out.axis = axis.normalized();
    if (!std::isfinite(in.offset_rad())) {
      return FieldError(field + ".offset_rad", "not a finite number", source);
    }
    if (!WithinLimit(in.offset_rad(), kMaxAngleRad)) {
      return FieldError(
          field + ".offset_rad",
          absl::StrFormat("%g rad is beyond +-%.0f rad (%.0f "
                          "turns)",
                          in.offset_rad(), kMaxAngleRad, kMaxAngleTurns),
          source);
    }
    out.offset_rad = in.offset_rad();
    if (in.has_limits()) {
      const v1::JointLimits& l = in.limits();
      if (!std::isfinite(l.lower_rad()) || !std::isfinite(l.upper_rad()) ||
          l.lower_rad() > l.upper_rad()) {
        return FieldError(field + ".limits",
                          absl::StrCat("[", l.lower_rad(), ", ", l.upper_rad(),
                                       "] rad is not an interval"),
                          source);
      }
      out.has_limits = true;
      out.lower_rad = l.lower_rad();
      out.upper_rad = l.upper_rad();
    }
  }
  absl::Status status =
      ToMotion(model.joint_from_flange(), "robot_model.joint_from_flange",
               source, &chain->joint_from_flange);
  if (!status.ok()) return status;
  for (int c = 0; c < model.couplings_size(); ++c) {
    const v1::JointCoupling& in = model.couplings(c);
    const int n = model.joints_size();
    if (in.joint_number() < 1 || in.joint_number() > n ||
        in.source_joint_number() < 1 || in.source_joint_number() > n ||
        in.joint_number() == in.source_joint_number() ||
        !std::isfinite(in.factor())) {
      return FieldError(
          absl::StrCat("robot_model.couplings[", c, "]"),
          absl::StrCat("joint_number ", in.joint_number(),
                       ", source_joint_number ", in.source_joint_number(),
                       ": expected two different joints of 1..", n,
                       " and a finite factor"),
          source);
    }
    chain->couplings.push_back(
        {in.joint_number() - 1, in.source_joint_number() - 1, in.factor()});
  }
  std::string error;
  if (!chain->IsValid(&error)) return FieldError("robot_model", error, source);
  return absl::OkStatus();
}

absl::Status FromProto(const v1::Problem& proto, Problem* problem,
                       SolveOptions* options, const KinematicChain* model,
                       PoseRotations rotations) {
  *problem = Problem();
  *options = SolveOptions();
  problem->method = ResolveMethod(proto);
  problem->poses.resize(proto.poses_size());
  const bool given_rotations =
      static_cast<int>(rotations.size()) == proto.poses_size();
  // The chain: the one given, or converted once when the first pose given
  // as joints needs it.
  KinematicChain converted;
  const KinematicChain* chain = model;
  std::vector<double> q;
  for (int i = 0; i < proto.poses_size(); ++i) {
    const v1::Pose& in = proto.poses(i);
    if (!in.joints().empty()) {
      if (chain == nullptr) {
        if (!proto.has_robot_model()) {
          return proto.robot_model_name().empty()
                     ? FieldError("robot_model",
                                  absl::StrCat(PoseField(i),
                                               " is given as joints; a robot "
                                               "model is needed"))
                     : FieldError("robot_model_name",
                                  absl::StrCat("'", proto.robot_model_name(),
                                               "' was not resolved to a "
                                               "robot_model (only the server "
                                               "keeps robot models by name)"));
        }
        absl::Status status = ChainFromProto(proto.robot_model(), &converted);
        if (!status.ok()) return status;
        chain = &converted;
      }
      absl::Status status = JointPose(in, i, *chain, &q, &problem->poses[i]);
      if (!status.ok()) return status;
    } else {
      if (!in.has_position()) {
        return FieldError(PoseField(i) + ".position", "missing", in.source());
      }
      absl::Status position = CheckVector(
          in.position(), PoseField(i) + ".position", kWorldRange, in.source());
      if (!position.ok()) return position;
      FlangePose& out = problem->poses[i];
      out.flange_in_world = ToEigen(in.position());
      if (given_rotations) {
        out.world_from_flange_rotation = rotations[i];
      } else {
        absl::Status status =
            ToRotation(in, i, &out.world_from_flange_rotation);
        if (!status.ok()) return status;
      }
    }
    FlangePose& out = problem->poses[i];
    out.group = in.group();
    switch (in.role()) {
      case v1::POSE_ROLE_TOOL:
        out.role = PoseRole::kTool;
        break;
      case v1::POSE_ROLE_REFERENCE:
        out.role = PoseRole::kReference;
        break;
      case v1::POSE_ROLE_ORIGIN:
        out.role = PoseRole::kOrigin;
        break;
      case v1::POSE_ROLE_AXIS:
      case v1::POSE_ROLE_PLANE:
      case v1::POSE_ROLE_JOG: {
        out.role = in.role() == v1::POSE_ROLE_AXIS    ? PoseRole::kAxis
                   : in.role() == v1::POSE_ROLE_PLANE ? PoseRole::kPlane
                                                      : PoseRole::kJog;
        absl::Status status = ToOrientationRole(in, i, &out);
        if (!status.ok()) return status;
        break;
      }
      default:
        return FieldError(PoseField(i) + ".role", "unknown role", in.source());
    }
  }
  if (proto.has_reference_tcp()) {
    absl::Status tcp =
        CheckVector(proto.reference_tcp(), "reference_tcp", kTcpRange);
    if (!tcp.ok()) return tcp;
    TcpPrior reference;
    reference.tcp_in_flange = ToEigen(proto.reference_tcp());
    absl::Status status =
        ToCovariance(proto.reference_tcp_covariance(),
                     "reference_tcp_covariance", &reference.covariance_mm2);
    if (!status.ok()) return status;
    problem->reference_tcp = reference;
  }
  if (proto.has_pin()) {
    absl::Status pin = CheckVector(proto.pin(), "pin", kWorldRange);
    if (!pin.ok()) return pin;
    problem->pin_in_world = ToEigen(proto.pin());
  }
  if (proto.has_cad_tcp()) {
    const v1::KnownTcp& cad = proto.cad_tcp();
    absl::Status tcp = CheckVector(cad.tcp(), "cad_tcp.tcp", kTcpRange);
    if (!tcp.ok()) return tcp;
    if (!ZeroOrWithin(cad.sigma_mm(), kMinSigmaMm, kMaxTcpCoordinateMm)) {
      return FieldError(
          "cad_tcp.sigma_mm",
          absl::StrFormat("%g mm is outside [%g, %g] mm; 0 takes the CAD TCP "
                          "as exact",
                          cad.sigma_mm(), kMinSigmaMm, kMaxTcpCoordinateMm));
    }
    TcpPrior prior;
    prior.tcp_in_flange = ToEigen(cad.tcp());
    prior.covariance_mm2 =
        cad.sigma_mm() * cad.sigma_mm() * Eigen::Matrix3d::Identity();
    problem->cad_tcp = prior;
  }
  if (proto.has_cad_frame()) {
    const v1::KnownFrame& cad = proto.cad_frame();
    const v1::Quaternion& q = cad.rotation();
    FramePrior frame;
    std::string error;
    if (!RotationFromQuaternion(q.w(), q.x(), q.y(), q.z(),
                                &frame.tool_rotation, &error)) {
      return FieldError("cad_frame.rotation", error);
    }
    if (!std::isfinite(cad.sigma_deg()) || cad.sigma_deg() < 0.0) {
      return FieldError("cad_frame.sigma_deg", "must be a finite number >= 0");
    }
    frame.sigma_rad = cad.sigma_deg() * kDegToRad;
    problem->cad_frame = frame;
  }
  problem->free_spin = proto.free_spin();
  if (problem->method == Method::kDirectCad && !proto.has_cad_tcp()) {
    return FieldError("cad_tcp", "the CAD method needs the CAD TCP");
  }
  if (problem->method != Method::kDirectCad && proto.poses().empty()) {
    return FieldError("poses", "no poses");
  }
  const v1::SolveOptions& in = proto.options();
  absl::Status checked = CheckOptions(in);
  if (!checked.ok()) return checked;
  options->loss = ToLoss(in.loss());
  options->loss_scale_mm = in.loss_scale_mm();
  options->sigma_mm = in.sigma_mm();
  options->formulation = in.formulation() == v1::FORMULATION_PAIRWISE
                             ? Formulation::kPairwise
                             : Formulation::kPivot;
  if (in.outlier_threshold_sigma() != 0.0) {
    options->outlier_threshold_sigma = in.outlier_threshold_sigma();
  }
  if (in.jog_sigma_mm() != 0.0) options->jog_sigma_mm = in.jog_sigma_mm();
  std::string error;
  if (!options->IsValid(&error)) return FieldError("options", error);
  return absl::OkStatus();
}

v1::Result ToProto(const v1::Problem& proto, const SolveResult& solved) {
  v1::Result result;
  result.set_robot(proto.robot());
  result.set_tool(proto.tool());
  result.set_source(proto.source());
  result.set_status(FromStatus(solved.status));
  result.set_message(solved.status == SolveStatus::kInvalidInput
                         ? solved.message + PoseSourceOf(proto, solved.message)
                         : solved.message);
  for (const std::string& warning : solved.warnings) {
    result.add_warnings(warning);
  }
  result.set_method(FromMethod(solved.method));
  result.set_formulation(solved.formulation == Formulation::kPairwise
                             ? v1::FORMULATION_PAIRWISE
                             : v1::FORMULATION_PIVOT);
  result.set_loss(FromLoss(solved.loss));
  result.set_pose_count(proto.poses_size());
  result.set_max_orientation_spread_deg(solved.max_orientation_spread_deg);
  for (int k = 0; k < 3; ++k) {
    result.add_singular_values(solved.singular_values[k]);
  }
  if (std::isfinite(solved.condition_number)) {
    result.set_condition_number(solved.condition_number);
  }
  for (const Eigen::Vector3d& d : solved.unobservable_directions_in_flange) {
    SetVector(d, result.add_unobservable_directions());
  }
  if (solved.status != SolveStatus::kOk) return result;

  SetVector(solved.tcp_in_flange, result.mutable_tcp());
  if (solved.has_covariance) {
    SetMatrix(solved.tcp_covariance_mm2, result.mutable_tcp_covariance());
    SetVector(solved.tcp_covariance_mm2.diagonal().cwiseMax(0.0).cwiseSqrt(),
              result.mutable_tcp_stddev_mm());
  }
  for (int index : solved.outliers) result.add_outliers(index);
  result.set_rms_residual_mm(solved.rms_residual_mm);
  result.set_mean_residual_mm(solved.mean_residual_mm);
  result.set_max_residual_mm(solved.max_residual_mm);
  for (size_t i = 0; i < solved.residual_mm.size(); ++i) {
    const v1::Pose& pose = proto.poses(i);
    v1::PoseResidual* r = result.add_residuals();
    r->set_index(static_cast<int>(i));
    r->set_id(pose.id());
    r->set_group(pose.group());
    r->set_role(pose.role());
    r->set_distance_mm(solved.residual_mm[i]);
    r->set_outlier(solved.is_outlier[i]);
  }
  for (const PinResult& pin : solved.pins) {
    v1::PinEstimate* p = result.add_pins();
    p->set_group(pin.group);
    SetVector(pin.pin_in_world, p->mutable_position());
    if (solved.has_covariance && !pin.covariance_mm2.isZero(0.0)) {
      SetMatrix(pin.covariance_mm2, p->mutable_covariance());
    }
  }
  result.set_sigma_mm(solved.sigma_mm);
  result.set_sigma_estimated(solved.sigma_estimated);
  result.set_loss_scale_mm(solved.loss_scale_mm);
  result.set_inlier_count(solved.inlier_count);
  for (const GroupResult& g : solved.group_results) {
    v1::GroupEstimate* e = result.add_group_estimates();
    e->set_group(g.group);
    e->set_pose_count(g.pose_count);
    e->set_observable(g.observable);
    if (g.observable) SetVector(g.tcp_in_flange, e->mutable_tcp());
  }
  result.set_group_spread_mm(solved.group_spread_mm);
  result.set_iterations(solved.iterations);
  if (solved.tool_frame) {
    SetToolFrame(*solved.tool_frame, result.mutable_tool_frame());
  }
  return result;
}

namespace {

v1::Result ConvertAndSolve(const v1::Problem& proto,
                           const std::atomic<bool>* cancel,
                           const KinematicChain* model,
                           PoseRotations rotations) {
  Problem problem;
  SolveOptions options;
  const absl::Status status =
      FromProto(proto, &problem, &options, model, rotations);
  if (!status.ok()) {
    return InvalidInputResult(proto, std::string(status.message()));
  }
  options.cancel = cancel;
  return ToProto(proto, Solve(problem, options));
}

}  // namespace

v1::Result SolveProblem(const v1::Problem& proto,
                        const std::atomic<bool>* cancel,
                        const KinematicChain* model) {
  return ConvertAndSolve(proto, cancel, model, {});
}

v1::Result SolveProblem(const v1::Problem& proto, PoseRotations rotations) {
  return ConvertAndSolve(proto, nullptr, nullptr, rotations);
}

}  // namespace tcpcal
