// Internal: the frame model linearised at an estimate, and what follows
// from it: the information, the covariance, the touch noise.
//
// J is the Jacobian of every row's residual (frame_rows.h) in the dense
// unknowns (FrameLayout). For per-row weights w_i (1, the robust loss's
// rho', 0 for a row left out) and noise sigma_i (touch sigma for touching
// rows, sigma_jog for jog rows) the weighted information is
//
//     H = sum_i w_i J_i^T J_i / sigma_i^2  +  the priors' information,
//
// and the estimator's covariance the sandwich H^-1 B H^-1 with
// B = sum_i w_i^2 J_i^T J_i / sigma_i^2 + priors (H^-1 for 0/1 weights).
// Inverses are pseudo-inverses: a direction with no information (the spin
// of a 5D tool, a left-out row's offset) gets no variance and is named by
// the observability analysis instead.
//
// The touch sigma (the prototype's, checked against the truth files'
// bounds): sigma^2 = sum |e_i|^2 / (3 m - tr(H_touch)) over the m touching
// inliers, tr(H_touch) being the trace of the hat matrix J H^-1 J^T W over
// their rows, i.e. the degrees of freedom the fit takes from the touches
// (the jogs, weighed with their given sigma, take the rest).
#ifndef TCPCAL_SOLVER_INTERNAL_FRAME_INFORMATION_H_
#define TCPCAL_SOLVER_INTERNAL_FRAME_INFORMATION_H_

#include <Eigen/Core>
#include <vector>

#include "solver/internal/fit_state.h"
#include "solver/internal/frame_rows.h"

namespace tcpcal::internal {

class FrameLinearisation {
 public:
  FrameLinearisation(const ModelData& data, const Estimate& estimate);

  const FrameLayout& layout() const { return layout_; }
  const std::vector<double>& norms() const { return norms_; }
  const Eigen::MatrixXd& jacobian(int row) const { return jacobians_[row]; }

  // H (power 1) or B (power 2) for the weights (empty: all 1).
  Eigen::MatrixXd Information(const std::vector<double>& weights, int power,
                              double sigma_mm, double jog_sigma_mm) const;

  // The touch sigma over the touching rows with weight 1 in inliers, with
  // its degrees of freedom (3 m - tr(H_touch), rounded down) into *dof; -1
  // without redundancy. start: the sigma the weights start from.
  double TouchSigma(const std::vector<bool>& inlier, double start,
                    double jog_sigma_mm, int* dof) const;

 private:
  const ModelData& data_;
  FrameLayout layout_;
  std::vector<Eigen::MatrixXd> jacobians_;
  std::vector<double> norms_;
};

// Whether a row touches the pin (its noise is the touch noise).
inline bool IsTouchingRow(RowKind kind) { return kind != RowKind::kJog; }

// The pseudo-inverse of a symmetric positive semi-definite matrix
// (eigenvalues below 1e-12 of the largest count as zero).
Eigen::MatrixXd PseudoInverse(const Eigen::MatrixXd& h);

// The information of a block (start, 3) with every other unknown
// eliminated: the Schur complement H_bb - H_bo H_oo^+ H_ob.
Eigen::Matrix3d MarginalInformation(const Eigen::MatrixXd& h, int start);

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_FRAME_INFORMATION_H_
