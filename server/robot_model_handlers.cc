#include "server/robot_model_handlers.h"

#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "engine/convert.h"
#include "server/handler_util.h"

namespace tcpcal {
namespace {

constexpr char kBusy[] = "tool library busy; retry later";

}  // namespace

v1::RobotModelRecord ModelRecord(const RobotModelEntry& entry) {
  v1::RobotModelRecord record;
  record.set_name(entry.name);
  record.set_revision(entry.revision);
  record.set_saved_at_us(entry.saved_at_us);
  record.set_note(entry.note);
  record.set_deleted(entry.deleted);
  if (!entry.deleted && !record.mutable_model()->ParseFromString(entry.model)) {
    record.clear_model();
  }
  return record;
}

#define TCPCAL_RETURN_IF_REFUSED(expr)                 \
  do {                                                 \
    const absl::Status refused_ = (expr);              \
    if (!refused_.ok()) return ToGrpcStatus(refused_); \
  } while (false)

void RobotModelHandlers::SaveRobotModel(SaveRobotModelCall* call) {
  RunOnPool(call, writes_, "SaveRobotModel", kBusy, [=](std::string* what) {
    const v1::SaveRobotModelRequest& request = call->request();
    *what = request.name().empty() ? "-" : LogText(request.name());
    if (request.name().empty()) {
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                          "name: a robot model needs a name");
    }
    TCPCAL_RETURN_IF_REFUSED(CheckName("name", request.name()));
    TCPCAL_RETURN_IF_REFUSED(CheckText("note", request.note(), kMaxNoteBytes));
    KinematicChain chain;
    const absl::Status valid = ChainFromProto(request.model(), &chain);
    if (!valid.ok()) {
      // The chain's messages name Problem.robot_model; here it is model.
      std::string message(valid.message());
      if (absl::StartsWith(message, "robot_model")) message.erase(0, 6);
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, message);
    }
    absl::StatusOr<RobotModelEntry> saved = models_->SaveModel(
        request.name(), request.model().SerializeAsString(), request.note());
    if (!saved.ok()) {
      return ToGrpcStatus(PublicStoreError(
          saved.status(), absl::StrCat("SaveRobotModel ", *what)));
    }
    // Solves by name from now on get this revision.
    cache_->Forget(request.name());
    absl::StrAppend(what, " revision ", saved->revision, " (",
                    request.model().joints_size(), " joints) by ",
                    LogText(call->caller()->name));
    *call->response() = ModelRecord(*saved);
    return grpc::Status::OK;
  });
}

void RobotModelHandlers::GetRobotModel(GetRobotModelCall* call) {
  RunOnPool(call, reads_, "GetRobotModel", kBusy, [=](std::string* what) {
    const v1::GetRobotModelRequest& request = call->request();
    *what = LogText(request.name());
    TCPCAL_RETURN_IF_REFUSED(CheckName("name", request.name()));
    absl::StatusOr<RobotModelEntry> entry = models_->GetModel(request.name());
    if (!entry.ok()) {
      return ToGrpcStatus(PublicStoreError(
          entry.status(), absl::StrCat("GetRobotModel ", *what)));
    }
    *call->response() = ModelRecord(*entry);
    return grpc::Status::OK;
  });
}

void RobotModelHandlers::ListRobotModels(ListRobotModelsCall* call) {
  RunOnPool(call, reads_, "ListRobotModels", kBusy, [=](std::string* what) {
    absl::StatusOr<std::vector<RobotModelEntry>> entries =
        models_->ListModels();
    if (!entries.ok()) {
      return ToGrpcStatus(
          PublicStoreError(entries.status(), "ListRobotModels"));
    }
    *what = absl::StrCat(entries->size(), " models");
    for (const RobotModelEntry& entry : *entries) {
      *call->response()->add_models() = ModelRecord(entry);
    }
    return grpc::Status::OK;
  });
}

void RobotModelHandlers::RobotModelHistory(RobotModelHistoryCall* call) {
  RunOnPool(call, reads_, "RobotModelHistory", kBusy, [=](std::string* what) {
    const v1::RobotModelHistoryRequest& request = call->request();
    *what = LogText(request.name());
    TCPCAL_RETURN_IF_REFUSED(CheckName("name", request.name()));
    absl::StatusOr<std::vector<RobotModelEntry>> entries =
        models_->ModelHistory(request.name());
    if (!entries.ok()) {
      return ToGrpcStatus(PublicStoreError(
          entries.status(), absl::StrCat("RobotModelHistory ", *what)));
    }
    absl::StrAppend(what, " (", entries->size(), " revisions)");
    for (const RobotModelEntry& entry : *entries) {
      *call->response()->add_records() = ModelRecord(entry);
    }
    return grpc::Status::OK;
  });
}

void RobotModelHandlers::DeleteRobotModel(DeleteRobotModelCall* call) {
  RunOnPool(call, writes_, "DeleteRobotModel", kBusy, [=](std::string* what) {
    const v1::DeleteRobotModelRequest& request = call->request();
    *what = LogText(request.name());
    TCPCAL_RETURN_IF_REFUSED(CheckName("name", request.name()));
    TCPCAL_RETURN_IF_REFUSED(CheckText("note", request.note(), kMaxNoteBytes));
    absl::StatusOr<RobotModelEntry> entry =
        models_->DeleteModel(request.name(), request.note());
    cache_->Forget(request.name());
    if (!entry.ok()) {
      return ToGrpcStatus(PublicStoreError(
          entry.status(), absl::StrCat("DeleteRobotModel ", *what)));
    }
    absl::StrAppend(what, " revision ", entry->revision, " by ",
                    LogText(call->caller()->name));
    *call->response() = ModelRecord(*entry);
    return grpc::Status::OK;
  });
}

}  // namespace tcpcal
