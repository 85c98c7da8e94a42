#include "client/cli_tools.h"

#include <cmath>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/time/time.h"
#include "client/cli.h"
#include "client/client.h"
#include "client/output.h"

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
  --server HOST:PORT   tcpcal-server (default 127.0.0.1:50051)
  --format NAME        text (default) | json (protobuf JSON: list and history
                       as ListToolsResponse / ToolHistoryResponse, show and
                       delete as ToolRecord)
  --note TEXT          delete: a note kept with the deletion record
  --timeout S          give up after S seconds (default 30)

exit status: 0 done, 1 no such tool, 2 bad usage, 3 the server could not be
reached or failed the call.
)";

struct ToolsFlags {
  std::vector<std::string> positional;
  std::string server = "127.0.0.1:50051";
  bool json = false;
  std::string note;
  double timeout_s = 30.0;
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
  return absl::StrFormat("%.3f mm %.1fs%s", d.distance_mm(), d.sigmas(),
                         d.exceeds_limit() ? " !" : "");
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
  for (size_t i = 0; i < args.size(); ++i) {
    std::string arg = args[i];
    if (arg == "--help" || arg == "-h") {
      *help = true;
      return true;
    }
    if (arg.rfind("--", 0) != 0) {
      flags->positional.push_back(arg);
      continue;
    }
    std::string value;
    const size_t eq = arg.find('=');
    if (eq != std::string::npos) {
      value = arg.substr(eq + 1);
      arg = arg.substr(0, eq);
    } else if (i + 1 < args.size()) {
      value = args[++i];
    } else {
      *error = absl::StrCat(arg, " needs a value");
      return false;
    }
    if (arg == "--server") {
      flags->server = value;
    } else if (arg == "--format") {
      if (value != "text" && value != "json") {
        *error =
            absl::StrCat("--format: '", value, "' is not one of text, json");
        return false;
      }
      flags->json = value == "json";
    } else if (arg == "--note") {
      flags->note = value;
    } else if (arg == "--timeout") {
      if (!absl::SimpleAtod(value, &flags->timeout_s) ||
          !(flags->timeout_s > 0.0) || !std::isfinite(flags->timeout_s)) {
        *error = absl::StrCat("--timeout: '", value, "' is not a number > 0");
        return false;
      }
    } else {
      *error = absl::StrCat("unknown option ", arg);
      return false;
    }
  }
  return true;
}

int Fail(const absl::Status& status, std::ostream& err) {
  err << "tcpcal tools: " << status.message() << "\n";
  return status.code() == absl::StatusCode::kNotFound ? kExitNotOk
                                                      : kExitUnavailable;
}

}  // namespace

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
  const std::string verb = p.empty() ? "" : p[0];
  const size_t operands = p.empty() ? 0 : p.size() - 1;
  const bool known =
      verb == "list" || verb == "show" || verb == "history" || verb == "delete";
  if (!known || (verb == "list" && operands > 1) ||
      (verb != "list" && operands != 2)) {
    err << "tcpcal tools: "
        << (!known
                ? (verb.empty()
                       ? std::string("no subcommand")
                       : absl::StrCat("unknown subcommand '", verb, "'"))
                : absl::StrCat(verb, verb == "list" ? " takes at most a ROBOT"
                                                    : " takes ROBOT TOOL"))
        << "\n\n"
        << kToolsUsage;
    return kExitRefused;
  }
  if (verb != "delete" && !flags.note.empty()) {
    err << "tcpcal tools: --note is for delete\n";
    return kExitRefused;
  }

  ClientOptions options;
  options.address = flags.server;
  options.timeout = std::chrono::milliseconds(
      static_cast<int64_t>(std::ceil(flags.timeout_s * 1000.0)));
  Client client(options);

  if (verb == "list") {
    const std::string robot = operands == 1 ? p[1] : "";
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
