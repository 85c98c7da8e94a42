#include "server/http_api.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/io/coded_stream.h>
#include <google/protobuf/io/zero_copy_stream_impl_lite.h>
#include <google/protobuf/util/json_util.h>

#include <algorithm>
#include <cstdint>
#include <memory>
#include <set>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"

namespace tcpcal {
namespace {

using google::protobuf::FieldDescriptor;

constexpr char kRoutes[] =
    "the API has GET /api/v1/tools[?robot=ROBOT], "
    "/api/v1/tools/{robot}/{tool} and /api/v1/tools/{robot}/{tool}/history";

int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// RFC 3986 percent-decoding of one path segment ('+' is a plus here).
absl::StatusOr<std::string> DecodeSegment(const std::string& segment) {
  std::string out;
  out.reserve(segment.size());
  for (size_t i = 0; i < segment.size(); ++i) {
    if (segment[i] != '%') {
      out += segment[i];
      continue;
    }
    const int high = i + 1 < segment.size() ? HexDigit(segment[i + 1]) : -1;
    const int low = i + 2 < segment.size() ? HexDigit(segment[i + 2]) : -1;
    if (high < 0 || low < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("path segment '", segment,
                       "': '%' must be followed by two hex "
                       "digits (percent-encode names, e.g. a '/' as %2F)"));
    }
    out += static_cast<char>(high * 16 + low);
    i += 2;
  }
  return out;
}

grpc::Status BadParameter(const std::string& name, const std::string& why) {
  return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                      absl::StrCat("query parameter '", name, "': ", why));
}

std::string JsonQuote(const std::string& text) {
  std::string out = "\"";
  for (const unsigned char c : text) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\r':
        out += "\\r";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (c < 0x20) {
          out += absl::StrFormat("\\u%04x", c);
        } else {
          out += static_cast<char>(c);
        }
    }
  }
  out += "\"";
  return out;
}

}  // namespace

absl::StatusOr<ApiRoute> RouteApiPath(const std::string& path) {
  const std::string prefix = "/api/v1/tools";
  absl::Status not_found = absl::NotFoundError(
      absl::StrCat("no API route for ", path, "; ", kRoutes));
  if (path.compare(0, prefix.size(), prefix) != 0) return not_found;
  std::string rest = path.substr(prefix.size());
  ApiRoute route;
  if (rest.empty() || rest == "/") {
    route.call = ApiCall::kListTools;
    return route;
  }
  if (rest[0] != '/') return not_found;
  std::vector<std::string> segments = absl::StrSplit(rest.substr(1), '/');
  if (segments.size() == 3 && segments[2] == "history") {
    route.call = ApiCall::kToolHistory;
  } else if (segments.size() == 2) {
    route.call = ApiCall::kGetTool;
  } else {
    return not_found;
  }
  absl::StatusOr<std::string> robot = DecodeSegment(segments[0]);
  if (!robot.ok()) return robot.status();
  absl::StatusOr<std::string> tool = DecodeSegment(segments[1]);
  if (!tool.ok()) return tool.status();
  if (robot->empty() || tool->empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        path, ": the robot and the tool must not be empty; ", kRoutes));
  }
  route.robot = *std::move(robot);
  route.tool = *std::move(tool);
  return route;
}

