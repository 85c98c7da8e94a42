// The service's limits on what one call may ask of it.
#ifndef TCPCAL_SERVER_LIMITS_H_
#define TCPCAL_SERVER_LIMITS_H_

#include <cstdint>

#include "store/store.h"

namespace tcpcal {

struct ServiceLimits {
  // Poses in one problem; a bigger problem is refused (RESOURCE_EXHAUSTED
  // for Calibrate, an INVALID_INPUT result inside a batch).
  int max_poses_per_problem = 100000;
  // Requests in one CalibrateBatch message.
  int max_problems_per_chunk = 10000;
  // Problems of one stream read but not yet answered; the server stops
  // reading the stream while this many are in flight, so a stream's memory
  // is bounded however long it is.
  int batch_window = 1024;
  // Concurrent CalibrateBatch streams; more are RESOURCE_EXHAUSTED.
  int max_streams = 64;
  // Estimated memory of the parsed requests (and their answers) that one
  // stream may hold at once (RequestCounts::EstimatedBytes): the stream is
  // read ahead only while they fit, and a message that alone is bigger is
  // RESOURCE_EXHAUSTED.
  int64_t stream_budget_bytes = int64_t{64} << 20;
  // The same over every Calibrate and CalibrateBatch call at once; a call
  // that does not fit is RESOURCE_EXHAUSTED (a stream with work in flight
  // waits for it instead). <= 0: unlimited.
  int64_t server_budget_bytes = int64_t{256} << 20;
  // A stream that sends no message for this long while nothing of it is
  // in flight is ended (DEADLINE_EXCEEDED), freeing its slot. 0: never.
  int stream_idle_timeout_s = 60;
  // Drift limits for saves that give none.
  DriftLimitValues drift_limit;
};

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_LIMITS_H_
