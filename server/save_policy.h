// When a solved Calibrate request is saved into the tool library: the
// request's acceptance limits (max_rms_mm, max_residual_mm) and the drift
// limit the save is judged by. Shared by Calibrate and CalibrateBatch; the
// tool library's own SaveTool takes the drift limit only.
#ifndef TCPCAL_SERVER_SAVE_POLICY_H_
#define TCPCAL_SERVER_SAVE_POLICY_H_

#include <string>

#include "absl/status/status.h"
#include "store/store.h"
#include "tcpcal/v1/service.pb.h"
#include "tcpcal/v1/tool_library.pb.h"

namespace tcpcal {

// Why result may not be saved under save's acceptance limits
// ("not saved: ..."), or empty when it may: its status must be OK, it must
// name a robot and a tool, and its RMS and largest residual must be within
// the limits that are set (> 0); a non-finite residual never is.
std::string AcceptanceRefusal(const v1::SaveRequest& save,
                              const v1::Result& result);

// The drift limit of one save: each value the request sets (> 0) replaces
// the server's default.
DriftLimitValues EffectiveDriftLimit(const v1::DriftLimit& requested,
                                     const DriftLimitValues& defaults);

// Whether requested sets a limit looser than the server's (a value above
// one of defaults' that is on): that needs role admin.
bool LoosensDriftLimit(const v1::DriftLimit& requested,
                       const DriftLimitValues& defaults);

// The tool record a save of result appends: the result's TCP, covariance,
// method, statistics and residuals, the request's note and request id, and
// who saves.
v1::ToolRecord RecordOf(const v1::CalibrateRequest& request,
                        const v1::Result& result,
                        const std::string& saved_by = "");

// "first record", or "drift 0.123 mm (1.5 sigma)" with " OVER LIMIT", for
// log lines.
std::string DriftText(const v1::Drift& drift);

class SavePolicy {
 public:
  // tools is not owned and must outlive the policy.
  SavePolicy(ToolStore* tools, const DriftLimitValues& default_drift_limit)
      : tools_(tools), default_drift_limit_(default_drift_limit) {}

  // The save of a request that asks for one (request.save().save()): the
  // record saved with its revision and drift and saved_by, or the reason it
  // was not (refused by AcceptanceRefusal, a name or note over the limits
  // of CheckName and CheckText, or the store's error as "not saved: tool
  // library: ..." in the form PublicStoreError gives a remote caller).
  // Waits for the store's commit. *store_status (optional): the store's
  // error (that same form) when the save was tried and failed, else OK.
  v1::SaveOutcome Apply(const v1::CalibrateRequest& request,
                        const v1::Result& result,
                        absl::Status* store_status = nullptr,
                        const std::string& saved_by = "") const;

  const DriftLimitValues& default_drift_limit() const {
    return default_drift_limit_;
  }

 private:
  ToolStore* const tools_;
  const DriftLimitValues default_drift_limit_;
};

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_SAVE_POLICY_H_
