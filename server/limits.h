// The service's limits on what one call may ask of it.
#ifndef TCPCAL_SERVER_LIMITS_H_
#define TCPCAL_SERVER_LIMITS_H_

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
  // Drift limits for saves that give none.
  DriftLimitValues drift_limit;
};

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_LIMITS_H_
