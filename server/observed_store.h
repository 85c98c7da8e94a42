// The server's store with its metrics: every call forwarded to the store
// behind it, and counted on the way back.
//
//   tcpcal_tool_saves_total           saves the tool library acknowledged
//                                     (a retried save answered with its first
//                                     record included)
//   tcpcal_drift_warnings_total       of those, the ones whose drift exceeds
//                                     the limit in force
//   tcpcal_store_errors_total{operation}
//                                     calls that failed for the store's sake:
//                                     every error but NOT_FOUND,
//                                     INVALID_ARGUMENT and ALREADY_EXISTS,
//                                     which are the caller's
//   tcpcal_store_up                   1 while the store answers its pings
//                                     (the health thread's, every 250 ms),
//                                     0 while it does not
#ifndef TCPCAL_SERVER_OBSERVED_STORE_H_
#define TCPCAL_SERVER_OBSERVED_STORE_H_

#include <memory>
#include <string>
#include <vector>

#include "server/metrics.h"
#include "store/store.h"

namespace tcpcal {

class ObservedStore final : public Store {
 public:
  // registry must outlive this.
  ObservedStore(std::unique_ptr<Store> store, metrics::Registry* registry);

  absl::StatusOr<v1::ToolRecord> Save(const v1::ToolRecord& record,
                                      const DriftLimitValues& limit) override;
  absl::StatusOr<v1::ToolRecord> Get(const std::string& robot,
                                     const std::string& tool) override;
  absl::StatusOr<std::vector<v1::ToolRecord>> List(
      const std::string& robot) override;
  absl::StatusOr<std::vector<v1::ToolRecord>> History(
      const std::string& robot, const std::string& tool) override;
  absl::StatusOr<ToolPage> ListPage(const std::string& robot,
                                    const std::string& after_robot,
                                    const std::string& after_tool,
                                    int limit) override;
  absl::StatusOr<ToolPage> HistoryPage(const std::string& robot,
                                       const std::string& tool,
                                       int64_t after_revision,
                                       int limit) override;
  absl::StatusOr<v1::ToolRecord> Delete(const std::string& robot,
                                        const std::string& tool,
                                        const std::string& note,
                                        const std::string& request_id,
                                        const std::string& saved_by) override;

  absl::StatusOr<RobotModelEntry> SaveModel(const std::string& name,
                                            const std::string& model,
                                            const std::string& note) override;
  absl::StatusOr<RobotModelEntry> GetModel(const std::string& name) override;
  absl::StatusOr<std::vector<RobotModelEntry>> ListModels() override;
  absl::StatusOr<std::vector<RobotModelEntry>> ModelHistory(
      const std::string& name) override;
  absl::StatusOr<RobotModelEntry> DeleteModel(const std::string& name,
                                              const std::string& note) override;

  absl::Status Ping() override;
  std::string Describe() const override { return store_->Describe(); }
  absl::Status Close() override { return store_->Close(); }

 private:
  enum Operation {
    kSave,
    kGet,
    kList,
    kHistory,
    kDelete,
    kSaveModel,
    kGetModel,
    kListModels,
    kModelHistory,
    kDeleteModel,
    kPing,
    kOperationCount,
  };

  // Counts status when it is the store's failure.
  void CountError(Operation operation, const absl::Status& status);
  // result, its error counted.
  template <typename T>
  absl::StatusOr<T> Count(Operation operation, absl::StatusOr<T> result) {
    CountError(operation, result.status());
    return result;
  }

  const std::unique_ptr<Store> store_;
  metrics::Counter* saves_;
  metrics::Counter* drift_warnings_;
  metrics::Counter* errors_[kOperationCount];
  metrics::Gauge* up_;
};

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_OBSERVED_STORE_H_
