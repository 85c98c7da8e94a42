// The estimators tcpcal-bench compares, each run on a solver::Problem:
//
//   closed_form    the stacked linear least-squares system [R_i -E_g][t; q]
//                  = -p_i solved directly (pins eliminated, a 3x3 system in
//                  t), written here independently of the engine: no Ceres,
//                  no reweighting; covariance sigma-hat^2 H^-1; the speed
//                  floor. Multi-approach and base-tool problems only; a
//                  CAD prior and a reference-TCP covariance are ignored.
//   pairwise_avg   the paper's pairwise form (A_j - A_i) r = 0, eq. (7),
//                  plain least squares, with repetitions handled as the paper
//                  does: each approach group (repetition) solved on its own
//                  and the observable groups' TCPs averaged; covariance
//                  sum C_g / k^2 (independent repetitions). Multi-approach
//                  only.
//   pivot_ls       the engine's pivot form with no loss (tcpcal::Solve,
//                  LossType::kNone): all repetitions in one joint solve.
//   huber, cauchy, soft_l1, tukey
//                  the engine's pivot form with that robust loss (scale from
//                  the data), outliers removed and refined in Ceres.
//
// Outliers are those each estimator flags (closed_form and pairwise_avg use
// the engine's rule: tip miss > 4.03 sigma-hat).
#ifndef TCPCAL_BENCHMARKS_BENCH_ESTIMATORS_H_
#define TCPCAL_BENCHMARKS_BENCH_ESTIMATORS_H_

#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

#include "solver/calibration.h"

namespace tcpcal::bench {

enum class EstimatorId {
  kClosedForm,
  kPairwiseAveraged,
  kPivotLs,
  kHuber,
  kCauchy,
  kSoftL1,
  kTukey
};

struct Estimator {
  EstimatorId id;
  const char* name;         // e.g. "cauchy"
  const char* description;  // one line for reports
};

// All estimators, in report order.
const std::vector<Estimator>& AllEstimators();

struct Estimate {
  // False when the estimator does not apply to the problem's method (e.g.
  // the pairwise form for a base-tool problem); status is then
  // kInvalidInput and message says why.
  bool applicable = true;
  SolveStatus status = SolveStatus::kNotSolved;
  std::string message;
  Eigen::Vector3d tcp = Eigen::Vector3d::Constant(std::nan(""));
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Constant(std::nan(""));
  bool has_covariance = false;
  std::vector<int> outliers;  // pose indices, ascending
  double seconds = 0.0;       // wall time of the solve alone
  // The tool frame (problems with orientation rows; the engine's
  // estimators only): its status, rotation (flange -> tool) and covariance
  // about the tool's axes (rad^2).
  bool has_frame = false;
  SolveStatus frame_status = SolveStatus::kNotSolved;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d rotation_covariance = Eigen::Matrix3d::Zero();
  bool has_rotation_covariance = false;
};

// Runs one estimator. base carries the problem's own options (sigma, ...);
// the estimator sets loss and formulation. Never throws.
Estimate RunEstimator(EstimatorId id, const Problem& problem,
                      const SolveOptions& base);

// The closed-form solve itself (exposed for the speed subcommand and tests).
Estimate ClosedFormLeastSquares(const Problem& problem,
                                double rank_tolerance = 1e-4,
                                double outlier_threshold_sigma = 4.03);

// Ground truth of one problem, as far as it is known.
struct Truth {
  std::string expect_status = "OK";  // "OK" or "UNDERDETERMINED"
  Eigen::Vector3d tcp = Eigen::Vector3d::Zero();
  // Cramer-Rao bound of the TCP (mm^2); has_crlb false when not given.
  Eigen::Matrix3d crlb = Eigen::Matrix3d::Zero();
  bool has_crlb = false;
  std::vector<int> outliers;  // planted, ascending
  int poses = 0;
  // Truth files of datasets/frame/: the tool rotation and its bound (rad^2,
  // about the tool's own axes), expect_frame_status.
  bool has_rotation = false;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d crlb_rotation = Eigen::Matrix3d::Zero();
  bool has_crlb_rotation = false;
  std::string expect_frame_status;
};

// The 3-dof chi-square 99% point: the reported covariance "covers" an error
// e when e^T C^-1 e is at most this.
constexpr double kChi2Dof3P99 = 11.344866730144373;

// An estimate judged against the truth. Error figures are NaN unless both
// the estimate and the truth are OK (and, for the CRLB ones, a bound given).
struct Judgement {
  bool as_expected = false;  // status == truth.expect_status
  double error_mm = std::nan("");
  double error_over_crlb = std::nan("");  // |e| / sqrt(trace CRLB)
  double chi2_crlb = std::nan("");        // e^T CRLB^-1 e
  double chi2_reported = std::nan("");    // e^T C_reported^-1 e
  bool covered = false;                   // chi2_reported <= kChi2Dof3P99
  int outliers_found = 0;                 // planted and flagged
  int outliers_missed = 0;                // planted, not flagged
  int outliers_extra = 0;                 // flagged, not planted
  // The tool frame, where the truth has a rotation and the frame is OK:
  // the angle of R_true^T R_est (degrees), over sqrt(trace CRLB), and
  // d^T CRLB^-1 d.
  bool frame_as_expected = false;
  double rotation_error_deg = std::nan("");
  double rotation_over_crlb = std::nan("");
  double rotation_chi2_crlb = std::nan("");
};

Judgement Judge(const Estimate& estimate, const Truth& truth);

}  // namespace tcpcal::bench

#endif  // TCPCAL_BENCHMARKS_BENCH_ESTIMATORS_H_
