#include "controllers/abb.h"

#include <algorithm>
#include <cctype>
#include <set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "controllers/conventions.h"
#include "controllers/text.h"
#include "solver/rotation.h"

namespace tcpcal {
namespace controllers {
namespace {

// mm and kg to 0.0001; the quaternion to 1e-6 (an angle error below 0.0002
// degree). RAPID's num is a float: 7 significant digits.
constexpr int kMmDecimals = 4;
constexpr int kQuaternionDecimals = 6;

enum class TokenKind { kIdent, kNumber, kString, kPunct, kEnd };

struct Token {
  TokenKind kind = TokenKind::kEnd;
  std::string_view text;
  int line = 0;
};

// RAPID's tokens, comments ('!' to the end of the line) left out.
std::vector<Token> Tokenize(std::string_view text) {
  std::vector<Token> tokens;
  int line = 1;
  size_t i = 0;
  auto is_ident = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  };
  while (i < text.size()) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      ++i;
    } else if (c == ' ' || c == '\t' || c == '\r') {
      ++i;
    } else if (c == '!') {
      while (i < text.size() && text[i] != '\n') ++i;
    } else if (c == '"') {
      size_t end = i + 1;
      while (end < text.size() && text[end] != '"' && text[end] != '\n') ++end;
      tokens.push_back({TokenKind::kString, text.substr(i, end + 1 - i), line});
      i = std::min(end + 1, text.size());
    } else if (std::isdigit(static_cast<unsigned char>(c)) ||
               (c == '.' && i + 1 < text.size() &&
                std::isdigit(static_cast<unsigned char>(text[i + 1])))) {
      size_t end = i;
      while (end < text.size() &&
             (is_ident(text[end]) || text[end] == '.' ||
              ((text[end] == '+' || text[end] == '-') &&
               (text[end - 1] == 'e' || text[end - 1] == 'E')))) {
        ++end;
      }
      tokens.push_back({TokenKind::kNumber, text.substr(i, end - i), line});
      i = end;
    } else if (is_ident(c)) {
      size_t end = i;
      while (end < text.size() && is_ident(text[end])) ++end;
      tokens.push_back({TokenKind::kIdent, text.substr(i, end - i), line});
      i = end;
    } else if (c == ':' && i + 1 < text.size() && text[i + 1] == '=') {
      tokens.push_back({TokenKind::kPunct, text.substr(i, 2), line});
      i += 2;
    } else {
      tokens.push_back({TokenKind::kPunct, text.substr(i, 1), line});
      ++i;
    }
  }
  tokens.push_back({TokenKind::kEnd, {}, line});
  return tokens;
}

bool IsPunct(const Token& t, std::string_view p) {
  return t.kind == TokenKind::kPunct && t.text == p;
}

bool IsIdent(const Token& t, std::string_view word) {
  return t.kind == TokenKind::kIdent && EqualsIgnoreCase(t.text, word);
}

// Words that end a declaration or start another: met inside an aggregate,
// they mean the declaration was cut short.
bool StartsStatement(const Token& t) {
  static const char* const kWords[] = {
      "PERS", "CONST", "VAR",       "TASK",   "LOCAL",   "PROC",
      "FUNC", "TRAP",  "ENDMODULE", "MODULE", "ENDPROC", "RECORD"};
  for (const char* w : kWords) {
    if (IsIdent(t, w)) return true;
  }
  return false;
}

// An aggregate [a, [b, c], ...] or one value (a signed number, a word).
struct Node {
  bool is_list = false;
  std::vector<Node> items;
  std::string value;  // the atom's text, sign included
  int line = 0;
};

struct ParseFailure {
  int line = 0;
  std::string message;
  bool truncated = false;  // stopped at a token that starts a statement
};

class AggregateParser {
 public:
  explicit AggregateParser(const std::vector<Token>& tokens, size_t* pos)
      : tokens_(tokens), pos_(*pos), out_pos_(pos) {}
  ~AggregateParser() { *out_pos_ = pos_; }

