// Internal: the paper's repetitions, each approach group solved alone.
//
// The paper repeats the calibration and averages the answers. Here every
// repetition goes into the one joint solve (each group with its own pin,
// which is statistically better); solving each group alone as well shows
// the repeatability: where a group's inlier poses determine the TCP by
// themselves, its own closed-form least-squares TCP (linear_model.h, unit
// weights, no prior), and the RMS distance of those TCPs from their mean,
//
//     spread = sqrt(sum_g |t_g - mean|^2 / G)     over the G observable groups.
//
// Only for two groups or more, and for the formulations that give per-group
// estimates (Model::GroupAlone: the pivot model).
#ifndef TCPCAL_SOLVER_INTERNAL_REPETITIONS_H_
#define TCPCAL_SOLVER_INTERNAL_REPETITIONS_H_

#include "solver/calibration.h"
#include "solver/internal/fit_state.h"

namespace tcpcal::internal {

// Stage 7: fills result->group_results and result->group_spread_mm from the
// inliers of the final fit.
void SolveGroupsAlone(const SolveOptions& options, const FitState& fit,
                      SolveResult* result);

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_REPETITIONS_H_
