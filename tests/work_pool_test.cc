// The server's bounded solver pool.
#include "server/work_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace tcpcal {
namespace {

// A task that holds its worker until released.
class Gate {
 public:
  void Wait() {
    std::unique_lock<std::mutex> lock(mu_);
    ++waiting_;
    changed_.notify_all();
    changed_.wait(lock, [this] { return open_; });
  }
  void AwaitWaiters(int n) {
    std::unique_lock<std::mutex> lock(mu_);
    changed_.wait(lock, [&] { return waiting_ >= n; });
  }
  void Open() {
    std::lock_guard<std::mutex> lock(mu_);
    open_ = true;
    changed_.notify_all();
  }

 private:
  std::mutex mu_;
  std::condition_variable changed_;
  int waiting_ = 0;
  bool open_ = false;
};

TEST(WorkPool, RunsHereOnlyWhenIdle) {
  WorkPool pool("test", 2, 4);
  std::thread::id ran_on;
  EXPECT_TRUE(pool.TryRunHere([&] { ran_on = std::this_thread::get_id(); }));
  EXPECT_EQ(ran_on, std::this_thread::get_id());

  Gate gate;
  ASSERT_TRUE(pool.TrySubmit([&] { gate.Wait(); }));
  gate.AwaitWaiters(1);
  bool ran = false;
  EXPECT_FALSE(pool.TryRunHere([&] { ran = true; }));
  EXPECT_FALSE(ran);
  gate.Open();
}

TEST(WorkPool, AFullPoolRefusesInteractiveTasksAtOnce) {
  WorkPool pool("test", 1, 1);
  Gate gate;
  std::atomic<int> done{0};
  ASSERT_TRUE(pool.TrySubmit([&] {
    gate.Wait();
    ++done;
  }));
  gate.AwaitWaiters(1);
  EXPECT_TRUE(pool.TrySubmit([&] { ++done; }));   // waits: 1 queued allowed
  EXPECT_FALSE(pool.TrySubmit([&] { ++done; }));  // refused
  // Bulk work is bounded by its callers, never refused while running.
  EXPECT_TRUE(pool.SubmitBulk([&] { ++done; }));
  gate.Open();
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (done.load() < 3 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_EQ(done.load(), 3);
}

TEST(WorkPool, InteractiveTasksOvertakeBulkOnes) {
  WorkPool pool("test", 1, 8);
  Gate gate;
  ASSERT_TRUE(pool.TrySubmit([&] { gate.Wait(); }));
  gate.AwaitWaiters(1);
  std::mutex mu;
  std::vector<char> order;
  for (int i = 0; i < 3; ++i) {
    pool.SubmitBulk([&] {
      std::lock_guard<std::mutex> lock(mu);
      order.push_back('b');
    });
  }
  ASSERT_TRUE(pool.TrySubmit([&] {
    std::lock_guard<std::mutex> lock(mu);
    order.push_back('i');
  }));
  gate.Open();
  pool.Stop();
  // ~WorkPool (end of scope below) runs what is queued; wait for it here.
  for (int spins = 0; spins < 30000; ++spins) {
    {
      std::lock_guard<std::mutex> lock(mu);
      if (order.size() == 4) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  std::lock_guard<std::mutex> lock(mu);
  EXPECT_EQ(std::string(order.begin(), order.end()), "ibbb");
}

TEST(WorkPool, StopRefusesNewTasksAndTheDestructorDrainsQueuedOnes) {
  std::atomic<int> done{0};
  {
    WorkPool pool("test", 1, 8);
    Gate gate;
    ASSERT_TRUE(pool.TrySubmit([&] {
      gate.Wait();
      ++done;
    }));
    gate.AwaitWaiters(1);
    for (int i = 0; i < 5; ++i) pool.SubmitBulk([&] { ++done; });
    pool.Stop();
    EXPECT_FALSE(pool.TrySubmit([&] { ++done; }));
    EXPECT_FALSE(pool.SubmitBulk([&] { ++done; }));
    EXPECT_FALSE(pool.TryRunHere([&] { ++done; }));
    gate.Open();
  }
  EXPECT_EQ(done.load(), 6);
}

}  // namespace
}  // namespace tcpcal
