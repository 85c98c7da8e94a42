// The proto <-> solver edge: validation messages name the field, results
// carry what the contract promises, batches isolate bad problems.
#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>
#include <string>

#include "engine/batch.h"
#include "engine/convert.h"
#include "solver/rotation.h"
#include "tests/support/synthetic_frame.h"

namespace tcpcal {
namespace {

// Four approaches of the shared four_point.csv (r1/gripper).
constexpr char kFourPoint[] = R"pb(
  robot: "r1"
  tool: "gripper"
  poses {
    position { x: 739.398947 y: -51.832408 z: 284.668363 }
    quaternion { w: 0.136292113 x: -0.983374494 y: 0.118405795 z: 0.019471305 }
    id: "a"
  }
  poses {
    position { x: 745.586210 y: 14.790051 z: 261.938337 }
    quaternion { w: 0.126552297 x: 0.924462922 y: 0.290412070 z: -0.212164211 }
    id: "b"
  }
  poses {
    position { x: 690.193923 y: -85.937798 z: 273.442026 }
    quaternion { w: 0.200504499 x: -0.059221047 y: 0.977408651 z: -0.031034552 }
  }
  poses {
    position { x: 764.028129 y: -49.434285 z: 280.243547 }
    quaternion { w: 0.123183883 x: 0.092396979 y: -0.975019351 z: 0.160080589 }
  }
)pb";

v1::Problem Parse(const std::string& text) {
  v1::Problem problem;
  EXPECT_TRUE(google::protobuf::TextFormat::ParseFromString(text, &problem));
  return problem;
}

std::string ConvertError(const v1::Problem& proto) {
  Problem problem;
  SolveOptions options;
  const absl::Status status = FromProto(proto, &problem, &options);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  return std::string(status.message());
}

TEST(FromProto, EmptyProblemHasNoPoses) {
  EXPECT_EQ(ConvertError(v1::Problem()), "poses: no poses");
}

TEST(FromProto, NamesTheFieldOfANonFinitePosition) {
  v1::Problem p = Parse(kFourPoint);
  p.mutable_poses(2)->mutable_position()->set_y(NAN);
  p.mutable_poses(2)->set_source("log.csv:4");
  EXPECT_EQ(ConvertError(p),
            "poses[2].position: not a finite number (log.csv:4)");
}

TEST(FromProto, NamesTheFieldOfABadQuaternion) {
  v1::Problem p = Parse(kFourPoint);
  p.mutable_poses(1)->mutable_quaternion()->set_w(1.0);
  const std::string error = ConvertError(p);
  EXPECT_EQ(error.rfind("poses[1].quaternion: quaternion norm", 0), 0u)
      << error;
}

TEST(FromProto, RefusesMissingOrientationAndShortMatrix) {
  v1::Problem p = Parse(kFourPoint);
  p.mutable_poses(0)->clear_quaternion();
  EXPECT_EQ(ConvertError(p), "poses[0]: no orientation set");
  p.mutable_poses(0)->mutable_matrix()->add_m(1.0);
  EXPECT_EQ(ConvertError(p).rfind("poses[0].matrix: has 1 numbers", 0), 0u);
}

TEST(FromProto, RefusesBadOptionsAndCovariance) {
  v1::Problem p = Parse(kFourPoint);
  p.mutable_options()->set_sigma_mm(-1.0);
  EXPECT_EQ(ConvertError(p).rfind("options.sigma_mm: -1 mm is outside", 0), 0u);
  p = Parse(kFourPoint);
  p.mutable_reference_tcp()->set_z(250.0);
  p.add_reference_tcp_covariance(1.0);
  EXPECT_EQ(ConvertError(p).rfind("reference_tcp_covariance: has 1", 0), 0u);
}

TEST(FromProto, ResolvesTheMethodFromTheKnowns) {
  Problem problem;
  SolveOptions options;
  v1::Problem p = Parse(kFourPoint);
  ASSERT_TRUE(FromProto(p, &problem, &options).ok());
  EXPECT_EQ(problem.method, Method::kMultiApproach);
  EXPECT_EQ(options.loss, LossType::kCauchy);

  p.mutable_pin()->set_x(731.0);
  ASSERT_TRUE(FromProto(p, &problem, &options).ok());
  EXPECT_EQ(problem.method, Method::kDirectMeasured);

  p = Parse(kFourPoint);
  p.mutable_poses(0)->set_role(v1::POSE_ROLE_REFERENCE);
  ASSERT_TRUE(FromProto(p, &problem, &options).ok());
  EXPECT_EQ(problem.method, Method::kBaseTool);

  v1::Problem cad;
  cad.mutable_cad_tcp()->mutable_tcp()->set_z(200.0);
  ASSERT_TRUE(FromProto(cad, &problem, &options).ok());
  EXPECT_EQ(problem.method, Method::kDirectCad);
}

TEST(SolveProblem, OkResultCarriesTheContractFields) {
  const v1::Result r = SolveProblem(Parse(kFourPoint));
  ASSERT_EQ(r.status(), v1::STATUS_OK) << r.message();
  EXPECT_EQ(r.robot(), "r1");
  EXPECT_EQ(r.tool(), "gripper");
  // Truth of four_point: (0.9457, 36.0371, 114.5983) mm, CRLB rms 0.087 mm.
  EXPECT_NEAR(r.tcp().x(), 0.9457, 0.3);
  EXPECT_NEAR(r.tcp().y(), 36.0371, 0.3);
  EXPECT_NEAR(r.tcp().z(), 114.5983, 0.5);
  ASSERT_EQ(r.tcp_covariance_size(), 9);
  EXPECT_DOUBLE_EQ(r.tcp_covariance(1), r.tcp_covariance(3));
  EXPECT_NEAR(r.tcp_stddev_mm().z() * r.tcp_stddev_mm().z(),
              r.tcp_covariance(8), 1e-15);
  ASSERT_EQ(r.residuals_size(), 4);
  EXPECT_EQ(r.residuals(0).id(), "a");
  EXPECT_EQ(r.residuals(3).index(), 3);
  EXPECT_GT(r.rms_residual_mm(), 0.0);
  EXPECT_GE(r.max_residual_mm(), r.rms_residual_mm());
  EXPECT_EQ(r.pins_size(), 1);
  EXPECT_EQ(r.pose_count(), 4);
  EXPECT_EQ(r.singular_values_size(), 3);
}

TEST(SolveProblem, UnderdeterminedHasDirectionsAndNoTcp) {
  v1::Problem p = Parse(kFourPoint);
  p.mutable_poses()->DeleteSubrange(2, 2);
  const v1::Result r = SolveProblem(p);
  EXPECT_EQ(r.status(), v1::STATUS_UNDERDETERMINED);
  EXPECT_FALSE(r.has_tcp());
  EXPECT_EQ(r.tcp_covariance_size(), 0);
  ASSERT_EQ(r.unobservable_directions_size(), 1);
  const v1::Vector3& u = r.unobservable_directions(0);
  EXPECT_NEAR(u.x() * u.x() + u.y() * u.y() + u.z() * u.z(), 1.0, 1e-12);
  EXPECT_NE(r.message().find("Add an approach"), std::string::npos);
}

TEST(SolveBatch, ABadProblemNeverSinksTheOthers) {
  v1::BatchRequest request;
  *request.add_problems() = Parse(kFourPoint);
  request.add_problems();  // empty: invalid
  *request.add_problems() = Parse(kFourPoint);
  request.mutable_problems(2)->set_robot("r2");
  BatchOptions options;
  options.threads = 2;
  const v1::BatchResponse response = SolveBatch(request, options);
  ASSERT_EQ(response.results_size(), 3);
  EXPECT_EQ(response.results(0).status(), v1::STATUS_OK);
  EXPECT_EQ(response.results(1).status(), v1::STATUS_INVALID_INPUT);
  EXPECT_EQ(response.results(1).message(), "poses: no poses");
  EXPECT_EQ(response.results(2).status(), v1::STATUS_OK);
  EXPECT_EQ(response.results(2).robot(), "r2");
  // Same input, same answer, whichever thread solved it.
  EXPECT_EQ(response.results(0).tcp().SerializeAsString(),
            response.results(2).tcp().SerializeAsString());
}

TEST(ParallelFor, RunsEveryIndexOnceAndReportsProgress) {
  std::vector<int> hits(1000, 0);
  int last_done = 0;
  BatchOptions options;
  options.threads = 4;
  options.progress = [&](int done, int total) {
    EXPECT_EQ(total, 1000);
    last_done = std::max(last_done, done);
  };
  ParallelFor(1000, options, [&](int i) { ++hits[i]; });
  for (int h : hits) ASSERT_EQ(h, 1);
  EXPECT_EQ(last_done, 1000);
}

// A synthetic frame problem as a proto (matrices, roles and axes).
v1::Problem FrameProblem(testing::FrameProcedure procedure,
                         Eigen::Matrix3d* truth) {
  testing::FrameSpec spec;
  spec.procedure = procedure;
  std::mt19937_64 rng(5);
  const testing::FrameSynthetic s = testing::MakeFrameSynthetic(spec, rng);
  *truth = s.tool_rotation;
  v1::Problem proto;
  proto.set_robot("r");
  proto.set_tool("t");
  for (size_t i = 0; i < s.problem.poses.size(); ++i) {
    const FlangePose& in = s.problem.poses[i];
    v1::Pose* p = proto.add_poses();
    p->mutable_position()->set_x(in.flange_in_world.x());
    p->mutable_position()->set_y(in.flange_in_world.y());
    p->mutable_position()->set_z(in.flange_in_world.z());
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        p->mutable_matrix()->add_m(in.world_from_flange_rotation(r, c));
      }
    }
    p->set_source("log.csv:" + std::to_string(i + 2));
    switch (in.role) {
      case PoseRole::kAxis:
        p->set_role(v1::POSE_ROLE_AXIS);
        break;
      case PoseRole::kPlane:
        p->set_role(v1::POSE_ROLE_PLANE);
        p->set_tool_plane(in.plane_normal_axis == 2   ? v1::TOOL_PLANE_XY
                          : in.plane_normal_axis == 1 ? v1::TOOL_PLANE_XZ
                                                      : v1::TOOL_PLANE_YZ);
        break;
      case PoseRole::kJog:
        p->set_role(v1::POSE_ROLE_JOG);
        break;
      case PoseRole::kOrigin:
        p->set_role(v1::POSE_ROLE_ORIGIN);
        break;
      default:
        continue;
    }
    p->set_tool_axis(static_cast<v1::ToolAxis>(1 + 2 * in.tool_axis +
                                               (in.axis_sign < 0 ? 1 : 0)));
  }
  return proto;
}

double AngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180.0 / M_PI;
}

TEST(SolveProblem, ToolFrameInEveryConvention) {
  Eigen::Matrix3d truth;
  const v1::Result r = SolveProblem(
      FrameProblem(testing::FrameProcedure::kFanucSixPointXz, &truth));
  ASSERT_EQ(r.status(), v1::STATUS_OK) << r.message();
  ASSERT_TRUE(r.has_tool_frame());
  const v1::ToolFrame& f = r.tool_frame();
  EXPECT_EQ(f.status(), v1::STATUS_OK) << f.message();
  std::string error;
  Eigen::Matrix3d from_quaternion, from_abc, from_wpr, from_vector, from_matrix;
  ASSERT_TRUE(RotationFromQuaternion(f.rotation().w(), f.rotation().x(),
                                     f.rotation().y(), f.rotation().z(),
                                     &from_quaternion, &error));
  EXPECT_GE(f.rotation().w(), 0.0);
  ASSERT_TRUE(RotationFromKukaAbc(f.kuka_abc().a(), f.kuka_abc().b(),
                                  f.kuka_abc().c(), &from_abc, &error));
  ASSERT_TRUE(RotationFromFanucWpr(f.fanuc_wpr().w(), f.fanuc_wpr().p(),
                                   f.fanuc_wpr().r(), &from_wpr, &error));
  ASSERT_TRUE(RotationFromRotationVector(
      f.rotation_vector().x(), f.rotation_vector().y(), f.rotation_vector().z(),
      &from_vector, &error));
  ASSERT_EQ(f.matrix().m_size(), 9);
  ASSERT_TRUE(RotationFromMatrix(f.matrix().m().data(), &from_matrix, &error));
  EXPECT_LT(AngleDeg(truth, from_quaternion), 0.1);
  for (const Eigen::Matrix3d* m :
       {&from_abc, &from_wpr, &from_vector, &from_matrix}) {
    EXPECT_LT(AngleDeg(from_quaternion, *m), 1e-9);
  }
  ASSERT_EQ(f.rotation_covariance_size(), 9);
  ASSERT_EQ(f.rotation_stddev_deg_size(), 3);
  ASSERT_EQ(f.covariance_size(), 36);
  EXPECT_NEAR(f.rotation_stddev_deg(1),
              std::sqrt(f.rotation_covariance(4)) * 180.0 / M_PI, 1e-12);
  // The 6x6's TCP block is the result's TCP covariance.
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      EXPECT_DOUBLE_EQ(f.covariance(6 * i + j), r.tcp_covariance(3 * i + j));
    }
  }
  EXPECT_EQ(f.unobservable_rotation_axes_size(), 0);
  EXPECT_EQ(f.jog_sigma_mm(), 0.03);
}

