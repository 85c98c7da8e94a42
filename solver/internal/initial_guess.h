// Internal: stage 3, the closed-form initial guess.
//
// The stacked linear system [R_i -E_g] [t; q] = -p_i at unit weights, solved
// through its reduced 3x3 form (linear_model.h): the least-squares answer,
// the start of the robust fit, and the answer itself with no loss. A CAD
// prior enters weighed with sigma: the one given, or the RMS residual per
// degree of freedom of the data's own fit (direct_input.h).
#ifndef TCPCAL_SOLVER_INTERNAL_INITIAL_GUESS_H_
#define TCPCAL_SOLVER_INTERNAL_INITIAL_GUESS_H_

#include "solver/calibration.h"
#include "solver/internal/fit_state.h"

namespace tcpcal::internal {

// Fills fit->estimate and fit->norms, with every weight 1, no outliers and
// sigma as given. Returns false when the result is final (a prior without
// the redundancy to weigh it).
bool InitialGuess(const SolveOptions& options, FitState* fit,
                  SolveResult* result);

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_INITIAL_GUESS_H_
