// Each orientation convention of solver/rotation.h against numbers worked out
// by hand, and the validation the approach-log format demands.
#include "solver/rotation.h"

#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <string>

#include "gtest/gtest.h"

namespace tcpcal {
namespace {

// EXPECT_TRUE(Contains(text, part)) prints the text when it fails.
::testing::AssertionResult Contains(const std::string& text,
                                    const std::string& part) {
  if (text.find(part) != std::string::npos) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure()
         << "'" << text << "' does not contain '" << part << "'";
}

constexpr double kTolerance = 1e-12;
constexpr double kHalfSqrt2 = 0.70710678118654752440;

Eigen::Matrix3d Rows(double r11, double r12, double r13, double r21, double r22,
                     double r23, double r31, double r32, double r33) {
  Eigen::Matrix3d m;
  m << r11, r12, r13, r21, r22, r23, r31, r32, r33;
  return m;
}

// Elementary rotations written out, independent of Eigen's AngleAxis.
Eigen::Matrix3d RotX(double deg) {
  const double c = std::cos(deg * M_PI / 180), s = std::sin(deg * M_PI / 180);
  return Rows(1, 0, 0, 0, c, -s, 0, s, c);
}
Eigen::Matrix3d RotY(double deg) {
  const double c = std::cos(deg * M_PI / 180), s = std::sin(deg * M_PI / 180);
  return Rows(c, 0, s, 0, 1, 0, -s, 0, c);
}
Eigen::Matrix3d RotZ(double deg) {
  const double c = std::cos(deg * M_PI / 180), s = std::sin(deg * M_PI / 180);
  return Rows(c, -s, 0, s, c, 0, 0, 0, 1);
}

// 90 degrees about z: x -> y, y -> -x.
const Eigen::Matrix3d kRotZ90 = Rows(0, -1, 0, 1, 0, 0, 0, 0, 1);
// 90 degrees about x: y -> z, z -> -y.
const Eigen::Matrix3d kRotX90 = Rows(1, 0, 0, 0, 0, -1, 0, 1, 0);
// 90 degrees about y: z -> x, x -> -z.
const Eigen::Matrix3d kRotY90 = Rows(0, 0, 1, 0, 1, 0, -1, 0, 0);

void ExpectNear(const Eigen::Matrix3d& actual, const Eigen::Matrix3d& expected,
                double tolerance = kTolerance) {
  EXPECT_LE((actual - expected).cwiseAbs().maxCoeff(), tolerance)
      << "actual:\n"
      << actual << "\nexpected:\n"
      << expected;
}

void ExpectOrthonormal(const Eigen::Matrix3d& r) {
  EXPECT_LE(
      (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(),
      1e-14);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-14);
}

TEST(KukaAbcTest, AIsAboutZ) {
  Eigen::Matrix3d r;
  std::string error;
  ASSERT_TRUE(RotationFromKukaAbc(90, 0, 0, &r, &error)) << error;
  ExpectNear(r, kRotZ90);
}

TEST(KukaAbcTest, BIsAboutYAndCAboutX) {
  Eigen::Matrix3d r;
  std::string error;
  ASSERT_TRUE(RotationFromKukaAbc(0, 90, 0, &r, &error)) << error;
  ExpectNear(r, kRotY90);
  ASSERT_TRUE(RotationFromKukaAbc(0, 0, 90, &r, &error)) << error;
  ExpectNear(r, kRotX90);
}

TEST(KukaAbcTest, OrderIsZThenYThenX) {
  // Rz(90) * Rx(90), multiplied out by hand: x -> y, y -> z, z -> x.
  const Eigen::Matrix3d zyx = Rows(0, 0, 1, 1, 0, 0, 0, 1, 0);
  // The other order, Rx(90) * Rz(90): x -> z, y -> -x, z -> -y.
  const Eigen::Matrix3d xyz = Rows(0, -1, 0, 0, 0, -1, 1, 0, 0);
  Eigen::Matrix3d r;
  std::string error;
  ASSERT_TRUE(RotationFromKukaAbc(90, 0, 90, &r, &error)) << error;
  ExpectNear(r, zyx);
  EXPECT_GT((r - xyz).cwiseAbs().maxCoeff(), 0.5);
  // The flange x axis ends up along world y.
  EXPECT_LE((r * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(),
            kTolerance);
}

TEST(KukaAbcTest, GeneralAnglesMatchElementaryProduct) {
  Eigen::Matrix3d r;
  std::string error;
  ASSERT_TRUE(RotationFromKukaAbc(-127.19, -25.98, -159.27, &r, &error));
  ExpectNear(r, RotZ(-127.19) * RotY(-25.98) * RotX(-159.27));
}

TEST(FanucWprTest, WIsAboutXAndRAboutZ) {
  Eigen::Matrix3d r;
  std::string error;
  ASSERT_TRUE(RotationFromFanucWpr(90, 0, 0, &r, &error)) << error;
  ExpectNear(r, kRotX90);
  ASSERT_TRUE(RotationFromFanucWpr(0, 90, 0, &r, &error)) << error;
  ExpectNear(r, kRotY90);
  ASSERT_TRUE(RotationFromFanucWpr(0, 0, 90, &r, &error)) << error;
  ExpectNear(r, kRotZ90);
}

TEST(FanucWprTest, OrderIsRThenPThenW) {
  // R = Rz(r) * Ry(p) * Rx(w): with r = 90, w = 90 the same hand-computed
  // matrix as KUKA a = 90, c = 90.
  Eigen::Matrix3d r;
  std::string error;
  ASSERT_TRUE(RotationFromFanucWpr(90, 0, 90, &r, &error)) << error;
  ExpectNear(r, Rows(0, 0, 1, 1, 0, 0, 0, 1, 0));
  ASSERT_TRUE(RotationFromFanucWpr(10, 20, 30, &r, &error)) << error;
  ExpectNear(r, RotZ(30) * RotY(20) * RotX(10));
}

TEST(RotationVectorTest, QuarterTurnAboutZ) {
  Eigen::Matrix3d r;
  std::string error;
  ASSERT_TRUE(RotationFromRotationVector(0, 0, M_PI / 2, &r, &error)) << error;
  ExpectNear(r, kRotZ90);
}

TEST(RotationVectorTest, HalfTurnAndZero) {
  Eigen::Matrix3d r;
  std::string error;
  ASSERT_TRUE(RotationFromRotationVector(M_PI, 0, 0, &r, &error)) << error;
  ExpectNear(r, Rows(1, 0, 0, 0, -1, 0, 0, 0, -1));
  ASSERT_TRUE(RotationFromRotationVector(0, 0, 0, &r, &error)) << error;
  ExpectNear(r, Eigen::Matrix3d::Identity());
  // Axis (1,1,1)/sqrt(3), 120 degrees: the cyclic permutation x->y->z->x.
  const double k = 2 * M_PI / 3 / std::sqrt(3.0);
  ASSERT_TRUE(RotationFromRotationVector(k, k, k, &r, &error)) << error;
  ExpectNear(r, Rows(0, 0, 1, 1, 0, 0, 0, 1, 0));
}

TEST(QuaternionTest, QuarterTurnAboutZ) {
  Eigen::Matrix3d r;
  std::string error;
  ASSERT_TRUE(RotationFromQuaternion(kHalfSqrt2, 0, 0, kHalfSqrt2, &r, &error))
      << error;
  ExpectNear(r, kRotZ90);
  // Scalar first: (0.7071, 0.7071, 0, 0) is about x, not a rotation by w.
  ASSERT_TRUE(RotationFromQuaternion(kHalfSqrt2, kHalfSqrt2, 0, 0, &r, &error))
      << error;
  ExpectNear(r, kRotX90);
}

TEST(QuaternionTest, NegatedQuaternionIsTheSameRotation) {
  Eigen::Matrix3d r, r_negated;
  std::string error;
  ASSERT_TRUE(RotationFromQuaternion(0.5, 0.5, 0.5, 0.5, &r, &error));
  ASSERT_TRUE(
      RotationFromQuaternion(-0.5, -0.5, -0.5, -0.5, &r_negated, &error));
  // (0.5, 0.5, 0.5, 0.5): 120 degrees about (1,1,1), x -> y -> z -> x.
  ExpectNear(r, Rows(0, 0, 1, 1, 0, 0, 0, 1, 0));
  ExpectNear(r_negated, r);
}

TEST(QuaternionTest, NormWithinToleranceIsAcceptedAndNormalised) {
  Eigen::Matrix3d r;
  std::string error;
  const double s = 1.0005;
  ASSERT_TRUE(
      RotationFromQuaternion(s * kHalfSqrt2, 0, 0, s * kHalfSqrt2, &r, &error))
      << error;
  ExpectOrthonormal(r);
  ExpectNear(r, kRotZ90);
}

TEST(QuaternionTest, NormOneAndAHalfIsRefusedWithTheNorm) {
  Eigen::Matrix3d r;
  std::string error;
  EXPECT_FALSE(RotationFromQuaternion(1.5, 0, 0, 0, &r, &error));
  EXPECT_TRUE(Contains(error, "quaternion norm 1.5, expected 1"));
  // Off by a little more than the tolerance.
  error.clear();
  EXPECT_FALSE(RotationFromQuaternion(1.002, 0, 0, 0, &r, &error));
  EXPECT_TRUE(Contains(error, "quaternion norm 1.002"));
}

TEST(QuaternionTest, ZeroIsRefused) {
  Eigen::Matrix3d r;
  std::string error;
  EXPECT_FALSE(RotationFromQuaternion(0, 0, 0, 0, &r, &error));
  EXPECT_TRUE(Contains(error, "quaternion norm 0"));
}

TEST(MatrixTest, RotationIsAccepted) {
  const double m[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};
  Eigen::Matrix3d r;
  std::string error;
  ASSERT_TRUE(RotationFromMatrix(m, &r, &error)) << error;
  // Row-major: m[1] is row 0, column 1.
  ExpectNear(r, kRotZ90);
}

TEST(MatrixTest, ReflectionIsRefused) {
  const double m[9] = {1, 0, 0, 0, 1, 0, 0, 0, -1};
  Eigen::Matrix3d r;
  std::string error;
  EXPECT_FALSE(RotationFromMatrix(m, &r, &error));
  EXPECT_TRUE(Contains(error, "not a rotation matrix (determinant -1"));
}

TEST(MatrixTest, ScaledMatrixIsRefused) {
  const double m[9] = {2, 0, 0, 0, 2, 0, 0, 0, 2};
  Eigen::Matrix3d r;
  std::string error;
  EXPECT_FALSE(RotationFromMatrix(m, &r, &error));
  EXPECT_TRUE(Contains(error, "not a rotation matrix (determinant 8"));
  // Scaled along one axis only (determinant 0.9), as in not_rotation.csv.
  const double squashed[9] = {0.9, 0, 0, 0, 1, 0, 0, 0, 1};
  error.clear();
  EXPECT_FALSE(RotationFromMatrix(squashed, &r, &error));
  EXPECT_TRUE(Contains(error, "not a rotation matrix"));
}

TEST(MatrixTest, NearlyOrthonormalIsAcceptedAndReorthonormalised) {
  // Rz(90) with entries disturbed by 1e-7, well inside the 1e-6 tolerance.
  const double m[9] = {1e-7, -1, 0, 1, -1e-7, 1e-7, 0, 0, 1 - 1e-7};
  Eigen::Matrix3d r;
  std::string error;
  ASSERT_TRUE(RotationFromMatrix(m, &r, &error)) << error;
  ExpectOrthonormal(r);
  ExpectNear(r, kRotZ90, 3e-7);
}

TEST(MatrixTest, OutsideToleranceIsRefused) {
  const double m[9] = {1e-5, -1, 0, 1, 0, 0, 0, 0, 1};
  Eigen::Matrix3d r;
  std::string error;
  EXPECT_FALSE(RotationFromMatrix(m, &r, &error));
  EXPECT_TRUE(Contains(error, "not a rotation matrix"));
}

TEST(NonFiniteTest, EveryConventionRefusesNanAndInfinity) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::Matrix3d r;
  std::string error;
  EXPECT_FALSE(RotationFromQuaternion(nan, 0, 0, 1, &r, &error));
  EXPECT_TRUE(Contains(error, "not a finite number"));
  error.clear();
  EXPECT_FALSE(RotationFromQuaternion(1, inf, 0, 0, &r, &error));
  EXPECT_FALSE(error.empty());
  error.clear();
  EXPECT_FALSE(RotationFromKukaAbc(0, inf, 0, &r, &error));
  EXPECT_FALSE(error.empty());
  error.clear();
  EXPECT_FALSE(RotationFromFanucWpr(0, 0, nan, &r, &error));
  EXPECT_FALSE(error.empty());
  error.clear();
  EXPECT_FALSE(RotationFromRotationVector(nan, 0, 0, &r, &error));
  EXPECT_FALSE(error.empty());
  error.clear();
  const double m[9] = {1, 0, 0, 0, 1, 0, 0, 0, nan};
  EXPECT_FALSE(RotationFromMatrix(m, &r, &error));
  EXPECT_TRUE(Contains(error, "not finite"));
}

TEST(AngleBetweenDegTest, KnownAngles) {
  const Eigen::Matrix3d identity = Eigen::Matrix3d::Identity();
  EXPECT_NEAR(AngleBetweenDeg(identity, identity), 0.0, 1e-6);
  EXPECT_NEAR(AngleBetweenDeg(identity, kRotZ90), 90.0, 1e-9);
  EXPECT_NEAR(AngleBetweenDeg(kRotZ90, identity), 90.0, 1e-9);
  EXPECT_NEAR(AngleBetweenDeg(RotZ(30), RotZ(-30)), 60.0, 1e-9);
  EXPECT_NEAR(AngleBetweenDeg(identity, RotX(180)), 180.0, 1e-6);
  // The relative rotation of a and a * Rx(45) is 45 degrees, whatever a is.
  const Eigen::Matrix3d a = RotZ(10) * RotY(20) * RotX(-70);
  EXPECT_NEAR(AngleBetweenDeg(a, a * RotX(45)), 45.0, 1e-9);
  // Rx(90) vs Rz(90): the relative rotation is 120 degrees (about (1,-1,1)).
  EXPECT_NEAR(AngleBetweenDeg(kRotX90, kRotZ90), 120.0, 1e-9);
}

}  // namespace
}  // namespace tcpcal
