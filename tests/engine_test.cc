// The proto <-> solver edge: validation messages name the field, results
// carry what the contract promises, batches isolate bad problems.
#include <google/protobuf/text_format.h>
#include <gtest/gtest.h>

#include <string>

#include "engine/batch.h"
#include "engine/convert.h"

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

}  // namespace
}  // namespace tcpcal
