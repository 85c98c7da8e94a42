// Solve() as a sequence of stages over an explicit fit state
// (internal/fit_state.h); each stage is in its own file under internal/,
// each method's maths beside its residuals:
//
//   internal/model.h           the rows and the interface of a formulation
//   internal/pivot_model.h     e_i = R_i t + p_i - q_g, the pins eliminated
//   internal/pairwise_model.h  (A_j - A_i) [t; 1] = 0, the paper's form
//   internal/base_tool.h       reference rows R_j t_ref + p_j - q_g
//   internal/direct_input.h    CAD TCP (given, or a prior), measured pin
//   internal/repetitions.h     each group alone
//   internal/result_guard.h    the last guard: no number that is not finite
#include "solver/calibration.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>

#include "solver/internal/direct_input.h"
#include "solver/internal/fit_state.h"
#include "solver/internal/frame_fit.h"
#include "solver/internal/frame_start.h"
#include "solver/internal/frame_summary.h"
#include "solver/internal/initial_guess.h"
#include "solver/internal/observability.h"
#include "solver/internal/refine.h"
#include "solver/internal/repetitions.h"
#include "solver/internal/result_guard.h"
#include "solver/internal/robust_fit.h"
#include "solver/internal/summarise.h"
#include "solver/internal/validation.h"
#include "solver/limits.h"

namespace tcpcal {
namespace {

// Stage 2: the tool frame. The closed-form stages run on the touch rows
// alone (they start the TCP and the pins), then the frame stages take every
// row into one Ceres problem.
void SolveToolFrame(const SolveOptions& options, internal::FitState* fit,
                    SolveResult* result) {
  fit->touch = std::make_unique<internal::FitState>();
  internal::FitState& touch = *fit->touch;
  touch.model = internal::TouchRowsModel(fit->model->data(), &fit->touch_rows);
  touch.pose_count = static_cast<int>(fit->touch_rows.size());
  touch.tool_poses = touch.pose_count;
  if (!internal::CheckObservability(options, &touch, result) ||
      !internal::InitialGuess(options, &touch, result)) {
    return;
  }
  if (options.loss != LossType::kNone) {
    internal::RobustFit(options, &touch, result);
  }
  fit->unknowns = touch.unknowns;
  if (!internal::StartFrame(options, fit, result) ||
      !internal::FitFrame(options, fit, result) ||
      !internal::SummariseFrame(options, fit, result)) {
    return;
  }
  // Each group's TCP from its touch rows alone, without the final outliers.
  touch.outlier.assign(touch.pose_count, false);
  for (int k = 0; k < touch.pose_count; ++k) {
    touch.outlier[k] = fit->outlier[fit->touch_rows[k]];
  }
  internal::SolveGroupsAlone(options, touch, result);
}

}  // namespace

bool SolveOptions::IsValid(std::string* error) const {
  auto fail = [error](const std::string& message) {
    *error = message;
    return false;
  };
  // 0, or within [low, high] (solver/limits.h); false for NaN.
  auto zero_or_within = [](double v, double low, double high) {
    return v == 0.0 || (v >= low && v <= high);
  };
  if (!zero_or_within(loss_scale_mm, kMinLossScaleMm, kMaxLossScaleMm)) {
    return fail(internal::Printf(
        "loss_scale_mm must be 0 (from the data) or within [%g, %g] mm",
        kMinLossScaleMm, kMaxLossScaleMm));
  }
  if (!zero_or_within(sigma_mm, kMinSigmaMm, kMaxSigmaMm)) {
    return fail(
        internal::Printf("sigma_mm must be 0 (estimated) or within [%g, %g] mm",
                         kMinSigmaMm, kMaxSigmaMm));
  }
  if (!(outlier_threshold_sigma >= kMinOutlierThresholdSigma &&
        outlier_threshold_sigma <= kMaxOutlierThresholdSigma)) {
    return fail(
        internal::Printf("outlier_threshold_sigma must be within [%g, %g]",
                         kMinOutlierThresholdSigma, kMaxOutlierThresholdSigma));
  }
  if (!(rank_tolerance > 0.0 && rank_tolerance < 1.0)) {
    return fail("rank_tolerance must be in (0, 1)");
  }
  if (!(jog_sigma_mm > 0.0) || !std::isfinite(jog_sigma_mm)) {
    return fail("jog_sigma_mm must be a finite number > 0");
  }
  if (!(max_rotation_stddev_deg > 0.0)) {
    return fail("max_rotation_stddev_deg must be > 0");
  }
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(max_solver_time_s >= 0.0) || !std::isfinite(max_solver_time_s)) {
    return fail("max_solver_time_s must be a finite number >= 0");
  }
  return true;
}

