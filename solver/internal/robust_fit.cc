#include "solver/internal/robust_fit.h"

#include <algorithm>

#include "solver/internal/outliers.h"

namespace tcpcal::internal {
namespace {

// The robust loss scale never drops below this (exact synthetic data).
constexpr double kMinLossScaleMm = 1e-6;
constexpr int kMaxIrlsIterations = 50;
// Rounds of flagging outliers and re-solving without them.
constexpr int kMaxRefitRounds = 5;

// IRLS rounds from the current estimate until the TCP stops moving: each
// term weighted weight_of(|r|, scale), excluded terms 0. update_sigma:
// re-estimate the robust sigma (and with it the scale) each round.
template <typename WeightOf>
void Irls(const SolveOptions& options, WeightOf weight_of, bool update_sigma,
          FitState* fit) {
  const Model& model = *fit->model;
  const ModelData& data = model.data();
  Estimate& estimate = fit->estimate;
  std::vector<double>& w = fit->term_weights;
  for (int round = 0; round < kMaxIrlsIterations; ++round) {
    const double scale =
        LossScale(options, fit->sigma_hat) * model.TermScaleRatio();
    model.TermNorms(estimate.tcp_in_flange, fit->norms, &w);
    for (size_t k = 0; k < w.size(); ++k) {
      w[k] = fit->excluded_terms[k] ? 0.0 : weight_of(w[k], scale);
    }
    model.BuildReducedSystem(w, &fit->system);
    const Eigen::Vector3d next = SolveTcp(
        data, fit->system, fit->sigma_for_prior, options.rank_tolerance);
    const double step = (next - estimate.tcp_in_flange).norm();
    estimate.tcp_in_flange = next;
    model.PinsAt(fit->system, estimate.tcp_in_flange, &estimate.pins_in_world);
    ResidualNorms(data, estimate.tcp_in_flange, estimate.pins_in_world,
                  &fit->norms);
    if (update_sigma && !fit->sigma_given) {
      fit->sigma_hat = RobustSigma(fit->norms, fit->unknowns);
    }
    if (step <= 1e-9 * (1.0 + estimate.tcp_in_flange.norm())) break;
  }
}

// Step 2: IRLS under the chosen loss at the current scale.
void ChosenLossIrls(const SolveOptions& options, FitState* fit) {
  fit->loss = MakeLoss(options.loss, LossScale(options, fit->sigma_hat) *
                                         fit->model->TermScaleRatio());
  const ceres::LossFunction* loss = fit->loss.get();
  Irls(
      options, [loss](double r, double) { return LossWeight(loss, r * r); },
      false, fit);
}

}  // namespace

std::unique_ptr<ceres::LossFunction> MakeLoss(LossType loss, double scale) {
  switch (loss) {
    case LossType::kNone:
      return nullptr;
    case LossType::kHuber:
      return std::make_unique<ceres::HuberLoss>(scale);
    case LossType::kCauchy:
      return std::make_unique<ceres::CauchyLoss>(scale);
    case LossType::kSoftL1:
      return std::make_unique<ceres::SoftLOneLoss>(scale);
    case LossType::kTukey:
      return std::make_unique<ceres::TukeyLoss>(scale);
  }
  return nullptr;
}

double LossWeight(const ceres::LossFunction* loss, double squared_norm) {
  if (loss == nullptr) return 1.0;
  double rho[3];
  loss->Evaluate(squared_norm, rho);
  return std::max(rho[1], 0.0);
}

double LossScale(const SolveOptions& options, double sigma_hat) {
  return options.loss_scale_mm > 0.0
             ? options.loss_scale_mm
             : std::max(LossScaleSigmas(options.loss) * sigma_hat,
                        kMinLossScaleMm);
}

void RobustFit(const SolveOptions& options, FitState* fit,
               SolveResult* result) {
  const Model& model = *fit->model;
  fit->excluded.assign(fit->pose_count, false);
  model.ExcludedTerms(fit->excluded, &fit->excluded_terms);
  fit->sigma_hat = fit->sigma_given ? options.sigma_mm
                                    : RobustSigma(fit->norms, fit->unknowns);
  // Step 1: Huber, its scale following the median residual.
  Irls(
      options,
      [](double r, double scale) { return r <= scale ? 1.0 : scale / r; }, true,
      fit);
  ChosenLossIrls(options, fit);
  // Step 3: the outlier rounds.
  for (int round = 0; round < kMaxRefitRounds; ++round) {
    FlagOutliers(options, fit);
    if (fit->outlier == fit->excluded) break;
    fit->excluded = fit->outlier;
    model.ExcludedTerms(fit->excluded, &fit->excluded_terms);
    if (!fit->sigma_given && fit->sigma > 0.0) fit->sigma_hat = fit->sigma;
    ChosenLossIrls(options, fit);
  }
  result->loss_scale_mm = LossScale(options, fit->sigma_hat);
}

}  // namespace tcpcal::internal
