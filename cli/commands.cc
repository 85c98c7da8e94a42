#include "cli/commands.h"

#include <algorithm>
#include <cctype>
#include <limits>
#include <vector>

#include "cli/cli11_flags.h"

namespace tcpcal::cli {
namespace {

using flags::AddChoice;
using flags::AddNumber;
using flags::AddSwitch;
using flags::AddText;
using flags::Range;

constexpr char kVersion[] = "tcpcal 0.1.0";

constexpr char kExitStatus[] =
    "exit status: 0 every problem OK (and with --save every result saved), 1 "
    "some problem not OK (underdetermined, invalid input, failed, or its tool "
    "frame not determined) or some result not saved (over --max-rms or "
    "--max-residual), 2 bad usage or a file refused as a whole, 3 the server "
    "could not be reached, failed the call, or its tool library failed a "
    "save.";

constexpr char kLibraryExitStatus[] =
    "exit status: 0 done, 1 no such %s or one the server refuses, 2 bad usage "
    "or an unreadable file, 3 the server could not be reached or failed the "
    "call.";

std::string Format(const char* pattern, const std::string& what) {
  std::string out = pattern;
  const size_t at = out.find("%s");
  return at == std::string::npos ? out : out.replace(at, 2, what);
}

// --cad-frame X,Y,Z,A,B,C[,SIGMA_MM,SIGMA_DEG] (both sigmas or neither,
// each >= 0).
flags::Setter FrameSetter(std::vector<double>* frame) {
  const flags::NumberList list{Range(), 6, 8,
                               "X,Y,Z,A,B,C or X,Y,Z,A,B,C,SIGMA_MM,SIGMA_DEG"};
  return [list, frame](const std::string& text, std::string* why) {
    std::vector<double> numbers;
    if (!flags::ParseNumberList(text, list, &numbers, why)) return false;
    if (numbers.size() == 7) {
      *why = "give both SIGMA_MM and SIGMA_DEG, or neither";
      return false;
    }
    if (numbers.size() == 8 && (numbers[6] < 0.0 || numbers[7] < 0.0)) {
      *why = "SIGMA_MM and SIGMA_DEG must be >= 0";
      return false;
    }
    *frame = std::move(numbers);
    return true;
  };
}

// --pin X,Y,Z, and with_sigma --reference-tcp, --cad-tcp X,Y,Z[,SIGMA]
// (SIGMA >= 0, mm per axis).
flags::Setter PointSetter(bool with_sigma, std::vector<double>* point) {
  const flags::NumberList list{Range(), 3, with_sigma ? 4u : 3u,
                               with_sigma ? "X,Y,Z or X,Y,Z,SIGMA" : "X,Y,Z"};
  return [list, point](const std::string& text, std::string* why) {
    std::vector<double> numbers;
    if (!flags::ParseNumberList(text, list, &numbers, why)) return false;
    if (numbers.size() == 4 && numbers[3] < 0.0) {
      *why = "SIGMA must be >= 0";
      return false;
    }
    *point = std::move(numbers);
    return true;
  };
}

void AddFormat(CLI::App* app, bool* json, const std::string& help) {
  AddChoice(app, "--format", json, {{"text", false}, {"json", true}}, help)
      ->group("output");
}

void AddServer(CLI::App* app, std::string* server, const std::string& help) {
  AddText(app, "--server", server, help)->type_name("HOST[:PORT]");
}

constexpr char kExportExitStatus[] =
    "exit status: 0 every tool exported, 1 some tool not exported (its "
    "problem or its tool frame not OK, or no such tool), 2 bad usage, an "
    "unreadable file or an export the controller would refuse, 3 the server "
    "could not be reached or failed the call.";

constexpr char kImportExitStatus[] =
    "exit status: 0 every declaration imported, 1 some declaration refused "
    "(malformed, or refused by the server), 2 bad usage or a file without "
    "any tool declaration, 3 the server could not be reached or failed the "
    "call.";

// --controller NAME: refused with the reason for Yaskawa, which has no
// documented tool-data syntax here (README, "Exporting to a controller").
void AddController(CLI::App* app, ControllerKind* controller,
                   const std::string& help) {
  flags::AddValue(
      app, "--controller",
      [controller](const std::string& text, std::string* why) {
        std::string lower;
        for (char c : text) lower += static_cast<char>(std::tolower(c));
        const std::pair<const char*, ControllerKind> names[] = {
            {"kuka", ControllerKind::kKuka},
            {"abb", ControllerKind::kAbb},
            {"fanuc", ControllerKind::kFanuc},
            {"ur", ControllerKind::kUr}};
        for (const auto& [name, kind] : names) {
          if (lower == name) {
            *controller = kind;
            return true;
          }
        }
        if (lower == "yaskawa" || lower == "motoman") {
          *why =
              "Yaskawa is not supported: no documented syntax of INFORM tool "
              "data was found (README, \"Exporting to a controller\"); one "
              "of kuka, abb, fanuc, ur";
        } else {
          *why = "'" + text + "' is not one of kuka, abb, fanuc, ur";
        }
        return false;
      },
      help + " (one of kuka, abb, fanuc, ur)", "NAME", "")
      ->group("controller");
}

// The flags of an export: the tools' numbers and names, ABB's load, FANUC's
// register, where the text goes.
void AddExportFlags(CLI::App* app, ControllerFlags* c) {
  AddController(app, &c->controller,
                "the controller whose syntax to write, required: kuka "
                "$config.dat TOOL_DATA, abb RAPID tooldata, fanuc a TP "
                "listing setting UTOOL, ur URScript set_tcp");
  flags::AddInt(app, "--number", &c->number, 1, std::numeric_limits<int>::max(),
                "the first tool's number (KUKA TOOL_DATA[N] 1-16, FANUC "
                "UTOOL[N] 1-10); the others follow, N+1, ...")
      ->default_str("1, 2, ... in order")
      ->group("controller");
  AddText(app, "--name", &c->name,
          "the tool's name in the controller, for an export of one tool")
      ->type_name("NAME")
      ->default_str("the tool's name made a legal identifier")
      ->group("controller");
  AddNumber(app, "--mass", &c->mass_kg, Range::Above(0),
            "abb: the tool's mass, kg. Required: an ABB controller refuses "
            "a tool without load data, and a wrong load misleads its motion "
            "and collision supervision")
      ->type_name("KG")
      ->default_str("")
      ->group("controller");
  flags::AddNumberList(app, "--cog", &c->cog_mm,
                       flags::NumberList{Range(), 3, 3, "X,Y,Z"},
                       "abb: the tool's centre of gravity in the flange "
                       "frame, mm. Required with --mass")
      ->type_name("X,Y,Z")
      ->default_str("")
      ->group("controller");
  flags::AddInt(app, "--register", &c->fanuc_register, 1, 2000,
                "fanuc: the position register that carries each frame to "
                "UTOOL[N] (its old content is overwritten)")
      ->type_name("R")
      ->default_str("50")
      ->group("controller");
  AddText(app, "--out", &c->out, "write the export to FILE")
      ->type_name("FILE")
      ->default_str("stdout")
      ->group("controller");
}

// --tls-ca, --tls-cert, --tls-key, --token-file (README, "Security").
void AddConnection(CLI::App* app, ConnectionFlags* c,
                   const std::string& group) {
  AddText(app, "--tls-ca", &c->tls_ca,
          "TLS: the CA certificates (PEM) the server's certificate must be "
          "signed by; any of the --tls flags turns TLS on")
      ->type_name("FILE")
      ->default_str("the system's CAs with --tls-cert, else plaintext")
      ->group(group);
  AddText(app, "--tls-cert", &c->tls_cert,
          "mutual TLS: this client's certificate (PEM, with --tls-key), for a "
          "server that requires one")
      ->type_name("FILE")
      ->default_str("none")
      ->group(group);
  AddText(app, "--tls-key", &c->tls_key,
          "mutual TLS: the private key of --tls-cert (PEM)")
      ->type_name("FILE")
      ->default_str("none")
      ->group(group);
  AddText(app, "--token-file", &c->token_file,
          "the bearer token for a server with --auth-tokens: the file's "
          "first line (keep it mode 600)")
      ->type_name("FILE")
      ->default_str("$TCPCAL_TOKEN when set, else none")
      ->group(group);
}

std::optional<std::string> CheckConnection(const ConnectionFlags& c) {
  if (c.tls_cert.empty() != c.tls_key.empty()) {
    return "--tls-cert and --tls-key go together: a client certificate "
           "needs its private key";
  }
  return std::nullopt;
}

bool IsUriTarget(const std::string& address) {
  for (const char* scheme :
       {"dns:", "ipv4:", "ipv6:", "unix:", "unix-abstract:", "vsock:"}) {
    if (address.rfind(scheme, 0) == 0) return true;
  }
  return false;
}

}  // namespace

std::string WithDefaultPortOne(const std::string& address) {
  const std::string port = ":" + std::to_string(kDefaultPort);
  if (address.empty() || IsUriTarget(address)) return address;
  if (address.front() == '[') {
    const size_t close = address.find(']');
    return close != std::string::npos && close + 1 == address.size()
               ? address + port
               : address;
  }
  const size_t colons =
      static_cast<size_t>(std::count(address.begin(), address.end(), ':'));
  if (colons == 0) return address + port;
  if (colons > 1) return "[" + address + "]" + port;  // a bare IPv6 address
  return address;
}

// Each of HOST:PORT,HOST:PORT,... (the client balances over several) gets
// the default port when it has none. Plain std: the `tcpcal` front binary
// links no absl (its start-up time, tests/cli_test.cc).
std::string WithDefaultPort(const std::string& address) {
  if (IsUriTarget(address)) return address;
  std::string out;
  size_t begin = 0;
  while (true) {
    const size_t comma = address.find(',', begin);
    out += WithDefaultPortOne(address.substr(begin, comma - begin));
    if (comma == std::string::npos) break;
    out += ',';
    begin = comma + 1;
  }
  return out;
}

CommandLine::CommandLine()
    : app_(flags::NewApp(
          "tcpcal",
          "Tool centre point calibration: the tool tip's position in the "
          "flange frame from the flange poses recorded while the tip touched "
          "a fixed pin from several directions, with its uncertainty, here "
          "or on tcpcal-server, which keeps every calibration in its tool "
          "library.",
          kVersion)) {
  app_->footer("Run `tcpcal COMMAND --help` for the flags of a command.");

  // solve
  CLI::App* solve = app_->add_subcommand(
      "solve",
      "calibrate the approach logs in FILE... (here, or on tcpcal-server: "
      "--server)\n"
      "\n"
      "Reads approach logs (CSV, see datasets/FORMAT.md: one pose a row; rows "
      "sharing robot and tool form one problem) and prints each problem's TCP "
      "in the flange frame (mm) with its standard deviations, residuals, "
      "outliers and observability; all numbers of the results with "
      "--format json.");
  solve->footer(kExitStatus);
  AddSolveFlags(solve, /*for_export=*/false);

  // export: a local solve, then the controller's syntax.
  CLI::App* export_app = app_->add_subcommand(
      "export",
      "calibrate the approach logs in FILE... here and write each OK tool's "
      "data in a robot controller's syntax\n"
      "\n"
      "Solves as `tcpcal solve` does (every flag of the estimation applies) "
      "and writes, for each OK tool, the controller's own declaration: KUKA "
      "TOOL_DATA/TOOL_NAME lines for $config.dat, an ABB RAPID tooldata, a "
      "FANUC TP listing that sets UTOOL, a URScript set_tcp line. A comment "
      "names each tool's robot, log, time and RMS. A calibrated tool frame "
      "(orientation rows, --cad-frame) is written with its rotation; without "
      "one the tool keeps the flange's orientation, and a comment says so. A "
      "tool whose problem, or whose tool frame, is not OK is not exported: "
      "its status goes to stderr. To export the tool library's records "
      "instead: "
      "`tcpcal tools export`.");
  export_app->footer(kExportExitStatus);
  AddExportFlags(export_app, &controller_);
  AddSolveFlags(export_app, /*for_export=*/true);

  AddLibraryCommands();
  for (const auto& [app, command] : {std::pair{solve, Command::kSolve},
                                     std::pair{export_app, Command::kExport}}) {
    app->parse_complete_callback(
        [this, command = command] { command_ = command; });
  }
}

// The flags of a solve, here or on tcpcal-server. export solves here and
// writes the controller's syntax: it takes neither the server's flags nor
// --format.
void CommandLine::AddSolveFlags(CLI::App* solve, bool for_export) {
  SolveFlags& s = solve_;
  solve
      ->add_option("FILE", s.files,
                   "approach logs (CSV); none with --cad-tcp or --cad-frame "
                   "alone")
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  const std::string method =
      "method (default: multi-approach, several approaches of one pin per "
      "group)";
  flags::AddValue(solve, "--reference-tcp", PointSetter(true, &s.reference_tcp),
                  "the reference tool's TCP (mm) for logs with role=reference "
                  "rows (base-tool method); SIGMA: its standard deviation per "
                  "axis (mm)",
                  "X,Y,Z[,SIGMA]", "")
      ->group(method);
  flags::AddValue(solve, "--pin", PointSetter(false, &s.pin),
                  "the pin tip's measured world position (mm): the direct "
                  "method, TCP = A^-1 pin, averaged over the poses",
                  "X,Y,Z", "")
      ->group(method);
  flags::AddValue(solve, "--cad-tcp", PointSetter(true, &s.cad_tcp),
                  "a CAD TCP (mm). Without SIGMA it is taken as given and the "
                  "poses are not used; with SIGMA (mm per axis) it is a prior "
                  "for the solve",
                  "X,Y,Z[,SIGMA]", "")
      ->group(method);
  flags::AddValue(solve, "--cad-frame", FrameSetter(&s.cad_frame),
                  "a CAD tool frame: the TCP (mm) and the rotation flange -> "
                  "tool as KUKA A,B,C (degrees); the orientation counterpart "
                  "of --cad-tcp. Without the sigmas it is taken as given and "
                  "the poses are not used; with them (mm and degrees per "
                  "axis) it is a prior for the solve",
                  "X,Y,Z,A,B,C[,SIGMA_MM,SIGMA_DEG]", "")
      ->group(method);
  AddText(solve, "--robot", &s.robot,
          "the robot's name, for a problem without FILE (--cad-tcp alone) or "
          "a log without a robot column")
      ->type_name("NAME")
      ->group(method);
  AddText(solve, "--tool", &s.tool, "the tool's name, likewise")
      ->type_name("NAME")
      ->group(method);

  const std::string joints =
      "joint-angle logs (columns j1..jN instead of a flange pose; degrees, or "
      "radians after a `# angle unit: rad` line)";
  AddText(solve, "--robot-model", &s.robot_model,
          "the robot's kinematic model, a URDF (*.urdf) or a DH table "
          "(*.dh.json, see datasets/FORMAT.md); required for joint logs, not "
          "used for logs of flange poses")
      ->type_name("FILE")
      ->group(joints);
  AddText(solve, "--robot-model-name", &s.robot_model_name,
          "with --server: the model kept under NAME in the server's "
          "robot-model library (`tcpcal models save`)")
      ->type_name("NAME")
      ->group(joints);
  AddText(solve, "--base-link", &s.base_link,
          "URDF: the link of the world frame")
      ->type_name("NAME")
      ->default_str("the root link")
      ->group(joints);
  AddText(solve, "--flange-link", &s.flange_link, "URDF: the flange link")
      ->type_name("NAME")
      ->default_str("the single leaf link")
      ->group(joints);

  const std::string estimation = "estimation";
  AddChoice(solve, "--loss", &s.loss,
            {{"none", Loss::kNone},
             {"huber", Loss::kHuber},
             {"cauchy", Loss::kCauchy},
             {"soft_l1", Loss::kSoftL1, {"soft-l1"}},
             {"tukey", Loss::kTukey}},
            "robust loss; none is plain least squares")
      ->default_str("cauchy")
      ->group(estimation);
  AddNumber(solve, "--loss-scale", &s.loss_scale_mm, Range::AtLeast(0),
            "residual norm where the loss starts to down-weight, mm")
      ->type_name("MM")
      ->default_str(
          "3 sigma, Tukey 4.685 sigma, sigma robustly estimated from the "
          "initial residuals as median distance / 1.5382")
      ->group(estimation);
  AddNumber(solve, "--sigma", &s.sigma_mm, Range::AtLeast(0),
            "touch noise per axis, e.g. the robot's repeatability, mm")
      ->type_name("MM")
      ->default_str("estimated from the inlier residuals")
      ->group(estimation);
  AddNumber(solve, "--outlier-threshold", &s.outlier_threshold_sigma,
            Range::Above(0),
            "flag a pose as an outlier when its tip miss exceeds K sigma")
      ->type_name("K")
      ->default_str(
          "4.03, the 3-dof chi-square 99.9% point; with sigma estimated, the "
          "threshold of the same false-alarm rate, e.g. 5.69 sigma-hat for 6 "
          "poses on one pin")
      ->group(estimation);
  AddChoice(
      solve, "--formulation", &s.formulation,
      {{"pivot", Formulation::kPivot}, {"pairwise", Formulation::kPairwise}},
      "pivot: the TCP and one pin per group; pairwise (no orientation "
      "rows): the paper's (A_j - A_i) r = 0 over pose pairs")
      ->default_str("pivot")
      ->group(estimation);

  const std::string frame =
      "tool frame (logs with orientation rows, datasets/FORMAT.md \"Tool "
      "orientation\")";
  AddNumber(solve, "--jog-sigma", &s.jog_sigma_mm, Range::Above(0),
            "positioning noise of jog rows per axis, the robot's "
            "repeatability, mm")
      ->type_name("MM")
      ->default_str("0.03")
      ->group(frame);
  AddSwitch(solve, "--free-spin", &s.free_spin,
            "the tool is 5D on purpose (a torch, a nozzle): with one taught "
            "axis the spin about it is the convention's (the rotation "
            "closest to the flange's) and the frame is OK rather than "
            "UNDERDETERMINED; the free axis is still named")
      ->group(frame);

  const std::string server = "server (default: solve here, in this process)";
  AddServer(solve, &s.server,
            "solve on tcpcal-server instead: the same results, the same "
            "output; port " +
                std::to_string(kDefaultPort) +
                " when none is given ($TCPCAL_SERVER is not read: say it "
                "here). Several servers: HOST:PORT,HOST:PORT,... (calls are "
                "balanced; a server that is down is avoided)");
  solve->get_option("--server")->group(server);
  AddSwitch(solve, "--save", &s.save,
            "keep each OK result in the server's tool library under its "
            "robot and tool (needs --server); the revision and drift of each "
            "save go to stderr")
      ->group(server);
  AddNumber(solve, "--max-rms", &s.max_rms_mm, Range::AtLeast(0),
            "with --save: do not save a result whose RMS residual exceeds MM")
      ->type_name("MM")
      ->default_str("no limit")
      ->group(server);
  AddNumber(solve, "--max-residual", &s.max_residual_mm, Range::AtLeast(0),
            "with --save: do not save a result whose largest residual "
            "exceeds MM")
      ->type_name("MM")
      ->default_str("no limit")
      ->group(server);
  AddText(solve, "--note", &s.note,
          "with --save: a note kept with each saved record")
      ->group(server);
  AddText(solve, "--request-id", &s.request_id,
          "with --save: the request id of every save of this run. Running "
          "the same command again with the same ID (say, after a timeout) "
          "returns the records the first run saved instead of adding "
          "revisions; use a new ID for a new calibration")
      ->type_name("ID")
      ->default_str("a new id per save")
      ->group(server);
  AddNumber(solve, "--timeout", &s.timeout_s, Range::Above(0),
            "with --server: give up after S seconds")
      ->type_name("S")
      ->default_str("60 plus 10 ms per problem")
      ->group(server);
  AddConnection(solve, &s.connection, server);

  AddFormat(solve, &s.json,
            "text: a table; json: the protobuf JSON of the batch response "
            "(tcpcal.v1.BatchResponse, proto field names, every field)");
  flags::AddInt(solve, "--threads", &s.threads, 0,
                std::numeric_limits<int>::max(), "solver threads; 0: all cores")
      ->group("output");
  AddSwitch(solve, "--quiet", &s.quiet,
            "no progress and no save reports on stderr (a drift over the "
            "limit and a result not saved are still reported)")
      ->group("output");
  if (for_export) {
    for (const char* name :
         {"--server", "--save", "--max-rms", "--max-residual", "--note",
          "--request-id", "--timeout", "--tls-ca", "--tls-cert", "--tls-key",
          "--token-file", "--format", "--robot-model-name"}) {
      solve->remove_option(solve->get_option(name));
    }
  }
}

// tools and models: the libraries of tcpcal-server.
void CommandLine::AddLibraryCommands() {
  LibraryFlags& l = library_;
  ControllerFlags& c = controller_;
  auto library = [&](const std::string& name, const std::string& what,
                     const std::string& description) {
    CLI::App* app = app_->add_subcommand(name, description);
    app->footer(Format(kLibraryExitStatus, what));
    AddServer(app, &l.server,
              "tcpcal-server; several: HOST:PORT,HOST:PORT,... (balanced, "
              "a server that is down avoided)");
    app->get_option("--server")->group("server");
    AddNumber(app, "--timeout", &l.timeout_s, Range::Above(0),
              "give up after S seconds")
        ->type_name("S")
        ->group("server");
    AddConnection(app, &l.connection, "server");
    return app;
  };
  auto verb = [&](CLI::App* parent, const std::string& name,
                  const std::string& description) {
    return flags::AddSubcommandWithParentFlags(parent, name, description);
  };

  CLI::App* tools = library(
      "tools", "tool",
      "the tool library of tcpcal-server: list, show, history, delete, "
      "export, import\n"
      "\n"
      "Every calibration saved with `tcpcal solve --server HOST --save` is "
      "kept under its robot and tool with its revision (1, 2, ...), its "
      "drift from the one before and the caller's note.");
  AddFormat(tools, &l.json,
            "text: a table; json: the protobuf JSON, list and history as "
            "ListToolsResponse / ToolHistoryResponse, show and delete as "
            "ToolRecord");
  CLI::App* tools_list =
      verb(tools, "list", "the current TCP of every tool (of ROBOT)");
  tools_list->add_option("ROBOT", l.robot);
  CLI::App* tools_show = verb(tools, "show", "a tool's current record in full");
  CLI::App* tools_history = verb(
      tools, "history", "every record of a tool, oldest first, with deletions");
  CLI::App* tools_delete =
      verb(tools, "delete", "delete a tool (its history stays)");
  for (CLI::App* app : {tools_show, tools_history, tools_delete}) {
    app->add_option("ROBOT", l.robot)->required();
    app->add_option("TOOL", l.tool)->required();
  }
  AddText(tools_delete, "--note", &l.note,
          "a note kept with the deletion record");
  CLI::App* tools_export =
      verb(tools, "export",
           "write the current records of ROBOT's tools (or of TOOL) in a robot "
           "controller's syntax\n"
           "\n"
           "The same text as `tcpcal export`, from the tool library: a comment "
           "names each tool's robot, revision, source, time and RMS.");
  tools_export->footer(kExportExitStatus);
  AddExportFlags(tools_export, &c);
  CLI::App* tools_import = verb(
      tools, "import",
      "save the tool data of a controller's backup FILE in the tool library\n"
      "\n"
      "Reads a KUKA $config.dat (TOOL_DATA with TOOL_NAME), an ABB RAPID "
      "module or system file (tooldata declarations), a FANUC TP listing "
      "with UTOOL assignments (as `tcpcal export` writes them) or URScript "
      "set_tcp lines, and saves each tool under ROBOT as a record of kind "
      "imported (method: direct input), a rotated tool with its rotation as "
      "the record's tool frame, so that the next calibration of the tool "
      "reports its drift from the controller's data. Unused slots "
      "(all zero) are skipped; a malformed declaration is refused with its "
      "line, and the good ones are still saved.");
  tools_import->footer(kImportExitStatus);
  AddController(tools_import, &c.controller,
                "the controller FILE is from; required");
  tools_import->add_option("FILE", c.file, "the controller's file")->required();
  AddSwitch(tools_import, "--dry-run", &c.dry_run,
            "print what would be saved and save nothing (no server is "
            "called)")
      ->group("controller");
  AddText(tools_import, "--note", &l.note,
          "a note kept with each imported record")
      ->group("controller");
  AddText(tools_export, "--robot", &l.robot,
          "the robot whose tools to export; required")
      ->type_name("NAME")
      ->group("controller");
  AddText(tools_import, "--robot", &l.robot,
          "the robot to save the file's tools under; required")
      ->type_name("NAME")
      ->group("controller");
  tools_export->add_option("TOOL", l.tool, "one tool; none: every tool");

  CLI::App* models = library(
      "models", "model",
      "the robot-model library of tcpcal-server: save, list, show, history, "
      "delete\n"
      "\n"
      "A model kept under a name lets a cell send only joint angles and its "
      "robot's name: `tcpcal solve --server HOST --robot-model-name NAME`.");
  AddFormat(models, &l.json,
            "text: a table; json: the protobuf JSON, list and history as "
            "ListRobotModelsResponse / RobotModelHistoryResponse, the others "
            "as RobotModelRecord");
  CLI::App* models_save =
      verb(models, "save", "keep a robot model (URDF or DH table) under NAME");
  models_save->add_option("NAME", l.name)->required();
  models_save->add_option("FILE", l.file)->required();
  AddText(models_save, "--base-link", &l.base_link,
          "URDF: the link of the world frame")
      ->type_name("NAME")
      ->default_str("the root link");
  AddText(models_save, "--flange-link", &l.flange_link, "URDF: the flange link")
      ->type_name("NAME")
      ->default_str("the single leaf link");
  AddText(models_save, "--note", &l.note, "a note kept with the revision");
  CLI::App* models_list =
      verb(models, "list", "the current revision of every model");
  CLI::App* models_show =
      verb(models, "show", "a model's current revision in full");
  CLI::App* models_history =
      verb(models, "history", "every revision of a model, oldest first");
  CLI::App* models_delete =
      verb(models, "delete", "delete a model (its history stays)");
  for (CLI::App* app : {models_show, models_history, models_delete}) {
    app->add_option("NAME", l.name)->required();
  }
  AddText(models_delete, "--note", &l.note,
          "a note kept with the deletion record");

  // Which command ran: each (sub)command's callback names it.
  const std::pair<CLI::App*, Command> commands[] = {
      {tools_list, Command::kToolsList},
      {tools_show, Command::kToolsShow},
      {tools_history, Command::kToolsHistory},
      {tools_delete, Command::kToolsDelete},
      {tools_export, Command::kToolsExport},
      {tools_import, Command::kToolsImport},
      {models_save, Command::kModelsSave},
      {models_list, Command::kModelsList},
      {models_show, Command::kModelsShow},
      {models_history, Command::kModelsHistory},
      {models_delete, Command::kModelsDelete},
  };
  for (const auto& [app, command] : commands) {
    app->parse_complete_callback(
        [this, command = command] { command_ = command; });
  }
}

CommandLine::~CommandLine() = default;

bool CommandLine::remote() const {
  if (command_ == Command::kNone || command_ == Command::kExport) return false;
  return command_ != Command::kSolve || !solve_.server.empty();
}

const CLI::App* CommandLine::Leaf() const {
  const CLI::App* app = app_.get();
  while (!app->get_subcommands().empty()) app = app->get_subcommands().front();
  return app;
}

std::string CommandLine::command_path() const {
  return flags::CommandPath(*Leaf());
}

std::optional<int> CommandLine::Parse(const std::vector<std::string>& args,
                                      std::ostream& out, std::ostream& err) {
  command_ = Command::kNone;
  if (std::optional<int> done = flags::Parse(*app_, args, out, err)) {
    return done;
  }
  solve_.server = WithDefaultPort(solve_.server);
  library_.server = WithDefaultPort(library_.server);
  if (command_ == Command::kSolve || command_ == Command::kExport) {
    if (std::optional<std::string> why = CheckSolve()) {
      return flags::UsageError(*Leaf(), *why, err);
    }
  }
  if (command_ == Command::kExport || command_ == Command::kToolsExport ||
      command_ == Command::kToolsImport) {
    if (std::optional<std::string> why = CheckController()) {
      return flags::UsageError(*Leaf(), *why, err);
    }
  }
  // The library commands (tools ..., models ...) take the connection flags
  // on their parent; solve checks its own in CheckSolve, export has none.
  if (command_ != Command::kNone && command_ != Command::kSolve &&
      command_ != Command::kExport) {
    if (std::optional<std::string> why = CheckConnection(library_.connection)) {
      const bool tools = command_ == Command::kToolsList ||
                         command_ == Command::kToolsShow ||
                         command_ == Command::kToolsHistory ||
                         command_ == Command::kToolsDelete ||
                         command_ == Command::kToolsExport ||
                         command_ == Command::kToolsImport;
      return flags::UsageError(
          *app_->get_subcommand(tools ? "tools" : "models"), *why, err);
    }
  }
  return std::nullopt;
}

std::optional<std::string> CommandLine::CheckSolve() const {
  const SolveFlags& s = solve_;
  if (!s.cad_tcp.empty() && !s.cad_frame.empty()) {
    return "--cad-tcp and --cad-frame both give the CAD TCP; give one";
  }
  if (s.files.empty() && s.cad_tcp.empty() && s.cad_frame.empty()) {
    return "no FILE given";
  }
  if (s.save && s.server.empty()) {
    return "--save stores in the tool library of a server: give --server";
  }
  if (!s.request_id.empty() && !s.save) {
    return "--request-id names the saves of a run: give --save";
  }
  if (s.server.empty() && (s.max_rms_mm > 0.0 || s.max_residual_mm > 0.0 ||
                           !s.note.empty() || s.timeout_s > 0.0)) {
    return "--max-rms, --max-residual, --note and --timeout need --server";
  }
  if (s.server.empty() && s.connection.any()) {
    return "--tls-ca, --tls-cert, --tls-key and --token-file are for a "
           "server: give --server";
  }
  if (std::optional<std::string> why = CheckConnection(s.connection)) {
    return why;
  }
  if (!s.pin.empty() && !s.reference_tcp.empty()) {
    return "--pin and --reference-tcp are two different methods; give one";
  }
  if (!s.robot_model_name.empty() && s.server.empty()) {
    return "--robot-model-name names a model of a server's library: give "
           "--server (or --robot-model FILE)";
  }
  if (!s.robot_model_name.empty() && !s.robot_model.empty()) {
    return "--robot-model and --robot-model-name: give one";
  }
  if (s.robot_model.empty() &&
      (!s.base_link.empty() || !s.flange_link.empty())) {
    return "--base-link and --flange-link name links of --robot-model FILE";
  }
  return std::nullopt;
}

std::optional<std::string> CommandLine::CheckController() const {
  const ControllerFlags& c = controller_;
  if (c.controller == ControllerKind::kNone) {
    return "give --controller NAME (one of kuka, abb, fanuc, ur)";
  }
  if (library_.json && (command_ == Command::kToolsExport ||
                        command_ == Command::kToolsImport)) {
    return "--format json: the output is the controller's own syntax, resp. "
           "a table of what was saved; leave --format out";
  }
  if ((command_ == Command::kToolsExport ||
       command_ == Command::kToolsImport) &&
      library_.robot.empty()) {
    return "give --robot NAME";
  }
  if (command_ == Command::kToolsImport) return std::nullopt;
  const bool abb = c.controller == ControllerKind::kAbb;
  const bool has_mass = c.mass_kg > 0.0;
  const bool has_cog = !c.cog_mm.empty();
  if (abb && (!has_mass || !has_cog)) {
    return "abb needs the tool's load, --mass KG and --cog X,Y,Z (mm, "
           "flange frame): an ABB controller refuses a tooldata without "
           "one, and a wrong load misleads its motion and collision "
           "supervision";
  }
  if (!abb && (has_mass || has_cog)) {
    return "--mass and --cog are ABB's load data; this controller's export "
           "has none";
  }
  if (c.fanuc_register != 0 && c.controller != ControllerKind::kFanuc) {
    return "--register is FANUC's position register; give it with "
           "--controller fanuc";
  }
  if (c.number != 0 && (c.controller == ControllerKind::kAbb ||
                        c.controller == ControllerKind::kUr)) {
    return "--number: ABB and UR tools have names, not numbers; give --name";
  }
  return std::nullopt;
}

}  // namespace tcpcal::cli