  bool Parse(Node* node, ParseFailure* failure) {
    const Token& t = tokens_[pos_];
    node->line = t.line;
    if (t.kind == TokenKind::kEnd || StartsStatement(t)) {
      failure->line = t.line;
      failure->truncated = true;
      return false;
    }
    if (IsPunct(t, "[")) {
      ++pos_;
      node->is_list = true;
      while (true) {
        Node item;
        if (!Parse(&item, failure)) return false;
        node->items.push_back(std::move(item));
        const Token& sep = tokens_[pos_];
        if (IsPunct(sep, ",")) {
          ++pos_;
        } else if (IsPunct(sep, "]")) {
          ++pos_;
          return true;
        } else if (sep.kind == TokenKind::kEnd || StartsStatement(sep) ||
                   IsPunct(sep, ";")) {
          failure->line = sep.line;
          failure->truncated = true;
          return false;
        } else {
          failure->line = sep.line;
          failure->message = absl::StrCat("expected ',' or ']', found '",
                                          Quote(sep.text), "'");
          return false;
        }
      }
    }
    if (IsPunct(t, "]") || IsPunct(t, ",") || IsPunct(t, ";")) {
      failure->line = t.line;
      failure->message =
          absl::StrCat("a value is missing before '", std::string(t.text), "'");
      return false;
    }
    // An atom: an optional sign, then one token.
    std::string value;
    if (IsPunct(t, "-") || IsPunct(t, "+")) {
      value = std::string(t.text);
      ++pos_;
    }
    const Token& atom = tokens_[pos_];
    if (atom.kind == TokenKind::kEnd || atom.kind == TokenKind::kPunct) {
      failure->line = atom.line;
      failure->message =
          absl::StrCat("a value is missing before '", Quote(atom.text), "'");
      return false;
    }
    node->value = value + std::string(atom.text);
    ++pos_;
    return true;
  }

 private:
  const std::vector<Token>& tokens_;
  size_t pos_;
  size_t* out_pos_;
};

class TooldataChecker {
 public:
  explicit TooldataChecker(std::string name) : name_(std::move(name)) {}

  // Numbers of a list of `count` numbers at `path`.
  bool Numbers(const Node& node, const std::string& path,
               const std::vector<std::string>& fields, double* out) {
    if (!List(node, path, fields.size(), "numbers")) return false;
    for (size_t i = 0; i < fields.size(); ++i) {
      if (!Number(node.items[i], path + "." + fields[i], &out[i])) return false;
    }
    return true;
  }

  bool List(const Node& node, const std::string& path, size_t count,
            const char* of) {
    if (!node.is_list || node.items.size() != count) {
      Fail(node.line,
           absl::StrFormat("%s is %s, not a list of %d %s", path,
                           node.is_list
                               ? absl::StrCat("a list of ", node.items.size())
                               : absl::StrCat("'", node.value, "'"),
                           count, of));
      return false;
    }
    return true;
  }

  bool Number(const Node& node, const std::string& path, double* out) {
    if (node.is_list) {
      Fail(node.line, path + " is a list, not a number");
      return false;
    }
    if (!ParseNumber(node.value, out)) {
      Fail(node.line,
           absl::StrCat(path, " is '", Quote(node.value), "', not a number"));
      return false;
    }
    return true;
  }

  void Fail(int line, std::string message) {
    line_ = line;
    message_ = absl::StrCat("tooldata ", name_, ": ", message);
  }

  int line() const { return line_; }
  const std::string& message() const { return message_; }

 private:
  std::string name_;
  int line_ = 0;
  std::string message_;
};

}  // namespace

bool IsRapidReservedWord(std::string_view word) {
  static const std::set<std::string> kReserved = {
      "ALIAS",    "AND",      "BACKWARD",  "CASE",     "CONNECT",   "CONST",
      "DEFAULT",  "DIV",      "DO",        "ELSE",     "ELSEIF",    "ENDFOR",
      "ENDFUNC",  "ENDIF",    "ENDMODULE", "ENDPROC",  "ENDRECORD", "ENDTEST",
      "ENDTRAP",  "ENDWHILE", "ERROR",     "EXIT",     "FALSE",     "FOR",
      "FROM",     "FUNC",     "GOTO",      "IF",       "INOUT",     "LOCAL",
      "MOD",      "MODULE",   "NOSTEPIN",  "NOT",      "NOVIEW",    "OR",
      "PERS",     "PROC",     "RAISE",     "READONLY", "RECORD",    "RETRY",
      "RETURN",   "STEP",     "SYSMODULE", "TASK",     "TEST",      "THEN",
      "TO",       "TRAP",     "TRUE",      "TRYNEXT",  "UNDO",      "VAR",
      "VIEWONLY", "WHILE",    "WITH",      "XOR"};
  return kReserved.count(ToUpper(word)) > 0;
}

