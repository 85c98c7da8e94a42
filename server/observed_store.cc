#include "server/observed_store.h"

#include <utility>

namespace tcpcal {
namespace {

constexpr const char* kOperationNames[] = {
    "save",          "get",          "list",      "history",
    "delete",        "save_model",   "get_model", "list_models",
    "model_history", "delete_model", "ping"};

// The caller's errors: a bad record, an unknown tool, a request id held by
// another kind of record. Everything else is the store's.
bool CallersError(const absl::Status& status) {
  return absl::IsNotFound(status) || absl::IsInvalidArgument(status) ||
         absl::IsAlreadyExists(status);
}

}  // namespace

ObservedStore::ObservedStore(std::unique_ptr<Store> store,
                             metrics::Registry* registry)
    : store_(std::move(store)) {
  static_assert(sizeof kOperationNames / sizeof kOperationNames[0] ==
                kOperationCount);
  saves_ = registry->AddCounter(
      "tcpcal_tool_saves_total",
      "Tool records saved (SaveTool, and Calibrate or CalibrateBatch with a "
      "save); a retried save answered with its first record included.");
  drift_warnings_ = registry->AddCounter(
      "tcpcal_drift_warnings_total",
      "Saved tool records whose drift from the tool's previous calibration "
      "exceeds the limit in force.");
  for (int op = 0; op < kOperationCount; ++op) {
    errors_[op] = registry->AddCounter(
        "tcpcal_store_errors_total",
        "Tool- and robot-model library calls that failed for the store's "
        "sake (not NOT_FOUND, INVALID_ARGUMENT or ALREADY_EXISTS), by "
        "operation.",
        {{"operation", kOperationNames[op]}});
  }
  up_ = registry->AddGauge(
      "tcpcal_store_up",
      "1 while the tool library's database answers the server's pings, 0 "
      "while it does not.");
  up_->Set(1.0);
}

void ObservedStore::CountError(Operation operation,
                               const absl::Status& status) {
  if (!status.ok() && !CallersError(status)) errors_[operation]->Increment();
}

absl::StatusOr<v1::ToolRecord> ObservedStore::Save(
    const v1::ToolRecord& record, const DriftLimitValues& limit) {
  absl::StatusOr<v1::ToolRecord> saved =
      Count(kSave, store_->Save(record, limit));
  if (saved.ok()) {
    saves_->Increment();
    if (saved->drift().exceeds_limit()) drift_warnings_->Increment();
  }
  return saved;
}

absl::StatusOr<v1::ToolRecord> ObservedStore::Get(const std::string& robot,
                                                  const std::string& tool) {
  return Count(kGet, store_->Get(robot, tool));
}

absl::StatusOr<std::vector<v1::ToolRecord>> ObservedStore::List(
    const std::string& robot) {
  return Count(kList, store_->List(robot));
}

absl::StatusOr<std::vector<v1::ToolRecord>> ObservedStore::History(
    const std::string& robot, const std::string& tool) {
  return Count(kHistory, store_->History(robot, tool));
}

absl::StatusOr<ToolPage> ObservedStore::ListPage(const std::string& robot,
                                                 const std::string& after_robot,
                                                 const std::string& after_tool,
                                                 int limit) {
  return Count(kList, store_->ListPage(robot, after_robot, after_tool, limit));
}

absl::StatusOr<ToolPage> ObservedStore::HistoryPage(const std::string& robot,
                                                    const std::string& tool,
                                                    int64_t after_revision,
                                                    int limit) {
  return Count(kHistory,
               store_->HistoryPage(robot, tool, after_revision, limit));
}

absl::StatusOr<v1::ToolRecord> ObservedStore::Delete(
    const std::string& robot, const std::string& tool, const std::string& note,
    const std::string& request_id, const std::string& saved_by) {
  return Count(kDelete,
               store_->Delete(robot, tool, note, request_id, saved_by));
}

absl::StatusOr<RobotModelEntry> ObservedStore::SaveModel(
    const std::string& name, const std::string& model,
    const std::string& note) {
  return Count(kSaveModel, store_->SaveModel(name, model, note));
}

absl::StatusOr<RobotModelEntry> ObservedStore::GetModel(
    const std::string& name) {
  return Count(kGetModel, store_->GetModel(name));
}

absl::StatusOr<std::vector<RobotModelEntry>> ObservedStore::ListModels() {
  return Count(kListModels, store_->ListModels());
}

absl::StatusOr<std::vector<RobotModelEntry>> ObservedStore::ModelHistory(
    const std::string& name) {
  return Count(kModelHistory, store_->ModelHistory(name));
}

absl::StatusOr<RobotModelEntry> ObservedStore::DeleteModel(
    const std::string& name, const std::string& note) {
  return Count(kDeleteModel, store_->DeleteModel(name, note));
}

absl::Status ObservedStore::Ping() {
  const absl::Status status = store_->Ping();
  CountError(kPing, status);
  up_->Set(status.ok() ? 1.0 : 0.0);
  return status;
}

}  // namespace tcpcal
