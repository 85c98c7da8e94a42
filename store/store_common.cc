#include "store/store_common.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "store/store.h"

namespace tcpcal {
namespace store_internal {

absl::Status ValidateRecord(const v1::ToolRecord& r) {
  if (r.robot().empty()) return absl::InvalidArgumentError("robot: empty");
  if (r.tool().empty()) return absl::InvalidArgumentError("tool: empty");
  if (r.kind() == v1::RECORD_KIND_DELETION) {
    return absl::InvalidArgumentError(
        "kind: RECORD_KIND_DELETION cannot be saved; delete the tool instead");
  }
  if (r.kind() != v1::RECORD_KIND_UNSPECIFIED &&
      r.kind() != v1::RECORD_KIND_CALIBRATION &&
      r.kind() != v1::RECORD_KIND_CAD && r.kind() != v1::RECORD_KIND_IMPORTED) {
    return absl::InvalidArgumentError(
        absl::StrCat("kind: unknown value ", static_cast<int>(r.kind())));
  }
  if (!r.has_tcp()) return absl::InvalidArgumentError("tcp: missing");
  if (!std::isfinite(r.tcp().x()) || !std::isfinite(r.tcp().y()) ||
      !std::isfinite(r.tcp().z())) {
    return absl::InvalidArgumentError(
        absl::StrCat("tcp: not finite (", r.tcp().x(), ", ", r.tcp().y(), ", ",
                     r.tcp().z(), ")"));
  }
  if (r.tcp_covariance_size() != 0 && r.tcp_covariance_size() != 9) {
    return absl::InvalidArgumentError(
        absl::StrCat("tcp_covariance: ", r.tcp_covariance_size(),
                     " values, expected 0 or 9 (row-major 3x3)"));
  }
  for (int i = 0; i < r.tcp_covariance_size(); ++i) {
    if (!std::isfinite(r.tcp_covariance(i))) {
      return absl::InvalidArgumentError(
          absl::StrCat("tcp_covariance[", i, "]: not finite"));
    }
  }
  return absl::OkStatus();
}

int64_t NowMicros() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string Quoted(const std::string& s) { return absl::StrCat("'", s, "'"); }

absl::Status NoTool(const std::string& robot, const std::string& tool) {
  return absl::NotFoundError(
      absl::StrCat("no tool ", Quoted(tool), " on robot ", Quoted(robot)));
}

absl::Status DeletedTool(const std::string& robot, const std::string& tool,
                         int64_t revision) {
  return absl::NotFoundError(
      absl::StrCat("tool ", Quoted(tool), " on robot ", Quoted(robot),
                   " was deleted at revision ", revision));
}

absl::Status AlreadyDeletedTool(const std::string& robot,
                                const std::string& tool, int64_t revision) {
  return absl::NotFoundError(
      absl::StrCat("tool ", Quoted(tool), " on robot ", Quoted(robot),
                   " was already deleted at revision ", revision));
}

absl::Status RequestIdTaken(const v1::ToolRecord& holder, bool for_deletion) {
  return absl::AlreadyExistsError(absl::StrCat(
      "request id ", Quoted(holder.request_id()), " already made revision ",
      holder.revision(), " of tool ", Quoted(holder.tool()), " on robot ",
      Quoted(holder.robot()), ", a ",
      holder.kind() == v1::RECORD_KIND_DELETION ? "deletion" : "save", "; a ",
      for_deletion ? "deletion" : "save", " needs a request id of its own"));
}

absl::Status NoModel(const std::string& name) {
  return absl::NotFoundError(absl::StrCat("no robot model ", Quoted(name)));
}

absl::Status DeletedModel(const std::string& name, int64_t revision) {
  return absl::NotFoundError(absl::StrCat(
      "robot model ", Quoted(name), " was deleted at revision ", revision));
}

absl::Status AlreadyDeletedModel(const std::string& name, int64_t revision) {
  return absl::NotFoundError(absl::StrCat("robot model ", Quoted(name),
                                          " was already deleted at revision ",
                                          revision));
}

}  // namespace store_internal
}  // namespace tcpcal

namespace tcpcal {
namespace {

// When the store's waits of the call in force must have ended: its
// deadline less a margin for the answer to get back, fixed when the
// deadline is set (so that two waits in a row, for the writer connection
// and then for SQLite's lock, do not each take their margin from what the
// other left and together overrun the deadline).
thread_local std::chrono::system_clock::time_point store_wait_until =
    std::chrono::system_clock::time_point::max();

}  // namespace

ScopedStoreDeadline::ScopedStoreDeadline(
    std::chrono::system_clock::time_point deadline)
    : previous_(store_wait_until) {
  using std::chrono::milliseconds;
  if (deadline == std::chrono::system_clock::time_point::max()) {
    store_wait_until = deadline;
    return;
  }
  // The answer needs time to get back: a tenth of what is left, at least
  // 50 ms and at most 200 ms.
  const auto remaining = std::chrono::duration_cast<milliseconds>(
      deadline - std::chrono::system_clock::now());
  const milliseconds margin =
      std::clamp(remaining / 10, milliseconds(50), milliseconds(200));
  store_wait_until = deadline - margin;
}

ScopedStoreDeadline::~ScopedStoreDeadline() { store_wait_until = previous_; }

std::chrono::milliseconds ScopedStoreDeadline::WaitBudget(
    std::chrono::milliseconds cap) {
  using std::chrono::milliseconds;
  if (store_wait_until == std::chrono::system_clock::time_point::max()) {
    return cap;
  }
  const auto remaining = std::chrono::duration_cast<milliseconds>(
      store_wait_until - std::chrono::system_clock::now());
  if (remaining <= milliseconds(0)) return milliseconds(0);
  return std::min(cap, remaining);
}

}  // namespace tcpcal
