// Drift between two records of one tool: a pure function, no I/O.
#ifndef TCPCAL_STORE_DRIFT_H_
#define TCPCAL_STORE_DRIFT_H_

#include "store/store.h"
#include "tcpcal/v1/tool_library.pb.h"

namespace tcpcal {

// How far next.tcp moved from previous.tcp (flange frame, mm).
//   has_previous = true, previous_revision = previous.revision,
//   delta_mm = next - previous, distance_mm = |delta|,
//   sigmas = distance / sqrt(u^T (C_prev + C_next) u), u = delta / |delta|,
//     where an empty covariance counts as zero; sigmas is 0 when both are
//     empty, when the distance is 0, or when that combined variance is not
//     positive (no usable uncertainty along the drift),
//   exceeds_limit = distance > max_mm or sigmas > max_sigmas, where a limit
//     <= 0 (or NaN) is off; limit_mm / limit_sigmas echo the limits in force
//     (0 when off).
// A covariance of any size other than 9 counts as empty.
// When both records have a tool frame, rotation holds the orientation's
// change (degrees, and sigmas from their rotation covariances); the limits
// are on the TCP only.
v1::Drift ComputeDrift(const v1::ToolRecord& previous,
                       const v1::ToolRecord& next,
                       const DriftLimitValues& limit);

}  // namespace tcpcal

#endif  // TCPCAL_STORE_DRIFT_H_
