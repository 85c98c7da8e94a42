// Seeded synthetic tool-frame problems (stage 2) with ground truth: the
// controllers' orientation procedures of datasets/FORMAT.md ("Tool
// orientation"), for the solver's Monte Carlo tests and benchmarks.
//
// A tool with TCP t and rotation R (flange -> tool) touches one pin q. A
// touching row i records a flange pose [R_i p_i] with exact R_i and
//
//     p_i = q + e_i - R_i m_i,
//
// m_i the touching point in the flange frame: t (tool, origin rows),
// t + s R k (axis rows, s the lever), t + R (u a + v b) (plane rows); e_i is
// the touch error (isotropic Gaussian, sigma_mm per axis, or a gross
// mis-touch). A jog row repeats its origin's orientation R_o and records
// p_j = p_o + L R_o R k + f_j, f_j Gaussian with jog_sigma_mm per axis.
#ifndef TCPCAL_TESTS_SUPPORT_SYNTHETIC_FRAME_H_
#define TCPCAL_TESTS_SUPPORT_SYNTHETIC_FRAME_H_

#include <Eigen/Core>
#include <random>
#include <vector>

#include "solver/calibration.h"

namespace tcpcal {
namespace testing {

enum class FrameProcedure {
  kKukaAbc2Point,    // tool rows, then axis-x and xy+y points
  kAbbElongator,     // tool rows, then axis+z and axis+x points
  kFanucSixPointXz,  // tool rows and an origin, then jog+x and jog+z
  kFanucSixPointXy,  // tool rows and an origin, then jog+x and jog+y
  kFiveD,            // tool rows, then axis+z points only (the spin free)
};

struct FrameSpec {
  FrameProcedure procedure = FrameProcedure::kAbbElongator;
  // Touches of the TCP (FANUC: the last one is the origin).
  int approach_poses = 4;
  // Each orientation touch (axis and plane points) this many times, each
  // from its own flange orientation. The 5D procedure touches at least 2.
  int orientation_repeats = 1;
  double sigma_mm = 0.05;
  double jog_sigma_mm = 0.02;
  // Distance of the axis and plane points from the TCP, and of the jogs.
  double lever_mm = 100.0;
  double jog_mm = 150.0;
  // Fraction (rounded to nearest) of the touching rows other than the
  // origin that are gross mis-touches, |e| uniform in [min, max] mm.
  double outlier_fraction = 0.0;
  double outlier_min_mm = 3.0;
  double outlier_max_mm = 15.0;
};

struct FrameSynthetic {
  Problem problem;
  Eigen::Vector3d tcp_in_flange = Eigen::Vector3d::Zero();
  Eigen::Vector3d pin_in_world = Eigen::Vector3d::Zero();
  Eigen::Matrix3d tool_rotation = Eigen::Matrix3d::Identity();
  // Per pose: the touching point in the flange frame (jog rows: the travel
  // L R k in the flange frame), for redrawing the errors.
  std::vector<Eigen::Vector3d> point_in_flange;
  std::vector<int> outliers;
  std::vector<bool> is_inlier;
  // Cramer-Rao bounds over the inlier rows: of the TCP (mm^2) and of the
  // rotation error d about the tool's axes (R_est = R Exp(d), rad^2; the
  // free spin of a 5D tool left out: its row and column are 0).
  Eigen::Matrix3d crlb_tcp_cov = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d crlb_rotation_cov = Eigen::Matrix3d::Zero();
};

FrameSynthetic MakeFrameSynthetic(const FrameSpec& spec, std::mt19937_64& rng);

// New touch and jog errors for the same poses and truth (the bounds do not
// change).
void RedrawFrameErrors(const FrameSpec& spec, std::mt19937_64& rng,
                       FrameSynthetic* synthetic);

// The bounds of the truth's inlier rows, from a numerically differentiated
// Fisher information of the model written here, independently of the
// solver (unknowns t, q, d and each orientation row's offsets).
void FrameCramerRao(const FrameSpec& spec, FrameSynthetic* synthetic);

}  // namespace testing
}  // namespace tcpcal

#endif  // TCPCAL_TESTS_SUPPORT_SYNTHETIC_FRAME_H_
