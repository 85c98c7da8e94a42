// No input takes the process down, and none is answered OK with a number
// that is not finite: the crash inputs and their like
// (hostile_inputs.h) with every loss and formulation through the engine
// edge (the local CLI's path and the server's), the solver's own refusals
// for a caller that bypasses the edge, inputs at the edges of the ranges
// (solver/limits.h) solved to finite answers, the guard in front of Ceres
// and the last guard of Solve().
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "engine/convert.h"
#include "solver/calibration.h"
#include "solver/internal/fit_state.h"
#include "solver/internal/initial_guess.h"
#include "solver/internal/observability.h"
#include "solver/internal/refine.h"
#include "solver/internal/result_guard.h"
#include "solver/internal/robust_fit.h"
#include "solver/limits.h"
#include "solver/rotation.h"
#include "tests/hostile_inputs.h"
#include "tests/solver_test_util.h"

namespace tcpcal {
namespace {

using testing::AllFormulations;
using testing::AllLosses;
using testing::HostileCases;
using testing::WithLossAndFormulation;

const double kNan = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

std::string Label(v1::Loss loss, v1::Formulation formulation) {
  return v1::Loss_Name(loss) + " " + v1::Formulation_Name(formulation);
}

bool AllFinite(const v1::Result& r) {
  auto finite = [](const v1::Vector3& v) {
    return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
  };
  bool ok = finite(r.tcp()) && finite(r.tcp_stddev_mm()) &&
            std::isfinite(r.rms_residual_mm()) &&
            std::isfinite(r.mean_residual_mm()) &&
            std::isfinite(r.max_residual_mm()) && std::isfinite(r.sigma_mm()) &&
            std::isfinite(r.loss_scale_mm()) &&
            std::isfinite(r.condition_number()) &&
            std::isfinite(r.group_spread_mm()) &&
            std::isfinite(r.max_orientation_spread_deg());
  for (double c : r.tcp_covariance()) ok = ok && std::isfinite(c);
  for (double s : r.singular_values()) ok = ok && std::isfinite(s);
  for (const v1::PoseResidual& e : r.residuals()) {
    ok = ok && std::isfinite(e.distance_mm());
  }
  for (const v1::PinEstimate& pin : r.pins()) {
    ok = ok && finite(pin.position());
    for (double c : pin.covariance()) ok = ok && std::isfinite(c);
  }
  for (const v1::Vector3& d : r.unobservable_directions()) ok = ok && finite(d);
  for (const v1::GroupEstimate& g : r.group_estimates()) {
    ok = ok && finite(g.tcp());
  }
  return ok;
}

TEST(HostileInput, TheUnchangedProblemsSolve) {
  for (v1::Problem base :
       {testing::FourPointProblem(), testing::JointProblem()}) {
    for (v1::Loss loss : AllLosses()) {
      for (v1::Formulation formulation : AllFormulations()) {
        const v1::Result r =
            SolveProblem(WithLossAndFormulation(base, loss, formulation));
        EXPECT_NE(r.status(), v1::STATUS_INVALID_INPUT)
            << base.robot() << " " << Label(loss, formulation) << ": "
            << r.message();
        EXPECT_NE(r.status(), v1::STATUS_FAILED) << r.message();
      }
    }
  }
}

// The crash inputs (and their like) with every loss and formulation:
// refused at the edge, naming the field, never an abort.
TEST(HostileInput, RefusedAtTheEdgeNamingTheField) {
  for (const testing::HostileCase& c : HostileCases()) {
    for (v1::Loss loss : AllLosses()) {
      for (v1::Formulation formulation : AllFormulations()) {
        const v1::Result r =
            SolveProblem(WithLossAndFormulation(c.problem, loss, formulation));
        EXPECT_EQ(r.status(), v1::STATUS_INVALID_INPUT)
            << c.name << " " << Label(loss, formulation) << ": " << r.message();
        EXPECT_EQ(r.message().rfind(c.field, 0), 0u)
            << c.name << ": '" << r.message() << "' does not start with '"
            << c.field << "'";
        EXPECT_TRUE(AllFinite(r)) << c.name;
      }
    }
  }
}

TEST(HostileInput, MessagesSayTheRangeAndWhy) {
  v1::Problem p = testing::FourPointProblem();
  p.mutable_poses(2)->mutable_position()->set_x(1e20);
  p.mutable_poses(2)->set_source("cell7.csv:4");
  EXPECT_EQ(SolveProblem(p).message(),
            "poses[2].position.x: 1e+20 mm is beyond +-100000 mm (100 m, "
            "farther than any robot cell reaches: a length unit mistake?) "
            "(cell7.csv:4)");
  p = testing::FourPointProblem();
  p.mutable_options()->set_sigma_mm(1e155);
  EXPECT_EQ(SolveProblem(p).message(),
            "options.sigma_mm: 1e+155 mm is outside [1e-06, 1000] mm (a "
            "touch noise from 1 nm to 1 m); 0 estimates it from the "
            "residuals");
}

// The edges of the ranges are accepted, and solved to finite numbers with
// every loss and formulation.
TEST(HostileInput, TheEdgesOfTheRangesSolveToFiniteAnswers) {
  std::vector<std::pair<std::string, v1::Problem>> edges;
  auto add = [&edges](const std::string& name, v1::Problem p) {
    edges.emplace_back(name, std::move(p));
  };
  v1::Problem p = testing::FourPointProblem();
  for (int i = 0; i < p.poses_size(); ++i) {
    v1::Vector3* position = p.mutable_poses(i)->mutable_position();
    position->set_x(position->x() + kMaxWorldCoordinateMm - 1000.0);
    position->set_y(position->y() - kMaxWorldCoordinateMm + 1000.0);
  }
  add("positions at the world's edge", p);
  for (double sigma : {kMinSigmaMm, kMaxSigmaMm}) {
    p = testing::FourPointProblem();
    p.mutable_options()->set_sigma_mm(sigma);
    add("sigma " + std::to_string(sigma), p);
  }
  for (double scale : {kMinLossScaleMm, kMaxLossScaleMm}) {
    p = testing::FourPointProblem();
    p.mutable_options()->set_loss_scale_mm(scale);
    add("loss scale " + std::to_string(scale), p);
  }
  for (double k : {kMinOutlierThresholdSigma, kMaxOutlierThresholdSigma}) {
    p = testing::FourPointProblem();
    p.mutable_options()->set_outlier_threshold_sigma(k);
    add("outlier threshold " + std::to_string(k), p);
  }
  p = testing::FourPointProblem();
  p.mutable_pin()->set_x(kMaxWorldCoordinateMm);
  p.mutable_pin()->set_y(-kMaxWorldCoordinateMm);
  add("a measured pin 100 m away from the poses", p);
  p = testing::FourPointProblem();
  p.mutable_cad_tcp()->mutable_tcp()->set_z(kMaxTcpCoordinateMm);
  p.mutable_cad_tcp()->set_sigma_mm(kMinSigmaMm);
  add("a 1 nm CAD prior 10 m away", p);
  p = testing::FourPointProblem();
  p.mutable_poses(0)->set_role(v1::POSE_ROLE_REFERENCE);
  p.mutable_reference_tcp()->set_z(-kMaxTcpCoordinateMm);
  for (int i = 0; i < 9; ++i) {
    p.add_reference_tcp_covariance(i == 0 ? kMaxCovarianceMm2 : 0.0);
  }
  add("a reference TCP at the range's edge, singular covariance", p);
  p = testing::FourPointProblem();
  p.mutable_poses(1)->mutable_position()->set_z(kMaxWorldCoordinateMm);
  add("one mis-touch 100 m off", p);
  p = testing::FourPointProblem();
  for (int i = 0; i < 4; ++i) *p.add_poses() = p.poses(i);
  for (int i = 0; i < p.poses_size(); ++i) {
    p.mutable_poses(i)->set_group(i % 4);
  }
  add("four groups of two", p);
  for (const auto& [name, problem] : edges) {
    for (v1::Loss loss : AllLosses()) {
      for (v1::Formulation formulation : AllFormulations()) {
        const v1::Result r =
            SolveProblem(WithLossAndFormulation(problem, loss, formulation));
        // The pairwise form is the multi-approach method's only.
        const bool pairwise_refused =
            formulation == v1::FORMULATION_PAIRWISE &&
            (problem.has_pin() || problem.has_reference_tcp());
        if (pairwise_refused) {
          EXPECT_EQ(r.status(), v1::STATUS_INVALID_INPUT) << r.message();
        } else {
          EXPECT_NE(r.status(), v1::STATUS_INVALID_INPUT)
              << name << " " << Label(loss, formulation) << ": " << r.message();
        }
        EXPECT_TRUE(AllFinite(r)) << name << " " << Label(loss, formulation)
                                  << ": " << r.DebugString();
        if (r.status() == v1::STATUS_OK) EXPECT_TRUE(r.has_tcp()) << name;
      }
    }
  }
}

// A caller of the solver that bypasses the edge (a benchmark, a test, the
// next front end) gets the same refusals from Solve() itself.
TEST(HostileInput, TheSolverRefusesWhatTheEdgeWould) {
  for (const testing::HostileCase& c : HostileCases()) {
    if (!c.solver_refuses) continue;
    for (v1::Loss loss : AllLosses()) {
      for (v1::Formulation formulation : AllFormulations()) {
        v1::Problem proto =
            WithLossAndFormulation(c.problem, loss, formulation);
        // Convert without the edge's checks: the fields as they are.
        Problem problem;
        SolveOptions options;
        if (FromProto(proto, &problem, &options).ok()) {
          ADD_FAILURE() << c.name << " passed the edge";
          continue;
        }
        problem = Problem();
        options = SolveOptions();
        options.loss = loss == v1::LOSS_NONE      ? LossType::kNone
                       : loss == v1::LOSS_HUBER   ? LossType::kHuber
                       : loss == v1::LOSS_SOFT_L1 ? LossType::kSoftL1
                       : loss == v1::LOSS_TUKEY   ? LossType::kTukey
                                                  : LossType::kCauchy;
        options.formulation = formulation == v1::FORMULATION_PAIRWISE
                                  ? Formulation::kPairwise
                                  : Formulation::kPivot;
        options.sigma_mm = proto.options().sigma_mm();
        options.loss_scale_mm = proto.options().loss_scale_mm();
        if (proto.options().outlier_threshold_sigma() != 0.0) {
          options.outlier_threshold_sigma =
              proto.options().outlier_threshold_sigma();
        }
        for (const v1::Pose& in : proto.poses()) {
          FlangePose pose;
          pose.flange_in_world = Eigen::Vector3d(
              in.position().x(), in.position().y(), in.position().z());
          // The quaternion's rotation even where the edge refuses it.
          const v1::Quaternion& q = in.quaternion();
          pose.world_from_flange_rotation =
              Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).toRotationMatrix();
          pose.role = in.role() == v1::POSE_ROLE_REFERENCE
                          ? PoseRole::kReference
                          : PoseRole::kTool;
          problem.poses.push_back(pose);
        }
        if (proto.has_pin()) {
          problem.method = Method::kDirectMeasured;
          problem.pin_in_world = Eigen::Vector3d(
              proto.pin().x(), proto.pin().y(), proto.pin().z());
        }
        if (proto.has_reference_tcp()) {
          problem.method = Method::kBaseTool;
          TcpPrior reference;
          reference.tcp_in_flange = Eigen::Vector3d(proto.reference_tcp().x(),
                                                    proto.reference_tcp().y(),
                                                    proto.reference_tcp().z());
          for (int i = 0; i < proto.reference_tcp_covariance_size(); ++i) {
            reference.covariance_mm2(i / 3, i % 3) =
                proto.reference_tcp_covariance(i);
          }
          problem.reference_tcp = reference;
        }
        if (proto.has_cad_tcp()) {
          TcpPrior prior;
          prior.tcp_in_flange = Eigen::Vector3d(proto.cad_tcp().tcp().x(),
                                                proto.cad_tcp().tcp().y(),
                                                proto.cad_tcp().tcp().z());
          const double s = proto.cad_tcp().sigma_mm();
          prior.covariance_mm2 = s * s * Eigen::Matrix3d::Identity();
          problem.cad_tcp = prior;
        }
        const SolveResult result = Solve(problem, options);
        EXPECT_NE(result.status, SolveStatus::kOk)
            << c.name << " " << Label(loss, formulation) << ": "
            << result.message;
        EXPECT_TRUE(internal::FirstNonFinite(result).empty())
            << c.name << ": " << internal::FirstNonFinite(result);
      }
    }
  }
}

TEST(HostileInput, RotationConversionsRefuseUnusableAngles) {
  Eigen::Matrix3d r;
  std::string error;
  EXPECT_FALSE(RotationFromRotationVector(1e241, 1e241, -1e241, &r, &error));
  EXPECT_EQ(error.rfind("rotation vector angle 1.73205e+241 rad is beyond", 0),
            0u)
      << error;
  EXPECT_TRUE(RotationFromRotationVector(kMaxAngleRad * 0.99, 0, 0, &r, &error))
      << error;
  EXPECT_TRUE(r.allFinite());
  EXPECT_FALSE(RotationFromKukaAbc(0, kMaxAngleDeg * 1.01, 0, &r, &error));
  EXPECT_EQ(error.rfind("b = 363600 deg is beyond +-360000 deg", 0), 0u)
      << error;
  EXPECT_TRUE(RotationFromFanucWpr(-kMaxAngleDeg, 0, kMaxAngleDeg, &r, &error));
  // Entries of 1e200 overflow R^T R to inf - inf = NaN, which the old
  // comparisons let through into a NaN rotation.
  double m[9];
  for (int i = 0; i < 9; ++i) m[i] = i % 2 == 0 ? 1e200 : -1e200;
  EXPECT_FALSE(RotationFromMatrix(m, &r, &error));
  EXPECT_TRUE(RotationFromQuaternion(1.0, 0.0, 0.0, 0.0, &r, &error));
  EXPECT_FALSE(RotationFromQuaternion(1e300, 1e300, 0.0, 0.0, &r, &error));
}

TEST(HostileInput, JointValuesBeyondAThousandTurnsAreRefused) {
  KinematicChain chain;
  chain.joints.resize(1);
  double model = 0.0;
  JointValueError error;
  const double beyond = kMaxAngleRad * 1.001;
  EXPECT_FALSE(ModelJointValues(chain, &beyond, 1, &model, &error));
  EXPECT_EQ(error.joint, 0);
  EXPECT_EQ(error.message.rfind("6289.47 rad is beyond +-6283 rad", 0), 0u)
      << error.message;
  const double within = kMaxAngleRad * 0.999;
  EXPECT_TRUE(ModelJointValues(chain, &within, 1, &model, &error));
  chain.joints[0].parent_from_joint.translation_mm.x() = 2e5;
  std::string why;
  EXPECT_FALSE(chain.IsValid(&why));
  EXPECT_NE(why.find("beyond +-100000 mm"), std::string::npos) << why;
}

// The guard in front of Ceres: the SIGABRT was Ceres' CHECK
// rho'(s) > 0 (corrector.cc:94) on a NaN from |r|^2 = inf against a Tukey
// scale^2 of inf. With the ranges checked no input gets there; should a
// fit ever arrive with such numbers, Refine fails the solve instead.
TEST(HostileInput, RefineFailsInsteadOfTrippingCeres) {
  const testing::SyntheticProblem synthetic =
      testing::Make(testing::SyntheticSpec(), 4101);
  // The case: a measured pin at 1e308, whose tip misses are finite
  // but square to inf, and whose Tukey scale (4.685 sigma-hat) is inf too.
  Problem far_pin = synthetic.problem;
  far_pin.method = Method::kDirectMeasured;
  far_pin.pin_in_world = Eigen::Vector3d(1e308, 0.0, 0.0);
  // Positions near 1e300.
  Problem far_poses = synthetic.problem;
  for (FlangePose& pose : far_poses.poses) pose.flange_in_world *= 1e300;
  for (const Problem& problem : {far_pin, far_poses}) {
    for (LossType loss : {LossType::kHuber, LossType::kCauchy,
                          LossType::kSoftL1, LossType::kTukey}) {
      for (Formulation formulation :
           {Formulation::kPivot, Formulation::kPairwise}) {
        SolveOptions options;
        options.loss = loss;
        options.formulation = formulation;
        // Past every range check: the fit set up by hand, as PrepareFit
        // does, and taken through the stages before Refine.
        internal::FitState fit;
        std::string error;
        fit.model = internal::MakeModel(problem, options, &error);
        if (fit.model == nullptr) continue;  // Pairwise with a known pin.
        fit.pose_count = static_cast<int>(problem.poses.size());
        fit.tool_poses = fit.pose_count;
        SolveResult result;
        ASSERT_TRUE(internal::CheckObservability(options, &fit, &result));
        ASSERT_TRUE(internal::InitialGuess(options, &fit, &result));
        internal::RobustFit(options, &fit, &result);
        EXPECT_FALSE(internal::Refine(options, &fit, &result));
        EXPECT_EQ(result.status, SolveStatus::kFailed);
        EXPECT_NE(result.message.find("numerical failure"), std::string::npos)
            << result.message;
      }
    }
  }
}

TEST(ResultGuard, FailsAnOkResultWithANaNAndKeepsNoNumber) {
  SolveResult result;
  result.status = SolveStatus::kOk;
  result.message = "TCP from 4 poses in 1 group(s)";
  result.warnings.push_back("a warning");
  result.tcp_in_flange = Eigen::Vector3d(1.0, kNan, 3.0);
  result.has_covariance = true;
  result.tcp_covariance_mm2 = Eigen::Matrix3d::Identity();
  result.residual_mm = {0.1, 0.2};
  result.rms_residual_mm = 0.15;
  internal::GuardFinite(&result);
  EXPECT_EQ(result.status, SolveStatus::kFailed);
  EXPECT_EQ(result.message,
            "numerical failure: tcp_in_flange.y = nan (was OK); the poses or "
            "options are too extreme to solve");
  EXPECT_EQ(result.warnings, std::vector<std::string>{"a warning"});
  EXPECT_FALSE(result.has_covariance);
  EXPECT_TRUE(result.residual_mm.empty());
  EXPECT_EQ(result.rms_residual_mm, 0.0);
  EXPECT_TRUE(internal::FirstNonFinite(result).empty());
}

TEST(ResultGuard, NamesEveryKindOfNumber) {
  auto first = [](void (*spoil)(SolveResult*)) {
    SolveResult r;
    r.status = SolveStatus::kOk;
    r.pins.resize(2);
    r.group_results.resize(2);
    r.residual_mm = {0.0, 0.0, 0.0};
    spoil(&r);
    return internal::FirstNonFinite(r);
  };
  EXPECT_EQ(first([](SolveResult* r) { r->tcp_covariance_mm2(1, 2) = kInf; }),
            "tcp_covariance_mm2(1,2) = inf");
  EXPECT_EQ(first([](SolveResult* r) { r->pins[1].pin_in_world.z() = -kInf; }),
            "pins[1].pin_in_world.z = -inf");
  EXPECT_EQ(first([](SolveResult* r) { r->residual_mm[2] = kNan; }),
            "residual_mm[2] = nan");
  EXPECT_EQ(first([](SolveResult* r) { r->sigma_mm = kNan; }),
            "sigma_mm = nan");
  EXPECT_EQ(first([](SolveResult* r) { r->max_residual_mm = kInf; }),
            "max_residual_mm = inf");
  EXPECT_EQ(first([](SolveResult* r) {
              r->group_results[0].tcp_in_flange.x() = kNan;
            }),
            "group_results[0].tcp_in_flange.x = nan");
  EXPECT_EQ(first([](SolveResult* r) { r->condition_number = kNan; }),
            "condition_number = nan");
  // A singular information's condition number is honestly infinite.
  EXPECT_EQ(first([](SolveResult* r) { r->condition_number = kInf; }), "");
}

TEST(ResultGuard, AnUnderdeterminedResultWithANaNFailsToo) {
  SolveResult result;
  result.status = SolveStatus::kUnderdetermined;
  result.message = "not determined";
  result.singular_values = Eigen::Vector3d(1.0, kNan, 0.0);
  result.unobservable_directions_in_flange.push_back(Eigen::Vector3d::UnitZ());
  internal::GuardFinite(&result);
  EXPECT_EQ(result.status, SolveStatus::kFailed);
  EXPECT_TRUE(result.unobservable_directions_in_flange.empty());
  EXPECT_EQ(result.singular_values, Eigen::Vector3d::Zero());
}

}  // namespace
}  // namespace tcpcal
