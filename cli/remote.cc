#include "cli/remote.h"

#include <cmath>
#include <optional>
#include <set>
#include <string>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/time.h"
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
          " serves others), that the host name is right, and that no firewall "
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

Client MakeClient(const LibraryFlags& flags) {
  ClientOptions options;
  options.address = flags.server;
  options.timeout = std::chrono::milliseconds(
      static_cast<int64_t>(std::ceil(flags.timeout_s * 1000.0)));
  return Client(options);
}

// The saves of a run on stderr, in problem order: every drift over the
// limit (always, even with --quiet); for up to kSaveLines saves one line
// each with the revision and drift or why it was not saved; for more, a
// count and the ones not saved.
constexpr int kSaveLines = 10;

void ReportSaves(const v1::BatchResponse& response,
                 const std::vector<std::optional<v1::SaveOutcome>>& saves,
                 bool quiet, std::ostream& err) {
  int asked = 0, saved = 0;
  for (const auto& save : saves) {
    asked += save.has_value();
    saved += save.has_value() && save->saved();
  }
  const bool each = asked <= kSaveLines;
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
    if (quiet) continue;
    if (!save.saved()) {
      err << "tcpcal: " << who << ": " << save.reason() << "\n";
    } else if (each) {
      err << "tcpcal: " << who << ": saved revision "
          << save.record().revision();
      if (drift.has_previous()) err << ", drift " << DriftText(drift);
      err << "\n";
    }
  }
  if (!quiet && !each) {
    err << "tcpcal: saved " << saved << " of " << asked << " results\n";
  }
}

// Solves on tcpcal-server through one CalibrateBatch stream. Problems with
// bad rows are answered here, as the local solve does; the others go to the
// server and their results land at their problem's place.
absl::Status SolveRemote(const SolveFlags& flags, const SolveInput& input,
                         Progress& progress, v1::BatchResponse* response,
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
  ClientOptions options;
  options.address = flags.server;
  Client client(options);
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
  if (flags.save) ReportSaves(*response, saves, flags.quiet, err);
  return status;
}

int RunSolve(const SolveFlags& flags, std::ostream& out, std::ostream& err) {
  if (flags.cad_tcp.size() == 3 && !flags.files.empty()) {
    err << "tcpcal solve: note: --cad-tcp without SIGMA is taken as given; "
           "the poses of the logs are not used\n";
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
  Progress progress(err, !flags.quiet);
  const absl::Status status =
      SolveRemote(flags, input, progress, &response, err);
  if (!status.ok()) {
    err << "tcpcal solve: " << CallError(status, flags.server, flags.timeout_s)
        << "\n";
    return kExitUnavailable;
  }
  return PrintResults(flags, response, input.refused, out);
}

int RunModels(Command command, const LibraryFlags& flags, std::ostream& out,
              std::ostream& err) {
  Client client = MakeClient(flags);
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
  Client client = MakeClient(flags);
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
