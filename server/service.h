// tcpcal.v1.CalibrationService: the registration of its RPCs, one handler
// per family, in the spirit of Cartographer's one handler per RPC:
//
//   Calibrate                          calibrate_handler.h (unary)
//   CalibrateBatch                     calibrate_batch_handler.h (stream)
//   SaveTool ... DeleteTool            tool_library_handlers.h
//   SaveRobotModel ... DeleteRobotModel robot_model_handlers.h
//
// Both calibrations go through one Calibrator (calibrator.h: the limits,
// robot models by name from the ModelCache, the SavePolicy). The echo
// service of the benchmarks is echo_service.h.
//
// Every call passes through Admission::Admit (admission.h: the bearer
// token and the role the RPC needs, auth.h) before its handler does any
// work. The memory budget of the server's requests in flight is shared by
// Calibrate and CalibrateBatch (memory_budget.h). TLS belongs to Server
// (server.h), which builds the gRPC server.
#ifndef TCPCAL_SERVER_SERVICE_H_
#define TCPCAL_SERVER_SERVICE_H_

#include "server/admission.h"
#include "server/calibrate_batch_handler.h"
#include "server/calibrate_handler.h"
#include "server/calibrator.h"
#include "server/limits.h"
#include "server/memory_budget.h"
#include "server/model_cache.h"
#include "server/robot_model_handlers.h"
#include "server/save_policy.h"
#include "server/service_metrics.h"
#include "server/tool_library_handlers.h"
#include "server/work_pool.h"
#include "store/store.h"
#include "tcpcal/v1/service.grpc.pb.h"

namespace tcpcal {

// Every RPC is registered raw (bytes in, bytes out) so that a message that
// does not even parse is answered INVALID_ARGUMENT with a message: gRPC's
// typed callback handlers answer such a request UNIMPLEMENTED with none,
// and end a stream at such a message as if the client had closed it.
// Calibrate and CalibrateBatch also count a request's poses before they
// parse it.
namespace service_internal {
using S = v1::CalibrationService;
using CalibrationServiceBase = S::WithRawCallbackMethod_Calibrate<
    S::WithRawCallbackMethod_CalibrateBatch<S::WithRawCallbackMethod_SaveTool<
        S::WithRawCallbackMethod_GetTool<S::WithRawCallbackMethod_ListTools<
            S::WithRawCallbackMethod_ToolHistory<
                S::WithRawCallbackMethod_DeleteTool<
                    S::WithRawCallbackMethod_SaveRobotModel<
                        S::WithRawCallbackMethod_GetRobotModel<
                            S::WithRawCallbackMethod_ListRobotModels<
                                S::WithRawCallbackMethod_RobotModelHistory<
                                    S::WithRawCallbackMethod_DeleteRobotModel<
                                        S::Service>>>>>>>>>>>>;
}  // namespace service_internal

class CalibrationServiceImpl final
    : public service_internal::CalibrationServiceBase {
 public:
  // solver runs the solves; library_reads and library_writes the tool- and
  // model-library calls (reads never queue behind saves). admission decides
  // who may call what; metrics counts every call. None is owned; all must
  // outlive the service's last call.
  CalibrationServiceImpl(WorkPool* solver, WorkPool* library_reads,
                         WorkPool* library_writes, ToolStore* tools,
                         RobotModelStore* models, const ServiceLimits& limits,
                         const Admission* admission, ServiceMetrics* metrics);

  grpc::ServerUnaryReactor* Calibrate(grpc::CallbackServerContext* context,
                                      const grpc::ByteBuffer* request,
                                      grpc::ByteBuffer* response) override;
  grpc::ServerBidiReactor<grpc::ByteBuffer, grpc::ByteBuffer>* CalibrateBatch(
      grpc::CallbackServerContext* context) override;

  grpc::ServerUnaryReactor* SaveTool(grpc::CallbackServerContext* context,
                                     const grpc::ByteBuffer* request,
                                     grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* GetTool(grpc::CallbackServerContext* context,
                                    const grpc::ByteBuffer* request,
                                    grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* ListTools(grpc::CallbackServerContext* context,
                                      const grpc::ByteBuffer* request,
                                      grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* ToolHistory(grpc::CallbackServerContext* context,
                                        const grpc::ByteBuffer* request,
                                        grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* DeleteTool(grpc::CallbackServerContext* context,
                                       const grpc::ByteBuffer* request,
                                       grpc::ByteBuffer* response) override;

  grpc::ServerUnaryReactor* SaveRobotModel(grpc::CallbackServerContext* context,
                                           const grpc::ByteBuffer* request,
                                           grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* GetRobotModel(grpc::CallbackServerContext* context,
                                          const grpc::ByteBuffer* request,
                                          grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* ListRobotModels(
      grpc::CallbackServerContext* context, const grpc::ByteBuffer* request,
      grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* RobotModelHistory(
      grpc::CallbackServerContext* context, const grpc::ByteBuffer* request,
      grpc::ByteBuffer* response) override;
  grpc::ServerUnaryReactor* DeleteRobotModel(
      grpc::CallbackServerContext* context, const grpc::ByteBuffer* request,
      grpc::ByteBuffer* response) override;

  // CalibrateBatch streams being served.
  int open_streams() const { return batch_.active_streams(); }

 private:
  // A library call of rpc: admitted, parsed into a Call, then handler(call);
  // otherwise finished with the refusal.
  template <typename Call, typename Handler>
  grpc::ServerUnaryReactor* Library(grpc::CallbackServerContext* context,
                                    Rpc rpc, const grpc::ByteBuffer* request,
                                    grpc::ByteBuffer* response,
                                    Handler handler);

  // Counts the call of rpc as started, then asks admission_ whether it may
  // go ahead: every call passes here before its handler does any work.
  grpc::Status Admit(grpc::CallbackServerContext* context, Rpc rpc,
                     Caller* caller) const;

  const ServiceLimits limits_;
  const Admission* const admission_;
  ServiceMetrics* const metrics_;
  MemoryBudget budget_;
  ModelCache model_cache_;
  const SavePolicy save_policy_;
  const Calibrator calibrator_;
  CalibrateHandler calibrate_;
  CalibrateBatchHandler batch_;
  ToolLibraryHandlers tool_library_;
  RobotModelHandlers robot_models_;
};

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_SERVICE_H_
