// Internal: the frame's closed-form start, a step after the TCP's.
//
// With t and the pins from the touch rows (the closed-form stages run on
// TouchRowsModel), each axis row gives a direction of its tool axis in the
// flange frame, d_i = R_i^T (q_g - p_i) - t (= s_i R k), and each jog row
// d_j = R_o^T (p_j - p_o) (= L_j R k). An orthogonal Procrustes (Kabsch) fit
// of the signed tool axes onto these directions, each weighted by its
// length, gives R = U diag(1, 1, det(U V^T)) V^T from the SVD
// U S V^T of sum w_i d_i k_i^T. With one taught axis k the start is the
// minimal rotation taking k onto its direction, the convention of a 5D
// tool, turned about it where plane rows in a plane through k name the
// side of the plane's other axis (their points, less their component along
// k, point along that axis). The rows' offsets follow from R.
#ifndef TCPCAL_SOLVER_INTERNAL_FRAME_START_H_
#define TCPCAL_SOLVER_INTERNAL_FRAME_START_H_

#include "solver/calibration.h"
#include "solver/internal/fit_state.h"

namespace tcpcal::internal {

// Moves fit->estimate to the start from fit->touch's estimate and leaves
// out (fit->excluded) the touch rows that fit left out. Returns false when
// the result is final: no tool axis taught and no CAD frame to start from.
bool StartFrame(const SolveOptions& options, FitState* fit,
                SolveResult* result);

// The rows' offsets (s, (u, v), L) at the estimate's t, pins and rotation.
void OffsetsAt(const ModelData& data, Estimate* estimate);

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_FRAME_START_H_