TEST(SolveProblem, TcpOnlyResultHasNoToolFrame) {
  const v1::Result r = SolveProblem(Parse(kFourPoint));
  ASSERT_EQ(r.status(), v1::STATUS_OK);
  EXPECT_FALSE(r.has_tool_frame());
}

TEST(FromProto, AnAxisPoseNeedsItsToolAxis) {
  Eigen::Matrix3d truth;
  v1::Problem proto =
      FrameProblem(testing::FrameProcedure::kAbbElongator, &truth);
  proto.mutable_poses(4)->clear_tool_axis();
  const v1::Result r = SolveProblem(proto);
  EXPECT_EQ(r.status(), v1::STATUS_INVALID_INPUT);
  EXPECT_NE(r.message().find("poses[4].tool_axis"), std::string::npos)
      << r.message();
  EXPECT_NE(r.message().find("log.csv:6"), std::string::npos);
}

TEST(SolveProblem, ASolverRefusalNamingAPoseGetsItsSource) {
  Eigen::Matrix3d truth;
  v1::Problem proto =
      FrameProblem(testing::FrameProcedure::kAbbElongator, &truth);
  proto.mutable_options()->set_formulation(v1::FORMULATION_PAIRWISE);
  const v1::Result r = SolveProblem(proto);
  EXPECT_EQ(r.status(), v1::STATUS_INVALID_INPUT);
  EXPECT_NE(r.message().find("pose 4 (axis+z)"), std::string::npos)
      << r.message();
  EXPECT_NE(r.message().find("(log.csv:6)"), std::string::npos);
}

TEST(FromProto, CadFrameAndFreeSpinAndJogSigma) {
  v1::Problem proto = Parse(kFourPoint);
  proto.mutable_cad_frame()->mutable_rotation()->set_w(1.0);
  proto.mutable_cad_frame()->set_sigma_deg(0.5);
  proto.set_free_spin(true);
  proto.mutable_options()->set_jog_sigma_mm(0.02);
  Problem problem;
  SolveOptions options;
  ASSERT_TRUE(FromProto(proto, &problem, &options).ok());
  ASSERT_TRUE(problem.cad_frame.has_value());
  EXPECT_NEAR(problem.cad_frame->sigma_rad, 0.5 * M_PI / 180.0, 1e-15);
  EXPECT_TRUE(problem.free_spin);
  EXPECT_EQ(options.jog_sigma_mm, 0.02);
  proto.mutable_cad_frame()->mutable_rotation()->set_w(0.5);
  EXPECT_FALSE(FromProto(proto, &problem, &options).ok());
}

}  // namespace
}  // namespace tcpcal
