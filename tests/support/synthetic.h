// Seeded synthetic approach problems with ground truth, for tests,
// benchmarks and the tcpcal-bench tool.
//
// The model is the one of DESIGN.md and datasets/FORMAT.md: a tool with TCP
// t = tcp_in_flange touches a fixed pin q_g (one per approach group g) from
// several orientations. The recorded pose world_from_flange = [R_i p_i] is
// exact; the tool tip sits at q_g + e_i, where the touch error e_i is
// isotropic Gaussian with sigma_mm per axis (a gross mis-touch for planted
// outliers), so the recorded flange position is
//
//     p_i = q_g + e_i - R_i t.
//
// Reference-tool poses (base-tool method) follow the same model with the
// reference TCP in place of t.
//
// Random numbers are drawn from the std::mt19937_64 bit stream only (own
// uniform and Gaussian transforms, no std::*_distribution), so a seed gives
// the same problem with every standard library.
#ifndef TCPCAL_TESTS_SUPPORT_SYNTHETIC_H_
#define TCPCAL_TESTS_SUPPORT_SYNTHETIC_H_

#include <Eigen/Core>
#include <optional>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "solver/calibration.h"

namespace tcpcal {
namespace testing {

// How the approach orientations are laid out.
enum class Geometry {
  // Each pose: the tool axis tilted from pointing straight down by a tilt in
  // [tilt_min_deg, tilt_max_deg] towards a random azimuth, and a random spin
  // about the tool axis. Well-posed from 3 poses on.
  kTilted,
  // All poses share one tilted orientation, spun about spin_axis_in_flange
  // only: the TCP component along that axis is unobservable.
  kSpinOnly,
  // Two tilted orientations (at least 15 degrees apart), shared by all
  // groups; pose k of a group uses orientation k % 2. The TCP is unobservable
  // along the axis of the relative rotation R_0^T R_1 (flange frame).
  kTwoApproaches,
  // Every pose has the same orientation: nothing about the TCP is
  // observable.
  kIdentical,
};

struct SyntheticSpec {
  // Tool poses per approach group, and the number of groups (each touches
  // its own pin).
  int poses_per_group = 4;
  int groups = 1;
  // Touch error per axis, mm (0: exact data).
  double sigma_mm = 0.05;

  Geometry geometry = Geometry::kTilted;
  // Tilt of the tool axis away from straight down, degrees.
  double tilt_min_deg = 20.0;
  double tilt_max_deg = 50.0;
  // Spin about the tool axis, uniform in [-spin_range_deg / 2,
  // spin_range_deg / 2]. kSpinOnly spreads its poses evenly over that range.
  double spin_range_deg = 360.0;
  // kSpinOnly: the common rotation axis, flange frame (normalised).
  Eigen::Vector3d spin_axis_in_flange = Eigen::Vector3d::UnitZ();

  // Fraction of the tool poses (rounded to nearest) that are gross
  // mis-touches: their error has a norm uniform in [outlier_min_mm,
  // outlier_max_mm] in a uniformly random direction. Reference poses are
  // never outliers.
  double outlier_fraction = 0.0;
  double outlier_min_mm = 3.0;
  double outlier_max_mm = 15.0;

  // Reference-tool poses per group. Non-zero makes a kBaseTool problem with
  // problem.reference_tcp = reference_tcp_in_flange (exact, zero
  // covariance).
  int reference_poses_per_group = 0;
  Eigen::Vector3d reference_tcp_in_flange = Eigen::Vector3d(0.0, 0.0, 250.0);

  // The true TCP. Unset: random, |t| uniform in [50, 300] mm, within 25
  // degrees of the flange z axis.
  std::optional<Eigen::Vector3d> tcp_in_flange;
  // Each group's pin is drawn uniformly in the box pin_nominal_in_world +-
  // pin_spread_mm (per axis).
  Eigen::Vector3d pin_nominal_in_world = Eigen::Vector3d(700.0, 0.0, 150.0);
  double pin_spread_mm = 50.0;
};

struct SyntheticProblem {
  // poses (grouped: group 0's reference poses, then its tool poses, then
  // group 1's...), method kMultiApproach or kBaseTool, reference_tcp.
  Problem problem;
  // Ground truth.
  Eigen::Vector3d tcp_in_flange = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> pins_in_world;  // indexed by group id
  double sigma_mm = 0.0;
  // The planted touch error e_i of every pose (world frame, mm).
  std::vector<Eigen::Vector3d> touch_error_in_world;
  // Indices (into problem.poses, ascending) of the planted outliers.
  std::vector<int> outliers;
  // One per pose: false for the planted outliers.
  std::vector<bool> is_inlier;
  std::optional<Eigen::Vector3d> reference_tcp;

