// The server's own bounded pool for CPU-bound work (solves, saves), so that
// gRPC's threads never block on a solve and overload is refused at once.
#ifndef TCPCAL_SERVER_WORK_POOL_H_
#define TCPCAL_SERVER_WORK_POOL_H_

#include <condition_variable>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace tcpcal {

class WorkPool {
 public:
  using Task = std::function<void()>;

  // threads workers (>= 1). At most max_queued interactive tasks wait for a
  // worker beyond those running; TrySubmit refuses the next one.
  WorkPool(std::string name, int threads, int max_queued);
  // Runs every task already submitted, then joins the workers.
  ~WorkPool();

  WorkPool(const WorkPool&) = delete;
  WorkPool& operator=(const WorkPool&) = delete;

  // An interactive task (a unary call): runs before any bulk task. Returns
  // false, without queueing, when every worker is busy and max_queued tasks
  // already wait, or after Stop().
  bool TrySubmit(Task task);

  // Runs a short interactive task on the calling thread when the pool is
  // idle (nothing running, nothing queued): it counts against the pool's
  // bound like a worker's task, and the caller saves the hand-off to a
  // worker (about 25 us on loopback, more than a small solve). Under load
  // the workers do the work. Returns false, running nothing, otherwise.
  bool TryRunHere(const Task& task);

  // A bulk task (a slice of a batch stream). Always queued: callers bound
  // their own number in flight (each stream has a window). Returns false
  // after Stop().
  bool SubmitBulk(Task task);

  // Refuses new tasks from now on; queued ones still run.
  void Stop();

  int threads() const { return threads_; }
  int max_queued() const { return max_queued_; }

  // For metrics: tasks waiting for a worker (interactive and bulk), and
  // tasks running. Each takes the pool's lock briefly.
  int queued() const;
  int running() const;

 private:
  void Work();

  const std::string name_;
  const int threads_;
  const int max_queued_;
  mutable std::mutex mu_;
  std::condition_variable ready_;
  std::deque<Task> interactive_;
  std::deque<Task> bulk_;
  int idle_ = 0;
  // Tasks running, on workers or on a caller (TryRunHere); at most threads.
  int running_ = 0;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_WORK_POOL_H_
