#include "solver/internal/initial_guess.h"

#include "solver/internal/direct_input.h"
#include "solver/internal/validation.h"

namespace tcpcal::internal {

bool InitialGuess(const SolveOptions& options, FitState* fit,
                  SolveResult* result) {
  const Model& model = *fit->model;
  const ModelData& data = model.data();
  const int data_dof = 3 * fit->pose_count - fit->unknowns;
  fit->sigma_given = options.sigma_mm > 0.0;
  fit->sigma_for_prior = options.sigma_mm;
  if (data.has_prior() && !fit->sigma_given &&
      !EstimatePriorSigma(model, fit->unweighted, data_dof,
                          options.rank_tolerance, &fit->sigma_for_prior)) {
    Refuse(
        "the poses leave no redundancy to estimate the touch noise that "
        "weighs them against the CAD prior: give sigma_mm (--sigma)",
        result);
    return false;
  }
  Estimate& estimate = fit->estimate;
  estimate.tcp_in_flange = SolveTcp(data, fit->unweighted, fit->sigma_for_prior,
                                    options.rank_tolerance);
  model.PinsAt(fit->unweighted, estimate.tcp_in_flange,
               &estimate.pins_in_world);
  ResidualNorms(data, estimate.tcp_in_flange, estimate.pins_in_world,
                &fit->norms);
  fit->weights.assign(model.TermCount(), 1.0);
  fit->outlier.assign(fit->pose_count, false);
  fit->sigma = options.sigma_mm;
  fit->sigma_dof = 3 * fit->pose_count - fit->unknowns;
  return true;
}

}  // namespace tcpcal::internal
