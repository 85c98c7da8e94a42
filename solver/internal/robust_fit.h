// Internal: stage 4, the robust fit in closed form (loss other than none).
//
// Iteratively reweighted least squares on the reduced system
// (linear_model.h), each term weighted by rho'(|r|^2) of its current norm:
//
//  1. Huber IRLS, re-estimating sigma from the median residual each round
//     (a robust start and scale);
//  2. IRLS under the chosen loss, its scale LossScaleSigmas(loss) * sigma
//     (or the one given);
//  3. outlier rounds: flag the outliers (outliers.h), leave them out,
//     re-estimate sigma and the loss scale from the inliers and repeat 2,
//     until the inlier set is stable (at most kMaxRefitRounds).
//
// Ceres then refines the last of these (refine.h), which puts it in its
// final basin, so that it converges in a step or two.
#ifndef TCPCAL_SOLVER_INTERNAL_ROBUST_FIT_H_
#define TCPCAL_SOLVER_INTERNAL_ROBUST_FIT_H_

#include <ceres/loss_function.h>

#include <memory>

#include "solver/calibration.h"
#include "solver/internal/fit_state.h"

namespace tcpcal::internal {

// The loss of the options at a scale (mm); null for LossType::kNone.
std::unique_ptr<ceres::LossFunction> MakeLoss(LossType loss, double scale);

// rho'(s): the weight the loss gives a term of squared norm s (1 without a
// loss).
double LossWeight(const ceres::LossFunction* loss, double squared_norm);

// The loss scale of a row, mm: the one given, or LossScaleSigmas(loss) *
// sigma_hat (never below 1e-6 mm, for exact synthetic data).
double LossScale(const SolveOptions& options, double sigma_hat);

// Moves fit->estimate to the robust fit and leaves fit->excluded (the
// outliers left out), fit->sigma_hat and fit->loss for Refine; reports the
// loss scale in *result.
void RobustFit(const SolveOptions& options, FitState* fit, SolveResult* result);

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_ROBUST_FIT_H_
