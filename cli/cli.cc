#include "cli/cli.h"

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <mutex>
#include <optional>
#include <set>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "cli/cli_tools.h"
#include "cli/flags.h"
#include "cli/output.h"
#include "client/client.h"
#include "engine/batch.h"
#include "engine/convert.h"
#include "io/approach_log.h"
#include "io/robot_model_file.h"
#include "solver/rotation.h"

namespace tcpcal {
namespace {

constexpr char kVersion[] = "tcpcal 0.1.0";

constexpr char kUsage[] = R"(tcpcal: tool centre point calibration

usage:
  tcpcal solve [options] FILE...   calibrate the approach logs in FILE...
                                   (locally, or on tcpcal-server: --server)
  tcpcal tools list [ROBOT]        the tool library of tcpcal-server
  tcpcal tools show ROBOT TOOL
  tcpcal tools history ROBOT TOOL
  tcpcal tools delete ROBOT TOOL
  tcpcal models save|list|show|history|delete ...
                                   the robot-model library of tcpcal-server
  tcpcal help [solve|tools|models] this text, or the options of a command
  tcpcal --version

Run `tcpcal COMMAND --help` for the options of solve, tools and models.
)";

constexpr char kSolveUsage[] = R"(usage: tcpcal solve [options] FILE...

Reads approach logs (CSV, see FORMAT.md: one pose a row; rows sharing robot
and tool form one problem) and prints each problem's TCP in the flange frame
(mm) with its covariance, residuals, outliers and observability.

method (default: multi-approach, several approaches of one pin per group):
  --reference-tcp X,Y,Z[,SIGMA]  the reference tool's TCP (mm) for logs with
                                 role=reference rows (base-tool method);
                                 SIGMA: its standard deviation per axis (mm)
  --pin X,Y,Z                    the pin tip's measured world position (mm):
                                 the direct method, TCP = A^-1 pin, averaged
  --cad-tcp X,Y,Z[,SIGMA]        a CAD TCP (mm). Without SIGMA it is taken as
                                 given and the poses are not used; with SIGMA
                                 (mm per axis) it is a prior for the solve
  --cad-frame X,Y,Z,A,B,C[,SIGMA_MM,SIGMA_DEG]
                                 a CAD tool frame: the TCP (mm) and the
                                 rotation flange -> tool as KUKA A,B,C
                                 (degrees); the orientation counterpart of
                                 --cad-tcp (without the sigmas taken as
                                 given, with them a prior for the solve)
  --robot NAME --tool NAME       name the problem when there is no FILE
                                 (--cad-tcp alone) or the log has no columns
joint-angle logs (columns j1..jN instead of a flange pose; degrees, or
radians after a `# angle unit: rad` line):
  --robot-model FILE   the robot's kinematic model, a URDF (*.urdf) or a DH
                       table (*.dh.json, see FORMAT.md); required for joint
                       logs, not used for logs of flange poses
  --robot-model-name NAME
                       with --server: the model kept under NAME in the
                       server's robot-model library (`tcpcal models save`)
  --base-link NAME     URDF: the link of the world frame (default: the root)
  --flange-link NAME   URDF: the flange link (default: the single leaf link)
estimation:
  --loss NAME          none | huber | cauchy | soft_l1 | tukey (default cauchy)
  --loss-scale MM      residual norm where the loss starts to down-weight
                       (default: 3 sigma, sigma robustly estimated from the
                       initial residuals as median distance / 1.5382)
  --sigma MM           touch noise per axis, e.g. the robot's repeatability;
                       default: estimated from the inlier residuals
  --outlier-threshold K
                       flag a pose as an outlier when its tip miss exceeds
                       K sigma (default 4.03, the 3-dof chi-square 99.9% point;
                       with sigma estimated, the threshold of the same
                       false-alarm rate: 5.69 sigma-hat for 6 poses on a pin)
  --formulation NAME   pivot (default: TCP and one pin per group) | pairwise
                       (the paper's (A_j - A_i) r = 0 over pose pairs; it
                       takes no orientation rows)
tool frame (logs with orientation rows, FORMAT.md "Tool orientation"):
  --jog-sigma MM       positioning noise of jog rows per axis, the robot's
                       repeatability (default 0.03)
  --free-spin          the tool is 5D on purpose (a torch, a nozzle): with
                       one taught axis the spin about it is the convention's
                       (the rotation closest to the flange's) and the frame
                       is OK rather than UNDERDETERMINED
server (default: solve here, in this process):
  --server HOST:PORT   solve on tcpcal-server instead (same results, same
                       output); $TCPCAL_SERVER is not read: say it here.
                       Several servers: HOST:PORT,HOST:PORT,... (calls are
                       balanced; a server that is down is avoided)
  --save               store each OK result in the server's tool library
                       under its robot and tool (needs --server); the
                       revision and drift of each save go to stderr
  --max-rms MM         with --save: do not save a result whose RMS residual
                       exceeds MM
  --max-residual MM    with --save: do not save a result whose largest
                       residual exceeds MM
  --note TEXT          with --save: a note kept with each saved record
  --request-id ID      with --save: the request id of every save of this
                       run. Running the same command again with the same ID
                       (say, after a timeout) returns the records the first
                       run saved instead of adding revisions; use a new ID
                       for a new calibration. Default: a new id per save
  --timeout S          with --server: give up after S seconds (default: 60
                       plus 10 ms per problem)
output:
  --format NAME        text (default: a table) | json (the protobuf JSON of
                       the batch response, every field printed)
  --threads N          solver threads (default: all cores)
  --quiet              no progress and no save reports on stderr (a drift
                       over the limit is still reported)

exit status: 0 every problem OK, 1 some problem not OK (underdetermined,
invalid input, failed), 2 bad usage or a file refused as a whole, 3 the
server could not be reached or failed the call.
)";

struct SolveFlags {
  std::vector<std::string> files;
  std::optional<std::vector<double>> reference_tcp;
  std::optional<std::vector<double>> pin;
  std::optional<std::vector<double>> cad_tcp;
  // X,Y,Z,A,B,C[,SIGMA_MM,SIGMA_DEG].
  std::optional<std::vector<double>> cad_frame;
  bool free_spin = false;
  std::string robot;
  std::string tool;
  // Joint-angle logs: the model file and the URDF link names.
  std::string robot_model;
  std::string robot_model_name;
  RobotModelFileOptions robot_model_links;
  v1::SolveOptions options;
  bool json = false;
  int threads = 0;
  bool quiet = false;
  std::string server;
  bool save = false;
  double max_rms = 0.0;
  double max_residual = 0.0;
  std::string note;
  std::string request_id;
  double timeout_s = 0.0;
};

// --pin, --reference-tcp, --cad-tcp: X,Y,Z (mm), and with_sigma also
// X,Y,Z,SIGMA (SIGMA >= 0, mm per axis).
FlagSet::Setter PointSetter(bool with_sigma,
                            std::optional<std::vector<double>>* point) {
  const NumberList list(Range(), 3, with_sigma ? 4 : 3,
                        with_sigma ? "X,Y,Z or X,Y,Z,SIGMA" : "X,Y,Z");
  return [list, point](const std::string& text, std::string* why) {
    std::vector<double> numbers;
    if (!ParseNumberList(text, list, &numbers, why)) return false;
    if (numbers.size() == 4 && numbers[3] < 0.0) {
      *why = "SIGMA must be >= 0";
      return false;
    }
    *point = std::move(numbers);
    return true;
  };
}

// Returns false with *error on bad usage; *help when --help was asked.
bool ParseSolveFlags(const std::vector<std::string>& args, SolveFlags* flags,
                     bool* help, std::string* error) {
  *help = false;
  v1::SolveOptions& options = flags->options;
  v1::Loss loss = options.loss();
  double loss_scale_mm = options.loss_scale_mm();
  double sigma_mm = options.sigma_mm();
  double outlier_threshold_sigma = options.outlier_threshold_sigma();
  double jog_sigma_mm = options.jog_sigma_mm();
  v1::Formulation formulation = options.formulation();
  // The flags' help is kSolveUsage.
  FlagSet set;
  set.Add("reference-tcp", PointSetter(true, &flags->reference_tcp), "");
  set.Add("pin", PointSetter(false, &flags->pin), "");
  set.Add("cad-tcp", PointSetter(true, &flags->cad_tcp), "");
  set.Add(
      "cad-frame",
      [flags](const std::string& text, std::string* why) {
        const NumberList list(Range(), 6, 8,
                              "X,Y,Z,A,B,C or X,Y,Z,A,B,C,SIGMA_MM,SIGMA_DEG");
        std::vector<double> numbers;
        if (!ParseNumberList(text, list, &numbers, why)) return false;
        if (numbers.size() == 7) {
          *why = "give both SIGMA_MM and SIGMA_DEG, or neither";
          return false;
        }
        if (numbers.size() == 8 && (numbers[6] < 0.0 || numbers[7] < 0.0)) {
          *why = "SIGMA_MM and SIGMA_DEG must be >= 0";
          return false;
        }
        flags->cad_frame = std::move(numbers);
        return true;
      },
      "");
  set.AddSwitch("free-spin", &flags->free_spin, "");
  set.AddDouble("jog-sigma", &jog_sigma_mm, Range::Above(0), "");
  set.AddString("robot", &flags->robot, "");
  set.AddString("tool", &flags->tool, "");
  set.AddString("robot-model", &flags->robot_model, "");
  set.AddString("robot-model-name", &flags->robot_model_name, "");
  set.AddString("base-link", &flags->robot_model_links.base_link, "");
  set.AddString("flange-link", &flags->robot_model_links.flange_link, "");
  set.AddChoice("loss", &loss,
                {{"none", v1::LOSS_NONE},
                 {"huber", v1::LOSS_HUBER},
                 {"cauchy", v1::LOSS_CAUCHY},
                 {"soft_l1", v1::LOSS_SOFT_L1, {"soft-l1"}},
                 {"tukey", v1::LOSS_TUKEY}},
                "");
  set.AddDouble("loss-scale", &loss_scale_mm, Range::AtLeast(0), "");
  set.AddDouble("sigma", &sigma_mm, Range::AtLeast(0), "");
  set.AddDouble("outlier-threshold", &outlier_threshold_sigma, Range::Above(0),
                "");
  set.AddChoice("formulation", &formulation,
                {{"pivot", v1::FORMULATION_PIVOT},
                 {"pairwise", v1::FORMULATION_PAIRWISE}},
                "");
  set.AddChoice("format", &flags->json, {{"text", false}, {"json", true}}, "");
  set.AddString("server", &flags->server, "");
  set.AddSwitch("save", &flags->save, "");
  set.AddDouble("max-rms", &flags->max_rms, Range::AtLeast(0), "");
  set.AddDouble("max-residual", &flags->max_residual, Range::AtLeast(0), "");
  set.AddString("note", &flags->note, "");
  set.AddString("request-id", &flags->request_id, "");
  set.AddDouble("timeout", &flags->timeout_s, Range::Above(0), "");
  set.Add(
      "threads",
      [flags](const std::string& text, std::string* why) {
        int threads = 0;
        if (!absl::SimpleAtoi(text, &threads) || threads < 0) {
          *why = absl::StrCat("'", text, "' is not a count");
          return false;
        }
        flags->threads = threads;
        return true;
      },
      "");
  set.AddSwitch("quiet", &flags->quiet, "");
  if (!set.Parse(args, &flags->files, error)) return false;
  if (set.help_requested()) {
    *help = true;
    return true;
  }
  options.set_loss(loss);
  options.set_loss_scale_mm(loss_scale_mm);
  options.set_sigma_mm(sigma_mm);
  options.set_outlier_threshold_sigma(outlier_threshold_sigma);
  options.set_jog_sigma_mm(jog_sigma_mm);
  options.set_formulation(formulation);
  if (flags->cad_tcp && flags->cad_frame) {
    *error = "--cad-tcp and --cad-frame both give the CAD TCP; give one";
    return false;
  }
  if (flags->files.empty() && !flags->cad_tcp && !flags->cad_frame) {
    *error = "no FILE given";
    return false;
  }
  if (flags->save && flags->server.empty()) {
    *error = "--save stores in the tool library of a server: give --server";
    return false;
  }
  if (!flags->request_id.empty() && !flags->save) {
    *error = "--request-id names the saves of a run: give --save";
    return false;
  }
  if (flags->server.empty() &&
      (flags->max_rms > 0.0 || flags->max_residual > 0.0 ||
       !flags->note.empty() || flags->timeout_s > 0.0)) {
    *error = "--max-rms, --max-residual, --note and --timeout need --server";
    return false;
  }
  if (flags->pin && flags->reference_tcp) {
    *error = "--pin and --reference-tcp are two different methods; give one";
    return false;
  }
  if (!flags->robot_model_name.empty() &&
      (flags->server.empty() || !flags->robot_model.empty())) {
    *error = flags->server.empty()
                 ? "--robot-model-name names a model of a server's library: "
                   "give --server (or --robot-model FILE)"
                 : "--robot-model and --robot-model-name: give one";
    return false;
  }
  if (flags->robot_model.empty() &&
      (!flags->robot_model_links.base_link.empty() ||
       !flags->robot_model_links.flange_link.empty())) {
    *error = "--base-link and --flange-link name links of --robot-model FILE";
    return false;
  }
  return true;
}

// Joint-angle logs: reads the --robot-model file (at most once, into
// *model) and gives it to the problems of a joint log. False with *error
// when the log needs a model that is not given or cannot be read.
bool AttachRobotModel(const SolveFlags& flags, const std::string& file,
                      ApproachLog* log, std::optional<v1::RobotModel>* model,
                      std::string* error) {
  if (log->joint_count == 0) return true;
  if (!flags.robot_model_name.empty()) {
    for (LogProblem& p : log->problems) {
      p.problem.set_robot_model_name(flags.robot_model_name);
    }
    return true;
  }
  if (flags.robot_model.empty()) {
    *error = absl::StrCat(file, ": a joint-angle log (columns j1..j",
                          log->joint_count,
                          "); give the robot's model with --robot-model FILE "
                          "(URDF or DH table), or with --server, "
                          "--robot-model-name NAME");
    return false;
  }
  if (!model->has_value()) {
    absl::StatusOr<v1::RobotModel> read =
        ReadRobotModelFile(flags.robot_model, flags.robot_model_links);
    if (!read.ok()) {
      *error = std::string(read.status().message());
      return false;
    }
    *model = *std::move(read);
  }
  for (LogProblem& p : log->problems) {
    *p.problem.mutable_robot_model() = **model;
  }
  return true;
}

v1::Vector3 ToVector(const std::vector<double>& v) {
  v1::Vector3 out;
  out.set_x(v[0]);
  out.set_y(v[1]);
  out.set_z(v[2]);
  return out;
}

// Puts the command line's knowns and options into a problem read from a log.
void ApplyFlags(const SolveFlags& flags, v1::Problem* problem) {
  *problem->mutable_options() = flags.options;
  if (problem->robot().empty()) problem->set_robot(flags.robot);
  if (problem->tool().empty()) problem->set_tool(flags.tool);
  if (flags.reference_tcp) {
    *problem->mutable_reference_tcp() = ToVector(*flags.reference_tcp);
    if (flags.reference_tcp->size() == 4) {
      const double s2 = (*flags.reference_tcp)[3] * (*flags.reference_tcp)[3];
      for (int i = 0; i < 9; ++i) {
        problem->add_reference_tcp_covariance(i % 4 == 0 ? s2 : 0.0);
      }
    }
  }
  if (flags.pin) {
    *problem->mutable_pin() = ToVector(*flags.pin);
    problem->set_method(v1::METHOD_DIRECT_MEASURED);
  }
  if (flags.cad_tcp) {
    v1::KnownTcp* cad = problem->mutable_cad_tcp();
    *cad->mutable_tcp() = ToVector(*flags.cad_tcp);
    const double sigma = flags.cad_tcp->size() == 4 ? (*flags.cad_tcp)[3] : 0.0;
    cad->set_sigma_mm(sigma);
    if (sigma == 0.0) problem->set_method(v1::METHOD_DIRECT_CAD);
  }
  if (flags.cad_frame) {
    const std::vector<double>& f = *flags.cad_frame;
    const bool with_sigma = f.size() == 8;
    v1::KnownTcp* cad = problem->mutable_cad_tcp();
    *cad->mutable_tcp() = ToVector(f);
    cad->set_sigma_mm(with_sigma ? f[6] : 0.0);
    Eigen::Matrix3d r;
    std::string unused;  // Finite angles always make a rotation.
    RotationFromKukaAbc(f[3], f[4], f[5], &r, &unused);
    const Eigen::Quaterniond q(r);
    v1::KnownFrame* frame = problem->mutable_cad_frame();
    frame->mutable_rotation()->set_w(q.w());
    frame->mutable_rotation()->set_x(q.x());
    frame->mutable_rotation()->set_y(q.y());
    frame->mutable_rotation()->set_z(q.z());
    frame->set_sigma_deg(with_sigma ? f[7] : 0.0);
    if (!with_sigma) problem->set_method(v1::METHOD_DIRECT_CAD);
  }
  problem->set_free_spin(flags.free_spin);
}

// Progress on stderr for batches that take more than a second: one line
// per second, and a last line.
class Progress {
 public:
  Progress(std::ostream& err, bool enabled) : err_(err), enabled_(enabled) {}

