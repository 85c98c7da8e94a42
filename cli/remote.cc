#include "cli/remote.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <optional>
#include <set>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/time.h"
#include "cli/controller_io.h"
#include "cli/library_output.h"
#include "cli/output.h"
#include "cli/solve.h"
#include "cli/table.h"
#include "client/client.h"
#include "io/robot_model_file.h"

namespace tcpcal::cli {
namespace {

// What a failed call tells the user: one sentence with the server's
// address and what to check when it could not be reached or did not answer
// in time, instead of gRPC's words for it; the server's own message
// otherwise (it names what was wrong).
std::string CallError(const absl::Status& status, const std::string& address,
                      double timeout_s) {
  // The server's own UNAVAILABLE (its tool library busy or down) carries
  // an error id; it says what happened, not the transport.
  if (status.code() == absl::StatusCode::kUnavailable &&
      status.message().find("(error id ") != absl::string_view::npos) {
    return std::string(status.message());
  }
  switch (status.code()) {
    case absl::StatusCode::kUnavailable: {
      // HOST:PORT or [IPV6]:PORT (WithDefaultPort), several of them
      // separated by commas; target URIs as given.
      const size_t colon = address.rfind(':');
      const bool host_port = colon != std::string::npos &&
                             address.find('/') == std::string::npos &&
                             address.compare(0, 5, "unix:") != 0;
      if (address.find(',') != std::string::npos) {
        return absl::StrCat(
            "cannot reach any of the tcpcal-servers at ", address,
            ": check that they are running and listening on those ports "
            "(tcpcal-server --listen), that the host names are right, and "
            "that no firewall blocks the ports");
      }
      if (!host_port) {
        return absl::StrCat("cannot reach tcpcal-server at ", address,
                            ": check that it is running and listening there");
      }
      const std::string host = address.substr(0, colon);
      const std::string port = address.substr(colon + 1);
      return absl::StrCat(
          "cannot reach tcpcal-server at ", address,
          ": check that it is running on ", host, " and listening on port ",
          port,
          " (tcpcal-server --listen; its default 127.0.0.1:", kDefaultPort,
          " serves this machine only, 0.0.0.0:", port,
          " with TLS serves others), that the host name is right, and that no "
          "firewall "
          "blocks the port");
    }
    case absl::StatusCode::kDeadlineExceeded:
      return absl::StrCat(
          "tcpcal-server at ", address, " did not answer within ",
          timeout_s > 0.0 ? absl::StrCat(timeout_s, " s")
                          : std::string("the time allowed"),
          ": it may be overloaded or stuck, or the address may not be a "
          "tcpcal-server; check it, or give more time with --timeout S");
    default:
      return std::string(status.message());
  }
}

// Reports a failed library call; the exit code: 1 for an unknown tool or
// model or one the server refuses, 3 for a server that failed the call.
int Fail(const absl::Status& status, const LibraryFlags& flags,
         std::ostream& err, const char* command = "tools") {
  err << "tcpcal " << command << ": "
      << CallError(status, flags.server, flags.timeout_s) << "\n";
  return status.code() == absl::StatusCode::kNotFound ||
                 status.code() == absl::StatusCode::kInvalidArgument
             ? kExitNotOk
             : kExitUnavailable;
}

// The client's options for address with the TLS files and the token of
// connection; an unreadable file, or a token file or TCPCAL_TOKEN that
// holds no token, is an error naming it (exit 2, before any call).
absl::StatusOr<ClientOptions> ConnectionOptions(
    const std::string& address, const ConnectionFlags& connection) {
  ClientOptions options;
  options.address = address;
  const std::pair<const char*, const std::string*> files[] = {
      {"--tls-ca", &connection.tls_ca},
      {"--tls-cert", &connection.tls_cert},
      {"--tls-key", &connection.tls_key}};
  for (const auto& [flag, path] : files) {
    if (path->empty()) continue;
    if (!std::ifstream(*path).good()) {
      return absl::NotFoundError(absl::StrCat(flag, " ", *path,
                                              ": cannot read the file (",
                                              std::strerror(errno), ")"));
    }
  }
  options.tls_ca_file = connection.tls_ca;
  options.tls_cert_file = connection.tls_cert;
  options.tls_key_file = connection.tls_key;
  absl::StatusOr<std::string> token = ReadToken(connection.token_file);
  if (!token.ok()) return token.status();
  options.token = *std::move(token);
  return options;
}

absl::StatusOr<Client> MakeClient(const LibraryFlags& flags) {
  absl::StatusOr<ClientOptions> options =
      ConnectionOptions(flags.server, flags.connection);
  if (!options.ok()) return options.status();
  options->timeout = std::chrono::milliseconds(
      static_cast<int64_t>(std::ceil(flags.timeout_s * 1000.0)));
  return Client(*std::move(options));
}

// The saves of a run on stderr, in problem order: every drift over the
// limit and every result not saved, with why (always, even with --quiet);
// for up to kSaveLines saves one line each with the revision and drift; for
// more, a count. Then, when some were not saved, how many.
constexpr int kSaveLines = 10;

struct SaveSummary {
  int asked = 0;
  int not_saved = 0;
  // Of those, the ones the tool library failed (error_code set): the
  // server's failure, not the result's.
  int failed = 0;
};

SaveSummary ReportSaves(
    const v1::BatchResponse& response,
    const std::vector<std::optional<v1::SaveOutcome>>& saves, bool quiet,
    std::ostream& err) {
  SaveSummary summary;
  for (const auto& save : saves) {
    if (!save.has_value()) continue;
    ++summary.asked;
    if (!save->saved()) {
      ++summary.not_saved;
      summary.failed += save->error_code() != 0;
    }
  }
  const bool each = summary.asked <= kSaveLines;
  for (size_t i = 0; i < saves.size(); ++i) {
    if (!saves[i]) continue;
    const v1::SaveOutcome& save = *saves[i];
    const v1::Result& result = response.results(i);
    const std::string who = absl::StrCat(result.robot(), "/", result.tool());
    const v1::Drift& drift = save.record().drift();
    if (save.saved() && drift.exceeds_limit()) {
      err << "tcpcal: warning: " << who << " moved " << DriftText(drift)
          << ", over the drift limit (" << Fixed(drift.limit_mm(), 3) << " mm, "
          << Fixed(drift.limit_sigmas(), 1)
          << " sigma): a bent or crashed tool?\n";
    }
    if (!save.saved()) {
      err << "tcpcal: " << who << ": " << save.reason() << "\n";
    } else if (each && !quiet) {
      err << "tcpcal: " << who << ": saved revision "
          << save.record().revision();
      if (drift.has_previous()) err << ", drift " << DriftText(drift);
      err << "\n";
    }
  }
  if (summary.not_saved > 0) {
    err << "tcpcal solve: " << summary.not_saved << " of " << summary.asked
        << (summary.asked == 1 ? " result" : " results") << " not saved";
    if (summary.failed > 0) {
      err << " (" << summary.failed
          << " because the tool library failed: run again later; "
             "--request-id makes that safe)";
    }
    err << "\n";
  } else if (!quiet && !each) {
    err << "tcpcal: saved " << summary.asked - summary.not_saved << " of "
        << summary.asked << " results\n";
  }
  return summary;
}

// Solves on tcpcal-server through one CalibrateBatch stream. Problems with
// bad rows are answered here, as the local solve does; the others go to the
// server and their results land at their problem's place.
absl::Status SolveRemote(const SolveFlags& flags, ClientOptions options,
                         const SolveInput& input, Progress& progress,
                         v1::BatchResponse* response, SaveSummary* saved,
                         std::ostream& err) {
  std::vector<v1::CalibrateRequest> requests;
  std::vector<int> slot;
  for (size_t i = 0; i < input.problems.size(); ++i) {
    if (!input.row_errors[i].empty()) {
      *response->mutable_results(i) =
          InvalidInputResult(input.problems[i], input.row_errors[i]);
      continue;
    }
    v1::CalibrateRequest& request = requests.emplace_back();
    *request.mutable_problem() = input.problems[i];
    if (flags.save) {
      v1::SaveRequest* save = request.mutable_save();
      save->set_save(true);
      save->set_max_rms_mm(flags.max_rms_mm);
      save->set_max_residual_mm(flags.max_residual_mm);
      save->set_note(flags.note);
      // One run saves each tool once (RunSolve checks), so one id serves
      // every problem: it names the save of that tool.
      request.set_request_id(flags.request_id);
    }
    slot.push_back(static_cast<int>(i));
  }
  if (requests.empty()) return absl::OkStatus();
  Client client(std::move(options));
  StreamOptions stream;
  if (flags.timeout_s > 0.0) {
    stream.timeout = std::chrono::milliseconds(
        static_cast<int64_t>(std::ceil(flags.timeout_s * 1000.0)));
  }
  const int total = static_cast<int>(requests.size());
  int done = 0;
  std::vector<std::optional<v1::SaveOutcome>> saves(input.problems.size());
  absl::Status status = client.CalibrateBatch(
      requests,
      [&](int64_t index, v1::CalibrateResponse&& answer) {
        if (index < 0 || index >= total) return;
        v1::Result* result = response->mutable_results(slot[index]);
        *result = std::move(*answer.mutable_result());
        if (answer.has_save()) {
          saves[slot[index]] = std::move(*answer.mutable_save());
        }
        progress.Update(++done, total);
      },
      stream);
  if (flags.save) *saved = ReportSaves(*response, saves, flags.quiet, err);
  return status;
}

int RunSolve(const SolveFlags& flags, std::ostream& out, std::ostream& err) {
  if (flags.cad_tcp.size() == 3 && !flags.files.empty()) {
    err << "tcpcal solve: note: --cad-tcp without SIGMA is taken as given; "
           "the poses of the logs are not used\n";
  }
  if (flags.cad_frame.size() == 6 && !flags.files.empty()) {
    err << "tcpcal solve: note: --cad-frame without the sigmas is taken as "
           "given; the poses of the logs are not used\n";
  }
  const SolveInput input = ReadProblems(flags, err);
  if (!flags.request_id.empty()) {
    // A request id names one save of a tool: two problems of one tool
    // would make the second save a "retry" of the first.
    std::set<std::pair<std::string, std::string>> tools;
    for (size_t i = 0; i < input.problems.size(); ++i) {
      if (!input.row_errors[i].empty()) continue;
      const v1::Problem& p = input.problems[i];
      if (!tools.insert({p.robot(), p.tool()}).second) {
        err << "tcpcal solve: --request-id: two problems save tool '"
            << p.tool() << "' of robot '" << p.robot()
            << "', and one request id names one save of a tool; save them "
               "in separate runs\n";
        return kExitRefused;
      }
    }
  }
  v1::BatchResponse response;
  for (size_t i = 0; i < input.problems.size(); ++i) response.add_results();
  absl::StatusOr<ClientOptions> options =
      ConnectionOptions(flags.server, flags.connection);
  if (!options.ok()) {
    err << "tcpcal solve: " << options.status().message() << "\n";
    return kExitRefused;
  }
  Progress progress(err, !flags.quiet);
  SaveSummary saved;
  const absl::Status status = SolveRemote(flags, *std::move(options), input,
                                          progress, &response, &saved, err);
  if (!status.ok()) {
    err << "tcpcal solve: " << CallError(status, flags.server, flags.timeout_s)
        << "\n";
    return kExitUnavailable;
  }
  const int printed = PrintResults(flags, response, input.refused, out);
  // A save that did not happen fails the run: the tool library still has
  // the old TCP.
  if (saved.failed > 0) return std::max(printed, kExitUnavailable);
  if (saved.not_saved > 0) return std::max(printed, kExitNotOk);
  return printed;
}

int RunModels(Command command, const LibraryFlags& flags, std::ostream& out,
              std::ostream& err) {
  absl::StatusOr<Client> made = MakeClient(flags);
  if (!made.ok()) {
    err << "tcpcal models: " << made.status().message() << "\n";
    return kExitRefused;
  }
  Client& client = *made;
  if (command == Command::kModelsList || command == Command::kModelsHistory) {
    absl::StatusOr<std::vector<v1::RobotModelRecord>> records =
        command == Command::kModelsList ? client.ListRobotModels()
                                        : client.RobotModelHistory(flags.name);
    if (!records.ok()) return Fail(records.status(), flags, err, "models");
    if (flags.json) {
      if (command == Command::kModelsList) {
        v1::ListRobotModelsResponse response;
        for (const auto& r : *records) *response.add_models() = r;
        out << ToJson(response);
      } else {
        v1::RobotModelHistoryResponse response;
        for (const auto& r : *records) *response.add_records() = r;
        out << ToJson(response);
      }
    } else if (records->empty()) {
      out << "no robot models in the library\n";
    } else {
      out << ModelTable(*records);
    }
    return kExitOk;
  }
  absl::StatusOr<v1::RobotModelRecord> record;
  if (command == Command::kModelsSave) {
    RobotModelFileOptions links;
    links.base_link = flags.base_link;
    links.flange_link = flags.flange_link;
    absl::StatusOr<v1::RobotModel> model =
        ReadRobotModelFile(flags.file, links);
    if (!model.ok()) {
      err << "tcpcal models: " << model.status().message() << "\n";
      return kExitRefused;
    }
    record = client.SaveRobotModel(flags.name, *model, flags.note);
  } else if (command == Command::kModelsShow) {
    record = client.GetRobotModel(flags.name);
  } else {
    record = client.DeleteRobotModel(flags.name, flags.note);
  }
  if (!record.ok()) return Fail(record.status(), flags, err, "models");
  out << (flags.json ? ToJson(*record) : ModelDetails(*record));
  return kExitOk;
}

int RunTools(Command command, const LibraryFlags& flags, std::ostream& out,
             std::ostream& err) {
  absl::StatusOr<Client> made = MakeClient(flags);
  if (!made.ok()) {
    err << "tcpcal tools: " << made.status().message() << "\n";
    return kExitRefused;
  }
  Client& client = *made;
  if (command == Command::kToolsList) {
    absl::StatusOr<std::vector<v1::ToolRecord>> tools =
        client.ListTools(flags.robot);
    if (!tools.ok()) return Fail(tools.status(), flags, err);
    if (flags.json) {
      v1::ListToolsResponse response;
      for (const v1::ToolRecord& r : *tools) *response.add_tools() = r;
      out << ToJson(response);
    } else if (tools->empty()) {
      out << (flags.robot.empty()
                  ? std::string("no tools in the library\n")
                  : absl::StrCat("no tools on robot '", flags.robot, "'\n"));
    } else {
      out << ToolTable(*tools, false);
    }
    return kExitOk;
  }
  if (command == Command::kToolsHistory) {
    absl::StatusOr<std::vector<v1::ToolRecord>> records =
        client.ToolHistory(flags.robot, flags.tool);
    if (!records.ok()) return Fail(records.status(), flags, err);
    if (flags.json) {
      v1::ToolHistoryResponse response;
      for (const v1::ToolRecord& r : *records) *response.add_records() = r;
      out << ToJson(response);
    } else {
      out << ToolTable(*records, true);
    }
    return kExitOk;
  }
  absl::StatusOr<v1::ToolRecord> record =
      command == Command::kToolsShow
          ? client.GetTool(flags.robot, flags.tool)
          : client.DeleteTool(flags.robot, flags.tool, flags.note);
  if (!record.ok()) return Fail(record.status(), flags, err);
  out << (flags.json ? ToJson(*record) : ToolDetails(*record));
  return kExitOk;
}

// `tools export`: the current records of the robot's tools (or of one).
int RunToolsExport(const LibraryFlags& flags, const ControllerFlags& controller,
                   std::ostream& out, std::ostream& err) {
  absl::StatusOr<Client> made = MakeClient(flags);
  if (!made.ok()) {
    err << "tcpcal tools export: " << made.status().message() << "\n";
    return kExitRefused;
  }
  Client& client = *made;
  std::vector<v1::ToolRecord> records;
  if (!flags.tool.empty()) {
    absl::StatusOr<v1::ToolRecord> record =
        client.GetTool(flags.robot, flags.tool);
    if (!record.ok()) return Fail(record.status(), flags, err);
    records.push_back(*std::move(record));
  } else {
    absl::StatusOr<std::vector<v1::ToolRecord>> tools =
        client.ListTools(flags.robot);
    if (!tools.ok()) return Fail(tools.status(), flags, err);
    records = *std::move(tools);
  }
  if (records.empty()) {
    err << "tcpcal tools export: no tools on robot '" << flags.robot
        << "'; `tcpcal tools list` lists the robots and tools\n";
    return kExitNotOk;
  }
  // A record whose tool frame is not OK is not exported, and says why; the
  // others are.
  std::vector<controllers::ToolData> tools;
  bool not_ok = false;
  for (const v1::ToolRecord& record : records) {
    absl::StatusOr<controllers::ToolData> tool = ToolDataFromRecord(record);
    if (!tool.ok()) {
      err << "tcpcal tools export: " << record.robot() << "/" << record.tool()
          << " revision " << record.revision() << ": not exported, "
          << tool.status().message() << "\n";
      not_ok = true;
      continue;
    }
    tools.push_back(*std::move(tool));
  }
  if (tools.empty()) return kExitNotOk;
  const int code = WriteExport(controller, std::move(tools),
                               "tcpcal tools export", out, err);
  if (code != kExitOk) return code;
  return not_ok ? kExitNotOk : kExitOk;
}

// The controller's name of an imported tool's slot: "TOOL_DATA[3]", ...
std::string Slot(ControllerKind controller, const controllers::ToolData& tool) {
  switch (controller) {
    case ControllerKind::kKuka:
      return absl::StrCat("TOOL_DATA[", tool.number, "]");
    case ControllerKind::kFanuc:
      return absl::StrCat("UTOOL[", tool.number, "]");
    case ControllerKind::kAbb:
      return absl::StrCat("tooldata ", tool.number);
    case ControllerKind::kUr:
      return absl::StrCat("set_tcp ", tool.number);
    case ControllerKind::kNone:
      break;
  }
  return absl::StrCat(tool.number);
}

// `tools import`: each tool of the file saved as an IMPORTED record (or
// listed, with --dry-run). Malformed declarations are named on err and make
// the exit code 1; the good ones are saved all the same.
int RunToolsImport(const LibraryFlags& flags, const ControllerFlags& controller,
                   std::ostream& out, std::ostream& err) {
  const std::string command = "tcpcal tools import";
  absl::StatusOr<controllers::ImportResult> read = controllers::ImportFile(
      ToController(controller.controller), controller.file);
  if (!read.ok()) {
    err << command << ": " << read.status().message() << "\n";
    return kExitRefused;
  }
  for (const controllers::ImportIssue& skipped : read->skipped) {
    err << command << ": skipped " << skipped.ToString() << "\n";
  }
  for (const controllers::ImportIssue& error : read->errors) {
    err << command << ": " << error.ToString() << "; not imported\n";
  }
  if (read->tools.empty() && read->errors.empty()) {
    if (!read->skipped.empty()) {
      err << command << ": " << controller.file
          << ": nothing to import, every tool declaration was skipped\n";
      return kExitOk;
    }
    err << command << ": " << controller.file << ": no "
        << controllers::ControllerName(ToController(controller.controller))
        << " tool declarations found; is --controller right?\n";
    return kExitRefused;
  }
  bool refused = !read->errors.empty();
  // Two declarations of one name would be two revisions of one tool, the
  // second drifting from the first: the first is kept.
  std::set<std::string> names;
  std::vector<const controllers::ToolData*> tools;
  for (const controllers::ToolData& tool : read->tools) {
    if (!names.insert(tool.name).second) {
      err << command << ": " << controller.file << ": "
          << Slot(controller.controller, tool) << ": the name '" << tool.name
          << "' is taken by an earlier tool of the file; not imported\n";
      refused = true;
      continue;
    }
    tools.push_back(&tool);
  }

  TextTable table;
  table.AddColumn(controller.dry_run ? "would save" : "saved",
                  TextTable::Align::kLeft);
  table.AddColumn("robot", TextTable::Align::kLeft);
  table.AddColumn("tool", TextTable::Align::kLeft);
  for (const char* header : {"x [mm]", "y [mm]", "z [mm]"}) {
    table.AddColumn(header, TextTable::Align::kRight);
  }
  table.AddColumn("orientation", TextTable::Align::kLeft);
  table.AddColumn("rev", TextTable::Align::kRight);
  table.AddColumn("drift", TextTable::Align::kLeft);
  int rows = 0;
  // The connection is checked (its files read) before any line is printed.
  std::optional<Client> client;
  if (!controller.dry_run) {
    absl::StatusOr<Client> made = MakeClient(flags);
    if (!made.ok()) {
      err << command << ": " << made.status().message() << "\n";
      return kExitRefused;
    }
    client.emplace(*std::move(made));
  }
  for (const controllers::ToolData* tool : tools) {
    v1::SaveToolRequest request;
    *request.mutable_record() =
        RecordFromToolData(*tool, flags.robot, controller.file, flags.note);
    if (tool->orientation_taught && !KeepsOrientation(request.record())) {
      err << command << ": note: " << Slot(controller.controller, *tool) << " '"
          << tool->name << "': its rotation is not kept, only its TCP\n";
    }
    std::vector<std::string> row = {
        Slot(controller.controller, *tool),
        flags.robot,
        tool->name,
        Fixed(tool->tcp_mm.x(), 4),
        Fixed(tool->tcp_mm.y(), 4),
        Fixed(tool->tcp_mm.z(), 4),
        tool->orientation_taught ? "rotated" : "flange's"};
    if (client) {
      absl::StatusOr<v1::ToolRecord> saved = client->SaveTool(request);
      if (!saved.ok()) {
        if (saved.status().code() != absl::StatusCode::kInvalidArgument) {
          if (rows > 0) out << table.Render();
          return Fail(saved.status(), flags, err);
        }
        err << command << ": " << controller.file << ": "
            << Slot(controller.controller, *tool) << " '" << tool->name
            << "': the server refuses it: " << saved.status().message() << "\n";
        refused = true;
        continue;
      }
      row.push_back(absl::StrCat(saved->revision()));
      const std::string drift = DriftText(saved->drift());
      row.push_back(drift.empty() ? "-" : drift);
    } else {
      row.insert(row.end(), {"-", "-"});
    }
    table.AddRow(std::move(row));
    ++rows;
  }
  if (rows > 0) {
    out << table.Render();
    out << "(orientation: flange's when the file gives the flange's "
           "orientation, rotated\notherwise; drift: the TCP's move from the "
           "tool's previous revision)\n";
  }
  return refused ? kExitNotOk : kExitOk;
}

}  // namespace

int RunRemote(const CommandLine& command_line, std::ostream& out,
              std::ostream& err) {
  switch (command_line.command()) {
    case Command::kSolve:
      return RunSolve(command_line.solve(), out, err);
    case Command::kToolsList:
    case Command::kToolsShow:
    case Command::kToolsHistory:
    case Command::kToolsDelete:
      return RunTools(command_line.command(), command_line.library(), out, err);
    case Command::kToolsExport:
      return RunToolsExport(command_line.library(), command_line.controller(),
                            out, err);
    case Command::kToolsImport:
      return RunToolsImport(command_line.library(), command_line.controller(),
                            out, err);
    case Command::kExport:
      break;
    case Command::kModelsSave:
    case Command::kModelsList:
    case Command::kModelsShow:
    case Command::kModelsHistory:
    case Command::kModelsDelete:
      return RunModels(command_line.command(), command_line.library(), out,
                       err);
    case Command::kNone:
      break;
  }
  return kExitRefused;
}

}  // namespace tcpcal::cli
