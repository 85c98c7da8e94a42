#include "solver/internal/frame_fit.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "solver/internal/direct_input.h"
#include "solver/internal/frame_information.h"
#include "solver/internal/outliers.h"
#include "solver/internal/robust_fit.h"
#include "solver/internal/rotation_manifold.h"
#include "solver/internal/statistics.h"

namespace tcpcal::internal {
namespace {

// Rounds of flagging outliers and re-solving without them.
constexpr int kMaxFrameRounds = 6;
// The touch sigma never drops below this when it weighs jogs (exact data).
constexpr double kMinSigmaMm = 1e-6;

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

// One Ceres solve from fit->estimate over the rows not left out.
bool SolveOnce(const SolveOptions& options, FitState* fit, int* iterations,
               std::string* error) {
  const Model& model = *fit->model;
  const ModelData& data = model.data();
  Estimate& e = fit->estimate;
  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  std::array<double, 3> t = {e.tcp_in_flange.x(), e.tcp_in_flange.y(),
                             e.tcp_in_flange.z()};
  std::vector<std::array<double, 3>> q(data.pin_count);
  for (int g = 0; g < data.pin_count; ++g) {
    q[g] = {e.pins_in_world[g].x(), e.pins_in_world[g].y(),
            e.pins_in_world[g].z()};
  }
  std::array<double, 4> rotation = QuaternionFromRotation(e.tool_rotation);
  std::vector<double> offsets = e.offsets;
  if (offsets.empty()) offsets.push_back(0.0);  // a valid pointer
  ParameterBlocks parameters;
  parameters.tcp_in_flange = t.data();
  parameters.pins_in_world = &q;
  parameters.tool_rotation = rotation.data();
  parameters.offsets = offsets.data();
  const double sigma = std::max(fit->sigma_hat, kMinSigmaMm);
  parameters.jog_weight = sigma / fit->jog_sigma;
  model.AddResidualBlocks(fit->excluded, fit->loss.get(), parameters, &problem);
  if (data.has_prior()) AddCadPriorBlock(data, sigma, t.data(), &problem);
  if (data.prior_rotation_information > 0.0) {
    AddFramePriorBlock(data, sigma, rotation.data(), &problem);
  }
  RightQuaternionManifold manifold;
  if (problem.HasParameterBlock(rotation.data())) {
    problem.SetManifold(rotation.data(), &manifold);
  }
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::DENSE_QR;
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
  *iterations += summary.num_successful_steps + summary.num_unsuccessful_steps;
  if (summary.termination_type == ceres::USER_FAILURE) {
    *error = "cancelled";
    return false;
  }
  if (summary.termination_type == ceres::FAILURE ||
      !std::isfinite(summary.final_cost)) {
    *error =
        "the Ceres refinement of the tool frame failed: " + summary.message;
    return false;
  }
  e.tcp_in_flange = Eigen::Vector3d(t[0], t[1], t[2]);
  for (int g = 0; g < data.pin_count; ++g) {
    e.pins_in_world[g] = Eigen::Vector3d(q[g][0], q[g][1], q[g][2]);
  }
  e.tool_rotation = RotationFromQuaternion(rotation.data());
  offsets.resize(e.offsets.size());
  e.offsets = offsets;
  return true;
}

}  // namespace

void FlagFrameOutliers(const SolveOptions& options, FitState* fit) {
  const ModelData& data = fit->model->data();
  const FrameLinearisation lin(data, fit->estimate);
  fit->norms = lin.norms();
  const int rows = fit->pose_count;
  auto flag = [&](double sigma, double threshold) {
    for (int i = 0; i < rows; ++i) {
      const bool touching = IsTouchingRow(data.rows[i].kind);
      const double limit =
          touching ? threshold * sigma
                   : options.outlier_threshold_sigma * fit->jog_sigma;
      fit->outlier[i] = fit->norms[i] > limit;
    }
  };
  std::vector<bool> inlier(rows);
  auto inliers = [&]() {
    for (int i = 0; i < rows; ++i) inlier[i] = !fit->outlier[i];
  };
  if (fit->sigma_given) {
    fit->sigma = options.sigma_mm;
    flag(fit->sigma, options.outlier_threshold_sigma);
    fit->sigma_dof = 0;
    return;
  }
  // Start from the robust median sigma of every touching row (mis-touches
  // do not move a median), then judge every row twice more at the sigma of
  // the inliers.
  std::fill(fit->outlier.begin(), fit->outlier.end(), false);
  inliers();
  int dof = 0;
  lin.TouchSigma(inlier, fit->sigma_hat, fit->jog_sigma, &dof);
  std::vector<double> touch_norms;
  for (int i = 0; i < rows; ++i) {
    if (IsTouchingRow(data.rows[i].kind)) touch_norms.push_back(fit->norms[i]);
  }
  const int absorbed = 3 * static_cast<int>(touch_norms.size()) - dof;
  const double robust = RobustSigma(touch_norms, absorbed);
  if (dof <= 0 || robust <= 0.0) {
    fit->sigma =
        lin.TouchSigma(inlier, fit->sigma_hat, fit->jog_sigma, &fit->sigma_dof);
    return;
  }
  flag(robust, StudentizedThreshold(options.outlier_threshold_sigma, dof));
  for (int pass = 0; pass < 2; ++pass) {
    inliers();
    const double sigma =
        lin.TouchSigma(inlier, fit->sigma_hat, fit->jog_sigma, &fit->sigma_dof);
    if (sigma <= 0.0) break;
    const std::vector<bool> before = fit->outlier;
    flag(sigma, StudentizedThreshold(options.outlier_threshold_sigma,
                                     std::max(fit->sigma_dof, 1)));
    if (fit->outlier == before) break;
  }
  inliers();
  fit->sigma =
      lin.TouchSigma(inlier, fit->sigma_hat, fit->jog_sigma, &fit->sigma_dof);
  if (fit->sigma < 0.0) {
    std::fill(fit->outlier.begin(), fit->outlier.end(), false);
  }
}

bool FitFrame(const SolveOptions& options, FitState* fit, SolveResult* result) {
  const FitState& touch = *fit->touch;
  fit->jog_sigma = options.jog_sigma_mm;
  fit->sigma_given = options.sigma_mm > 0.0;
  fit->sigma_for_prior = touch.sigma_for_prior;
  // The touch noise that scales the loss and weighs the jogs: the robust
  // fit's, or the touch rows' own spread without a loss.
  fit->sigma_hat = fit->sigma_given ? options.sigma_mm : touch.sigma_hat;
  if (fit->sigma_hat <= 0.0) {
    fit->sigma_hat = RobustSigma(touch.norms, touch.unknowns);
  }
  fit->outlier.assign(fit->pose_count, false);
  result->iterations = 0;
  std::string error;
  for (int round = 0; round < kMaxFrameRounds; ++round) {
    fit->loss = MakeLoss(options.loss, LossScale(options, fit->sigma_hat));
    if (!SolveOnce(options, fit, &result->iterations, &error)) {
      result->status = SolveStatus::kFailed;
      result->message = error;
      return false;
    }
    FlagFrameOutliers(options, fit);
    // Plain least squares keeps every row (they are flagged, not left out).
    if (options.loss == LossType::kNone || fit->outlier == fit->excluded) {
      break;
    }
    fit->excluded = fit->outlier;
    if (!fit->sigma_given && fit->sigma > 0.0) fit->sigma_hat = fit->sigma;
  }
  result->loss_scale_mm = options.loss == LossType::kNone
                              ? 0.0
                              : LossScale(options, fit->sigma_hat);
  return true;
}

}  // namespace tcpcal::internal
