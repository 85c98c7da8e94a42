#include "server/calibrate_batch_handler.h"

#include <algorithm>
#include <array>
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

  // active_streams counts this stream until OnDone.
  BatchReactor(const Calibrator* calibrator, WorkPool* solver,
               std::atomic<int>* active_streams)
      : calibrator_(calibrator),
        solver_(solver),
        active_streams_(active_streams) {
    StartRead(&in_bytes_);
  }

  void OnReadDone(bool ok) override {
    if (!ok) {
      Act(Update([this] { reads_done_ = true; }));
      return;
    }
    ++messages_;
    // The message lives on its own arena until its last slice is solved:
    // parsing allocates from a few blocks and nothing is freed message by
    // message.
    auto chunk = std::make_shared<ArenaChunk>();
    if (!grpc::SerializationTraits<v1::BatchRequestChunk>::Deserialize(
             &in_bytes_, chunk->message)
             .ok()) {
      Act(Update([&] {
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
    const v1::BatchRequestChunk& in = *chunk->message;
    const int count = in.requests_size();
    const int max_chunk = calibrator_->limits().max_problems_per_chunk;
    if (count > max_chunk) {
      Act(Update([&] {
        error_ = grpc::Status(
            grpc::StatusCode::RESOURCE_EXHAUSTED,
            absl::StrCat("a CalibrateBatch message holds ", count,
                         " requests, over the server's limit of ", max_chunk));
        reads_done_ = true;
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
    }
    for (const auto& slice : slices) {
      // Copies, not the structured bindings: a lambda may not capture those
      // before C++20 (clang 14 refuses, for the sanitizer build).
      const int begin = slice.first;
      const int end = slice.second;
      const bool queued = solver_->SubmitBulk([this, chunk, first, begin, end] {
        Solve(*chunk->message, first, begin, end);
      });
      if (!queued) {
        Act(Update([&] {
          --tasks_;
          unanswered_ -= end - begin;
          error_ = grpc::Status(grpc::StatusCode::UNAVAILABLE,
                                "server shutting down");
          cancelled_.store(true);
        }));
      }
    }
    Act(Update([this] { read_paused_ = true; }));
  }

  void OnWriteDone(bool ok) override {
    Act(Update([&] {
      writing_ = false;
      unanswered_ -= out_.items_size();
      answered_ += out_.items_size();
      out_.Clear();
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
    active_streams_->fetch_sub(1);
    delete this;
  }

 private:
  // A read message on its arena.
  struct ArenaChunk {
    google::protobuf::Arena arena;
    v1::BatchRequestChunk* const message =
        google::protobuf::Arena::CreateMessage<v1::BatchRequestChunk>(&arena);
  };

  // What to do once the lock is released: gRPC calls are never made while
  // holding mu_.
  struct Actions {
    bool read = false;
    bool write = false;
    bool finish = false;
  };

  // Runs change under the lock, then decides what the state calls for.
  template <typename Change>
  Actions Update(Change change) {
    std::lock_guard<std::mutex> lock(mu_);
    change();
    Actions actions;
    if (finished_) return actions;
    const bool cancelled = cancelled_.load();
    if (read_paused_ && (cancelled || unanswered_ < Window())) {
      read_paused_ = false;
      if (cancelled) {
        reads_done_ = true;
      } else {
        actions.read = true;
      }
    }
    if (!writing_ && !cancelled && pending_.items_size() > 0) {
      writing_ = true;
      out_.Swap(&pending_);
      actions.write = true;
    }
    if (reads_done_ && tasks_ == 0 && !writing_ &&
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
    if (actions.read) StartRead(&in_bytes_);
    if (actions.finish) Finish(final_status_);
  }

  int Window() const { return calibrator_->limits().batch_window; }

  // A pool task: the problems [begin, end) of chunk, whose first problem is
  // the stream's problem number first.
  void Solve(const v1::BatchRequestChunk& chunk, int64_t first, int begin,
             int end) {
    std::vector<v1::CalibrateResponse> responses;
    responses.reserve(end - begin);
    absl::Status unavailable;
    for (int i = begin; i < end && !cancelled_.load(); ++i) {
      absl::Status save_status;
      responses.push_back(
          calibrator_->Handle(chunk.requests(i), &cancelled_, &save_status));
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
      unanswered_ -= (end - begin) - static_cast<int>(responses.size());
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
};

}  // namespace

grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>*
CalibrateBatchHandler::CalibrateBatch(grpc::CallbackServerContext* context) {
  const int max_streams = calibrator_->limits().max_streams;
  const int streams = active_streams_.fetch_add(1) + 1;
  if (streams > max_streams) {
    active_streams_.fetch_sub(1);
    LOG(INFO) << "CalibrateBatch from " << context->peer() << ": refused, over "
              << max_streams << " streams";
    return new RefusedStream(
        grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                     absl::StrCat("the server already serves ", max_streams,
                                  " CalibrateBatch streams; retry later")));
  }
  return new BatchReactor(calibrator_, solver_, &active_streams_);
}

}  // namespace tcpcal
