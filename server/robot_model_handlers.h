// The robot-model library's RPCs: SaveRobotModel, GetRobotModel,
// ListRobotModels, RobotModelHistory, DeleteRobotModel. They run on the
// library pool like the tool library's (RESOURCE_EXHAUSTED when it is full);
// a model is checked as a kinematic chain before it is saved, and a save or
// a delete drops it from the model cache that solves by model name read, so
// that the next solve through this server uses the new revision.
#ifndef TCPCAL_SERVER_ROBOT_MODEL_HANDLERS_H_
#define TCPCAL_SERVER_ROBOT_MODEL_HANDLERS_H_

#include <grpcpp/grpcpp.h>

#include "server/handler_util.h"
#include "server/model_cache.h"
#include "server/work_pool.h"
#include "store/store.h"
#include "tcpcal/v1/robot_model.pb.h"

namespace tcpcal {

// The proto record of a stored revision; the model is left out of a
// deletion (and of stored bytes that do not parse).
v1::RobotModelRecord ModelRecord(const RobotModelEntry& entry);

using SaveRobotModelCall =
    LibraryCall<v1::SaveRobotModelRequest, v1::RobotModelRecord>;
using GetRobotModelCall =
    LibraryCall<v1::GetRobotModelRequest, v1::RobotModelRecord>;
using ListRobotModelsCall =
    LibraryCall<v1::ListRobotModelsRequest, v1::ListRobotModelsResponse>;
using RobotModelHistoryCall =
    LibraryCall<v1::RobotModelHistoryRequest, v1::RobotModelHistoryResponse>;
using DeleteRobotModelCall =
    LibraryCall<v1::DeleteRobotModelRequest, v1::RobotModelRecord>;

class RobotModelHandlers {
 public:
  // None is owned; all must outlive the handlers' last call. reads serves
  // the reads, writes the saves and deletions.
  RobotModelHandlers(WorkPool* reads, WorkPool* writes, RobotModelStore* models,
                     ModelCache* cache)
      : reads_(reads), writes_(writes), models_(models), cache_(cache) {}

  // INVALID_ARGUMENT naming the field for a model without a name (or a
  // name that CheckName refuses) or one that is not a valid chain.
  void SaveRobotModel(SaveRobotModelCall* call);
  void GetRobotModel(GetRobotModelCall* call);
  void ListRobotModels(ListRobotModelsCall* call);
  void RobotModelHistory(RobotModelHistoryCall* call);
  void DeleteRobotModel(DeleteRobotModelCall* call);

 private:
  WorkPool* const reads_;
  WorkPool* const writes_;
  RobotModelStore* const models_;
  ModelCache* const cache_;
};

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_ROBOT_MODEL_HANDLERS_H_
