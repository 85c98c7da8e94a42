// A budget of bytes shared by the calls of a server: what parsed requests
// (and their answers) may take at once. Calls take their estimate before
// they parse and give it back when they are answered; a call that cannot
// take it is refused (RESOURCE_EXHAUSTED) or, in a stream that has work in
// flight, waits for its own work to be answered.
#ifndef TCPCAL_SERVER_MEMORY_BUDGET_H_
#define TCPCAL_SERVER_MEMORY_BUDGET_H_

#include <atomic>
#include <cstdint>

namespace tcpcal {

class MemoryBudget {
 public:
  // limit_bytes <= 0: unlimited.
  explicit MemoryBudget(int64_t limit_bytes) : limit_(limit_bytes) {}

  // Takes bytes when they fit; false, taking nothing, otherwise.
  bool TryTake(int64_t bytes) {
    if (limit_ <= 0) return true;
    int64_t used = used_.load(std::memory_order_relaxed);
    do {
      if (used + bytes > limit_) return false;
    } while (!used_.compare_exchange_weak(used, used + bytes,
                                          std::memory_order_relaxed));
    return true;
  }
  void Give(int64_t bytes) {
    if (limit_ > 0) used_.fetch_sub(bytes, std::memory_order_relaxed);
  }

  int64_t limit() const { return limit_; }
  int64_t used() const { return used_.load(std::memory_order_relaxed); }

 private:
  const int64_t limit_;
  std::atomic<int64_t> used_{0};
};

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_MEMORY_BUDGET_H_
