#include "server/model_cache.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "engine/convert.h"
#include "tcpcal/v1/robot_model.pb.h"

namespace tcpcal {

ModelCache::ModelCache(RobotModelStore* models, Clock::duration ttl,
                       std::function<Clock::time_point()> now)
    : models_(models), ttl_(ttl), now_(std::move(now)) {}

absl::StatusOr<std::shared_ptr<const KinematicChain>> ModelCache::LookUp(
    const std::string& name) {
  const Clock::time_point now = now_();
  {
    std::lock_guard<std::mutex> lock(mu_);
    auto it = entries_.find(name);
    if (it != entries_.end() && now - it->second.fetched < ttl_) {
      return it->second.chain;
    }
  }
  absl::StatusOr<RobotModelEntry> entry = models_->GetModel(name);
  if (!entry.ok()) {
    Forget(name);
    return entry.status();
  }
  v1::RobotModel model;
  if (!model.ParseFromString(entry->model)) {
    return absl::DataLossError(absl::StrCat("robot model '", name,
                                            "' revision ", entry->revision,
                                            " does not parse"));
  }
  auto chain = std::make_shared<KinematicChain>();
  const absl::Status status = ChainFromProto(model, chain.get());
  if (!status.ok()) return status;
  std::lock_guard<std::mutex> lock(mu_);
  entries_[name] = Entry{chain, now};
  return chain;
}

void ModelCache::Forget(const std::string& name) {
  std::lock_guard<std::mutex> lock(mu_);
  entries_.erase(name);
}

}  // namespace tcpcal
