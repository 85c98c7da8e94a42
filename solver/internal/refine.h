// Internal: stage 5, the Ceres refinement (loss other than none).
//
// The model's residual blocks (one per term not left out, under the loss of
// the robust fit) and the CAD prior's block over the parameter blocks t and
// q_g, solved from the robust fit's estimate. Then the terms' weights
// rho'(|r|^2) at the answer: the weights of the final estimate, behind its
// covariance (summarise.h).
#ifndef TCPCAL_SOLVER_INTERNAL_REFINE_H_
#define TCPCAL_SOLVER_INTERNAL_REFINE_H_

#include "solver/calibration.h"
#include "solver/internal/fit_state.h"

namespace tcpcal::internal {

// Moves fit->estimate to the Ceres solution and sets fit->norms and
// fit->weights there; reports the iterations in *result. Returns false when
// the result is final (kFailed: Ceres failed, or was cancelled).
bool Refine(const SolveOptions& options, FitState* fit, SolveResult* result);

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_REFINE_H_
