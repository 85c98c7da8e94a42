// The tool library's RPCs: SaveTool, GetTool, ListTools, ToolHistory,
// DeleteTool. Each runs on one of the library's pools (a commit waits for
// the disk, which a gRPC thread must not): reads on their own, so that they
// never queue behind saves waiting for a locked database; RESOURCE_EXHAUSTED
// at once when the pool is full, UNAVAILABLE when the store cannot answer
// within the call's deadline. The store's NOT_FOUND, INVALID_ARGUMENT and
// ALREADY_EXISTS are the call's; its other errors reach the caller only as
// what went wrong and an error id (PublicStoreError).
//
// Names (robot, tool) are checked (CheckName): at most 128 bytes of
// printable text; notes at most 4 KiB. ListTools and ToolHistory answer by
// pages (page_size, page_token).
#ifndef TCPCAL_SERVER_TOOL_LIBRARY_HANDLERS_H_
#define TCPCAL_SERVER_TOOL_LIBRARY_HANDLERS_H_

#include <grpcpp/grpcpp.h>

#include <string>

#include "server/handler_util.h"
#include "server/save_policy.h"
#include "server/work_pool.h"
#include "store/store.h"
#include "tcpcal/v1/tool_library.pb.h"

namespace tcpcal {

using SaveToolCall = LibraryCall<v1::SaveToolRequest, v1::SaveToolResponse>;
using GetToolCall = LibraryCall<v1::GetToolRequest, v1::ToolRecord>;
using ListToolsCall = LibraryCall<v1::ListToolsRequest, v1::ListToolsResponse>;
using ToolHistoryCall =
    LibraryCall<v1::ToolHistoryRequest, v1::ToolHistoryResponse>;
using DeleteToolCall = LibraryCall<v1::DeleteToolRequest, v1::ToolRecord>;

// Pages of ListTools and ToolHistory: page_size 0 means kDefaultPageSize,
// more than kMaxPageSize is cut to it.
inline constexpr int kDefaultPageSize = 100;
inline constexpr int kMaxPageSize = 1000;

// The page size a request's page_size asks for; INVALID_ARGUMENT when
// negative.
absl::StatusOr<int> PageSize(int requested);

// The opaque page tokens: the key of the last record of a page.
std::string ListPageToken(const std::string& robot, const std::string& tool);
bool ParseListPageToken(const std::string& token, std::string* robot,
                        std::string* tool);
std::string HistoryPageToken(int64_t revision);
bool ParseHistoryPageToken(const std::string& token, int64_t* revision);

class ToolLibraryHandlers {
 public:
  // None is owned; all must outlive the handlers' last call. reads serves
  // GetTool, ListTools and ToolHistory; writes SaveTool and DeleteTool.
  ToolLibraryHandlers(WorkPool* reads, WorkPool* writes, ToolStore* tools,
                      const SavePolicy* save_policy)
      : reads_(reads),
        writes_(writes),
        tools_(tools),
        save_policy_(save_policy) {}

  // A record saved as given (its saved_by set to the caller's name), judged
  // by the request's drift limit or the server's; a drift limit looser than
  // the server's needs role admin.
  void SaveTool(SaveToolCall* call);
  void GetTool(GetToolCall* call);
  void ListTools(ListToolsCall* call);
  // The tool's records, oldest first, by pages.
  void ToolHistory(ToolHistoryCall* call);
  void DeleteTool(DeleteToolCall* call);

 private:
  WorkPool* const reads_;
  WorkPool* const writes_;
  ToolStore* const tools_;
  const SavePolicy* const save_policy_;
};

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_TOOL_LIBRARY_HANDLERS_H_
