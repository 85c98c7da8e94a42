// One Calibrate request solved and, when it asks, saved: the work Calibrate
// and CalibrateBatch share. Validate, convert, solve and convert back are
// the engine's (SolveProblem); this adds the service's limits, robot models
// by name and the save policy.
#ifndef TCPCAL_SERVER_CALIBRATOR_H_
#define TCPCAL_SERVER_CALIBRATOR_H_

#include <atomic>

#include "server/auth.h"
#include "server/limits.h"
#include "server/model_cache.h"
#include "server/save_policy.h"
#include "server/service_metrics.h"
#include "tcpcal/v1/service.pb.h"

namespace tcpcal {

class Calibrator {
 public:
  // None is owned; all must outlive the calibrator. metrics counts the
  // problems solved.
  Calibrator(const ServiceLimits* limits, ModelCache* models,
             const SavePolicy* save_policy, ServiceMetrics* metrics)
      : limits_(limits),
        models_(models),
        save_policy_(save_policy),
        metrics_(metrics) {}

  // The result of one problem: INVALID_INPUT for a problem over the pose
  // limit or naming an unknown robot model; a problem that names a model
  // (robot_model_name, no inline robot_model) is solved with the library's
  // current revision. cancel (optional) stops the solve. Runs on a solver
  // thread (or on a gRPC thread for a small problem, see CalibrateHandler).
  v1::Result Solve(const v1::Problem& problem,
                   const std::atomic<bool>* cancel) const;

  // Solve, then the save the request asks for (SavePolicy), which waits for
  // the store's commit, the record saved_by caller's name (the caller's
  // role is checked before: MaySave). *save_status: the tool library's error
  // when a save was tried and failed, else OK; UNAVAILABLE (the database down
  // or busy) fails the call, so that the client tries again, elsewhere.
  v1::CalibrateResponse Handle(const v1::CalibrateRequest& request,
                               const std::atomic<bool>* cancel,
                               absl::Status* save_status,
                               const Caller& caller = Caller()) const;

  // PERMISSION_DENIED (named) when request saves and caller may not: a save
  // needs role operator, a drift limit looser than the server's admin.
  absl::Status MaySave(const v1::CalibrateRequest& request,
                       const Caller& caller) const;

  const ServiceLimits& limits() const { return *limits_; }

 private:
  v1::Result SolveUncounted(const v1::Problem& problem,
                            const std::atomic<bool>* cancel) const;

  const ServiceLimits* const limits_;
  ModelCache* const models_;
  const SavePolicy* const save_policy_;
  ServiceMetrics* const metrics_;
};

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_CALIBRATOR_H_
