// Internal: what the poses determine (DESIGN.md, "Observability").
//
// The TCP's information (the reduced 3x3 system of linear_model.h) has the
// directions of the flange frame as eigenvectors: one with a (near) zero
// eigenvalue is a direction along which no pose moves the tip miss, e.g. the
// axis of the relative rotation R_1^T R_2 of two approaches (R_2 - R_1 has
// rank 2), or the common axis of rotations that all turn about one axis.
// Such a TCP is never made up: the answer is UNDERDETERMINED with the
// directions and what would fix them, unless a CAD prior fixes them.
#ifndef TCPCAL_SOLVER_INTERNAL_OBSERVABILITY_H_
#define TCPCAL_SOLVER_INTERNAL_OBSERVABILITY_H_

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "solver/calibration.h"
#include "solver/internal/fit_state.h"

namespace tcpcal::internal {

struct Observability {
  Eigen::Vector3d singular_values;  // sqrt of the eigenvalues, largest first
  double condition_number = 0.0;
  // Unit vectors, flange frame, with the sign convention that the largest
  // component is positive (the same geometry reports the same vector).
  std::vector<Eigen::Vector3d> unobservable;
};

// A direction is unobservable when its singular value is below
// rank_tolerance times the larger of the largest one and sqrt(scale), the
// value of a perfectly spread set of the same weight (so that identical
// poses, whose information is rounding noise, are all unobservable).
Observability Analyse(const Eigen::Matrix3d& information, double scale,
                      double rank_tolerance);

// Largest angle between two of the rotations, degrees: exact for up to 256
// of them, else a farthest-point search (a lower bound that is within a
// factor 2 and in practice exact for approach sets).
double OrientationSpreadDeg(const std::vector<Eigen::Quaterniond>& q);

// Stage 2: the observability of the data alone, before any weighting, into
// *result (singular values, condition number); fills fit->unweighted and
// fit->unknowns. Returns false when the result is final (UNDERDETERMINED,
// with the directions and what would fix them).
bool CheckObservability(const SolveOptions& options, FitState* fit,
                        SolveResult* result);

// Marks the result UNDERDETERMINED along the unobservable directions, with
// a message for the cell engineer (after_outliers: the weighting of the
// robust fit, not the poses themselves, lost the directions).
void ReportUnderdetermined(const Observability& observability, int tool_poses,
                           bool after_outliers, SolveResult* result);

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_OBSERVABILITY_H_
