#include "server/auth.h"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/escaping.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"

namespace tcpcal {
namespace {

constexpr size_t kMinTokenLength = 16;

bool ParseRole(absl::string_view text, Role* role) {
  if (text == "reader") {
    *role = Role::kReader;
  } else if (text == "operator") {
    *role = Role::kOperator;
  } else if (text == "admin") {
    *role = Role::kAdmin;
  } else {
    return false;
  }
  return true;
}

absl::string_view Describe(const Caller& caller) {
  return caller.name.empty() ? absl::string_view("(unnamed)")
                             : absl::string_view(caller.name);
}

}  // namespace

const char* RoleName(Role role) {
  switch (role) {
    case Role::kReader:
      return "reader";
    case Role::kOperator:
      return "operator";
    case Role::kAdmin:
      return "admin";
  }
  return "?";
}

const char* RpcName(Rpc rpc) {
  switch (rpc) {
    case Rpc::kCalibrate:
      return "Calibrate";
    case Rpc::kCalibrateBatch:
      return "CalibrateBatch";
    case Rpc::kSaveTool:
      return "SaveTool";
    case Rpc::kGetTool:
      return "GetTool";
    case Rpc::kListTools:
      return "ListTools";
    case Rpc::kToolHistory:
      return "ToolHistory";
    case Rpc::kDeleteTool:
      return "DeleteTool";
    case Rpc::kSaveRobotModel:
      return "SaveRobotModel";
    case Rpc::kGetRobotModel:
      return "GetRobotModel";
    case Rpc::kListRobotModels:
      return "ListRobotModels";
    case Rpc::kRobotModelHistory:
      return "RobotModelHistory";
    case Rpc::kDeleteRobotModel:
      return "DeleteRobotModel";
    case Rpc::kEcho:
      return "Echo";
    case Rpc::kEchoBatch:
      return "EchoBatch";
  }
  return "?";
}

Role RequiredRole(Rpc rpc) {
  switch (rpc) {
    case Rpc::kSaveTool:
      return Role::kOperator;
    case Rpc::kDeleteTool:
    case Rpc::kSaveRobotModel:
    case Rpc::kDeleteRobotModel:
      return Role::kAdmin;
    case Rpc::kCalibrate:
    case Rpc::kCalibrateBatch:
    case Rpc::kGetTool:
    case Rpc::kListTools:
    case Rpc::kToolHistory:
    case Rpc::kGetRobotModel:
    case Rpc::kListRobotModels:
    case Rpc::kRobotModelHistory:
    case Rpc::kEcho:
    case Rpc::kEchoBatch:
      return Role::kReader;
  }
  return Role::kAdmin;
}

absl::StatusOr<TokenTable> TokenTable::Parse(absl::string_view text,
                                             absl::string_view file_name) {
  TokenTable table;
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    line = absl::StripAsciiWhitespace(line);
    if (line.empty() || line.front() == '#') continue;
    const std::string where = absl::StrCat(file_name, ":", line_number, ": ");
    std::vector<absl::string_view> words = absl::StrSplit(
        line, absl::MaxSplits(absl::ByAnyChar(" \t"), 2), absl::SkipEmpty());
    if (words.size() < 3) {
      return absl::InvalidArgumentError(absl::StrCat(
          where, "expected TOKEN ROLE NAME (", words.size(), " fields)"));
    }
    const absl::string_view token = words[0];
    if (token.size() < kMinTokenLength) {
      return absl::InvalidArgumentError(absl::StrCat(
          where, "the token is ", token.size(), " characters, at least ",
          kMinTokenLength, " are needed (e.g. from `openssl rand -hex 32`)"));
    }
    for (const char c : token) {
      if (c < 0x21 || c > 0x7e) {
        return absl::InvalidArgumentError(absl::StrCat(
            where, "the token has a character that is not printable ASCII"));
      }
    }
    Caller caller;
    if (!ParseRole(words[1], &caller.role)) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, "role '", absl::CHexEscape(words[1]),
                       "' is none of reader, operator, admin"));
    }
    caller.name = std::string(absl::StripAsciiWhitespace(words[2]));
    if (!table.tokens_.emplace(std::string(token), std::move(caller)).second) {
      return absl::InvalidArgumentError(
          absl::StrCat(where, "the same token as an earlier line"));
    }
  }
  if (table.tokens_.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(file_name,
                     ": no tokens (lines of TOKEN ROLE NAME); an empty file "
                     "would lock every caller out"));
  }
  return table;
}