grpc::Status FillFromQuery(const std::multimap<std::string, std::string>& query,
                           const std::vector<std::string>& path_fields,
                           google::protobuf::Message* request) {
  const google::protobuf::Descriptor* descriptor = request->GetDescriptor();
  const google::protobuf::Reflection* reflection = request->GetReflection();
  std::vector<std::string> known;
  for (int i = 0; i < descriptor->field_count(); ++i) {
    const std::string& name = descriptor->field(i)->name();
    if (std::find(path_fields.begin(), path_fields.end(), name) ==
        path_fields.end()) {
      known.push_back(name);
    }
  }
  const std::string known_text =
      known.empty()
          ? "this call takes none"
          : absl::StrCat("this call takes ", absl::StrJoin(known, ", "));
  for (auto it = query.begin(); it != query.end(); ++it) {
    const std::string& name = it->first;
    const std::string& value = it->second;
    if (query.count(name) > 1)
      return BadParameter(name, "given more than once");
    if (std::find(path_fields.begin(), path_fields.end(), name) !=
        path_fields.end()) {
      return BadParameter(name, "given by the path, not the query");
    }
    const FieldDescriptor* field = descriptor->FindFieldByName(name);
    if (field == nullptr) {
      return BadParameter(name, absl::StrCat("unknown; ", known_text));
    }
    if (field->is_repeated() ||
        field->cpp_type() == FieldDescriptor::CPPTYPE_MESSAGE) {
      return BadParameter(name, "not settable from a query");
    }
    const std::string not_a = absl::StrCat("'", value, "' is not ");
    switch (field->cpp_type()) {
      case FieldDescriptor::CPPTYPE_STRING:
        reflection->SetString(request, field, value);
        break;
      case FieldDescriptor::CPPTYPE_INT32: {
        int32_t v = 0;
        if (!absl::SimpleAtoi(value, &v)) {
          return BadParameter(name, not_a + "a 32-bit integer");
        }
        reflection->SetInt32(request, field, v);
        break;
      }
      case FieldDescriptor::CPPTYPE_INT64: {
        int64_t v = 0;
        if (!absl::SimpleAtoi(value, &v)) {
          return BadParameter(name, not_a + "an integer");
        }
        reflection->SetInt64(request, field, v);
        break;
      }
      case FieldDescriptor::CPPTYPE_UINT32: {
        uint32_t v = 0;
        if (!absl::SimpleAtoi(value, &v)) {
          return BadParameter(name, not_a + "a non-negative 32-bit integer");
        }
        reflection->SetUInt32(request, field, v);
        break;
      }
      case FieldDescriptor::CPPTYPE_UINT64: {
        uint64_t v = 0;
        if (!absl::SimpleAtoi(value, &v)) {
          return BadParameter(name, not_a + "a non-negative integer");
        }
        reflection->SetUInt64(request, field, v);
        break;
      }
      case FieldDescriptor::CPPTYPE_DOUBLE:
      case FieldDescriptor::CPPTYPE_FLOAT: {
        double v = 0.0;
        if (!absl::SimpleAtod(value, &v)) {
          return BadParameter(name, not_a + "a number");
        }
        if (field->cpp_type() == FieldDescriptor::CPPTYPE_DOUBLE) {
          reflection->SetDouble(request, field, v);
        } else {
          reflection->SetFloat(request, field, static_cast<float>(v));
        }
        break;
      }
      case FieldDescriptor::CPPTYPE_BOOL:
        if (value != "true" && value != "false") {
          return BadParameter(name, not_a + "true or false");
        }
        reflection->SetBool(request, field, value == "true");
        break;
      case FieldDescriptor::CPPTYPE_ENUM: {
        const google::protobuf::EnumValueDescriptor* v =
            field->enum_type()->FindValueByName(value);
        if (v == nullptr) {
          return BadParameter(
              name, not_a + absl::StrCat("a value of ",
                                         field->enum_type()->full_name()));
        }
        reflection->SetEnum(request, field, v);
        break;
      }
      default:
        return BadParameter(name, "not settable from a query");
    }
  }
  return grpc::Status::OK;
}

absl::StatusOr<std::string> ToApiJson(
    const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = true;
  std::string json;
  const auto status =
      google::protobuf::util::MessageToJsonString(message, &json, options);
  if (!status.ok()) {
    return absl::InternalError(
        absl::StrCat("cannot print the answer as JSON (a name or note that is "
                     "not UTF-8?): ",
                     std::string(status.message())));
  }
  return json;
}

