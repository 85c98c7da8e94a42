// Calibrate: one problem, unary. Registered raw (bytes in, bytes out; see
// service.h), so the handler parses the request itself, onto an arena that
// is part of the call.
//
// Two paths. A small problem (kSolveHerePoses poses or fewer, no save) is
// solved on the gRPC thread that received it when the solver pool is idle,
// counted against the pool's bound, and the call ends through gRPC's default
// reactor on that thread: the hand-off to a solver thread would cost more
// than the solve, and a reactor of our own would have its OnDone run on
// gRPC's executor, a thread hop per call. Every other call is queued on the
// solver pool (RESOURCE_EXHAUSTED at once when it is full) with a reactor of
// its own, whose OnCancel stops the solve on a cancellation or the deadline.
#ifndef TCPCAL_SERVER_CALIBRATE_HANDLER_H_
#define TCPCAL_SERVER_CALIBRATE_HANDLER_H_

#include <grpcpp/grpcpp.h>

#include "server/auth.h"
#include "server/calibrator.h"
#include "server/memory_budget.h"
#include "server/service_metrics.h"
#include "server/work_pool.h"

namespace tcpcal {

class CalibrateHandler {
 public:
  // Problems up to this size may be solved on the receiving gRPC thread
  // (well under 0.1 ms).
  static constexpr int kSolveHerePoses = 64;

  // None is owned; all must outlive the handler's last call.
  CalibrateHandler(const Calibrator* calibrator, WorkPool* solver,
                   MemoryBudget* budget, ServiceMetrics* metrics)
      : calibrator_(calibrator),
        solver_(solver),
        budget_(budget),
        metrics_(metrics) {}

  // INVALID_ARGUMENT for bytes that do not parse as a CalibrateRequest or an
  // invalid problem (the message names the field), RESOURCE_EXHAUSTED for a
  // problem over the pose limit (counted before the request is parsed), a
  // request that does not fit the server's memory budget or a full solver
  // pool, PERMISSION_DENIED for a save caller may not make, CANCELLED when
  // the client gave up; otherwise OK with the CalibrateResponse (an
  // unsolvable problem is a normal answer with its own status).
  grpc::ServerUnaryReactor* Calibrate(grpc::CallbackServerContext* context,
                                      const grpc::ByteBuffer* request,
                                      grpc::ByteBuffer* response,
                                      const Caller& caller);

 private:
  const Calibrator* const calibrator_;
  WorkPool* const solver_;
  MemoryBudget* const budget_;
  ServiceMetrics* const metrics_;
};

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_CALIBRATE_HANDLER_H_
