#include "cli/cli_tools.h"

#include <cmath>
#include <initializer_list>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/time.h"
#include "cli/cli.h"
#include "cli/flags.h"
#include "cli/output.h"
#include "client/client.h"
#include "io/robot_model_file.h"

namespace tcpcal {
namespace {

constexpr char kToolsUsage[] = R"(usage:
  tcpcal tools list [ROBOT] [options]     current TCP of every tool (of ROBOT)
  tcpcal tools show ROBOT TOOL [options]  a tool's current record in full
  tcpcal tools history ROBOT TOOL [options]
                                          every record of a tool, oldest
                                          first, deletions included
  tcpcal tools delete ROBOT TOOL [options]
                                          delete a tool (its history stays)
options:
  --server HOST:PORT   tcpcal-server (default 127.0.0.1:50051); several:
                       HOST:PORT,HOST:PORT,... (balanced, down ones avoided)
  --format NAME        text (default) | json (protobuf JSON: list and history
                       as ListToolsResponse / ToolHistoryResponse, show and
                       delete as ToolRecord)
  --note TEXT          delete: a note kept with the deletion record
  --timeout S          give up after S seconds (default 30)

exit status: 0 done, 1 no such tool, 2 bad usage, 3 the server could not be
reached or failed the call.
)";

constexpr char kModelsUsage[] = R"(usage:
  tcpcal models save NAME FILE [options]  keep a robot model (URDF or DH table)
                                          under NAME; joint logs then need
                                          only `solve --robot-model-name NAME`
  tcpcal models list [options]            current revision of every model
  tcpcal models show NAME [options]       a model's current revision in full
  tcpcal models history NAME [options]    every revision, oldest first
  tcpcal models delete NAME [options]     delete a model (its history stays)
options:
  --server HOST:PORT   tcpcal-server (default 127.0.0.1:50051); several:
                       HOST:PORT,HOST:PORT,... (balanced, down ones avoided)
  --format NAME        text (default) | json (protobuf JSON: list and history
                       as ListRobotModelsResponse / RobotModelHistoryResponse,
                       the others as RobotModelRecord)
  --base-link NAME     save, URDF: the link of the world frame (default root)
  --flange-link NAME   save, URDF: the flange link (default the single leaf)
  --note TEXT          save, delete: a note kept with the revision
  --timeout S          give up after S seconds (default 30)

exit status: 0 done, 1 no such model or a model the server refuses, 2 bad
usage or an unreadable model file, 3 the server could not be reached or
failed the call.
)";

struct ToolsFlags {
  std::vector<std::string> positional;
  std::string server = "127.0.0.1:50051";
  bool json = false;
  std::string note;
  double timeout_s = 30.0;
  RobotModelFileOptions links;
};

std::string Kind(v1::RecordKind kind) {
  switch (kind) {
    case v1::RECORD_KIND_CALIBRATION:
      return "calibration";
    case v1::RECORD_KIND_CAD:
      return "cad";
    case v1::RECORD_KIND_DELETION:
      return "deleted";
    default:
      return "?";
  }
}

std::string Time(int64_t us) {
  return absl::FormatTime("%Y-%m-%d %H:%M:%S", absl::FromUnixMicros(us),
                          absl::UTCTimeZone());
}

// The largest standard deviation over the three axes, or "-".
std::string Stddev(const v1::ToolRecord& r) {
  if (r.tcp_covariance_size() != 9) return "-";
  const double worst =
      std::max({r.tcp_covariance(0), r.tcp_covariance(4), r.tcp_covariance(8)});
  return absl::StrFormat("%.4f", std::sqrt(std::max(0.0, worst)));
}

std::string DriftCell(const v1::ToolRecord& r) {
  const v1::Drift& d = r.drift();
  if (r.kind() == v1::RECORD_KIND_DELETION || !d.has_previous()) return "-";
  std::string cell = absl::StrFormat("%.3f mm %.1fs%s", d.distance_mm(),
                                     d.sigmas(), d.exceeds_limit() ? " !" : "");
  if (d.has_rotation()) {
    absl::StrAppendFormat(&cell, ", %.3f deg %.1fs", d.rotation().angle_deg(),
                          d.rotation().sigmas());
  }
  return cell;
}

