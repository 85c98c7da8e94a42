// ComputeDrift against hand-computed numbers.
#include "store/drift.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace tcpcal {
namespace {

v1::ToolRecord Record(int64_t revision, double x, double y, double z,
                      const std::vector<double>& covariance = {}) {
  v1::ToolRecord r;
  r.set_revision(revision);
  r.mutable_tcp()->set_x(x);
  r.mutable_tcp()->set_y(y);
  r.mutable_tcp()->set_z(z);
  for (double c : covariance) r.add_tcp_covariance(c);
  return r;
}

std::vector<double> Diagonal(double a, double b, double c) {
  return {a, 0, 0, 0, b, 0, 0, 0, c};
}

TEST(DriftTest, DistanceAndDeltaWithoutCovariances) {
  // (3, 4, 0) mm: the 3-4-5 triangle.
  const v1::Drift d = ComputeDrift(Record(7, 10, 20, 100),
                                   Record(8, 13, 24, 100), DriftLimitValues());
  EXPECT_TRUE(d.has_previous());
  EXPECT_EQ(d.previous_revision(), 7);
  EXPECT_DOUBLE_EQ(d.delta_mm().x(), 3);
  EXPECT_DOUBLE_EQ(d.delta_mm().y(), 4);
  EXPECT_DOUBLE_EQ(d.delta_mm().z(), 0);
  EXPECT_DOUBLE_EQ(d.distance_mm(), 5);
  EXPECT_EQ(d.sigmas(), 0);        // neither record has a covariance
  EXPECT_TRUE(d.exceeds_limit());  // 5 mm > the default 1 mm
  EXPECT_EQ(d.limit_mm(), 1.0);
  EXPECT_EQ(d.limit_sigmas(), 5.0);
}

TEST(DriftTest, DefaultsAreDocumentedValues) {
  const DriftLimitValues limit;
  EXPECT_EQ(limit.max_mm, 1.0);
  EXPECT_EQ(limit.max_sigmas, 5.0);
}

TEST(DriftTest, SigmasWithDiagonalCovariances) {
  // u = (0.6, 0.8, 0); C = diag(1,1,1) + diag(3,0,0) = diag(4,1,1);
  // u^T C u = 0.36 * 4 + 0.64 * 1 = 2.08.
  const v1::Drift d =
      ComputeDrift(Record(1, 0, 0, 0, Diagonal(1, 1, 1)),
                   Record(2, 3, 4, 0, Diagonal(3, 0, 0)), {0, 0});
  EXPECT_DOUBLE_EQ(d.distance_mm(), 5);
  EXPECT_NEAR(d.sigmas(), 5 / std::sqrt(2.08), 1e-12);
  EXPECT_NEAR(d.sigmas(), 3.4668762264, 1e-9);
}

TEST(DriftTest, SigmasWithCorrelationAndOneCovarianceMissing) {
  // Only the previous record has one: [[1, .5, 0], [.5, 1, 0], [0, 0, 1]];
  // u = (0.6, 0.8, 0): 0.36 + 0.64 + 2 * 0.6 * 0.8 * 0.5 = 1.48.
  const v1::Drift d =
      ComputeDrift(Record(1, 1, 1, 1, {1, 0.5, 0, 0.5, 1, 0, 0, 0, 1}),
                   Record(2, 4, 5, 1), {0, 0});
  EXPECT_NEAR(d.sigmas(), 5 / std::sqrt(1.48), 1e-12);
  // The same, the other way round (only the next one has it).
  const v1::Drift e =
      ComputeDrift(Record(1, 1, 1, 1),
                   Record(2, 4, 5, 1, {1, 0.5, 0, 0.5, 1, 0, 0, 0, 1}), {0, 0});
  EXPECT_NEAR(e.sigmas(), 5 / std::sqrt(1.48), 1e-12);
}

TEST(DriftTest, SigmasAlongZ) {
  // 0.2 mm along z; variances along z 0.0004 + 0.0005 = 0.0009 (0.03 mm):
  // 0.2 / 0.03 = 6.67 sigmas. x and y variances must not matter.
  const v1::Drift d = ComputeDrift(
      Record(1, 0, 0, 250, Diagonal(9, 9, 0.0004)),
      Record(2, 0, 0, 250.2, Diagonal(7, 7, 0.0005)), DriftLimitValues());
  EXPECT_NEAR(d.distance_mm(), 0.2, 1e-12);
  EXPECT_NEAR(d.sigmas(), 0.2 / 0.03, 1e-9);
  // 0.2 mm is under 1 mm, but 6.7 sigmas is over 5.
  EXPECT_TRUE(d.exceeds_limit());
}

TEST(DriftTest, LimitsOnAndOff) {
  const v1::ToolRecord a = Record(1, 0, 0, 0, Diagonal(1, 1, 1));
  const v1::ToolRecord b =
      Record(2, 3, 4, 0, Diagonal(3, 0, 0));  // 5 mm, 3.47σ
  auto exceeds = [&](double max_mm, double max_sigmas) {
    return ComputeDrift(a, b, {max_mm, max_sigmas}).exceeds_limit();
  };
  EXPECT_TRUE(exceeds(4.9, 0));  // mm limit only
  EXPECT_FALSE(exceeds(5.1, 0));
  EXPECT_FALSE(exceeds(5, 0));   // strictly greater
  EXPECT_TRUE(exceeds(0, 3.4));  // sigmas limit only
  EXPECT_FALSE(exceeds(0, 3.5));
  EXPECT_FALSE(exceeds(0, 0));    // both off
  EXPECT_FALSE(exceeds(-1, -1));  // negative is off too
  EXPECT_TRUE(exceeds(10, 3));    // either one suffices
  EXPECT_TRUE(exceeds(1, 10));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(exceeds(nan, nan));  // NaN is off, not "always exceeded"

  const v1::Drift on = ComputeDrift(a, b, {2, 3});
  EXPECT_EQ(on.limit_mm(), 2);
  EXPECT_EQ(on.limit_sigmas(), 3);
  const v1::Drift off = ComputeDrift(a, b, {-2, 0});
  EXPECT_EQ(off.limit_mm(), 0);
  EXPECT_EQ(off.limit_sigmas(), 0);
}

TEST(DriftTest, NoMovementIsZeroSigmas) {
  const v1::Drift d =
      ComputeDrift(Record(1, 1, 2, 3, Diagonal(1, 1, 1)),
                   Record(2, 1, 2, 3, Diagonal(1, 1, 1)), DriftLimitValues());
  EXPECT_EQ(d.distance_mm(), 0);
  EXPECT_EQ(d.sigmas(), 0);
  EXPECT_FALSE(d.exceeds_limit());
}

TEST(DriftTest, NoVarianceAlongTheDriftIsZeroSigmas) {
  // All-zero covariances, and one with variance only across the drift.
  EXPECT_EQ(ComputeDrift(Record(1, 0, 0, 0, Diagonal(0, 0, 0)),
                         Record(2, 0, 0, 1, Diagonal(0, 0, 0)), {0, 0})
                .sigmas(),
            0);
  EXPECT_EQ(ComputeDrift(Record(1, 0, 0, 0, Diagonal(1, 1, 0)),
                         Record(2, 0, 0, 1), {0, 0})
                .sigmas(),
            0);
}

// A tool frame turned by angle_deg about the tool's z axis from identity,
// with rotation standard deviation sigma_deg per axis.
void SetFrame(double angle_deg, double sigma_deg, v1::ToolRecord* r) {
  const double half = angle_deg * M_PI / 360.0;
  v1::Quaternion* q = r->mutable_tool_frame()->mutable_rotation();
  q->set_w(std::cos(half));
  q->set_z(std::sin(half));
  const double v = std::pow(sigma_deg * M_PI / 180.0, 2);
  for (double c : Diagonal(v, v, v)) {
    r->mutable_tool_frame()->add_rotation_covariance(c);
  }
}

TEST(DriftTest, RotationInDegreesAndSigmasBesideTheTcp) {
  v1::ToolRecord a = Record(1, 0, 0, 100), b = Record(2, 0, 0, 100);
  SetFrame(10.0, 0.1, &a);
  SetFrame(10.5, 0.1, &b);
  const v1::Drift d = ComputeDrift(a, b, DriftLimitValues());
  ASSERT_TRUE(d.has_rotation());
  EXPECT_NEAR(d.rotation().angle_deg(), 0.5, 1e-9);
  EXPECT_NEAR(d.rotation().rotation_deg().z(), 0.5, 1e-9);
  EXPECT_NEAR(d.rotation().rotation_deg().x(), 0.0, 1e-12);
  // 0.5 deg over sqrt(0.1^2 + 0.1^2) deg.
  EXPECT_NEAR(d.rotation().sigmas(), 0.5 / std::sqrt(0.02), 1e-6);
  EXPECT_FALSE(d.exceeds_limit());  // the limits are on the TCP
}

TEST(DriftTest, NoRotationDriftWithoutBothFrames) {
  v1::ToolRecord a = Record(1, 0, 0, 100), b = Record(2, 0, 0, 100);
  SetFrame(10.0, 0.1, &b);
  EXPECT_FALSE(ComputeDrift(a, b, DriftLimitValues()).has_rotation());
}

}  // namespace
}  // namespace tcpcal
