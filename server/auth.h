// Who may call what: the bearer tokens of --auth-tokens, the role each of
// the service's RPCs needs, and the one check of a caller against it. No
// gRPC here, so that another front end (the HTTP one) calls the same check
// with its own request's header and peer certificate.
//
// The tokens file: one token a line, `TOKEN ROLE NAME`, blank lines and
// lines starting with '#' ignored. TOKEN is at least 16 printable ASCII
// characters without blanks, ROLE one of reader, operator, admin, NAME the
// rest of the line (who the token is for: it becomes a saved record's
// saved_by). The file must not be readable by others than its owner (mode &
// 077 == 0): it holds every credential of the library.
//
// The roles, each including the ones below it:
//   reader    solves (Calibrate, CalibrateBatch without saves) and reads
//   operator  also saves (SaveTool, Calibrate with a save) and imports
//   admin     also deletes, saves robot models, and sets drift limits looser
//             than the server's own
//
// Without a tokens file every caller is admin (the loopback development
// server); with one, every call needs a known token.
#ifndef TCPCAL_SERVER_AUTH_H_
#define TCPCAL_SERVER_AUTH_H_

#include <string>
#include <unordered_map>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace tcpcal {

enum class Role { kReader = 1, kOperator = 2, kAdmin = 3 };

// "reader", "operator", "admin".
const char* RoleName(Role role);

// The service's RPCs, for what is decided per RPC before its work.
enum class Rpc {
  kCalibrate,
  kCalibrateBatch,
  kSaveTool,
  kGetTool,
  kListTools,
  kToolHistory,
  kDeleteTool,
  kSaveRobotModel,
  kGetRobotModel,
  kListRobotModels,
  kRobotModelHistory,
  kDeleteRobotModel,
  kEcho,
  kEchoBatch,
};

// "SaveTool", ... for messages and logs.
const char* RpcName(Rpc rpc);

// The role an RPC needs to be admitted at all. A Calibrate or CalibrateBatch
// request that saves needs kOperator besides (checked once it is parsed),
// and a save with a drift limit looser than the server's kAdmin.
Role RequiredRole(Rpc rpc);

// Who is calling, once admitted.
struct Caller {
  Role role = Role::kAdmin;
  // The token's NAME, else the verified client certificate's subject, else
  // empty: what a record this caller saves keeps as saved_by.
  std::string name;
};

// The parsed tokens file.
class TokenTable {
 public:
  // Parses the text of a tokens file; errors name file_name, the line and
  // what is wrong (never the token itself).
  static absl::StatusOr<TokenTable> Parse(absl::string_view text,
                                          absl::string_view file_name);
  // Reads and parses path; refuses a file others can read or write.
  static absl::StatusOr<TokenTable> ReadFile(const std::string& path);

  // The caller a token stands for, or null.
  const Caller* Find(absl::string_view token) const;
  size_t size() const { return tokens_.size(); }

 private:
  std::unordered_map<std::string, Caller> tokens_;
};

// "Bearer TOKEN" -> "TOKEN" (the scheme's case ignored, blanks around the
// token trimmed); empty for anything else.
absl::string_view BearerToken(absl::string_view authorization);

class Authenticator {
 public:
  // No tokens: every caller is admin.
  Authenticator() = default;
  explicit Authenticator(TokenTable tokens)
      : tokens_(std::move(tokens)), enabled_(true) {}

  bool enabled() const { return enabled_; }

  // Whether a call may do what needs role `needed` (what: the RPC or action,
  // for the message). authorization: the request's authorization header
  // ("Bearer TOKEN"), empty when absent; certificate_subject: the verified
  // client certificate's subject, empty without one. UNAUTHENTICATED
  // without a known token, PERMISSION_DENIED for a token below the role;
  // both name the role needed. On success *caller (optional) says who.
  absl::Status Check(absl::string_view authorization,
                     absl::string_view certificate_subject, Role needed,
                     absl::string_view what, Caller* caller) const;

  // PERMISSION_DENIED naming what and the role it needs unless caller has
  // it (for the checks after admission: a save, a looser drift limit).
  static absl::Status Allow(const Caller& caller, Role needed,
                            absl::string_view what);

 private:
  TokenTable tokens_;
  bool enabled_ = false;
};

}  // namespace tcpcal

#endif  // TCPCAL_SERVER_AUTH_H_