  // Cramer-Rao bound of the TCP over the inlier poses (CramerRaoTcp), mm^2,
  // and sqrt of its trace. Infinite when the TCP is not observable.
  Eigen::Matrix3d crlb_tcp_cov = Eigen::Matrix3d::Zero();
  double crlb_tcp_rms_mm = 0.0;
  // Unit vectors (flange frame) along which the inlier poses do not
  // determine the TCP (UnobservableTcpDirections). Empty when observable.
  std::vector<Eigen::Vector3d> unobservable_directions_in_flange;
};

// Draws one problem. Deterministic given the rng state.
SyntheticProblem MakeSynthetic(const SyntheticSpec& spec, std::mt19937_64& rng);

// Keeps the orientations, the truth and the outlier indices of *synthetic
// and draws new touch errors (Gaussian with spec.sigma_mm for inliers,
// gross with spec.outlier_min/max_mm for the planted outliers), updating
// the flange positions. The Cramer-Rao bound does not change, which is what
// a Monte-Carlo run over one pose set wants.
void RedrawTouchErrors(const SyntheticSpec& spec, std::mt19937_64& rng,
                       SyntheticProblem* synthetic);

// Cramer-Rao bound of the TCP (mm^2): the TCP block of the inverse Fisher
// information of the full model, computed densely and independently of the
// solver. Unknowns: t, one pin per group that has a used pose, and (base
// tool with a non-zero reference covariance) the reference TCP. Rows, each
// with sigma_mm^2 I covariance: used tool poses (R_i t + p_i - q_g), used
// reference poses when problem.reference_tcp is set (R_j t_ref + p_j - q_g,
// t_ref a constant unless it has a covariance). kDirectMeasured: the pin is
// problem.pin_in_world, a constant. Gaussian priors enter as information:
// the reference TCP's covariance, and problem.cad_tcp's covariance when
// non-zero (a Bayesian bound then); covariances must be zero or positive
// definite. kDirectCad returns cad_tcp's covariance.
//
// use: one flag per pose (empty: all poses). Returns a matrix of +infinity
// when the used poses do not determine the TCP (see
// UnobservableTcpDirections); zero when sigma_mm is 0 and no prior is given.
Eigen::Matrix3d CramerRaoTcp(const Problem& problem,
                             const std::vector<bool>& use, double sigma_mm);

// The TCP's Fisher information at sigma 1 with the pins (and an uncertain
// reference TCP) eliminated, i.e. the Schur complement of the dense
// information; priors are not included. Same use convention as above.
Eigen::Matrix3d TcpInformation(const Problem& problem,
                               const std::vector<bool>& use);

// Unit eigenvectors of TcpInformation whose eigenvalue is below
// relative_tolerance times the largest (all three when it is zero),
// smallest eigenvalue first.
std::vector<Eigen::Vector3d> UnobservableTcpDirections(
    const Problem& problem, const std::vector<bool>& use,
    double relative_tolerance = 1e-10);

// Largest angle between any two tool-pose orientations, degrees.
double MaxOrientationSpreadDeg(const Problem& problem);

// A synthetic problem with the labels an approach log gives it.
struct LabeledSynthetic {
  std::string robot;
  std::string tool;
  const SyntheticProblem* synthetic = nullptr;
};

// Writes the problems as one approach-log CSV (datasets/FORMAT.md): header
// robot,tool,group,role,x,y,z,qw,qx,qy,qz, positions in mm, all values with
// 17 significant digits so the file reproduces the problem to the last bit
// of the positions.
void WriteApproachLogCsv(const std::vector<LabeledSynthetic>& problems,
                         std::ostream& out);

// Writes the matching <name>.truth.json (datasets/FORMAT.md): robot, tool,
// expect_status, tcp, tips, sigma_mm, outliers, poses, reference_tcp,
// crlb_tcp_cov and crlb_tcp_rms_mm (observable problems), and
// unobservable_axis_flange (underdetermined ones, the first direction).
void WriteTruthJson(const std::vector<LabeledSynthetic>& problems,
                    std::ostream& out);

}  // namespace testing
}  // namespace tcpcal

#endif  // TCPCAL_TESTS_SUPPORT_SYNTHETIC_H_