std::string Table(const std::vector<v1::ToolRecord>& records, bool with_drift) {
  size_t rw = 5, tw = 4;
  for (const v1::ToolRecord& r : records) {
    rw = std::max(rw, r.robot().size());
    tw = std::max(tw, r.tool().size());
  }
  const int w1 = static_cast<int>(rw), w2 = static_cast<int>(tw);
  std::string out =
      absl::StrFormat("%-*s %-*s %4s %-11s %10s %10s %10s %7s %7s %5s  %-19s",
                      w1, "ROBOT", w2, "TOOL", "REV", "KIND", "X", "Y", "Z",
                      "SD", "RMS", "POSES", "SAVED (UTC)");
  if (with_drift) absl::StrAppendFormat(&out, "  %-16s", "DRIFT");
  out += "  NOTE\n";
  for (const v1::ToolRecord& r : records) {
    absl::StrAppendFormat(&out, "%-*s %-*s %4d %-11s ", w1, r.robot(), w2,
                          r.tool(), r.revision(), Kind(r.kind()));
    if (r.kind() == v1::RECORD_KIND_DELETION) {
      absl::StrAppendFormat(&out, "%10s %10s %10s %7s %7s %5s  ", "-", "-", "-",
                            "-", "-", "-");
    } else {
      absl::StrAppendFormat(&out, "%10.4f %10.4f %10.4f %7s %7.4f %5d  ",
                            r.tcp().x(), r.tcp().y(), r.tcp().z(), Stddev(r),
                            r.rms_residual_mm(), r.pose_count());
    }
    absl::StrAppendFormat(&out, "%-19s", Time(r.saved_at_us()));
    if (with_drift) absl::StrAppendFormat(&out, "  %-16s", DriftCell(r));
    absl::StrAppend(&out, "  ", r.note(), "\n");
  }
  return out;
}

std::string Details(const v1::ToolRecord& r) {
  std::string out = absl::StrFormat(
      "robot      %s\ntool       %s\nrevision   %d (%s)\nsaved      %s UTC\n",
      r.robot(), r.tool(), r.revision(), Kind(r.kind()), Time(r.saved_at_us()));
  if (r.kind() != v1::RECORD_KIND_DELETION) {
    absl::StrAppendFormat(&out, "tcp        %.4f %.4f %.4f mm (flange)\n",
                          r.tcp().x(), r.tcp().y(), r.tcp().z());
    if (r.tcp_covariance_size() == 9) {
      absl::StrAppendFormat(&out, "stddev     %.4f %.4f %.4f mm\n",
                            std::sqrt(std::max(0.0, r.tcp_covariance(0))),
                            std::sqrt(std::max(0.0, r.tcp_covariance(4))),
                            std::sqrt(std::max(0.0, r.tcp_covariance(8))));
    }
    absl::StrAppendFormat(
        &out,
        "method     %s\nposes      %d (%d inliers)\nresiduals  rms %.4f, "
        "mean %.4f, max %.4f mm\nspread     %.1f deg\n",
        v1::Method_Name(r.method()), r.pose_count(), r.inlier_count(),
        r.rms_residual_mm(), r.mean_residual_mm(), r.max_residual_mm(),
        r.max_orientation_spread_deg());
    absl::StrAppendFormat(&out, "drift      %s\n", DriftCell(r));
  }
  if (!r.source().empty())
    absl::StrAppend(&out, "source     ", r.source(), "\n");
  if (!r.note().empty()) absl::StrAppend(&out, "note       ", r.note(), "\n");
  if (!r.request_id().empty()) {
    absl::StrAppend(&out, "request    ", r.request_id(), "\n");
  }
  return out;
}

bool Parse(const std::vector<std::string>& args, ToolsFlags* flags, bool* help,
           std::string* error) {
  // The flags' help is kToolsUsage and kModelsUsage.
  FlagSet set;
  set.AddString("server", &flags->server, "");
  set.AddChoice("format", &flags->json, {{"text", false}, {"json", true}}, "");
  set.AddString("note", &flags->note, "");
  set.AddString("base-link", &flags->links.base_link, "");
  set.AddString("flange-link", &flags->links.flange_link, "");
  set.AddDouble("timeout", &flags->timeout_s, Range::Above(0), "");
  if (!set.Parse(args, &flags->positional, error)) return false;
  *help = set.help_requested();
  return true;
}

int Fail(const absl::Status& status, std::ostream& err,
         const char* command = "tools") {
  err << "tcpcal " << command << ": " << status.message() << "\n";
  return status.code() == absl::StatusCode::kNotFound ||
                 status.code() == absl::StatusCode::kInvalidArgument
             ? kExitNotOk
             : kExitUnavailable;
}

