#include "server/tool_library_handlers.h"

#include <string>
#include <utility>
#include <vector>

#include "absl/strings/escaping.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "server/admission.h"

namespace tcpcal {
namespace {

constexpr char kBusy[] = "tool library busy; retry later";
constexpr char kBadToken[] =
    "page_token: not a token this server gave for this listing (start again "
    "without one)";

#define TCPCAL_RETURN_IF_REFUSED(expr)                 \
  do {                                                 \
    const absl::Status refused_ = (expr);              \
    if (!refused_.ok()) return ToGrpcStatus(refused_); \
  } while (false)

}  // namespace

absl::StatusOr<int> PageSize(int requested) {
  if (requested < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("page_size: ", requested, " is negative (0 means ",
                     kDefaultPageSize, ", at most ", kMaxPageSize, ")"));
  }
  if (requested == 0) return kDefaultPageSize;
  return std::min(requested, kMaxPageSize);
}

std::string ListPageToken(const std::string& robot, const std::string& tool) {
  return absl::WebSafeBase64Escape(
      absl::StrCat("L", robot.size(), ":", robot, tool));
}

bool ParseListPageToken(const std::string& token, std::string* robot,
                        std::string* tool) {
  std::string raw;
  if (!absl::WebSafeBase64Unescape(token, &raw) || raw.empty() ||
      raw[0] != 'L') {
    return false;
  }
  const size_t colon = raw.find(':');
  size_t length = 0;
  if (colon == std::string::npos ||
      !absl::SimpleAtoi(absl::string_view(raw).substr(1, colon - 1), &length) ||
      length > raw.size() - colon - 1) {
    return false;
  }
  *robot = raw.substr(colon + 1, length);
  *tool = raw.substr(colon + 1 + length);
  return !robot->empty() && !tool->empty();
}

std::string HistoryPageToken(int64_t revision) {
  return absl::WebSafeBase64Escape(absl::StrCat("H", revision));
}

bool ParseHistoryPageToken(const std::string& token, int64_t* revision) {
  std::string raw;
  return absl::WebSafeBase64Unescape(token, &raw) && raw.size() > 1 &&
         raw[0] == 'H' &&
         absl::SimpleAtoi(absl::string_view(raw).substr(1), revision) &&
         *revision >= 1;
}

void ToolLibraryHandlers::SaveTool(SaveToolCall* call) {
  RunOnPool(call, writes_, "SaveTool", kBusy, [=](std::string* what) {
    const v1::SaveToolRequest& request = call->request();
    const v1::ToolRecord& in = request.record();
    *what = ToolName(in.robot(), in.tool());
    TCPCAL_RETURN_IF_REFUSED(CheckName("record.robot", in.robot()));
    TCPCAL_RETURN_IF_REFUSED(CheckName("record.tool", in.tool()));
    TCPCAL_RETURN_IF_REFUSED(
        CheckText("record.note", in.note(), kMaxNoteBytes));
    TCPCAL_RETURN_IF_REFUSED(
        CheckText("record.request_id", in.request_id(), kMaxRequestIdBytes));
    TCPCAL_RETURN_IF_REFUSED(
        CheckText("record.source", in.source(), kMaxNoteBytes));
    if (LoosensDriftLimit(request.drift_limit(),
                          save_policy_->default_drift_limit())) {
      grpc::Status allowed = Admission::Allow(
          call->context(), *call->caller(), Role::kAdmin,
          "SaveTool with a drift limit looser than the server's");
      if (!allowed.ok()) return allowed;
    }
    v1::ToolRecord record = in;
    record.set_saved_by(call->caller()->name);
    absl::StatusOr<v1::ToolRecord> saved = tools_->Save(
        record, EffectiveDriftLimit(request.drift_limit(),
                                    save_policy_->default_drift_limit()));
    if (!saved.ok()) {
      return ToGrpcStatus(
          PublicStoreError(saved.status(), absl::StrCat("SaveTool ", *what)));
    }
    absl::StrAppend(what, " revision ", saved->revision(), ", ",
                    DriftText(saved->drift()), " by ",
                    LogText(call->caller()->name));
    *call->response()->mutable_record() = *std::move(saved);
    return grpc::Status::OK;
  });
}

void ToolLibraryHandlers::GetTool(GetToolCall* call) {
  RunOnPool(call, reads_, "GetTool", kBusy, [=](std::string* what) {
    const v1::GetToolRequest& request = call->request();
    *what = ToolName(request.robot(), request.tool());
    TCPCAL_RETURN_IF_REFUSED(CheckName("robot", request.robot()));
    TCPCAL_RETURN_IF_REFUSED(CheckName("tool", request.tool()));
    absl::StatusOr<v1::ToolRecord> record =
        tools_->Get(request.robot(), request.tool());
    if (!record.ok()) {
      return ToGrpcStatus(
          PublicStoreError(record.status(), absl::StrCat("GetTool ", *what)));
    }
    *call->response() = *std::move(record);
    return grpc::Status::OK;
  });
}

