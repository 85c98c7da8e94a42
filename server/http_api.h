// The HTTP API's mapping onto the service's messages, as functions of their
// own (http_api_test checks them without a server; http_server.h serves
// them). The API is the RPCs' over HTTP, as grpc-gateway maps them:
//
//   GET /api/v1/tools[?robot=R]                  ListTools -> ListToolsResponse
//   GET /api/v1/tools/{robot}/{tool}             GetTool -> ToolRecord
//   GET /api/v1/tools/{robot}/{tool}/history     ToolHistory ->
//   ToolHistoryResponse
//
// Path segments are percent-decoded (a name with a '/' is sent as %2F); query
// parameters set the request message's fields of the same name, so a field
// the request gains (page_size, page_token) is a parameter at once. Bodies
// are the protobuf JSON mapping with the CLI's options (proto field names,
// every field printed); errors are {"code": 5, "status": "NOT_FOUND",
// "message": "..."} with the HTTP status of that code.
#ifndef TCPCAL_SERVER_HTTP_API_H_
#define TCPCAL_SERVER_HTTP_API_H_

#include <grpcpp/grpcpp.h>

#include <map>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "absl/status/statusor.h"
#include "google/protobuf/message.h"

namespace tcpcal {

// The API's calls.
enum class ApiCall { kListTools, kGetTool, kToolHistory };

struct ApiRoute {
  ApiCall call = ApiCall::kListTools;
  // kGetTool, kToolHistory: the decoded names from the path.
  std::string robot;
  std::string tool;
};

// The route of path (the request target's path, still percent-encoded,
// without the query). NOT_FOUND naming the API's routes for any other path
// under /api/; INVALID_ARGUMENT for a bad percent escape or an empty name.
absl::StatusOr<ApiRoute> RouteApiPath(const std::string& path);

// Sets request's fields from query parameters of their proto names: strings
// as given, numbers, booleans (true/false) and enums (by value name)
// parsed. INVALID_ARGUMENT naming the parameter for a name the request does
// not have (or one of path_fields, which the path gives), a parameter given
// twice, a value that does not parse, or a field that is not a singular
// scalar.
grpc::Status FillFromQuery(const std::multimap<std::string, std::string>& query,
                           const std::vector<std::string>& path_fields,
                           google::protobuf::Message* request);

// The protobuf JSON mapping of message: proto field names, every field
// printed, no whitespace. INTERNAL when it cannot be printed (a string
// field that is not UTF-8).
absl::StatusOr<std::string> ToApiJson(const google::protobuf::Message& message);

// The JSON of ToApiJson, with the elements of one repeated message field
// printed one by one and kept: a record's JSON is printed once, however
// often the page polls the list it is in. Records never change once saved,
// and a record's bytes are its cache key, so what is kept is always what
// printing would give: byte for byte ToApiJson (http_server_test checks).
// Protobuf's JSON printer is the API's main cost (a 1,000-tool list: about
// 40 ms of CPU, against 1 ms for gRPC's own ListTools). Thread-safe.
class JsonCache {
 public:
  // Keeps at most max_bytes of keys and JSON; when full, starts over.
  explicit JsonCache(size_t max_bytes = 64 << 20) : max_bytes_(max_bytes) {}

  // ToApiJson(message), the elements of its repeated message field named
  // field printed through the cache.
  absl::StatusOr<std::string> ToJson(const google::protobuf::Message& message,
                                     const std::string& field);

  // Elements printed and found, for tests.
  size_t misses() const;
  size_t hits() const;

 private:
  const size_t max_bytes_;
  mutable std::mutex mu_;
  std::unordered_map<std::string, std::string> json_;  // under mu_
  size_t bytes_ = 0;                                   // under mu_
  size_t misses_ = 0;                                  // under mu_
  size_t hits_ = 0;                                    // under mu_
};

// The HTTP status of a gRPC code: google.rpc.Code's documented mapping (as
// grpc-gateway's): NOT_FOUND 404, INVALID_ARGUMENT 400, UNAUTHENTICATED 401,
// PERMISSION_DENIED 403, RESOURCE_EXHAUSTED 429, UNAVAILABLE 503, ...
int HttpStatusOf(grpc::StatusCode code);

// {"code":5,"status":"NOT_FOUND","message":"..."} (the message escaped as
// JSON).
std::string ErrorJson(const grpc::Status& status);

// "NOT_FOUND", "INVALID_ARGUMENT", ... (google.rpc.Code's names).
const char* CodeName(grpc::StatusCode code);

// A quoted strong entity tag of body (FNV-1a 64, hex), for conditional GETs.
std::string EntityTag(const std::string& body);

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_HTTP_API_H_