Client MakeClient(const ToolsFlags& flags) {
  ClientOptions options;
  options.address = flags.server;
  options.timeout = std::chrono::milliseconds(
      static_cast<int64_t>(std::ceil(flags.timeout_s * 1000.0)));
  return Client(options);
}

std::string ModelTable(const std::vector<v1::RobotModelRecord>& records) {
  size_t nw = 4;
  for (const v1::RobotModelRecord& r : records) {
    nw = std::max(nw, r.name().size());
  }
  const int w = static_cast<int>(nw);
  std::string out =
      absl::StrFormat("%-*s %4s %-8s %6s  %-19s  %s\n", w, "NAME", "REV",
                      "STATE", "JOINTS", "SAVED (UTC)", "SOURCE / NOTE");
  for (const v1::RobotModelRecord& r : records) {
    absl::StrAppendFormat(
        &out, "%-*s %4d %-8s %6s  %-19s  %s\n", w, r.name(), r.revision(),
        r.deleted() ? "deleted" : "current",
        r.deleted() ? std::string("-") : absl::StrCat(r.model().joints_size()),
        Time(r.saved_at_us()),
        absl::StrCat(
            r.model().source(),
            r.note().empty() || r.model().source().empty() ? "" : " / ",
            r.note()));
  }
  return out;
}

std::string ModelDetails(const v1::RobotModelRecord& r) {
  std::string out = absl::StrFormat(
      "name       %s\nrevision   %d%s\nsaved      %s UTC\n", r.name(),
      r.revision(), r.deleted() ? " (deleted)" : "", Time(r.saved_at_us()));
  if (!r.note().empty()) absl::StrAppend(&out, "note       ", r.note(), "\n");
  if (r.deleted()) return out;
  const v1::RobotModel& m = r.model();
  absl::StrAppendFormat(
      &out,
      "source     %s\nbase link  %s\nflange     %s\n"
      "joints     %d%s\n",
      m.source(), m.base_link().empty() ? "-" : m.base_link(),
      m.flange_link().empty() ? "-" : m.flange_link(), m.joints_size(),
      m.couplings_size() > 0
          ? absl::StrCat(", ", m.couplings_size(), " coupling(s)")
          : "");
  for (int i = 0; i < m.joints_size(); ++i) {
    const v1::RobotJoint& j = m.joints(i);
    absl::StrAppendFormat(&out, "  %d %-12s axis (%.3g %.3g %.3g)", i + 1,
                          j.name(), j.axis_x(), j.axis_y(), j.axis_z());
    if (j.has_limits()) {
      absl::StrAppendFormat(&out, "  limits [%.1f, %.1f] deg",
                            j.limits().lower_rad() * 180.0 / M_PI,
                            j.limits().upper_rad() * 180.0 / M_PI);
    }
    out += "\n";
  }
  return out;
}

// A subcommand and the operands it takes (their names for the message).
struct Verb {
  const char* name;
  size_t min_operands;
  size_t max_operands;
  const char* operands;
};

// True when positional[0] is one of verbs with an operand count it takes;
// otherwise says what is wrong, then the usage, on err.
bool CheckVerb(const char* command, const std::vector<std::string>& positional,
               std::initializer_list<Verb> verbs, const char* usage,
               std::ostream& err) {
  const std::string verb = positional.empty() ? "" : positional[0];
  const size_t operands = positional.empty() ? 0 : positional.size() - 1;
  std::string problem = verb.empty()
                            ? "no subcommand"
                            : absl::StrCat("unknown subcommand '", verb, "'");
  for (const Verb& v : verbs) {
    if (verb != v.name) continue;
    if (operands >= v.min_operands && operands <= v.max_operands) return true;
    problem = absl::StrCat(verb, " takes ", v.operands);
  }
  err << "tcpcal " << command << ": " << problem << "\n\n" << usage;
  return false;
}

}  // namespace

