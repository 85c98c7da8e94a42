#include "server/service.h"

#include "server/handler_util.h"

namespace tcpcal {

CalibrationServiceImpl::CalibrationServiceImpl(
    WorkPool* solver, WorkPool* library_reads, WorkPool* library_writes,
    ToolStore* tools, RobotModelStore* models, const ServiceLimits& limits,
    const Admission* admission, ServiceMetrics* metrics)
    : limits_(limits),
      admission_(admission),
      metrics_(metrics),
      budget_(limits_.server_budget_bytes),
      model_cache_(models),
      save_policy_(tools, limits_.drift_limit),
      calibrator_(&limits_, &model_cache_, &save_policy_, metrics_),
      calibrate_(&calibrator_, solver, &budget_, metrics_),
      batch_(&calibrator_, solver, &budget_, metrics_),
      tool_library_(library_reads, library_writes, tools, &save_policy_),
      robot_models_(library_reads, library_writes, models, &model_cache_) {}

grpc::Status CalibrationServiceImpl::Admit(grpc::CallbackServerContext* context,
                                           Rpc rpc, Caller* caller) const {
  metrics_->Started(rpc);
  return admission_->Admit(context, rpc, caller);
}

template <typename Call, typename Handler>
grpc::ServerUnaryReactor* CalibrationServiceImpl::Library(
    grpc::CallbackServerContext* context, Rpc rpc,
    const grpc::ByteBuffer* request, grpc::ByteBuffer* response,
    Handler handler) {
  auto* call = new Call(context, response, metrics_, rpc);
  grpc::Status status = Admit(context, rpc, call->caller());
  if (status.ok()) status = call->Parse(request);
  if (!status.ok()) {
    if (status.error_code() == grpc::StatusCode::INVALID_ARGUMENT) {
      LOG(INFO) << RpcName(rpc) << ": " << Outcome(status);
    }
    call->Reply(status);  // gRPC deletes it (OnDone)
    return call;
  }
  handler(call);
  return call;
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::Calibrate(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request,
    grpc::ByteBuffer* response) {
  const Clock::time_point start = Clock::now();
  Caller caller;
  if (grpc::Status refused = Admit(context, Rpc::kCalibrate, &caller);
      !refused.ok()) {
    grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
    metrics_->Finished(Rpc::kCalibrate, refused.error_code(), start);
    reactor->Finish(refused);
    return reactor;
  }
  return calibrate_.Calibrate(context, request, response, caller);
}

grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>*
CalibrationServiceImpl::CalibrateBatch(grpc::CallbackServerContext* context) {
  const Clock::time_point start = Clock::now();
  Caller caller;
  if (grpc::Status refused = Admit(context, Rpc::kCalibrateBatch, &caller);
      !refused.ok()) {
    metrics_->Finished(Rpc::kCalibrateBatch, refused.error_code(), start);
    return new RefusedStream(refused);
  }
  return batch_.CalibrateBatch(context, caller);
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::SaveTool(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request,
    grpc::ByteBuffer* response) {
  return Library<SaveToolCall>(
      context, Rpc::kSaveTool, request, response,
      [this](SaveToolCall* call) { tool_library_.SaveTool(call); });
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::GetTool(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request,
    grpc::ByteBuffer* response) {
  return Library<GetToolCall>(
      context, Rpc::kGetTool, request, response,
      [this](GetToolCall* call) { tool_library_.GetTool(call); });
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::ListTools(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request,
    grpc::ByteBuffer* response) {
  return Library<ListToolsCall>(
      context, Rpc::kListTools, request, response,
      [this](ListToolsCall* call) { tool_library_.ListTools(call); });
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::ToolHistory(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request,
    grpc::ByteBuffer* response) {
  return Library<ToolHistoryCall>(
      context, Rpc::kToolHistory, request, response,
      [this](ToolHistoryCall* call) { tool_library_.ToolHistory(call); });
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::DeleteTool(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request,
    grpc::ByteBuffer* response) {
  return Library<DeleteToolCall>(
      context, Rpc::kDeleteTool, request, response,
      [this](DeleteToolCall* call) { tool_library_.DeleteTool(call); });
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::SaveRobotModel(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request,
    grpc::ByteBuffer* response) {
  return Library<SaveRobotModelCall>(
      context, Rpc::kSaveRobotModel, request, response,
      [this](SaveRobotModelCall* call) { robot_models_.SaveRobotModel(call); });
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::GetRobotModel(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request,
    grpc::ByteBuffer* response) {
  return Library<GetRobotModelCall>(
      context, Rpc::kGetRobotModel, request, response,
      [this](GetRobotModelCall* call) { robot_models_.GetRobotModel(call); });
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::ListRobotModels(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request,
    grpc::ByteBuffer* response) {
  return Library<ListRobotModelsCall>(context, Rpc::kListRobotModels, request,
                                      response,
                                      [this](ListRobotModelsCall* call) {
                                        robot_models_.ListRobotModels(call);
                                      });
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::RobotModelHistory(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request,
    grpc::ByteBuffer* response) {
  return Library<RobotModelHistoryCall>(context, Rpc::kRobotModelHistory,
                                        request, response,
                                        [this](RobotModelHistoryCall* call) {
                                          robot_models_.RobotModelHistory(call);
                                        });
}

grpc::ServerUnaryReactor* CalibrationServiceImpl::DeleteRobotModel(
    grpc::CallbackServerContext* context, const grpc::ByteBuffer* request,
    grpc::ByteBuffer* response) {
  return Library<DeleteRobotModelCall>(context, Rpc::kDeleteRobotModel, request,
                                       response,
                                       [this](DeleteRobotModelCall* call) {
                                         robot_models_.DeleteRobotModel(call);
                                       });
}

}  // namespace tcpcal