absl::StatusOr<std::string> ExportAbb(const std::vector<ToolData>& tools,
                                      const ExportOptions& options) {
  std::string out = "! tcpcal tool data for ABB RAPID (tooldata)";
  if (!options.generated_at.empty()) {
    absl::StrAppend(&out, ", exported ", options.generated_at);
  }
  absl::StrAppend(
      &out,
      "\n! tframe: TCP in the wrist (flange) frame, mm; rotation quaternion "
      "q1..q4, scalar first\n! tload: mass kg, centre of gravity mm, a point "
      "load (axes [1,0,0,0], inertia 0)\n");
  std::set<std::string> names;
  for (size_t i = 0; i < tools.size(); ++i) {
    const ToolData& tool = tools[i];
    if (absl::Status s = CheckFinite(tool, static_cast<int>(i)); !s.ok()) {
      return s;
    }
    const int number = tool.number > 0 ? tool.number : static_cast<int>(i) + 1;
    const std::string name =
        LegalName(Controller::kAbb,
                  tool.name.empty() ? tool.source.tool : tool.name, number);
    const std::string which = absl::StrFormat("tool %d ('%s')", i + 1, name);
    if (!tool.load.has_value()) {
      return absl::InvalidArgumentError(
          which +
          ": ABB controllers refuse a tool without load data; give its mass "
          "(--mass KG) and centre of gravity in the flange frame (--cog "
          "X,Y,Z, mm)");
    }
    if (!(tool.load->mass_kg > 0.0)) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s: mass %g kg: ABB controllers refuse a tool mass of 0 or less; "
          "give the tool's mass in kg (--mass KG)",
          which, tool.load->mass_kg));
    }
    if (!names.insert(ToUpper(name)).second) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s: an earlier tool has the same RAPID name (names are "
          "case-insensitive); give each tool its own name (--name)",
          which));
    }
    absl::StrAppend(&out, "! ", name, ": ",
                    CommentSafe(ProvenanceText(tool.source), ""), "\n");
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    if (tool.orientation_taught) {
      q = CanonicalQuaternion(tool.flange_from_tool.toRotationMatrix());
    } else {
      absl::StrAppend(&out,
                      "! orientation not calibrated: the rotation is the "
                      "flange's [1,0,0,0]\n");
    }
    const auto mm = [](double v) { return FormatShort(v, kMmDecimals); };
    const auto qc = [](double v) {
      return FormatShort(v, kQuaternionDecimals);
    };
    absl::StrAppend(&out, "PERS tooldata ", name, ":=[TRUE,[[",
                    mm(tool.tcp_mm.x()), ",", mm(tool.tcp_mm.y()), ",",
                    mm(tool.tcp_mm.z()), "],[", qc(q.w()), ",", qc(q.x()), ",",
                    qc(q.y()), ",", qc(q.z()), "]],[", mm(tool.load->mass_kg),
                    ",[", mm(tool.load->cog_mm.x()), ",",
                    mm(tool.load->cog_mm.y()), ",", mm(tool.load->cog_mm.z()),
                    "],[1,0,0,0],0,0,0]];\n");
  }
  return out;
}

