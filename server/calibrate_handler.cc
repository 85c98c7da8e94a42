#include "server/calibrate_handler.h"

#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "glog/logging.h"
#include "google/protobuf/arena.h"
#include "proto/result_util.h"
#include "server/handler_util.h"
#include "server/request_scan.h"
#include "server/save_policy.h"
#include "store/store.h"
#include "tcpcal/v1/service.grpc.pb.h"  // SerializationTraits of messages

namespace tcpcal {
namespace {

// One Calibrate call: its parsed request, admission, the solve, the log
// line and the serialized response. It finishes through a reactor given to
// Finish: gRPC's default one when the call is solved on the thread that
// received it (no reaction of ours left to run), or CalibrateReactor's.
class CalibrateCall {
 public:
  // budget_bytes of budget are given back when the call is destroyed.
  // deadline: the call's, which a save's waits for the store end before.
  CalibrateCall(const Calibrator* calibrator, ServiceMetrics* metrics,
                const grpc::ByteBuffer* request, grpc::ByteBuffer* response,
                const Caller& caller, MemoryBudget* budget,
                int64_t budget_bytes,
                std::chrono::system_clock::time_point deadline)
      : calibrator_(calibrator),
        metrics_(metrics),
        out_(response),
        caller_(caller),
        budget_(budget),
        budget_bytes_(budget_bytes),
        deadline_(deadline) {
    grpc::ByteBuffer bytes = *request;  // shares the slices
    parsed_ = grpc::SerializationTraits<v1::CalibrateRequest>::Deserialize(
                  &bytes, &request_)
                  .ok();
    if (!parsed_) request_bytes_ = request->Length();
  }
  ~CalibrateCall() { budget_->Give(budget_bytes_); }

  // Why the call cannot be solved at all, or OK.
  grpc::Status Admit() const {
    if (!parsed_) {
      return grpc::Status(
          grpc::StatusCode::INVALID_ARGUMENT,
          absl::StrCat("request: ", request_bytes_,
                       " bytes that do not parse as a tcpcal.v1."
                       "CalibrateRequest (a client of another API version, "
                       "or a corrupt message?)"));
    }
    const int poses = request_.problem().poses_size();
    const int limit = calibrator_->limits().max_poses_per_problem;
    if (poses > limit) {
      return grpc::Status(
          grpc::StatusCode::RESOURCE_EXHAUSTED,
          absl::StrCat("problem.poses: ", poses,
                       " poses, over the server's limit of ", limit));
    }
    if (absl::Status allowed = calibrator_->MaySave(request_, caller_);
        !allowed.ok()) {
      LOG(WARNING) << "denied Calibrate "
                   << ToolName(request_.problem().robot(),
                               request_.problem().tool())
                   << ": " << LogText(allowed.message());
      return ToGrpcStatus(allowed);
    }
    return grpc::Status::OK;
  }

  // A problem small enough to solve on a gRPC thread, and not one to save
  // (a commit waits for the disk, which a gRPC thread must not).
  bool Small() const {
    return request_.problem().poses_size() <=
               CalibrateHandler::kSolveHerePoses &&
           !request_.save().save();
  }

  // Solves (and saves, if asked) unless cancelled; the call's status.
  grpc::Status Solve(const std::atomic<bool>* cancelled) {
    if (cancelled->load()) {
      return grpc::Status(grpc::StatusCode::CANCELLED,
                          "cancelled before solve");
    }
    absl::Status save_status;
    {
      // A locked store answers UNAVAILABLE before the call's deadline.
      ScopedStoreDeadline store_deadline(deadline_);
      response_ =
          calibrator_->Handle(request_, cancelled, &save_status, caller_);
    }
    if (absl::IsUnavailable(save_status)) {
      // Asked to save and could not: a failed call the client may retry
      // (the request id makes it safe), not an answer without the save.
      return grpc::Status(
          grpc::StatusCode::UNAVAILABLE,
          absl::StrCat("not saved: tool library: ", save_status.message()));
    }
    const v1::Result& result = response_.result();
    if (cancelled->load()) {
      return grpc::Status(grpc::StatusCode::CANCELLED,
                          "cancelled during solve");
    }
    if (result.status() == v1::STATUS_INVALID_INPUT) {
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, result.message());
    }
    return grpc::Status::OK;
  }

  // Logs and counts the outcome and finishes the call through reactor.
  void Finish(const grpc::Status& status, grpc::ServerUnaryReactor* reactor) {
    const v1::Problem& problem = request_.problem();
    std::string outcome =
        status.ok() ? StatusName(response_.result().status()) : Outcome(status);
    if (status.ok() && response_.has_save()) {
      const v1::SaveOutcome& save = response_.save();
      absl::StrAppend(
          &outcome,
          save.saved()
              ? absl::StrCat(", saved revision ", save.record().revision(),
                             ", ", DriftText(save.record().drift()))
              : absl::StrCat(", ", save.reason()));
    }
    LOG(INFO) << absl::StrFormat("Calibrate %s poses=%d: %s (%.2f ms)",
                                 ToolName(problem.robot(), problem.tool()),
                                 problem.poses_size(), outcome,
                                 MillisecondsSince(start_));
    metrics_->Finished(Rpc::kCalibrate, status.error_code(), start_);
    if (!status.ok()) {
      reactor->Finish(status);
      return;
    }
    bool own_buffer = false;
    reactor->Finish(grpc::SerializationTraits<v1::CalibrateResponse>::Serialize(
        response_, out_, &own_buffer));
  }

