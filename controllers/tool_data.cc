#include "controllers/tool_data.h"

#include <cctype>
#include <fstream>
#include <sstream>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "controllers/abb.h"
#include "controllers/fanuc.h"
#include "controllers/kuka.h"
#include "controllers/text.h"
#include "controllers/ur.h"

namespace tcpcal {
namespace controllers {
namespace {

// `name` with every run of characters that `legal` refuses replaced by one
// '_', trimmed, cut to max_length.
template <typename Legal>
std::string Legalize(std::string_view name, Legal legal, size_t max_length) {
  std::string out;
  bool replaced = false;
  for (char c : Trim(name)) {
    if (legal(static_cast<unsigned char>(c))) {
      out += c;
      replaced = false;
    } else if (!replaced) {
      out += '_';
      replaced = true;
    }
  }
  if (out.size() > max_length) out.resize(max_length);
  return std::string(Trim(out));
}

bool IsWordChar(unsigned char c) {
  return c < 0x80 && (std::isalnum(c) || c == '_');
}

bool IsPrintableAscii(unsigned char c) { return c >= 0x20 && c < 0x7f; }

// Empty, or only the '_' of replaced characters and blanks.
bool NothingLegal(const std::string& name) {
  return name.find_first_not_of("_ ") == std::string::npos;
}

}  // namespace

const char* ControllerName(Controller controller) {
  switch (controller) {
    case Controller::kKuka:
      return "kuka";
    case Controller::kAbb:
      return "abb";
    case Controller::kFanuc:
      return "fanuc";
    case Controller::kUr:
      return "ur";
  }
  return "?";
}

std::optional<Controller> ControllerFromName(std::string_view name) {
  for (Controller c : {Controller::kKuka, Controller::kAbb, Controller::kFanuc,
                       Controller::kUr}) {
    if (EqualsIgnoreCase(name, ControllerName(c))) return c;
  }
  return std::nullopt;
}

std::string ControllerNames() { return "kuka, abb, fanuc, ur"; }

std::string LegalName(Controller controller, std::string_view name,
                      int number) {
  std::string legal;
  switch (controller) {
    case Controller::kKuka:
      legal = Legalize(
          name, [](unsigned char c) { return IsPrintableAscii(c) && c != '"'; },
          kKukaNameLength);
      break;
    case Controller::kAbb:
      legal = Legalize(name, IsWordChar, kAbbNameLength);
      if (NothingLegal(legal)) break;
      if (!std::isalpha(static_cast<unsigned char>(legal[0]))) {
        legal = ("t" + legal).substr(0, kAbbNameLength);
      }
      // Reserved words, and the predefined tool0, wobj0 and load0 that a
      // declaration of the same name would clash with.
      if (IsRapidReservedWord(legal) || EqualsIgnoreCase(legal, "tool0") ||
          EqualsIgnoreCase(legal, "wobj0") ||
          EqualsIgnoreCase(legal, "load0")) {
        legal += "_t";
      }
      break;
    case Controller::kFanuc:
      legal = Legalize(
          name,
          [](unsigned char c) {
            return IsPrintableAscii(c) && c != ';' && c != '!';
          },
          kFanucNameLength);
      break;
    case Controller::kUr:
      legal = Legalize(name, IsWordChar, kUrNameLength);
      if (NothingLegal(legal)) break;
      if (!std::isalpha(static_cast<unsigned char>(legal[0]))) {
        legal = ("tcp" + legal).substr(0, kUrNameLength);
      }
      break;
  }
  // Nothing legal left: a name from the number.
  if (NothingLegal(legal)) {
    legal = absl::StrCat("tool", number);
  }
  return legal;
}

std::string ImportIssue::ToString() const {
  return absl::StrCat(file, ":", line, ": ", message);
}

absl::StatusOr<std::string> Export(Controller controller,
                                   const std::vector<ToolData>& tools,
                                   const ExportOptions& options) {
  if (tools.empty()) {
    return absl::InvalidArgumentError("no tools to export");
  }
  switch (controller) {
    case Controller::kKuka:
      return ExportKuka(tools, options);
    case Controller::kAbb:
      return ExportAbb(tools, options);
    case Controller::kFanuc:
      return ExportFanuc(tools, options);
    case Controller::kUr:
      return ExportUr(tools, options);
  }
  return absl::InvalidArgumentError("unknown controller");
}

ImportResult Import(Controller controller, std::string_view text,
                    std::string_view file_name) {
  switch (controller) {
    case Controller::kKuka:
      return ImportKuka(text, file_name);
    case Controller::kAbb:
      return ImportAbb(text, file_name);
    case Controller::kFanuc:
      return ImportFanuc(text, file_name);
    case Controller::kUr:
      return ImportUr(text, file_name);
  }
  return {};
}

absl::StatusOr<ImportResult> ImportFile(Controller controller,
                                        const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return absl::NotFoundError(
        absl::StrCat(path, ": cannot be opened; check the path"));
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) {
    return absl::DataLossError(absl::StrCat(path, ": read failed"));
  }
  // Issues name the file as given.
  return Import(controller, text.str(), path);
}

}  // namespace controllers
}  // namespace tcpcal