  void Update(int done, int total) {
    if (!enabled_) return;
    const auto now = std::chrono::steady_clock::now();
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    if (elapsed < 1.0) return;
    if (done < total && now - last_ < std::chrono::seconds(1)) return;
    last_ = now;
    err_ << "tcpcal: solved " << done << "/" << total << " problems ("
         << (100 * done / total) << "%, " << static_cast<int>(elapsed)
         << " s)\n";
  }

 private:
  std::ostream& err_;
  const bool enabled_;
  const std::chrono::steady_clock::time_point start_ =
      std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_ = start_;
};

// Prints the results; the exit code they call for.
int Finish(const SolveFlags& flags, const v1::BatchResponse& response,
           bool refused, std::ostream& out) {
  out << (flags.json ? BatchToJson(response, flags.threads)
                     : ToTable(response));
  if (refused) return kExitRefused;
  for (const v1::Result& r : response.results()) {
    if (r.status() != v1::STATUS_OK) return kExitNotOk;
  }
  return kExitOk;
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
      err << absl::StrFormat(
          "tcpcal: warning: %s moved %.3f mm (%.1f sigma) since revision %d, "
          "over the drift limit (%.3g mm, %.3g sigma): a bent or crashed "
          "tool?\n",
          who, drift.distance_mm(), drift.sigmas(), drift.previous_revision(),
          drift.limit_mm(), drift.limit_sigmas());
    }
    if (quiet) continue;
    if (!save.saved()) {
      err << "tcpcal: " << who << ": " << save.reason() << "\n";
    } else if (each) {
      err << "tcpcal: " << who << ": saved revision "
          << save.record().revision();
      if (drift.has_previous()) {
        err << absl::StrFormat(", drift %.3f mm (%.1f sigma) from revision %d",
                               drift.distance_mm(), drift.sigmas(),
                               drift.previous_revision());
        if (drift.has_rotation()) {
          err << absl::StrFormat(", turned %.3f deg (%.1f sigma)",
                                 drift.rotation().angle_deg(),
                                 drift.rotation().sigmas());
        }
      }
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
absl::Status SolveRemote(const SolveFlags& flags,
                         const std::vector<v1::Problem>& problems,
                         const std::vector<std::string>& row_errors,
                         Progress& progress, v1::BatchResponse* response,
                         std::ostream& err) {
  std::vector<v1::CalibrateRequest> requests;
  std::vector<int> slot;
  for (size_t i = 0; i < problems.size(); ++i) {
    if (!row_errors[i].empty()) {
      *response->mutable_results(i) =
          InvalidInputResult(problems[i], row_errors[i]);
      continue;
    }
    v1::CalibrateRequest& request = requests.emplace_back();
    *request.mutable_problem() = problems[i];
    if (flags.save) {
      v1::SaveRequest* save = request.mutable_save();
      save->set_save(true);
      save->set_max_rms_mm(flags.max_rms);
      save->set_max_residual_mm(flags.max_residual);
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
  std::vector<std::optional<v1::SaveOutcome>> saves(problems.size());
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

int RunSolve(const std::vector<std::string>& args, std::ostream& out,
             std::ostream& err) {
  SolveFlags flags;
  bool help = false;
  std::string error;
  if (!ParseSolveFlags(args, &flags, &help, &error)) {
    err << "tcpcal solve: " << error << "\n"
        << "Run `tcpcal solve --help` for usage.\n";
    return kExitRefused;
  }
  if (help) {
    out << kSolveUsage;
    return kExitOk;
  }
  if (flags.cad_tcp && flags.cad_tcp->size() == 3 && !flags.files.empty()) {
    err << "tcpcal solve: note: --cad-tcp without SIGMA is taken as given; "
           "the poses of the logs are not used\n";
  }
  if (flags.cad_frame && flags.cad_frame->size() == 6 && !flags.files.empty()) {
    err << "tcpcal solve: note: --cad-frame without the sigmas is taken as "
           "given; the poses of the logs are not used\n";
  }
  // Problems in file order; those with bad rows are answered without a solve.
  std::vector<v1::Problem> problems;
  std::vector<std::string> row_errors;
  // The rotations the reader converted, so that a local solve does not
  // convert them again (empty for a joint log).
  std::vector<std::vector<Eigen::Matrix3d>> rotations;
  bool refused = false;
  std::optional<v1::RobotModel> robot_model;
  for (const std::string& file : flags.files) {
    absl::StatusOr<ApproachLog> log = ReadApproachLog(file);
    if (!log.ok()) {
      err << "tcpcal solve: " << log.status().message() << "\n";
      refused = true;
      continue;
    }
    if (!AttachRobotModel(flags, file, &*log, &robot_model, &error)) {
      err << "tcpcal solve: " << error << "\n";
      refused = true;
      continue;
    }
    for (LogProblem& p : log->problems) {
      problems.push_back(std::move(p.problem));
      row_errors.push_back(absl::StrJoin(p.errors, "; "));
      rotations.push_back(std::move(p.world_from_flange_rotations));
    }
  }
  if (flags.files.empty()) {
    problems.emplace_back();
    row_errors.emplace_back();
    rotations.emplace_back();
  }
  for (v1::Problem& problem : problems) ApplyFlags(flags, &problem);

  v1::BatchResponse response;
  for (size_t i = 0; i < problems.size(); ++i) response.add_results();
  if (!flags.request_id.empty()) {
    // A request id names one save of a tool: two problems of one tool
    // would make the second save a "retry" of the first.
    std::set<std::pair<std::string, std::string>> tools;
    for (size_t i = 0; i < problems.size(); ++i) {
      if (!row_errors[i].empty()) continue;
      if (!tools.insert({problems[i].robot(), problems[i].tool()}).second) {
        err << "tcpcal solve: --request-id: two problems save tool '"
            << problems[i].tool() << "' of robot '" << problems[i].robot()
            << "', and one request id names one save of a tool; save them "
               "in separate runs\n";
        return kExitRefused;
      }
    }
  }
  Progress progress(err, !flags.quiet);
  if (!flags.server.empty()) {
    const absl::Status status =
        SolveRemote(flags, problems, row_errors, progress, &response, err);
    if (!status.ok()) {
      err << "tcpcal solve: " << status.message() << "\n";
      return kExitUnavailable;
    }
    return Finish(flags, response, refused, out);
  }
  BatchOptions batch;
  batch.threads = flags.threads;
  batch.progress = [&progress](int done, int total) {
    progress.Update(done, total);
  };
  ParallelFor(static_cast<int>(problems.size()), batch, [&](int i) {
    *response.mutable_results(i) =
        row_errors[i].empty() ? SolveProblem(problems[i], rotations[i])
                              : InvalidInputResult(problems[i], row_errors[i]);
  });

  return Finish(flags, response, refused, out);
}

}  // namespace

int RunCli(const std::vector<std::string>& args, std::ostream& out,
           std::ostream& err) {
  if (args.empty()) {
    err << kUsage;
    return kExitRefused;
  }
  const std::string& command = args[0];
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  if (command == "--help" || command == "-h" || command == "help") {
    if (!rest.empty() && rest[0] == "tools")
      return RunTools({"--help"}, out, err);
    out << (!rest.empty() && rest[0] == "solve" ? kSolveUsage : kUsage);
    return kExitOk;
  }
  if (command == "--version") {
    out << kVersion << "\n";
    return kExitOk;
  }
  if (command == "solve") return RunSolve(rest, out, err);
  if (command == "tools") return RunTools(rest, out, err);
  if (command == "models") return RunModels(rest, out, err);
  err << "tcpcal: unknown command '" << command << "'\n\n" << kUsage;
  return kExitRefused;
}

}  // namespace tcpcal
