// The robot-model library's current revisions as checked kinematic chains,
// so that a joint-angle problem naming its robot's model (robot_model_name)
// costs one map look-up, not a parse and a check of the model.
#ifndef TCPCAL_SERVER_MODEL_CACHE_H_
#define TCPCAL_SERVER_MODEL_CACHE_H_

#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>

#include "absl/status/statusor.h"
#include "solver/kinematics.h"
#include "store/store.h"

namespace tcpcal {

class ModelCache {
 public:
  using Clock = std::chrono::steady_clock;

  // A model is read again from the store once it is this old: another
  // server sharing the database is seen that late.
  static constexpr std::chrono::seconds kDefaultTtl{1};

  // models is not owned and must outlive the cache. now is the clock (tests
  // give their own).
  explicit ModelCache(RobotModelStore* models,
                      Clock::duration ttl = kDefaultTtl,
                      std::function<Clock::time_point()> now = Clock::now);

  // The library's current revision of name as a checked chain: from the
  // cache while younger than the ttl, else from the store (then cached).
  // The store's status (NOT_FOUND: no model or a deleted one) forgets the
  // name; DATA_LOSS for stored bytes that do not parse; INVALID_ARGUMENT
  // naming the field for a stored model that is not a valid chain. Safe to
  // call from many threads.
  absl::StatusOr<std::shared_ptr<const KinematicChain>> LookUp(
      const std::string& name);

  // Drops name, so that the next LookUp reads the store: after a save or a
  // delete through this server.
  void Forget(const std::string& name);

 private:
  struct Entry {
    std::shared_ptr<const KinematicChain> chain;
    Clock::time_point fetched;
  };

  RobotModelStore* const models_;
  const Clock::duration ttl_;
  const std::function<Clock::time_point()> now_;
  std::mutex mu_;
  std::unordered_map<std::string, Entry> entries_;
};

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_MODEL_CACHE_H_
