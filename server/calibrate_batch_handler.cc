#include "server/calibrate_batch_handler.h"

#include <grpcpp/alarm.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "glog/logging.h"
#include "google/protobuf/arena.h"
#include "proto/result_util.h"
#include "server/handler_util.h"
#include "server/request_scan.h"
#include "store/store.h"
#include "tcpcal/v1/service.grpc.pb.h"  // SerializationTraits of messages

namespace tcpcal {
namespace {

// One stream (see the header for its flow control). Every change of state
// goes through Update, under mu_, which decides what the new state calls for
// (a read, a write, the finish); Act then does it without the lock.
class BatchReactor final
    : public grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer> {
 public:
  // A pool task solves a slice of a message's problems and hands its
  // results to the writer together: up to kSlice problems or kSlicePoses
  // poses, so that the hand-off and the write are amortised over several
  // results (with many streams a write per result would cost more than the
  // solves), yet a result waits for at most about a millisecond of other
  // solves.
  static constexpr int kSlice = 16;
  static constexpr int kSlicePoses = 1024;

  // active_streams counts this stream until OnDone, when metrics counts
  // its end. budget: the server's. deadline: the stream's, which a save's
  // waits for the store end before.
  BatchReactor(const Calibrator* calibrator, WorkPool* solver,
               ServiceMetrics* metrics, std::atomic<int>* active_streams,
               MemoryBudget* budget, const Caller& caller,
               std::chrono::system_clock::time_point deadline)
      : calibrator_(calibrator),
        solver_(solver),
        metrics_(metrics),
        active_streams_(active_streams),
        budget_(budget),
        caller_(caller),
        deadline_(deadline) {
    {
      std::lock_guard<std::mutex> lock(mu_);
      reading_ = true;
      ArmIdleAlarm(Clock::now());
    }
    StartRead(&in_bytes_);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {
      Act(Update([this] {
        reading_ = false;
        reads_done_ = true;
      }));
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      reading_ = false;
      last_message_ = Clock::now();
    }
    ++messages_;
    // Counted before it is parsed (see request_scan.h).
    const RequestCounts counts = ScanBatchRequestChunk(in_bytes_);
    const int max_chunk = calibrator_->limits().max_problems_per_chunk;
    const int64_t stream_budget = calibrator_->limits().stream_budget_bytes;
    const int64_t cost = counts.EstimatedBytes();
    grpc::Status refused;
    if (counts.requests > max_chunk) {
      refused = grpc::Status(
          grpc::StatusCode::RESOURCE_EXHAUSTED,
          absl::StrCat("a CalibrateBatch message holds ", counts.requests,
                       " requests, over the server's limit of ", max_chunk));
    } else if (stream_budget > 0 && cost > stream_budget) {
      refused = grpc::Status(
          grpc::StatusCode::RESOURCE_EXHAUSTED,
          absl::StrCat(
              "message ", messages_, " of the stream: ", counts.requests,
              " requests of ", counts.poses, " poses, about ", cost >> 20,
              " MiB parsed, over a stream's budget of ", stream_budget >> 20,
              " MiB; send fewer poses per message"));
    }
    if (!refused.ok()) {
      Act(Update([&] {
        error_ = refused;
        reads_done_ = true;
      }));
      return;
    }
    // The message waits (unparsed) until its cost fits the stream's budget
    // and the server's; Update hands it on.
    Act(Update([&] {
      stashed_ = true;
      stashed_cost_ = cost;
    }));
  }

  // Parses the stashed message (its cost taken) and queues its slices.
  void ProcessStashed() {
    // The message lives on its own arena until its last result is written:
    // parsing allocates from a few blocks and nothing is freed message by
    // message.
    auto chunk = std::make_shared<ArenaChunk>();
    chunk->cost = stashed_cost_;
    if (!grpc::SerializationTraits<v1::BatchRequestChunk>::Deserialize(
             &in_bytes_, chunk->message)
             .ok()) {
      Act(Update([&] {
        GiveBack(chunk->cost);
        processing_ = false;
        error_ = grpc::Status(
            grpc::StatusCode::INVALID_ARGUMENT,
            absl::StrCat("message ", messages_, " of the stream (after ",
                         next_index_,
                         " requests): bytes that do not parse as a "
                         "tcpcal.v1.BatchRequestChunk"));
        reads_done_ = true;
      }));
      return;
    }
    in_bytes_.Clear();
    const v1::BatchRequestChunk& in = *chunk->message;
    const int count = in.requests_size();
    for (int i = 0; i < count; ++i) {
      if (absl::Status allowed = calibrator_->MaySave(in.requests(i), caller_);
          !allowed.ok()) {
        LOG(WARNING) << "denied CalibrateBatch request " << next_index_ + i
                     << ": " << LogText(allowed.message());
        Act(Update([&] {
          GiveBack(chunk->cost);
          processing_ = false;
          error_ =
              grpc::Status(grpc::StatusCode::PERMISSION_DENIED,
                           absl::StrCat("request ", next_index_ + i,
                                        " of the stream: ", allowed.message()));
          reads_done_ = true;
        }));
        return;
      }
    }
    if (count == 0) {
      Act(Update([&] {
        GiveBack(chunk->cost);
        processing_ = false;
        read_paused_ = true;
      }));
      return;
    }
    std::vector<std::pair<int, int>> slices;
    for (int begin = 0, poses = 0, i = 0; i < count; ++i) {
      poses += in.requests(i).problem().poses_size();
      if (i + 1 == count || i + 1 - begin == kSlice || poses >= kSlicePoses) {
        slices.emplace_back(begin, i + 1);
        begin = i + 1;
        poses = 0;
      }
    }
    int64_t first = 0;
    {
      std::lock_guard<std::mutex> lock(mu_);
      first = next_index_;
      next_index_ += count;
      unanswered_ += count;
      tasks_ += static_cast<int>(slices.size());
      chunk->unwritten = count;
      live_chunks_.push_back(chunk);
    }
    for (const auto& slice : slices) {
      // Copies, not the structured bindings: a lambda may not capture those
      // before C++20 (clang 14 refuses, for the sanitizer build).
      const int begin = slice.first;
      const int end = slice.second;
      const bool queued = solver_->SubmitBulk([this, chunk, first, begin, end] {
        Solve(chunk.get(), first, begin, end);
      });
      if (!queued) {
        Act(Update([&] {
          --tasks_;
          unanswered_ -= end - begin;
          Written(chunk.get(), end - begin);
          error_ = grpc::Status(grpc::StatusCode::UNAVAILABLE,
                                "server shutting down");
          cancelled_.store(true);
        }));
      }
    }
    Act(Update([this] {
      processing_ = false;
      read_paused_ = true;
    }));
  }

  void OnWriteDone(bool ok) override {
    Act(Update([&] {
      writing_ = false;
      unanswered_ -= out_.items_size();
      answered_ += out_.items_size();
      out_.Clear();
      for (const auto& [chunk, n] : out_chunks_) Written(chunk, n);
      out_chunks_.clear();
      if (!ok) cancelled_.store(true);
    }));
  }

  void OnCancel() override {
    Act(Update([this] { cancelled_.store(true); }));
  }

  void OnDone() override {
    std::string statuses;
    for (size_t s = 0; s < counts_.size(); ++s) {
      if (counts_[s] == 0) continue;
      absl::StrAppend(
          &statuses, " ",
          absl::AsciiStrToLower(StatusName(static_cast<v1::Status>(s))), "=",
          counts_[s]);
    }
    const double ms = MillisecondsSince(start_);
    LOG(INFO) << absl::StrFormat(
        "CalibrateBatch problems=%d answered=%d%s: %s (%.1f ms, %.0f/s)",
        next_index_, answered_, statuses,
        final_status_.ok() ? std::string("OK") : Outcome(final_status_), ms,
        ms > 0.0 ? answered_ / ms * 1e3 : 0.0);
    metrics_->Finished(Rpc::kCalibrateBatch, final_status_.error_code(),
                       start_);
    active_streams_->fetch_sub(1);
    {
      std::lock_guard<std::mutex> lock(mu_);
      done_ = true;
      // What was never answered (a cancelled stream) goes back too.
      for (const std::shared_ptr<ArenaChunk>& chunk : live_chunks_) {
        GiveBack(chunk->cost);
      }
      live_chunks_.clear();
    }
    // Outside the lock: the alarm's callback takes it. With done_ set
    // nothing replaces the alarm any more.
    if (idle_alarm_) idle_alarm_->Cancel();
    Unref();
  }

 private:
  // A read message on its arena, and its cost in the budgets until its
  // last result is written.
  struct ArenaChunk {
    google::protobuf::Arena arena;
    v1::BatchRequestChunk* const message =
        google::protobuf::Arena::CreateMessage<v1::BatchRequestChunk>(&arena);
    int64_t cost = 0;
    int unwritten = 0;  // under mu_
  };

  // What to do once the lock is released: gRPC calls are never made while
  // holding mu_.
  struct Actions {
    bool read = false;
    bool write = false;
    bool finish = false;
    bool process = false;
  };

  // Under mu_: n results of chunk are written (or will never be); the
  // chunk's cost goes back once all are.
  void Written(ArenaChunk* chunk, int n) {
    chunk->unwritten -= n;
    if (chunk->unwritten > 0) return;
    GiveBack(chunk->cost);
    for (auto it = live_chunks_.begin(); it != live_chunks_.end(); ++it) {
      if (it->get() == chunk) {
        live_chunks_.erase(it);
        break;
      }
    }
  }

  // Under mu_: cost leaves both budgets.
  void GiveBack(int64_t cost) {
    stream_cost_ -= cost;
    budget_->Give(cost);
  }

  // Under mu_: takes the stashed message's cost when it fits the stream's
  // budget (or the stream holds nothing) and the server's. A stream that
  // holds nothing and does not fit the server's gets RESOURCE_EXHAUSTED.
  bool TakeStashed() {
    const int64_t stream_budget = calibrator_->limits().stream_budget_bytes;
    if (stream_cost_ > 0 && stream_budget > 0 &&
        stream_cost_ + stashed_cost_ > stream_budget) {
      return false;
    }
    if (!budget_->TryTake(stashed_cost_)) {
      if (stream_cost_ == 0) {
        stashed_ = false;
        error_ = grpc::Status(
            grpc::StatusCode::RESOURCE_EXHAUSTED,
            absl::StrCat("the server's memory for requests in flight (",
                         budget_->limit() >> 20,
                         " MiB) is taken by other calls; retry later"));
        reads_done_ = true;
      }
      return false;
    }
    stream_cost_ += stashed_cost_;
    stashed_ = false;
    return true;
  }

  // Under mu_: the idle alarm, due at from + the idle timeout. It holds a
  // reference to the reactor until it has run.
  void ArmIdleAlarm(Clock::time_point from) {
    const int timeout_s = calibrator_->limits().stream_idle_timeout_s;
    if (timeout_s <= 0 || done_) return;
    refs_.fetch_add(1);
    // A new alarm each time: an alarm's callback must not set it again.
    idle_alarm_ = std::make_unique<grpc::Alarm>();
    const auto due = std::chrono::system_clock::now() +
                     (from + std::chrono::seconds(timeout_s) - Clock::now());
    idle_alarm_->Set(due, [this](bool fired) { OnIdleAlarm(fired); });
  }

  void OnIdleAlarm(bool fired) {
    Actions actions;
    if (fired) {
      const int timeout_s = calibrator_->limits().stream_idle_timeout_s;
      std::lock_guard<std::mutex> lock(mu_);
      const Clock::time_point now = Clock::now();
      const bool waiting_for_client =
          reading_ && unanswered_ == 0 && tasks_ == 0 && !writing_;
      if (!finished_ && !done_ && waiting_for_client &&
          now - last_message_ >= std::chrono::seconds(timeout_s)) {
        idle_ = true;
        LOG(INFO) << "CalibrateBatch: no message for " << timeout_s
                  << " s; ending the stream";
        error_ = grpc::Status(
            grpc::StatusCode::DEADLINE_EXCEEDED,
            absl::StrCat("the stream sent no message for ", timeout_s,
                         " s (the server's --stream-idle-timeout-s) and was "
                         "ended to free its slot"));
        finished_ = true;
        final_status_ = error_;
        actions.finish = true;
      } else if (!finished_ && !done_) {
        ArmIdleAlarm(waiting_for_client ? last_message_ : now);
      }
    }
    Act(actions);
    Unref();
  }

  void Unref() {
    if (refs_.fetch_sub(1) == 1) delete this;
  }

  // Runs change under the lock, then decides what the state calls for.
  template <typename Change>
  Actions Update(Change change) {
    std::lock_guard<std::mutex> lock(mu_);
    change();
    Actions actions;
    if (finished_) return actions;
    const bool cancelled = cancelled_.load();
    if (stashed_ && !processing_) {
      if (cancelled) {
        stashed_ = false;
        reads_done_ = true;
      } else if (TakeStashed()) {
        processing_ = true;
        actions.process = true;
      }
    }
    const int64_t stream_budget = calibrator_->limits().stream_budget_bytes;
    if (read_paused_ &&
        (cancelled || (unanswered_ < Window() &&
                       (stream_budget <= 0 || stream_cost_ < stream_budget)))) {
      read_paused_ = false;
      if (cancelled) {
        reads_done_ = true;
      } else {
        actions.read = true;
        reading_ = true;
      }
    }
    if (!writing_ && !cancelled && pending_.items_size() > 0) {
      writing_ = true;
      out_.Swap(&pending_);
      out_chunks_.swap(pending_chunks_);
      actions.write = true;
    }
    if (reads_done_ && !stashed_ && !processing_ && tasks_ == 0 && !writing_ &&
        (cancelled || pending_.items_size() == 0)) {
      finished_ = true;
      if (!error_.ok()) {
        final_status_ = error_;
      } else if (cancelled) {
        final_status_ = grpc::Status(grpc::StatusCode::CANCELLED, "cancelled");
      }
      actions.finish = true;
    }
    return actions;
  }

  void Act(const Actions& actions) {
    if (actions.write) {
      // out_ is this write's alone until OnWriteDone (writing_).
      bool own_buffer = false;
      out_bytes_.Clear();
      grpc::SerializationTraits<v1::BatchResponseChunk>::Serialize(
          out_, &out_bytes_, &own_buffer);
      StartWrite(&out_bytes_);
    }
    if (actions.process) {
      ProcessStashed();  // it ends with an Update (and Act) of its own
      return;
    }
    if (actions.read) StartRead(&in_bytes_);
    if (actions.finish) Finish(final_status_);
  }

  int Window() const { return calibrator_->limits().batch_window; }

  // A pool task: the problems [begin, end) of chunk, whose first problem is
  // the stream's problem number first.
  void Solve(ArenaChunk* arena_chunk, int64_t first, int begin, int end) {
    const v1::BatchRequestChunk& chunk = *arena_chunk->message;
    std::vector<v1::CalibrateResponse> responses;
    responses.reserve(end - begin);
    absl::Status unavailable;
    ScopedStoreDeadline store_deadline(deadline_);
    for (int i = begin; i < end && !cancelled_.load(); ++i) {
      absl::Status save_status;
      responses.push_back(calibrator_->Handle(chunk.requests(i), &cancelled_,
                                              &save_status, caller_));
      if (absl::IsUnavailable(save_status)) {
        // The tool library is down: end the stream UNAVAILABLE with this
        // request unanswered, so that the client sends it again (to
        // another server); its request id makes that safe.
        responses.pop_back();
        unavailable = save_status;
        break;
      }
    }
    Act(Update([&] {
      if (!unavailable.ok() && error_.ok()) {
        error_ = grpc::Status(
            grpc::StatusCode::UNAVAILABLE,
            absl::StrCat("not saved: tool library: ", unavailable.message()));
        cancelled_.store(true);
      }
      // Problems skipped for a cancellation are never answered.
      const int skipped = (end - begin) - static_cast<int>(responses.size());
      unanswered_ -= skipped;
      if (skipped > 0) Written(arena_chunk, skipped);
      if (!responses.empty()) {
        pending_chunks_.emplace_back(arena_chunk,
                                     static_cast<int>(responses.size()));
      }
      for (size_t k = 0; k < responses.size(); ++k) {
        ++counts_[std::clamp<int>(responses[k].result().status(), 0,
                                  counts_.size() - 1)];
        v1::BatchResultItem* item = pending_.add_items();
        item->set_index(first + begin + static_cast<int64_t>(k));
        *item->mutable_response() = std::move(responses[k]);
      }
      --tasks_;
    }));
  }

  const Calibrator* const calibrator_;
  WorkPool* const solver_;
  ServiceMetrics* const metrics_;
  std::atomic<int>* const active_streams_;
  const Clock::time_point start_ = Clock::now();
  std::atomic<bool> cancelled_{false};

  std::mutex mu_;
  grpc::ByteBuffer in_bytes_;       // the read in progress
  v1::BatchResponseChunk out_;      // the write in progress
  grpc::ByteBuffer out_bytes_;      // out_, serialized
  int messages_ = 0;                // read so far
  v1::BatchResponseChunk pending_;  // results waiting for the next write
  bool read_paused_ = false;        // a read is due once the window allows
  bool reads_done_ = false;         // no more reads: end of stream or error
  bool writing_ = false;
  bool finished_ = false;
  int tasks_ = 0;       // pool tasks still to run
  int unanswered_ = 0;  // read, result not yet written
  int next_index_ = 0;
  int answered_ = 0;
  std::array<int, v1::Status_ARRAYSIZE> counts_{};
  grpc::Status error_;
  grpc::Status final_status_;

  MemoryBudget* const budget_;
  const Caller caller_;
  const std::chrono::system_clock::time_point deadline_;
  // The reactor is deleted when gRPC is done with it (OnDone) and no idle
  // alarm holds it.
  std::atomic<int> refs_{1};
  // Under mu_ from here on.
  bool reading_ = false;     // a read is outstanding
  bool stashed_ = false;     // in_bytes_ holds a message waiting for budget
  bool processing_ = false;  // ProcessStashed is running
  bool idle_ = false;
  bool done_ = false;  // OnDone ran
  int64_t stashed_cost_ = 0;
  int64_t stream_cost_ = 0;  // this stream's share of the budgets
  Clock::time_point last_message_ = Clock::now();
  std::unique_ptr<grpc::Alarm> idle_alarm_;
  // Chunks with results not yet written, and how many results of each are
  // in pending_ and in out_.
  std::vector<std::shared_ptr<ArenaChunk>> live_chunks_;
  std::vector<std::pair<ArenaChunk*, int>> pending_chunks_;
  std::vector<std::pair<ArenaChunk*, int>> out_chunks_;
};

}  // namespace

grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>*
CalibrateBatchHandler::CalibrateBatch(grpc::CallbackServerContext* context,
                                      const Caller& caller) {
  const Clock::time_point start = Clock::now();
  const int max_streams = calibrator_->limits().max_streams;
  const int streams = active_streams_.fetch_add(1) + 1;
  if (streams > max_streams) {
    active_streams_.fetch_sub(1);
    LOG(INFO) << "CalibrateBatch from " << context->peer() << ": refused, over "
              << max_streams << " streams";
    metrics_->Finished(Rpc::kCalibrateBatch,
                       grpc::StatusCode::RESOURCE_EXHAUSTED, start);
    return new RefusedStream(
        grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                     absl::StrCat("the server already serves ", max_streams,
                                  " CalibrateBatch streams; retry later")));
  }
  return new BatchReactor(calibrator_, solver_, metrics_, &active_streams_,
                          budget_, caller, context->deadline());
}

}  // namespace tcpcal
