// Internal: the frame's robust fit, one Ceres problem over every row.
//
// Unknowns: t, the pins, the tool rotation (a quaternion on
// RightQuaternionManifold) and each orientation row's offsets. Every
// touching row (tool, origin, reference, axis, plane) keeps its tip miss in
// mm under the chosen loss at the scale of the touch fit (robust_fit.h);
// jog rows' position misses are scaled by sigma / sigma_jog so that the
// same loss sees them in touch units. Priors (CAD TCP, CAD frame) are
// plain least-squares terms.
//
// Outliers are flagged over every row by the same rule as the TCP's
// (outliers.h): |e_i| > threshold * sigma for touching rows, with sigma
// estimated from the touching inliers and the hat-matrix degrees of freedom
// (frame_information.h), and |f_j| > threshold * sigma_jog for jog rows
// (sigma_jog given). Flagged rows are left out and the fit repeated until
// the set is stable.
#ifndef TCPCAL_SOLVER_INTERNAL_FRAME_FIT_H_
#define TCPCAL_SOLVER_INTERNAL_FRAME_FIT_H_

#include "solver/calibration.h"
#include "solver/internal/fit_state.h"

namespace tcpcal::internal {

// From StartFrame's estimate to the final one, with fit->outlier,
// fit->sigma, fit->sigma_dof, fit->loss and fit->norms at it. Returns false
// when the result is final (Ceres failed or was cancelled).
bool FitFrame(const SolveOptions& options, FitState* fit, SolveResult* result);

// Flags the outliers at the current estimate (fit->outlier) and estimates
// fit->sigma and fit->sigma_dof (sigma -1 without redundancy).
void FlagFrameOutliers(const SolveOptions& options, FitState* fit);

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_FRAME_FIT_H_