absl::StatusOr<TokenTable> TokenTable::ReadFile(const std::string& path) {
  struct stat st;
  if (stat(path.c_str(), &st) != 0) {
    return absl::NotFoundError(
        absl::StrCat("--auth-tokens ", path, ": ", std::strerror(errno)));
  }
  if (!S_ISREG(st.st_mode)) {
    return absl::InvalidArgumentError(
        absl::StrCat("--auth-tokens ", path, ": not a regular file"));
  }
  if ((st.st_mode & 077) != 0) {
    return absl::PermissionDeniedError(absl::StrFormat(
        "--auth-tokens %s: mode %04o lets other users read or change the "
        "tokens; make it readable by its owner only: chmod 600 %s",
        path, st.st_mode & 07777, path));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return absl::PermissionDeniedError(
        absl::StrCat("--auth-tokens ", path, ": cannot read it"));
  }
  std::ostringstream text;
  text << in.rdbuf();
  return Parse(text.str(), path);
}

const Caller* TokenTable::Find(absl::string_view token) const {
  // Heterogeneous lookup is C++20; a std::string of a token is one small
  // allocation (or none, up to 15 characters) per call.
  auto it = tokens_.find(std::string(token));
  return it == tokens_.end() ? nullptr : &it->second;
}

absl::string_view BearerToken(absl::string_view authorization) {
  authorization = absl::StripAsciiWhitespace(authorization);
  constexpr absl::string_view kScheme = "bearer ";
  if (authorization.size() <= kScheme.size() ||
      !absl::EqualsIgnoreCase(authorization.substr(0, kScheme.size()),
                              kScheme)) {
    return {};
  }
  return absl::StripAsciiWhitespace(authorization.substr(kScheme.size()));
}

absl::Status Authenticator::Check(absl::string_view authorization,
                                  absl::string_view certificate_subject,
                                  Role needed, absl::string_view what,
                                  Caller* caller) const {
  if (!enabled_) {
    if (caller != nullptr) {
      caller->role = Role::kAdmin;
      caller->name = std::string(certificate_subject);
    }
    return absl::OkStatus();
  }
  const absl::string_view token = BearerToken(authorization);
  if (token.empty()) {
    return absl::UnauthenticatedError(absl::StrCat(
        what, " needs a bearer token of role ", RoleName(needed),
        " or above (metadata 'authorization: Bearer TOKEN'; tcpcal "
        "--token-file FILE or TCPCAL_TOKEN)"));
  }
  const Caller* found = tokens_.Find(token);
  if (found == nullptr) {
    return absl::UnauthenticatedError(
        absl::StrCat(what, ": the bearer token is not one this server knows; ",
                     what, " needs role ", RoleName(needed), " or above"));
  }
  if (absl::Status allowed = Allow(*found, needed, what); !allowed.ok()) {
    return allowed;
  }
  if (caller != nullptr) *caller = *found;
  return absl::OkStatus();
}

absl::Status Authenticator::Allow(const Caller& caller, Role needed,
                                  absl::string_view what) {
  if (static_cast<int>(caller.role) >= static_cast<int>(needed)) {
    return absl::OkStatus();
  }
  return absl::PermissionDeniedError(
      absl::StrCat(what, " needs role ", RoleName(needed), "; the token of '",
                   Describe(caller), "' has role ", RoleName(caller.role)));
}

}  // namespace tcpcal