int RunModels(const std::vector<std::string>& args, std::ostream& out,
              std::ostream& err) {
  ToolsFlags flags;
  bool help = false;
  std::string error;
  if (!Parse(args, &flags, &help, &error)) {
    err << "tcpcal models: " << error << "\nRun `tcpcal models --help`.\n";
    return kExitRefused;
  }
  if (help) {
    out << kModelsUsage;
    return kExitOk;
  }
  const std::vector<std::string>& p = flags.positional;
  if (!CheckVerb("models", p,
                 {{"save", 2, 2, "NAME FILE"},
                  {"list", 0, 0, "no operand"},
                  {"show", 1, 1, "NAME"},
                  {"history", 1, 1, "NAME"},
                  {"delete", 1, 1, "NAME"}},
                 kModelsUsage, err)) {
    return kExitRefused;
  }
  const std::string& verb = p[0];
  if (verb != "save" &&
      (!flags.links.base_link.empty() || !flags.links.flange_link.empty())) {
    err << "tcpcal models: --base-link and --flange-link are for save\n";
    return kExitRefused;
  }
  if (verb != "save" && verb != "delete" && !flags.note.empty()) {
    err << "tcpcal models: --note is for save and delete\n";
    return kExitRefused;
  }
  Client client = MakeClient(flags);
  if (verb == "list" || verb == "history") {
    absl::StatusOr<std::vector<v1::RobotModelRecord>> records =
        verb == "list" ? client.ListRobotModels()
                       : client.RobotModelHistory(p[1]);
    if (!records.ok()) return Fail(records.status(), err, "models");
    if (flags.json) {
      if (verb == "list") {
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
  if (verb == "save") {
    absl::StatusOr<v1::RobotModel> model =
        ReadRobotModelFile(p[2], flags.links);
    if (!model.ok()) {
      err << "tcpcal models: " << model.status().message() << "\n";
      return kExitRefused;
    }
    record = client.SaveRobotModel(p[1], *model, flags.note);
  } else if (verb == "show") {
    record = client.GetRobotModel(p[1]);
  } else {
    record = client.DeleteRobotModel(p[1], flags.note);
  }
  if (!record.ok()) return Fail(record.status(), err, "models");
  out << (flags.json ? ToJson(*record) : ModelDetails(*record));
  return kExitOk;
}

int RunTools(const std::vector<std::string>& args, std::ostream& out,
             std::ostream& err) {
  ToolsFlags flags;
  bool help = false;
  std::string error;
  if (!Parse(args, &flags, &help, &error)) {
    err << "tcpcal tools: " << error << "\nRun `tcpcal tools --help`.\n";
    return kExitRefused;
  }
  if (help) {
    out << kToolsUsage;
    return kExitOk;
  }
  const std::vector<std::string>& p = flags.positional;
  if (!CheckVerb("tools", p,
                 {{"list", 0, 1, "at most a ROBOT"},
                  {"show", 2, 2, "ROBOT TOOL"},
                  {"history", 2, 2, "ROBOT TOOL"},
                  {"delete", 2, 2, "ROBOT TOOL"}},
                 kToolsUsage, err)) {
    return kExitRefused;
  }
  const std::string& verb = p[0];
  if (verb != "delete" && !flags.note.empty()) {
    err << "tcpcal tools: --note is for delete\n";
    return kExitRefused;
  }

  if (!flags.links.base_link.empty() || !flags.links.flange_link.empty()) {
    err << "tcpcal tools: --base-link and --flange-link are for models save\n";
    return kExitRefused;
  }
  Client client = MakeClient(flags);

  if (verb == "list") {
    const std::string robot = p.size() == 2 ? p[1] : "";
    absl::StatusOr<std::vector<v1::ToolRecord>> tools = client.ListTools(robot);
    if (!tools.ok()) return Fail(tools.status(), err);
    if (flags.json) {
      v1::ListToolsResponse response;
      for (const v1::ToolRecord& r : *tools) *response.add_tools() = r;
      out << ToJson(response);
    } else if (tools->empty()) {
      out << (robot.empty()
                  ? std::string("no tools in the library\n")
                  : absl::StrCat("no tools on robot '", robot, "'\n"));
    } else {
      out << Table(*tools, false);
    }
    return kExitOk;
  }
  const std::string& robot = p[1];
  const std::string& tool = p[2];
  if (verb == "history") {
    absl::StatusOr<std::vector<v1::ToolRecord>> records =
        client.ToolHistory(robot, tool);
    if (!records.ok()) return Fail(records.status(), err);
    if (flags.json) {
      v1::ToolHistoryResponse response;
      for (const v1::ToolRecord& r : *records) *response.add_records() = r;
      out << ToJson(response);
    } else {
      out << Table(*records, true);
    }
    return kExitOk;
  }
  absl::StatusOr<v1::ToolRecord> record =
      verb == "show" ? client.GetTool(robot, tool)
                     : client.DeleteTool(robot, tool, flags.note);
  if (!record.ok()) return Fail(record.status(), err);
  out << (flags.json ? ToJson(*record) : Details(*record));
  return kExitOk;
}

}  // namespace tcpcal
