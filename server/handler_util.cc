#include "server/handler_util.h"

#include <atomic>
#include <random>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"

namespace tcpcal {
namespace {

constexpr size_t kMaxLogTextBytes = 200;

// Whether text is valid UTF-8 without control characters (C0 other than
// those allowed, DEL, C1).
bool Printable(absl::string_view text, bool allow_tab_newline) {
  for (size_t i = 0; i < text.size();) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c < 0x80) {
      const bool allowed_space =
          allow_tab_newline && (c == '\t' || c == '\n' || c == '\r');
      if ((c < 0x20 && !allowed_space) || c == 0x7f) return false;
      ++i;
      continue;
    }
    int length = 0;
    uint32_t code = 0;
    if ((c & 0xe0) == 0xc0) {
      length = 2;
      code = c & 0x1f;
    } else if ((c & 0xf0) == 0xe0) {
      length = 3;
      code = c & 0x0f;
    } else if ((c & 0xf8) == 0xf0) {
      length = 4;
      code = c & 0x07;
    } else {
      return false;
    }
    if (i + length > text.size()) return false;
    for (int k = 1; k < length; ++k) {
      const unsigned char d = static_cast<unsigned char>(text[i + k]);
      if ((d & 0xc0) != 0x80) return false;
      code = (code << 6) | (d & 0x3f);
    }
    static constexpr uint32_t kMin[] = {0, 0, 0x80, 0x800, 0x10000};
    if (code < kMin[length] || code > 0x10ffff ||
        (code >= 0xd800 && code <= 0xdfff)) {
      return false;
    }
    if (code >= 0x80 && code <= 0x9f) return false;      // C1 controls
    if (code == 0x2028 || code == 0x2029) return false;  // line separators
    i += length;
  }
  return true;
}

}  // namespace

std::string Outcome(const grpc::Status& status) {
  if (status.ok()) return "OK";
  return absl::StrCat(absl::StatusCodeToString(
                          static_cast<absl::StatusCode>(status.error_code())),
                      ": ", LogText(status.error_message()));
}

std::string LogText(absl::string_view text) {
  if (text.size() > kMaxLogTextBytes) {
    return absl::StrCat(absl::CHexEscape(text.substr(0, kMaxLogTextBytes)),
                        "...");
  }
  return absl::CHexEscape(text);
}

std::string ToolName(const std::string& robot, const std::string& tool) {
  return absl::StrCat(robot.empty() ? "-" : LogText(robot), "/",
                      tool.empty() ? "-" : LogText(tool));
}

grpc::Status ToGrpcStatus(const absl::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(status.code()),
                      std::string(status.message()));
}

std::string NewErrorId() {
  static std::atomic<uint64_t> counter{0};
  thread_local std::mt19937_64 random(std::random_device{}());
  const uint64_t bits =
      (random() & ~uint64_t{0xffff}) ^
      (counter.fetch_add(1, std::memory_order_relaxed) & uint64_t{0xffff});
  return absl::StrCat("e-",
                      absl::Hex(bits & 0xffffffffffffULL, absl::kZeroPad12));
}

absl::Status PublicStoreError(const absl::Status& status,
                              absl::string_view what) {
  switch (status.code()) {
    case absl::StatusCode::kOk:
    case absl::StatusCode::kNotFound:
    case absl::StatusCode::kInvalidArgument:
    case absl::StatusCode::kAlreadyExists:
      return status;
    default:
      break;
  }
  const char* general = "the tool library failed";
  switch (status.code()) {
    case absl::StatusCode::kUnavailable:
    case absl::StatusCode::kDeadlineExceeded:
      general = "the tool library is busy or unreachable; retry later";
      break;
    case absl::StatusCode::kResourceExhausted:
      general = "the tool library is out of space";
      break;
    case absl::StatusCode::kDataLoss:
      general = "the tool library's database is damaged";
      break;
    case absl::StatusCode::kFailedPrecondition:
    case absl::StatusCode::kPermissionDenied:
      general = "the tool library cannot be used as it is";
      break;
    default:
      break;
  }
  const std::string id = NewErrorId();
  LOG(WARNING) << "error " << id << ": " << what << ": "
               << absl::StatusCodeToString(status.code()) << ": "
               << LogText(status.message());
  const absl::StatusCode code =
      status.code() == absl::StatusCode::kDeadlineExceeded
          ? absl::StatusCode::kUnavailable
          : status.code();
  return absl::Status(code, absl::StrCat(general, " (error id ", id,
                                         "; the server's log has the "
                                         "details under it)"));
}

absl::Status CheckName(absl::string_view field, absl::string_view name,
                       bool required) {
  if (name.empty()) {
    if (!required) return absl::OkStatus();
    return absl::InvalidArgumentError(absl::StrCat(field, ": empty"));
  }
  if (name.size() > kMaxNameBytes) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ": ", name.size(), " bytes, over the limit of ", kMaxNameBytes));
  }
  if (!Printable(name, /*allow_tab_newline=*/false)) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ": '", LogText(name),
        "' has a character that is not printable (a control character, "
        "or bytes that are not UTF-8); names are printable text"));
  }
  return absl::OkStatus();
}

absl::Status CheckText(absl::string_view field, absl::string_view text,
                       size_t max_bytes) {
  if (text.size() > max_bytes) {
    return absl::InvalidArgumentError(absl::StrCat(
        field, ": ", text.size(), " bytes, over the limit of ", max_bytes));
  }
  if (!Printable(text, /*allow_tab_newline=*/true)) {
    return absl::InvalidArgumentError(
        absl::StrCat(field,
                     ": has a control character, or bytes that are "
                     "not UTF-8"));
  }
  return absl::OkStatus();
}

}  // namespace tcpcal
