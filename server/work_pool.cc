#include "server/work_pool.h"

#include <algorithm>
#include <utility>

namespace tcpcal {

WorkPool::WorkPool(std::string name, int threads, int max_queued)
    : name_(std::move(name)), max_queued_(std::max(0, max_queued)) {
  threads = std::max(1, threads);
  workers_.reserve(threads);
  for (int i = 0; i < threads; ++i) workers_.emplace_back([this] { Work(); });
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
      return stopping_ || !interactive_.empty() || !bulk_.empty();
    });
    --idle_;
    std::deque<Task>& queue = !interactive_.empty() ? interactive_ : bulk_;
    if (queue.empty()) return;  // stopping and drained
    Task task = std::move(queue.front());
    queue.pop_front();
    lock.unlock();
    task();
    lock.lock();
  }
}

}  // namespace tcpcal
