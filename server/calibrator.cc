#include "server/calibrator.h"

#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "engine/convert.h"

namespace tcpcal {

v1::Result Calibrator::Solve(const v1::Problem& problem,
                             const std::atomic<bool>* cancel) const {
  v1::Result result = SolveUncounted(problem, cancel);
  metrics_->Solved(result.status());
  return result;
}

v1::Result Calibrator::SolveUncounted(const v1::Problem& problem,
                                      const std::atomic<bool>* cancel) const {
  const int max_poses = limits_->max_poses_per_problem;
  if (problem.poses_size() > max_poses) {
    return InvalidInputResult(
        problem,
        absl::StrCat("poses: ", problem.poses_size(),
                     " poses, over the server's limit of ", max_poses));
  }
  if (problem.robot_model_name().empty() || problem.has_robot_model()) {
    return SolveProblem(problem, cancel);
  }
  absl::StatusOr<std::shared_ptr<const KinematicChain>> chain =
      models_->LookUp(problem.robot_model_name());
  if (!chain.ok()) {
    return InvalidInputResult(
        problem, absl::StrCat("robot_model_name: ", chain.status().message()));
  }
  return SolveProblem(problem, cancel, chain->get());
}

v1::CalibrateResponse Calibrator::Handle(const v1::CalibrateRequest& request,
                                         const std::atomic<bool>* cancel,
                                         absl::Status* save_status,
                                         const Caller& caller) const {
  *save_status = absl::OkStatus();
  v1::CalibrateResponse response;
  response.set_request_id(request.request_id());
  *response.mutable_result() = Solve(request.problem(), cancel);
  if (request.save().save()) {
    *response.mutable_save() = save_policy_->Apply(request, response.result(),
                                                   save_status, caller.name);
  }
  return response;
}

absl::Status Calibrator::MaySave(const v1::CalibrateRequest& request,
                                 const Caller& caller) const {
  if (!request.save().save()) return absl::OkStatus();
  if (absl::Status allowed =
          Authenticator::Allow(caller, Role::kOperator, "a save");
      !allowed.ok()) {
    return allowed;
  }
  if (LoosensDriftLimit(request.save().drift_limit(),
                        save_policy_->default_drift_limit())) {
    return Authenticator::Allow(
        caller, Role::kAdmin,
        "a save with a drift limit looser than the server's");
  }
  return absl::OkStatus();
}

}  // namespace tcpcal
