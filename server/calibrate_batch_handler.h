// CalibrateBatch: a bidirectional stream of problems, each answered with its
// own result (and status) as soon as it is solved, tagged with its index.
// Registered raw (see service.h): a message that does not parse ends the
// stream with INVALID_ARGUMENT naming it, after answering everything before
// it.
//
// Flow control: the stream is read ahead only while fewer than
// ServiceLimits::batch_window problems are unanswered and their estimated
// memory (request_scan.h) is within the stream's budget, and a message is
// parsed only once its estimate fits the server's budget too, so memory is
// bounded however long the stream and however many streams. A stream that
// sends nothing for stream_idle_timeout_s while nothing of it is in flight
// is ended. Read problems are solved in slices on the
// solver pool (behind any unary call) and each slice's results go to the
// writer together; those that finish while a write is in progress go in the
// next message.
#ifndef TCPCAL_SERVER_CALIBRATE_BATCH_HANDLER_H_
#define TCPCAL_SERVER_CALIBRATE_BATCH_HANDLER_H_

#include <grpcpp/grpcpp.h>

#include <atomic>

#include "server/auth.h"
#include "server/calibrator.h"
#include "server/memory_budget.h"
#include "server/service_metrics.h"
#include "server/work_pool.h"

namespace tcpcal {

class CalibrateBatchHandler {
 public:
  // None is owned; all must outlive the handler's last stream.
  CalibrateBatchHandler(const Calibrator* calibrator, WorkPool* solver,
                        MemoryBudget* budget, ServiceMetrics* metrics)
      : calibrator_(calibrator),
        solver_(solver),
        budget_(budget),
        metrics_(metrics) {}

  // A stream's reactor; RESOURCE_EXHAUSTED at once beyond
  // ServiceLimits::max_streams concurrent streams, RESOURCE_EXHAUSTED for a
  // message of more than max_problems_per_chunk requests or over the
  // stream's memory budget (both counted before it is parsed), or when the
  // server's budget is taken by other calls while the stream has nothing in
  // flight; PERMISSION_DENIED for a save caller may not make;
  // DEADLINE_EXCEEDED for a stream idle longer than stream_idle_timeout_s;
  // UNAVAILABLE when the server shuts down under it.
  grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* CalibrateBatch(
      grpc::CallbackServerContext* context, const Caller& caller);

  // Streams being served.
  int active_streams() const { return active_streams_.load(); }

 private:
  const Calibrator* const calibrator_;
  WorkPool* const solver_;
  MemoryBudget* const budget_;
  ServiceMetrics* const metrics_;
  std::atomic<int> active_streams_{0};
};

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_CALIBRATE_BATCH_HANDLER_H_
