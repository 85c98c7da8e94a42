// The synthetic generators' random numbers and approach geometry
// (synthetic.h, synthetic_frame.h). Drawn from the std::mt19937_64 bit
// stream only (own uniform and Gaussian transforms, no
// std::*_distribution), so that a seed gives the same problem with every
// standard library.
#ifndef TCPCAL_TESTS_SUPPORT_RANDOM_H_
#define TCPCAL_TESTS_SUPPORT_RANDOM_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>

namespace tcpcal {
namespace testing {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegToRad = kPi / 180.0;

// Uniform in [0, 1), 53 random bits.
inline double Uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

inline double Uniform(double lo, double hi, std::mt19937_64& rng) {
  return lo + (hi - lo) * Uniform01(rng);
}

// Uniform in {0, ..., n - 1}.
inline int UniformIndex(int n, std::mt19937_64& rng) {
  return std::min(n - 1, static_cast<int>(Uniform01(rng) * n));
}

// Standard normal (Box-Muller, one value per two uniforms).
inline double Gaussian(std::mt19937_64& rng) {
  const double u1 = 1.0 - Uniform01(rng);  // (0, 1]
  const double u2 = Uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

inline Eigen::Vector3d Gaussian3(std::mt19937_64& rng) {
  const double x = Gaussian(rng);
  const double y = Gaussian(rng);
  const double z = Gaussian(rng);
  return Eigen::Vector3d(x, y, z);
}

inline Eigen::Vector3d RandomUnitVector(std::mt19937_64& rng) {
  Eigen::Vector3d v;
  do {
    v = Gaussian3(rng);
  } while (v.norm() < 1e-6);
  return v.normalized();
}

// world_from_flange rotation that points tool_axis_in_flange down, tilted
// from -z_world by tilt towards azimuth, spun by spin about the tool axis.
inline Eigen::Matrix3d ApproachRotation(
    const Eigen::Vector3d& tool_axis_in_flange, double tilt, double azimuth,
    double spin) {
  const Eigen::Vector3d axis = tool_axis_in_flange.normalized();
  const Eigen::Matrix3d flange_axis_to_z =
      Eigen::Quaterniond::FromTwoVectors(axis, Eigen::Vector3d::UnitZ())
          .toRotationMatrix();
  // Tilt about the horizontal axis perpendicular to the azimuth, so that the
  // azimuth adds no spin of its own.
  const Eigen::Vector3d tilt_axis(-std::sin(azimuth), std::cos(azimuth), 0.0);
  return (Eigen::AngleAxisd(tilt, tilt_axis) *
          Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()))
             .toRotationMatrix() *
         flange_axis_to_z * Eigen::AngleAxisd(spin, axis).toRotationMatrix();
}

}  // namespace testing
}  // namespace tcpcal

#endif  // TCPCAL_TESTS_SUPPORT_RANDOM_H_
