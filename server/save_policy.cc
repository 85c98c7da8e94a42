#include "server/save_policy.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "proto/result_util.h"
#include "server/handler_util.h"

namespace tcpcal {

std::string AcceptanceRefusal(const v1::SaveRequest& save,
                              const v1::Result& result) {
  if (result.status() != v1::STATUS_OK) {
    return absl::StrCat("not saved: status ", StatusName(result.status()));
  }
  if (result.robot().empty() || result.tool().empty()) {
    return "not saved: the problem names no robot or no tool";
  }
  // Negated comparisons: a NaN residual is over any limit.
  if (save.max_rms_mm() > 0.0 &&
      !(result.rms_residual_mm() <= save.max_rms_mm())) {
    return absl::StrFormat(
        "not saved: RMS residual %.4g mm over the limit %.4g mm",
        result.rms_residual_mm(), save.max_rms_mm());
  }
  if (save.max_residual_mm() > 0.0 &&
      !(result.max_residual_mm() <= save.max_residual_mm())) {
    return absl::StrFormat(
        "not saved: largest residual %.4g mm over the limit %.4g mm",
        result.max_residual_mm(), save.max_residual_mm());
  }
  return "";
}

DriftLimitValues EffectiveDriftLimit(const v1::DriftLimit& requested,
                                     const DriftLimitValues& defaults) {
  DriftLimitValues limit = defaults;
  if (requested.max_mm() > 0.0) limit.max_mm = requested.max_mm();
  if (requested.max_sigmas() > 0.0) limit.max_sigmas = requested.max_sigmas();
  return limit;
}

bool LoosensDriftLimit(const v1::DriftLimit& requested,
                       const DriftLimitValues& defaults) {
  return (defaults.max_mm > 0.0 && requested.max_mm() > defaults.max_mm) ||
         (defaults.max_sigmas > 0.0 &&
          requested.max_sigmas() > defaults.max_sigmas);
}

v1::ToolRecord RecordOf(const v1::CalibrateRequest& request,
                        const v1::Result& result, const std::string& saved_by) {
  v1::ToolRecord record;
  record.set_robot(result.robot());
  record.set_tool(result.tool());
  record.set_kind(result.method() == v1::METHOD_DIRECT_CAD
                      ? v1::RECORD_KIND_CAD
                      : v1::RECORD_KIND_CALIBRATION);
  *record.mutable_tcp() = result.tcp();
  *record.mutable_tcp_covariance() = result.tcp_covariance();
  record.set_method(result.method());
  record.set_pose_count(result.pose_count());
  record.set_inlier_count(result.inlier_count());
  record.set_rms_residual_mm(result.rms_residual_mm());
  record.set_mean_residual_mm(result.mean_residual_mm());
  record.set_max_residual_mm(result.max_residual_mm());
  record.set_max_orientation_spread_deg(result.max_orientation_spread_deg());
  record.set_note(request.save().note());
  record.set_request_id(request.request_id());
  record.set_source(result.source());
  *record.mutable_residuals() = result.residuals();
  record.set_saved_by(saved_by);
  if (result.has_tool_frame()) {
    *record.mutable_tool_frame() = result.tool_frame();
  }
  return record;
}

std::string DriftText(const v1::Drift& drift) {
  if (!drift.has_previous()) return "first record";
  std::string text = absl::StrFormat(
      "drift %.3f mm (%.1f sigma)%s", drift.distance_mm(), drift.sigmas(),
      drift.exceeds_limit() ? " OVER LIMIT" : "");
  if (drift.has_rotation()) {
    absl::StrAppendFormat(&text, ", turned %.3f deg (%.1f sigma)",
                          drift.rotation().angle_deg(),
                          drift.rotation().sigmas());
  }
  return text;
}

v1::SaveOutcome SavePolicy::Apply(const v1::CalibrateRequest& request,
                                  const v1::Result& result,
                                  absl::Status* store_status,
                                  const std::string& saved_by) const {
  if (store_status != nullptr) *store_status = absl::OkStatus();
  v1::SaveOutcome outcome;
  std::string refusal = AcceptanceRefusal(request.save(), result);
  if (refusal.empty()) {
    absl::Status checked = CheckName("robot", result.robot());
    checked.Update(CheckName("tool", result.tool()));
    checked.Update(
        CheckText("save.note", request.save().note(), kMaxNoteBytes));
    checked.Update(
        CheckText("request_id", request.request_id(), kMaxRequestIdBytes));
    if (!checked.ok()) refusal = absl::StrCat("not saved: ", checked.message());
  }
  if (!refusal.empty()) {
    outcome.set_reason(std::move(refusal));
    return outcome;
  }
  absl::StatusOr<v1::ToolRecord> saved = tools_->Save(
      RecordOf(request, result, saved_by),
      EffectiveDriftLimit(request.save().drift_limit(), default_drift_limit_));
  if (saved.ok()) {
    outcome.set_saved(true);
    *outcome.mutable_record() = *std::move(saved);
  } else {
    const absl::Status shown = PublicStoreError(
        saved.status(),
        absl::StrCat("save of ", ToolName(result.robot(), result.tool())));
    if (store_status != nullptr) *store_status = shown;
    outcome.set_error_code(static_cast<int>(shown.code()));
    outcome.set_reason(
        absl::StrCat("not saved: tool library: ", shown.message()));
  }
  return outcome;
}

}  // namespace tcpcal