void ToolLibraryHandlers::ListTools(ListToolsCall* call) {
  RunOnPool(call, reads_, "ListTools", kBusy, [=](std::string* what) {
    const v1::ListToolsRequest& request = call->request();
    *what = request.robot().empty() ? "fleet" : LogText(request.robot());
    TCPCAL_RETURN_IF_REFUSED(
        CheckName("robot", request.robot(), /*required=*/false));
    absl::StatusOr<int> size = PageSize(request.page_size());
    TCPCAL_RETURN_IF_REFUSED(size.status());
    std::string after_robot, after_tool;
    if (!request.page_token().empty() &&
        !ParseListPageToken(request.page_token(), &after_robot, &after_tool)) {
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, kBadToken);
    }
    absl::StatusOr<ToolPage> page =
        tools_->ListPage(request.robot(), after_robot, after_tool, *size);
    if (!page.ok()) {
      return ToGrpcStatus(
          PublicStoreError(page.status(), absl::StrCat("ListTools ", *what)));
    }
    absl::StrAppend(what, " (", page->records.size(), " tools",
                    page->more ? ", more follow" : "", ")");
    v1::ListToolsResponse* response = call->response();
    if (page->more && !page->records.empty()) {
      const v1::ToolRecord& last = page->records.back();
      response->set_next_page_token(ListPageToken(last.robot(), last.tool()));
    }
    for (v1::ToolRecord& record : page->records) {
      record.clear_residuals();  // a summary (tool_library.proto)
      *response->add_tools() = std::move(record);
    }
    return grpc::Status::OK;
  });
}

void ToolLibraryHandlers::ToolHistory(ToolHistoryCall* call) {
  RunOnPool(call, reads_, "ToolHistory", kBusy, [=](std::string* what) {
    const v1::ToolHistoryRequest& request = call->request();
    *what = ToolName(request.robot(), request.tool());
    TCPCAL_RETURN_IF_REFUSED(CheckName("robot", request.robot()));
    TCPCAL_RETURN_IF_REFUSED(CheckName("tool", request.tool()));
    absl::StatusOr<int> size = PageSize(request.page_size());
    TCPCAL_RETURN_IF_REFUSED(size.status());
    int64_t after = 0;
    if (!request.page_token().empty() &&
        !ParseHistoryPageToken(request.page_token(), &after)) {
      return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, kBadToken);
    }
    absl::StatusOr<ToolPage> page =
        tools_->HistoryPage(request.robot(), request.tool(), after, *size);
    if (!page.ok()) {
      return ToGrpcStatus(
          PublicStoreError(page.status(), absl::StrCat("ToolHistory ", *what)));
    }
    absl::StrAppend(what, " (", page->records.size(), " records",
                    page->more ? ", more follow" : "", ")");
    v1::ToolHistoryResponse* response = call->response();
    if (page->more && !page->records.empty()) {
      response->set_next_page_token(
          HistoryPageToken(page->records.back().revision()));
    }
    for (v1::ToolRecord& record : page->records) {
      *response->add_records() = std::move(record);
    }
    return grpc::Status::OK;
  });
}

void ToolLibraryHandlers::DeleteTool(DeleteToolCall* call) {
  RunOnPool(call, writes_, "DeleteTool", kBusy, [=](std::string* what) {
    const v1::DeleteToolRequest& request = call->request();
    *what = ToolName(request.robot(), request.tool());
    TCPCAL_RETURN_IF_REFUSED(CheckName("robot", request.robot()));
    TCPCAL_RETURN_IF_REFUSED(CheckName("tool", request.tool()));
    TCPCAL_RETURN_IF_REFUSED(CheckText("note", request.note(), kMaxNoteBytes));
    TCPCAL_RETURN_IF_REFUSED(
        CheckText("request_id", request.request_id(), kMaxRequestIdBytes));
    absl::StatusOr<v1::ToolRecord> record =
        tools_->Delete(request.robot(), request.tool(), request.note(),
                       request.request_id(), call->caller()->name);
    if (!record.ok()) {
      return ToGrpcStatus(PublicStoreError(record.status(),
                                           absl::StrCat("DeleteTool ", *what)));
    }
    absl::StrAppend(what, " revision ", record->revision(), " by ",
                    LogText(call->caller()->name));
    *call->response() = *std::move(record);
    return grpc::Status::OK;
  });
}

}  // namespace tcpcal
