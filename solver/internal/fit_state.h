// Internal: the state of one solve as it passes through the stages of
// Solve() (calibration.cc), in the order they fill it:
//
//   PrepareFit          the model, the tool poses and their orientation spread
//   CheckObservability  the unweighted system and the unknowns it determines
//   InitialGuess        the closed-form least-squares estimate (weights 1)
//   RobustFit           IRLS under the loss, outlier rounds (loss != none)
//   Refine              Ceres from there; the weights at its answer
//   Summarise           outliers, sigma, covariance, observability at the
//                       final weights, residual statistics
//   SolveGroupsAlone    each approach group on its own (the repetitions)
//
// Every stage reads and writes this struct, never a capture: what a stage
// leaves behind is here, with its meaning.
#ifndef TCPCAL_SOLVER_INTERNAL_FIT_STATE_H_
#define TCPCAL_SOLVER_INTERNAL_FIT_STATE_H_

#include <ceres/loss_function.h>

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "solver/calibration.h"
#include "solver/internal/linear_model.h"
#include "solver/internal/model.h"

namespace tcpcal::internal {

// The unknowns at one point of the fit.
struct Estimate {
  Eigen::Vector3d tcp_in_flange = Eigen::Vector3d::Zero();
  // Per dense pin index (ModelData::pin_group gives the group id).
  std::vector<Eigen::Vector3d> pins_in_world;
  // Stage 2: the tool rotation (flange -> tool) and the orientation rows'
  // offsets (ModelRow::offset says where a row's start).
  Eigen::Matrix3d tool_rotation = Eigen::Matrix3d::Identity();
  std::vector<double> offsets;
};

struct FitState {
  // PrepareFit: the model of the problem; its rows are the poses in input
  // order. tool_poses counts the rows of the tool being calibrated.
  std::unique_ptr<Model> model;
  int pose_count = 0;
  int tool_poses = 0;

  // CheckObservability: the system at unit weights, and the unknowns the
  // touches determine (a prior fixes the unobservable rest).
  ReducedSystem unweighted;
  int unknowns = 0;

  // InitialGuess: the touch noise that weighs a prior against the touches
  // (the one given, or estimated from the data's own fit).
  bool sigma_given = false;
  double sigma_for_prior = 0.0;

  // The current estimate and its rows' tip-miss norms |e_i|.
  Estimate estimate;
  std::vector<double> norms;

  // Outlier flags and the noise at the current estimate (outliers.h):
  // sigma is the one given, or estimated from the inliers with sigma_dof
  // degrees of freedom (-1 when no redundancy is left to estimate it).
  std::vector<bool> outlier;
  double sigma = 0.0;
  int sigma_dof = 0;

  // RobustFit: the rows left out of the fit (and the terms that use one),
  // the robust sigma behind the loss scale, and the loss at that scale.
  std::vector<bool> excluded;
  std::vector<bool> excluded_terms;
  double sigma_hat = 0.0;
  std::unique_ptr<ceres::LossFunction> loss;

  // The weights of the current estimate, per term: 1 for plain least
  // squares, rho'(|r|^2) under a robust loss, 0 for the terms left out.
  std::vector<double> weights;

  // Storage the IRLS rounds reuse: a small problem's rounds would otherwise
  // spend as much on allocation as on arithmetic.
  std::vector<double> term_weights;
  ReducedSystem system;

  // Stage 2 (the model has orientation rows; frame_start.h, frame_fit.h,
  // frame_summary.h). touch: the closed-form stages' fit of the touch rows
  // alone (TouchRowsModel), touch_rows its rows' indices here.
  std::unique_ptr<FitState> touch;
  std::vector<int> touch_rows;
  // StartFrame: the one taught axis whose spin the convention fixes (-1:
  // two or more axes taught), and whether the plane rows leave the sign of
  // the other axes open (they name only that axis' side).
  int single_axis = -1;
  bool sign_open = false;
  // FitFrame: the positioning noise of jog rows, mm.
  double jog_sigma = 0.0;
};

// Stage 1: validates the poses, builds the model and measures the
// orientation spread of the tool poses into *result. Returns false when
// the result is final (invalid input).
bool PrepareFit(const Problem& problem, const SolveOptions& options,
                FitState* fit, SolveResult* result);

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_FIT_STATE_H_
