#include "solver/internal/refine.h"

#include <ceres/ceres.h>

#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "solver/internal/direct_input.h"
#include "solver/internal/robust_fit.h"
#include "solver/internal/validation.h"

namespace tcpcal::internal {
namespace {

class CancelCallback : public ceres::IterationCallback {
 public:
  explicit CancelCallback(const std::atomic<bool>* cancel) : cancel_(cancel) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) final {
    return cancel_->load(std::memory_order_relaxed) ? ceres::SOLVER_ABORT
                                                    : ceres::SOLVER_CONTINUE;
  }

 private:
  const std::atomic<bool>* cancel_;
};

bool Finite(const Estimate& estimate) {
  if (!estimate.tcp_in_flange.allFinite()) return false;
  for (const Eigen::Vector3d& pin : estimate.pins_in_world) {
    if (!pin.allFinite()) return false;
  }
  return true;
}

// What Ceres' residual blocks need to evaluate without tripping a CHECK
// (Ceres 2.1, corrector.cc: |r|^2 >= 0, and rho'(s) > 0 wherever
// rho''(s) > 0): a finite start, every term's |r|^2 finite (an infinite s
// against an infinite scale^2 is NaN in every loss), and the loss scale^2
// finite and normal (a scale^2 that underflows to 0 makes Tukey's s / a^2
// NaN at s = 0). Within solver/limits.h this always holds; false with
// *error when it does not, so that the solve fails instead of the process.
bool CeresCanEvaluate(const SolveOptions& options, const FitState& fit,
                      std::string* error) {
  const Model& model = *fit.model;
  const double scale =
      LossScale(options, fit.sigma_hat) * model.TermScaleRatio();
  if (!(std::isfinite(scale * scale) &&
        scale * scale >= std::numeric_limits<double>::min())) {
    *error = Printf(
        "numerical failure before the refinement: the loss scale %.6g mm "
        "squared is not a normal number",
        scale);
    return false;
  }
  if (!Finite(fit.estimate)) {
    *error =
        "numerical failure before the refinement: the robust fit's estimate "
        "is not finite";
    return false;
  }
  std::vector<double> norms;
  model.TermNorms(fit.estimate.tcp_in_flange, fit.norms, &norms);
  for (size_t k = 0; k < norms.size(); ++k) {
    if (fit.excluded_terms[k]) continue;
    if (!std::isfinite(norms[k] * norms[k])) {
      *error = Printf(
          "numerical failure before the refinement: residual term %zu's "
          "squared norm (%.6g mm)^2 is not finite",
          k, norms[k]);
      return false;
    }
  }
  return true;
}

// Solves the Ceres problem from fit->estimate and moves it to the answer.
// Returns false with *error, leaving the estimate, when Ceres fails or is
// cancelled.
bool SolveWithCeres(const SolveOptions& options, FitState* fit, int* iterations,
                    std::string* error) {
  if (!CeresCanEvaluate(options, *fit, error)) return false;
  const Model& model = *fit->model;
  Estimate* estimate = &fit->estimate;
  const ModelData& data = model.data();
  ceres::Problem::Options problem_options;
  // The loss belongs to the fit state; Ceres only evaluates it.
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  const Eigen::Vector3d& tcp = estimate->tcp_in_flange;
  std::array<double, 3> t = {tcp.x(), tcp.y(), tcp.z()};
  std::vector<std::array<double, 3>> q(data.pin_count);
  for (int g = 0; g < data.pin_count; ++g) {
    const Eigen::Vector3d& pin = estimate->pins_in_world[g];
    q[g] = {pin.x(), pin.y(), pin.z()};
  }
  ParameterBlocks parameters;
  parameters.tcp_in_flange = t.data();
  parameters.pins_in_world = &q;
  model.AddResidualBlocks(fit->excluded, fit->loss.get(), parameters, &problem);
  if (data.has_prior()) {
    AddCadPriorBlock(data, fit->sigma_for_prior, t.data(), &problem);
  }
  ceres::Solver::Options solver_options;
  // Few unknowns and many residuals: the normal equations are cheap and well
  // conditioned (rotations have unit singular values); many pins are
  // eliminated by the Schur complement.
  solver_options.linear_solver_type =
      data.pin_count > 4 ? ceres::DENSE_SCHUR : ceres::DENSE_NORMAL_CHOLESKY;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = 1e-12;
  solver_options.parameter_tolerance = 1e-12;
  solver_options.gradient_tolerance = 1e-14;
  solver_options.logging_type = ceres::SILENT;
  solver_options.num_threads = 1;
  if (options.max_solver_time_s > 0.0) {
    solver_options.max_solver_time_in_seconds = options.max_solver_time_s;
  }
  std::unique_ptr<CancelCallback> cancel;
  if (options.cancel != nullptr) {
    cancel = std::make_unique<CancelCallback>(options.cancel);
    solver_options.callbacks.push_back(cancel.get());
  }
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  *iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  if (summary.termination_type == ceres::USER_FAILURE) {
    *error = "cancelled";
    return false;
  }
  if (summary.termination_type == ceres::FAILURE ||
      !std::isfinite(summary.final_cost)) {
    *error = "the Ceres refinement failed: " + summary.message;
    return false;
  }
  Estimate solved;
  solved.tcp_in_flange = Eigen::Vector3d(t[0], t[1], t[2]);
  solved.pins_in_world.resize(data.pin_count);
  for (int g = 0; g < data.pin_count; ++g) {
    solved.pins_in_world[g] = Eigen::Vector3d(q[g][0], q[g][1], q[g][2]);
  }
  if (!Finite(solved)) {
    *error = "the Ceres refinement ended at a point that is not finite: " +
             summary.message;
    return false;
  }
  *estimate = std::move(solved);
  return true;
}

}  // namespace

bool Refine(const SolveOptions& options, FitState* fit, SolveResult* result) {
  std::string error;
  if (!SolveWithCeres(options, fit, &result->iterations, &error)) {
    result->status = SolveStatus::kFailed;
    result->message = error;
    return false;
  }
  const Model& model = *fit->model;
  const Estimate& estimate = fit->estimate;
  ResidualNorms(model.data(), estimate.tcp_in_flange, estimate.pins_in_world,
                &fit->norms);
  std::vector<double> r;
  model.TermNorms(estimate.tcp_in_flange, fit->norms, &r);
  fit->weights.resize(r.size());
  for (size_t k = 0; k < r.size(); ++k) {
    fit->weights[k] =
        fit->excluded_terms[k] ? 0.0 : LossWeight(fit->loss.get(), r[k] * r[k]);
  }
  return true;
}

}  // namespace tcpcal::internal
