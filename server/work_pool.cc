#include "server/work_pool.h"

#include <algorithm>
#include <utility>

namespace tcpcal {

WorkPool::WorkPool(std::string name, int threads, int max_queued)
    : name_(std::move(name)),
      threads_(std::max(1, threads)),
      max_queued_(std::max(0, max_queued)) {
  workers_.reserve(threads_);
  for (int i = 0; i < threads_; ++i) workers_.emplace_back([this] { Work(); });
}

WorkPool::~WorkPool() {
  Stop();
  {
    std::lock_guard<std::mutex> lock(mu_);
    ready_.notify_all();
  }
  for (std::thread& worker : workers_) worker.join();
}

bool WorkPool::TrySubmit(Task task) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_) return false;
    // Interactive tasks that no idle worker will take at once. Bulk tasks do
    // not count: interactive ones overtake them.
    const int waiting = static_cast<int>(interactive_.size()) - idle_;
    if (waiting >= max_queued_) return false;
    interactive_.push_back(std::move(task));
  }
  ready_.notify_one();
  return true;
}

bool WorkPool::TryRunHere(const Task& task) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_ || !interactive_.empty() || !bulk_.empty() || running_ > 0) {
      return false;
    }
    ++running_;
  }
  task();
  bool queued = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    --running_;
    queued = !interactive_.empty() || !bulk_.empty();
  }
  // A worker may have waited for the share this task held; wake one only
  // then (a wake-up for nothing costs a futex call and a context switch).
  if (queued) ready_.notify_one();
  return true;
}

bool WorkPool::SubmitBulk(Task task) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (stopping_) return false;
    bulk_.push_back(std::move(task));
  }
  ready_.notify_one();
  return true;
}

void WorkPool::Stop() {
  std::lock_guard<std::mutex> lock(mu_);
  stopping_ = true;
}

void WorkPool::Work() {
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    ++idle_;
    ready_.wait(lock, [this] {
      const bool work = !interactive_.empty() || !bulk_.empty();
      return (work && running_ < threads()) || (stopping_ && !work);
    });
    --idle_;
    std::deque<Task>& queue = !interactive_.empty() ? interactive_ : bulk_;
    if (queue.empty()) return;  // stopping and drained
    Task task = std::move(queue.front());
    queue.pop_front();
    ++running_;
    lock.unlock();
    task();
    lock.lock();
    --running_;
    // Another worker may have waited for this share (after a TryRunHere).
    if (!interactive_.empty() || !bulk_.empty()) ready_.notify_one();
  }
}

int WorkPool::queued() const {
  std::lock_guard<std::mutex> lock(mu_);
  return static_cast<int>(interactive_.size() + bulk_.size());
}

int WorkPool::running() const {
  std::lock_guard<std::mutex> lock(mu_);
  return running_;
}

}  // namespace tcpcal