namespace {

// The stages in order, into *result.
void RunStages(const Problem& problem, const SolveOptions& options,
               SolveResult* result) {
  std::string error;
  if (!options.IsValid(&error)) {
    internal::Refuse("invalid options: " + error, result);
    return;
  }
  if (problem.method == Method::kDirectCad) {
    internal::SolveDirectCad(problem, result);
    if (result->status == SolveStatus::kOk && problem.cad_frame) {
      internal::ReportCadFrame(*problem.cad_frame, result);
    }
    return;
  }
  // Each stage returns false when it has given the result its final status
  // (invalid input, underdetermined, failed).
  internal::FitState fit;
  if (!internal::PrepareFit(problem, options, &fit, result)) return;
  if (fit.model->data().has_frame) {
    SolveToolFrame(options, &fit, result);
    return;
  }
  if (!internal::CheckObservability(options, &fit, result) ||
      !internal::InitialGuess(options, &fit, result)) {
    return;
  }
  // With no loss the closed form is the answer; otherwise the robust fit
  // and the Ceres refinement from it.
  if (options.loss != LossType::kNone) {
    internal::RobustFit(options, &fit, result);
    if (!internal::Refine(options, &fit, result)) return;
  }
  if (!internal::Summarise(options, &fit, result)) return;
  internal::SolveGroupsAlone(options, fit, result);
  // No orientation rows: a CAD frame is the frame, as given.
  if (problem.cad_frame) internal::ReportCadFrame(*problem.cad_frame, result);
}

}  // namespace

SolveResult Solve(const Problem& problem, const SolveOptions& options) {
  SolveResult result;
  result.method = problem.method;
  result.formulation = options.formulation;
  result.loss = options.loss;
  RunStages(problem, options, &result);
  // The last guard: never a number that is not finite, least of all in an
  // OK answer (internal/result_guard.h).
  internal::GuardFinite(&result);
  return result;
}

double LossScaleSigmas(LossType loss) {
  return loss == LossType::kTukey ? 4.685 : 3.0;
}

const char* ToString(SolveStatus status) {
  switch (status) {
    case SolveStatus::kNotSolved:
      return "NOT_SOLVED";
    case SolveStatus::kOk:
      return "OK";
    case SolveStatus::kUnderdetermined:
      return "UNDERDETERMINED";
    case SolveStatus::kInvalidInput:
      return "INVALID_INPUT";
    case SolveStatus::kFailed:
      return "FAILED";
  }
  return "?";
}

const char* ToString(LossType loss) {
  switch (loss) {
    case LossType::kNone:
      return "none";
    case LossType::kHuber:
      return "huber";
    case LossType::kCauchy:
      return "cauchy";
    case LossType::kSoftL1:
      return "soft_l1";
    case LossType::kTukey:
      return "tukey";
  }
  return "?";
}

const char* ToString(Method method) {
  switch (method) {
    case Method::kMultiApproach:
      return "multi-approach";
    case Method::kBaseTool:
      return "base tool";
    case Method::kDirectCad:
      return "direct (CAD)";
    case Method::kDirectMeasured:
      return "direct (measured pin)";
  }
  return "?";
}

std::string RoleName(const FlangePose& pose) {
  static constexpr char kAxes[] = "xyz";
  const bool axis_ok = pose.tool_axis >= 0 && pose.tool_axis <= 2;
  const char axis = axis_ok ? kAxes[pose.tool_axis] : '?';
  const char sign = pose.axis_sign < 0 ? '-' : '+';
  switch (pose.role) {
    case PoseRole::kTool:
      return "tool";
    case PoseRole::kReference:
      return "reference";
    case PoseRole::kOrigin:
      return "origin";
    case PoseRole::kAxis:
      return std::string("axis") + sign + axis;
    case PoseRole::kJog:
      return std::string("jog") + sign + axis;
    case PoseRole::kPlane: {
      const int normal = pose.plane_normal_axis;
      if (!axis_ok || normal < 0 || normal > 2 || normal == pose.tool_axis) {
        return std::string("plane?") + sign + axis;
      }
      const int other = 3 - normal - pose.tool_axis;
      const int lo = std::min(other, pose.tool_axis);
      const int hi = std::max(other, pose.tool_axis);
      return std::string() + kAxes[lo] + kAxes[hi] + sign + axis;
    }
  }
  return "?";
}

const char* ToString(Formulation formulation) {
  return formulation == Formulation::kPivot ? "pivot" : "pairwise";
}

}  // namespace tcpcal
