// Internal: the frame's summary at the final estimate.
//
// The information H of the final weights (frame_information.h) gives:
//
//  - the TCP's observability, from its block with every other unknown
//    eliminated (the Schur complement), as for the TCP alone;
//  - the rotation's, from its block likewise: an eigenvalue tiny against
//    the largest (below 1e-8 of it), or one whose standard deviation
//    exceeds options.max_rotation_stddev_deg, names a rotation axis in the
//    tool frame that the poses do not determine. One taught axis k (a 5D
//    tool) leaves the spin about k free: the rotation is then the
//    convention's, the minimal rotation taking the flange's axis k onto the
//    taught one (the rotation closest to the flange's), and the frame is
//    UNDERDETERMINED unless the problem says the tool is 5D on purpose
//    (free_spin);
//  - the 6x6 covariance of (t, d) and the pins', H^+ B H^+ at the touch
//    sigma and the jog sigma.
//
// Every inlier orientation row's offset must have its role's sign (s > 0,
// the named side's u > 0, L > 0): a fit that puts a point on the other
// side contradicts the row, and the problem is refused naming it.
#ifndef TCPCAL_SOLVER_INTERNAL_FRAME_SUMMARY_H_
#define TCPCAL_SOLVER_INTERNAL_FRAME_SUMMARY_H_

#include "solver/calibration.h"
#include "solver/internal/fit_state.h"

namespace tcpcal::internal {

// Fills *result (TCP, pins, residuals, tool frame). Returns false when the
// result is final without a TCP (UNDERDETERMINED, or a row against its
// role).
bool SummariseFrame(const SolveOptions& options, FitState* fit,
                    SolveResult* result);

// A CAD frame taken as given, for a problem without orientation rows.
void ReportCadFrame(const FramePrior& prior, SolveResult* result);

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_FRAME_SUMMARY_H_