absl::StatusOr<std::string> JsonCache::ToJson(
    const google::protobuf::Message& message, const std::string& field) {
  const FieldDescriptor* repeated =
      message.GetDescriptor()->FindFieldByName(field);
  if (repeated == nullptr || !repeated->is_repeated() ||
      repeated->cpp_type() != FieldDescriptor::CPPTYPE_MESSAGE) {
    return ToApiJson(message);
  }
  // The message without the field prints it as "field":[] (every field is
  // printed); the elements go between the brackets, as the printer puts
  // them, comma-separated. A string value cannot hold that text: its quotes
  // would be escaped.
  std::unique_ptr<google::protobuf::Message> rest(message.New());
  rest->CopyFrom(message);
  rest->GetReflection()->ClearField(rest.get(), repeated);
  absl::StatusOr<std::string> outer = ToApiJson(*rest);
  if (!outer.ok()) return outer;
  const std::string empty = absl::StrCat("\"", field, "\":[]");
  const size_t at = outer->find(empty);
  if (at == std::string::npos) return ToApiJson(message);

  const google::protobuf::Reflection* reflection = message.GetReflection();
  const int count = reflection->FieldSize(message, repeated);
  std::string json = outer->substr(0, at + empty.size() - 1);
  for (int i = 0; i < count; ++i) {
    const google::protobuf::Message& element =
        reflection->GetRepeatedMessage(message, repeated, i);
    std::string key;
    {
      google::protobuf::io::StringOutputStream stream(&key);
      google::protobuf::io::CodedOutputStream coded(&stream);
      coded.SetSerializationDeterministic(true);
      element.SerializeToCodedStream(&coded);
    }
    if (i > 0) json += ',';
    {
      std::lock_guard<std::mutex> lock(mu_);
      auto found = json_.find(key);
      if (found != json_.end()) {
        ++hits_;
        json += found->second;
        continue;
      }
    }
    absl::StatusOr<std::string> printed = ToApiJson(element);
    if (!printed.ok()) return printed;
    json += *printed;
    std::lock_guard<std::mutex> lock(mu_);
    ++misses_;
    const size_t size = key.size() + printed->size();
    if (bytes_ + size > max_bytes_) {
      json_.clear();
      bytes_ = 0;
    }
    if (size <= max_bytes_ && json_.emplace(std::move(key), *printed).second) {
      bytes_ += size;
    }
  }
  json += outer->substr(at + empty.size() - 1);
  return json;
}

size_t JsonCache::misses() const {
  std::lock_guard<std::mutex> lock(mu_);
  return misses_;
}

size_t JsonCache::hits() const {
  std::lock_guard<std::mutex> lock(mu_);
  return hits_;
}

int HttpStatusOf(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return 200;
    case grpc::StatusCode::CANCELLED:
      return 499;
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::FAILED_PRECONDITION:
    case grpc::StatusCode::OUT_OF_RANGE:
      return 400;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return 504;
    case grpc::StatusCode::NOT_FOUND:
      return 404;
    case grpc::StatusCode::ALREADY_EXISTS:
    case grpc::StatusCode::ABORTED:
      return 409;
    case grpc::StatusCode::PERMISSION_DENIED:
      return 403;
    case grpc::StatusCode::UNAUTHENTICATED:
      return 401;
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return 429;
    case grpc::StatusCode::UNIMPLEMENTED:
      return 501;
    case grpc::StatusCode::UNAVAILABLE:
      return 503;
    default:  // UNKNOWN, INTERNAL, DATA_LOSS
      return 500;
  }
}

const char* CodeName(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return "OK";
    case grpc::StatusCode::CANCELLED:
      return "CANCELLED";
    case grpc::StatusCode::UNKNOWN:
      return "UNKNOWN";
    case grpc::StatusCode::INVALID_ARGUMENT:
      return "INVALID_ARGUMENT";
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return "DEADLINE_EXCEEDED";
    case grpc::StatusCode::NOT_FOUND:
      return "NOT_FOUND";
    case grpc::StatusCode::ALREADY_EXISTS:
      return "ALREADY_EXISTS";
    case grpc::StatusCode::PERMISSION_DENIED:
      return "PERMISSION_DENIED";
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return "RESOURCE_EXHAUSTED";
    case grpc::StatusCode::FAILED_PRECONDITION:
      return "FAILED_PRECONDITION";
    case grpc::StatusCode::ABORTED:
      return "ABORTED";
    case grpc::StatusCode::OUT_OF_RANGE:
      return "OUT_OF_RANGE";
    case grpc::StatusCode::UNIMPLEMENTED:
      return "UNIMPLEMENTED";
    case grpc::StatusCode::INTERNAL:
      return "INTERNAL";
    case grpc::StatusCode::UNAVAILABLE:
      return "UNAVAILABLE";
    case grpc::StatusCode::DATA_LOSS:
      return "DATA_LOSS";
    case grpc::StatusCode::UNAUTHENTICATED:
      return "UNAUTHENTICATED";
    default:
      return "UNKNOWN";
  }
}

std::string ErrorJson(const grpc::Status& status) {
  return absl::StrCat("{\"code\":", static_cast<int>(status.error_code()),
                      ",\"status\":\"", CodeName(status.error_code()),
                      "\",\"message\":", JsonQuote(status.error_message()),
                      "}");
}

std::string EntityTag(const std::string& body) {
  uint64_t hash = 14695981039346656037ull;
  for (const unsigned char c : body) {
    hash ^= c;
    hash *= 1099511628211ull;
  }
  return absl::StrFormat("\"%016x\"", hash);
}

}  // namespace tcpcal