 private:
  static google::protobuf::ArenaOptions InlineBlock(char* block, size_t size) {
    google::protobuf::ArenaOptions options;
    options.initial_block = block;
    options.initial_block_size = size;
    return options;
  }

  const Calibrator* const calibrator_;
  ServiceMetrics* const metrics_;
  grpc::ByteBuffer* const out_;
  const Caller caller_;
  MemoryBudget* const budget_;
  const int64_t budget_bytes_;
  const std::chrono::system_clock::time_point deadline_;
  const Clock::time_point start_ = Clock::now();
  // The request is parsed onto an arena whose first block is part of the
  // call (an 8-pose request takes about 2 KiB): no allocation per field and
  // nothing to free field by field.
  alignas(8) char arena_block_[4096];
  google::protobuf::Arena arena_{
      InlineBlock(arena_block_, sizeof arena_block_)};
  v1::CalibrateRequest& request_ =
      *google::protobuf::Arena::CreateMessage<v1::CalibrateRequest>(&arena_);
  v1::CalibrateResponse response_;
  bool parsed_ = false;
  size_t request_bytes_ = 0;
};

// A Calibrate call solved on the solver pool: the reactor owns the call
// until gRPC is done with it, and a cancellation (or the deadline) reaches
// the solve through cancelled_.
class CalibrateReactor final : public grpc::ServerUnaryReactor {
 public:
  explicit CalibrateReactor(std::unique_ptr<CalibrateCall> call)
      : call_(std::move(call)) {}

  // Queues the solve; false when the pool is full.
  bool Submit(WorkPool* pool) {
    return pool->TrySubmit(
        [this] { call_->Finish(call_->Solve(&cancelled_), this); });
  }

  // Finishes a call that was not queued.
  void Refuse(const grpc::Status& status) { call_->Finish(status, this); }

  void OnCancel() override { cancelled_.store(true); }
  void OnDone() override { delete this; }

 private:
  const std::unique_ptr<CalibrateCall> call_;
  std::atomic<bool> cancelled_{false};
};

}  // namespace

grpc::ServerUnaryReactor* CalibrateHandler::Calibrate(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request,
    grpc::ByteBuffer* response, const Caller& caller) {
  const Clock::time_point start = Clock::now();
  // Counted before anything is parsed: a request of 10^6 empty poses is
  // 2 MB on the wire and would take hundreds of MB parsed.
  const RequestCounts counts = ScanCalibrateRequest(*request);
  const int limit = calibrator_->limits().max_poses_per_problem;
  grpc::Status refused;
  if (counts.poses > limit) {
    refused = grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                           absl::StrCat("problem.poses: ", counts.poses,
                                        " poses, over the server's limit of ",
                                        limit, " (counted before parsing)"));
  } else if (!budget_->TryTake(counts.EstimatedBytes())) {
    refused = grpc::Status(
        grpc::StatusCode::RESOURCE_EXHAUSTED,
        absl::StrCat("the server's memory for requests in flight (",
                     budget_->limit() >> 20,
                     " MiB) is taken by other calls; "
                     "retry later"));
  }
  if (!refused.ok()) {
    LOG(INFO) << absl::StrFormat("Calibrate poses=%d: %s", counts.poses,
                                 Outcome(refused));
    metrics_->Finished(Rpc::kCalibrate, refused.error_code(), start);
    grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
    reactor->Finish(refused);
    return reactor;
  }
  auto call = std::make_unique<CalibrateCall>(
      calibrator_, metrics_, request, response, caller, budget_,
      counts.EstimatedBytes(), context->deadline());
  if (grpc::Status refused = call->Admit(); !refused.ok()) {
    grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
    call->Finish(refused, reactor);
    return reactor;
  }
  // The inline path (see the header): a small problem, an idle pool.
  if (call->Small()) {
    grpc::ServerUnaryReactor* reactor = nullptr;
    if (solver_->TryRunHere([&] {
          const std::atomic<bool> not_cancelled{false};
          reactor = context->DefaultReactor();
          call->Finish(call->Solve(&not_cancelled), reactor);
        })) {
      return reactor;
    }
  }
  auto* reactor = new CalibrateReactor(std::move(call));
  if (!reactor->Submit(solver_)) {
    // Not queued: the reactor finishes here and gRPC deletes it (OnDone).
    reactor->Refuse(grpc::Status(
        grpc::StatusCode::RESOURCE_EXHAUSTED,
        absl::StrCat("solver pool full (", solver_->threads(), " running, ",
                     solver_->max_queued(), " queued); retry later")));
  }
  return reactor;
}

}  // namespace tcpcal
