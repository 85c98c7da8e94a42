// Internal: the outlier rule and the touch noise behind it.
//
// A pose is an outlier when its tip miss exceeds a threshold times sigma:
// options.outlier_threshold_sigma (4.03, the 3-dof chi-square 99.9% point)
// for sigma given. For sigma estimated from d = 3 m - n degrees of freedom
// the ratio |e| / sigma-hat has heavier tails, the more so the fewer the
// degrees of freedom, and the threshold grows to keep the same false-alarm
// probability (statistics.h).
//
// sigma starts from the robust median estimate (RobustSigma), the poses
// beyond the threshold are flagged, and sigma is re-estimated from the
// inliers as sqrt(sum |e_i|^2 / (3 m - n)), twice more, each time flagging
// again.
#ifndef TCPCAL_SOLVER_INTERNAL_OUTLIERS_H_
#define TCPCAL_SOLVER_INTERNAL_OUTLIERS_H_

#include <vector>

#include "solver/calibration.h"
#include "solver/internal/fit_state.h"

namespace tcpcal::internal {

// sigma from the median tip miss (the median of a 3D Gaussian miss distance
// is 1.5382 sigma), inflated by sqrt(3 m / dof) because fitted residuals are
// smaller than the errors by the unknowns the fit absorbed. 0 without
// redundancy.
double RobustSigma(const std::vector<double>& norms, int unknowns);

// Flags the outliers at the current estimate into fit->outlier and
// estimates fit->sigma and fit->sigma_dof from the inliers (or keeps the
// sigma given). Where the formulation's pins follow the inliers (pairwise),
// they are re-centred on them before each judgement, changing fit->norms.
void FlagOutliers(const SolveOptions& options, FitState* fit);

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_OUTLIERS_H_
