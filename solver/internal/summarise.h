// Internal: stage 6, the answer at the final estimate.
//
// The outliers and sigma at the final estimate (outliers.h; with no loss
// sigma comes from every pose, since plain least squares keeps them all in
// its estimate); the observability at the final weights (down-weighting the
// outliers can lose a direction the poses had); the residual statistics over
// the inliers; the covariance H^-1 (sigma^2 B + ...) H^-1 of the TCP and
// the pins' from the model (linear_model.h); the warnings and the message.
#ifndef TCPCAL_SOLVER_INTERNAL_SUMMARISE_H_
#define TCPCAL_SOLVER_INTERNAL_SUMMARISE_H_

#include "solver/calibration.h"
#include "solver/internal/fit_state.h"

namespace tcpcal::internal {

// Fills *result from the fit; status kOk with its message and warnings, or
// returns false when the result is final (UNDERDETERMINED at the final
// weights).
bool Summarise(const SolveOptions& options, FitState* fit, SolveResult* result);

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_SUMMARISE_H_