ImportResult ImportAbb(std::string_view text, std::string_view file_name) {
  ImportResult result;
  const std::vector<Token> tokens = Tokenize(text);
  const std::string file(file_name);
  auto error = [&](int line, std::string message) {
    result.errors.push_back({file, line, std::move(message)});
  };
  // Skips to just after the next ';' (or to a token that starts a statement).
  auto resync = [&](size_t* pos) {
    while (tokens[*pos].kind != TokenKind::kEnd) {
      if (IsPunct(tokens[*pos], ";")) {
        ++*pos;
        return;
      }
      if (StartsStatement(tokens[*pos])) return;
      ++*pos;
    }
  };
  int count = 0;
  size_t pos = 0;
  while (tokens[pos].kind != TokenKind::kEnd) {
    // A declaration: [TASK|LOCAL] PERS|CONST|VAR tooldata NAME := VALUE ;
    if (!(IsIdent(tokens[pos], "tooldata") && pos > 0 &&
          (IsIdent(tokens[pos - 1], "PERS") ||
           IsIdent(tokens[pos - 1], "CONST") ||
           IsIdent(tokens[pos - 1], "VAR")))) {
      ++pos;
      continue;
    }
    const int decl_line = tokens[pos - 1].line;
    ++pos;
    const Token& name_token = tokens[pos];
    if (name_token.kind != TokenKind::kIdent) {
      // A routine's parameter ("PERS tooldata" without a name) or garbage.
      continue;
    }
    const std::string name(name_token.text);
    ++pos;
    if (IsPunct(tokens[pos], "{")) {
      error(decl_line, absl::StrCat("tooldata ", name,
                                    ": arrays of tooldata are not read; "
                                    "declare each tool on its own"));
      resync(&pos);
      continue;
    }
    if (IsPunct(tokens[pos], ";")) {
      result.skipped.push_back(
          {file, decl_line,
           absl::StrCat("tooldata ", name, ": declared without a value")});
      ++pos;
      continue;
    }
    if (!IsPunct(tokens[pos], ":=")) continue;  // a parameter list, etc.
    ++pos;
    Node value;
    ParseFailure failure;
    bool parsed;
    {
      AggregateParser parser(tokens, &pos);
      parsed = parser.Parse(&value, &failure);
    }
    if (!parsed) {
      if (failure.truncated) {
        error(decl_line,
              absl::StrCat("tooldata ", name,
                           ": the declaration is truncated: it ends (line ",
                           failure.line, ") before its closing ']' and ';'"));
      } else {
        error(failure.line,
              absl::StrCat("tooldata ", name, ": ", failure.message));
      }
      resync(&pos);
      continue;
    }
    if (!IsPunct(tokens[pos], ";")) {
      error(tokens[pos].line,
            absl::StrCat("tooldata ", name,
                         ": expected ';' after the value, found '",
                         Quote(tokens[pos].text), "'"));
      resync(&pos);
      continue;
    }
    ++pos;
    // [robhold, [[x,y,z],[q1..q4]], [mass,[cx,cy,cz],[a1..a4],ix,iy,iz]]
    TooldataChecker check(name);
    double trans[3], rot[4], mass, cog[3], aom[4], inertia[3];
    bool ok =
        check.List(value, "the value", 3, "parts (robhold, tframe, tload)");
    bool robhold = true;
    if (ok) {
      const Node& hold = value.items[0];
      if (!hold.is_list && EqualsIgnoreCase(hold.value, "TRUE")) {
        robhold = true;
      } else if (!hold.is_list && EqualsIgnoreCase(hold.value, "FALSE")) {
        robhold = false;
      } else {
        check.Fail(hold.line, absl::StrCat("robhold is '", Quote(hold.value),
                                           "', not TRUE or FALSE"));
        ok = false;
      }
    }
    ok = ok && check.List(value.items[1], "tframe", 2, "parts (trans, rot)") &&
         check.Numbers(value.items[1].items[0], "tframe.trans", {"x", "y", "z"},
                       trans) &&
         check.Numbers(value.items[1].items[1], "tframe.rot",
                       {"q1", "q2", "q3", "q4"}, rot) &&
         check.List(value.items[2], "tload", 6,
                    "parts (mass, cog, aom, ix, iy, iz)") &&
         check.Number(value.items[2].items[0], "tload.mass", &mass) &&
         check.Numbers(value.items[2].items[1], "tload.cog", {"x", "y", "z"},
                       cog) &&
         check.Numbers(value.items[2].items[2], "tload.aom",
                       {"q1", "q2", "q3", "q4"}, aom) &&
         check.Number(value.items[2].items[3], "tload.ix", &inertia[0]) &&
         check.Number(value.items[2].items[4], "tload.iy", &inertia[1]) &&
         check.Number(value.items[2].items[5], "tload.iz", &inertia[2]);
    Eigen::Matrix3d rotation;
    std::string rotation_error;
    if (ok && !RotationFromQuaternion(rot[0], rot[1], rot[2], rot[3], &rotation,
                                      &rotation_error)) {
      check.Fail(value.items[1].items[1].line, "tframe.rot: " + rotation_error);
      ok = false;
    }
    if (!ok) {
      error(check.line(), check.message());
      continue;
    }
    ++count;
    if (!robhold) {
      result.skipped.push_back(
          {file, decl_line,
           absl::StrCat("tooldata ", name,
                        ": a stationary tool (robhold FALSE): its tframe is "
                        "in world coordinates, not a TCP in the flange "
                        "frame")});
      continue;
    }
    const bool identity = rotation.isIdentity(1e-12);
    if (trans[0] == 0.0 && trans[1] == 0.0 && trans[2] == 0.0 && identity) {
      result.skipped.push_back(
          {file, decl_line,
           absl::StrCat("tooldata ", name,
                        ": the flange itself (tframe all zero, as tool0)")});
      continue;
    }
    ToolData tool;
    tool.number = count;
    tool.name = name;
    tool.tcp_mm = Eigen::Vector3d(trans[0], trans[1], trans[2]);
    tool.flange_from_tool = Eigen::Quaterniond(rotation).normalized();
    tool.orientation_taught = !identity;
    Load load;
    load.mass_kg = mass;
    load.cog_mm = Eigen::Vector3d(cog[0], cog[1], cog[2]);
    tool.load = load;
    if (!FiniteFrame(tool)) {
      error(decl_line, absl::StrCat("tooldata ", name,
                                    ": the frame is not finite (a value is too "
                                    "large to be a tool frame)"));
      continue;
    }
    tool.source.log_file = absl::StrCat(std::string(file_name), ":", decl_line);
    result.tools.push_back(std::move(tool));
  }
  return result;
}

}  // namespace controllers
}  // namespace tcpcal
