// The tcpcal command line: its commands, their flags and help (CLI11,
// through tcpcal::flags), shared by the three binaries behind the `tcpcal`
// command (see helpers.h). Plain C++: no protobuf, no gRPC, so that
// `tcpcal help` and bad usage are answered by a program that loads nothing
// else.
#ifndef TCPCAL_CLI_COMMANDS_H_
#define TCPCAL_CLI_COMMANDS_H_

#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace CLI {
class App;
}  // namespace CLI

namespace tcpcal::cli {

// Exit codes of every command.
inline constexpr int kExitOk = 0;           // every problem solved OK
inline constexpr int kExitNotOk = 1;        // some problem is not OK
inline constexpr int kExitRefused = 2;      // bad usage or unreadable input
inline constexpr int kExitUnavailable = 3;  // the server failed the call

// tcpcal-server's port when --server names none.
inline constexpr int kDefaultPort = 50051;

// --server's value as gRPC wants it: HOST and [IPV6] get the default port
// (gRPC itself would take 443); HOST:PORT, [IPV6]:PORT and gRPC target URIs
// (dns:, ipv4:, ipv6:, unix:) are kept.
std::string WithDefaultPort(const std::string& address);

// The estimator's choices as the flags name them (the engine maps them to
// the proto's enums; kDefault leaves the proto field unset).
enum class Loss { kDefault, kNone, kHuber, kCauchy, kSoftL1, kTukey };
enum class Formulation { kDefault, kPivot, kPairwise };

// How to reach a tcpcal-server that wants TLS or a bearer token (README,
// "Security"). Files are PEM; the token comes from token_file (its first
// line) or else from the environment variable TCPCAL_TOKEN.
struct ConnectionFlags {
  std::string tls_ca;
  std::string tls_cert;
  std::string tls_key;
  std::string token_file;
  // Whether any was given.
  bool any() const {
    return !tls_ca.empty() || !tls_cert.empty() || !tls_key.empty() ||
           !token_file.empty();
  }
};

struct SolveFlags {
  std::vector<std::string> files;
  // X,Y,Z (mm) and for reference_tcp and cad_tcp optionally SIGMA (mm);
  // empty when not given.
  std::vector<double> reference_tcp;
  std::vector<double> pin;
  std::vector<double> cad_tcp;
  // The CAD tool frame X,Y,Z,A,B,C (mm, KUKA degrees) and optionally
  // SIGMA_MM,SIGMA_DEG; empty when not given.
  std::vector<double> cad_frame;
  // The tool is 5D on purpose: one taught axis, the spin the convention's.
  bool free_spin = false;
  std::string robot;
  std::string tool;
  // Joint-angle logs: the model file or its name in the server's library,
  // and the URDF link names.
  std::string robot_model;
  std::string robot_model_name;
  std::string base_link;
  std::string flange_link;
  Loss loss = Loss::kDefault;
  double loss_scale_mm = 0.0;
  double sigma_mm = 0.0;
  double outlier_threshold_sigma = 0.0;
  // Positioning noise of jog rows, mm; 0: the engine's default (0.03).
  double jog_sigma_mm = 0.0;
  Formulation formulation = Formulation::kDefault;
  bool json = false;
  int threads = 0;
  bool quiet = false;
  // Empty: solve in this process.
  std::string server;
  ConnectionFlags connection;
  bool save = false;
  double max_rms_mm = 0.0;
  double max_residual_mm = 0.0;
  std::string note;
  // With --save: the request id of every save of the run; empty: a new id
  // per save.
  std::string request_id;
  double timeout_s = 0.0;
};

// tools and models: the library of tcpcal-server.
struct LibraryFlags {
  std::string server = "127.0.0.1:50051";
  ConnectionFlags connection;
  bool json = false;
  double timeout_s = 30.0;
  std::string note;
  // tools: ROBOT (list: empty for every robot) and TOOL; models: NAME and,
  // for save, FILE with the URDF link names.
  std::string robot;
  std::string tool;
  std::string name;
  std::string file;
  std::string base_link;
  std::string flange_link;
};

// The robot controllers whose tool data `export`, `tools export` and
// `tools import` speak (tcpcal::controllers; commands.cc links none of it).
enum class ControllerKind { kNone, kKuka, kAbb, kFanuc, kUr };

// The controller flags of export, tools export and tools import.
struct ControllerFlags {
  ControllerKind controller = ControllerKind::kNone;
  // The first tool's number; the others follow (N + 1, ...). 0: 1, 2, ...
  int number = 0;
  // The one tool's name in the controller; empty: its tcpcal name made a
  // legal identifier.
  std::string name;
  // ABB's load data: the mass (kg, < 0: not given) and the centre of
  // gravity (X,Y,Z mm in the flange frame, empty: not given).
  double mass_kg = -1.0;
  std::vector<double> cog_mm;
  // FANUC's position register; 0: not given (50).
  int fanuc_register = 0;
  // Empty: stdout.
  std::string out;
  // tools import: the controller's file, and only print what would be
  // saved.
  std::string file;
  bool dry_run = false;
};

enum class Command {
  kNone,
  kSolve,
  kExport,
  kToolsExport,
  kToolsImport,
  kToolsList,
  kToolsShow,
  kToolsHistory,
  kToolsDelete,
  kModelsSave,
  kModelsList,
  kModelsShow,
  kModelsHistory,
  kModelsDelete,
};

class CommandLine {
 public:
  CommandLine();
  ~CommandLine();
  CommandLine(const CommandLine&) = delete;
  CommandLine& operator=(const CommandLine&) = delete;

  // Parses args (without the program name) and checks the flags' combinations.
  // Returns the exit status when the run ends here (help or version on out:
  // 0; bad usage on err: 2); nullopt: run command().
  std::optional<int> Parse(const std::vector<std::string>& args,
                           std::ostream& out, std::ostream& err);

  Command command() const { return command_; }
  // Whether command() talks to tcpcal-server (solve --server, tools,
  // models; not export, which solves here): only tcpcal-remote links gRPC.
  bool remote() const;
  const SolveFlags& solve() const { return solve_; }
  const LibraryFlags& library() const { return library_; }
  const ControllerFlags& controller() const { return controller_; }
  // "tcpcal tools show", for messages.
  std::string command_path() const;

 private:
  void AddSolveFlags(CLI::App* solve, bool for_export);
  void AddLibraryCommands();
  // The innermost subcommand given (the root before Parse).
  const CLI::App* Leaf() const;
  std::optional<std::string> CheckSolve() const;
  std::optional<std::string> CheckController() const;

  std::unique_ptr<CLI::App> app_;
  SolveFlags solve_;
  LibraryFlags library_;
  ControllerFlags controller_;
  Command command_ = Command::kNone;
};

}  // namespace tcpcal::cli

#endif  // TCPCAL_CLI_COMMANDS_H_
