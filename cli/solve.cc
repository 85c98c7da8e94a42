#include "cli/solve.h"

#include <memory>
#include <optional>

#include "Eigen/Geometry"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "cli/output.h"
#include "engine/batch.h"
#include "engine/convert.h"
#include "io/approach_log.h"
#include "io/robot_model_file.h"
#include "solver/rotation.h"

namespace tcpcal::cli {
namespace {

v1::Loss ToProto(Loss loss) {
  switch (loss) {
    case Loss::kNone:
      return v1::LOSS_NONE;
    case Loss::kHuber:
      return v1::LOSS_HUBER;
    case Loss::kCauchy:
      return v1::LOSS_CAUCHY;
    case Loss::kSoftL1:
      return v1::LOSS_SOFT_L1;
    case Loss::kTukey:
      return v1::LOSS_TUKEY;
    case Loss::kDefault:
      break;
  }
  return v1::LOSS_UNSPECIFIED;
}

v1::Formulation ToProto(Formulation formulation) {
  switch (formulation) {
    case Formulation::kPivot:
      return v1::FORMULATION_PIVOT;
    case Formulation::kPairwise:
      return v1::FORMULATION_PAIRWISE;
    case Formulation::kDefault:
      break;
  }
  return v1::FORMULATION_UNSPECIFIED;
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
  v1::SolveOptions* options = problem->mutable_options();
  options->set_loss(ToProto(flags.loss));
  options->set_loss_scale_mm(flags.loss_scale_mm);
  options->set_sigma_mm(flags.sigma_mm);
  options->set_outlier_threshold_sigma(flags.outlier_threshold_sigma);
  options->set_formulation(ToProto(flags.formulation));
  options->set_jog_sigma_mm(flags.jog_sigma_mm);
  if (problem->robot().empty()) problem->set_robot(flags.robot);
  if (problem->tool().empty()) problem->set_tool(flags.tool);
  if (!flags.reference_tcp.empty()) {
    *problem->mutable_reference_tcp() = ToVector(flags.reference_tcp);
    if (flags.reference_tcp.size() == 4) {
      const double s2 = flags.reference_tcp[3] * flags.reference_tcp[3];
      for (int i = 0; i < 9; ++i) {
        problem->add_reference_tcp_covariance(i % 4 == 0 ? s2 : 0.0);
      }
    }
  }
  if (!flags.pin.empty()) {
    *problem->mutable_pin() = ToVector(flags.pin);
    problem->set_method(v1::METHOD_DIRECT_MEASURED);
  }
  if (!flags.cad_tcp.empty()) {
    v1::KnownTcp* cad = problem->mutable_cad_tcp();
    *cad->mutable_tcp() = ToVector(flags.cad_tcp);
    const double sigma = flags.cad_tcp.size() == 4 ? flags.cad_tcp[3] : 0.0;
    cad->set_sigma_mm(sigma);
    if (sigma == 0.0) problem->set_method(v1::METHOD_DIRECT_CAD);
  }
  if (!flags.cad_frame.empty()) {
    const std::vector<double>& f = flags.cad_frame;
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
    RobotModelFileOptions links;
    links.base_link = flags.base_link;
    links.flange_link = flags.flange_link;
    absl::StatusOr<v1::RobotModel> read =
        ReadRobotModelFile(flags.robot_model, links);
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

}  // namespace

SolveInput ReadProblems(const SolveFlags& flags, std::ostream& err,
                        const std::string& command) {
  SolveInput input;
  std::optional<v1::RobotModel> robot_model;
  std::string error;
  for (const std::string& file : flags.files) {
    absl::StatusOr<ApproachLog> log = ReadApproachLog(file);
    if (!log.ok()) {
      err << command << ": " << log.status().message() << "\n";
      input.refused = true;
      continue;
    }
    if (!AttachRobotModel(flags, file, &*log, &robot_model, &error)) {
      err << command << ": " << error << "\n";
      input.refused = true;
      continue;
    }
    for (LogProblem& p : log->problems) {
      input.problems.push_back(std::move(p.problem));
      input.row_errors.push_back(absl::StrJoin(p.errors, "; "));
      input.rotations.push_back(std::move(p.world_from_flange_rotations));
    }
  }
  if (flags.files.empty()) {
    input.problems.emplace_back();
    input.row_errors.emplace_back();
    input.rotations.emplace_back();
  }
  for (v1::Problem& problem : input.problems) ApplyFlags(flags, &problem);
  return input;
}

void Progress::Update(int done, int total) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  if (elapsed < 1.0) return;
  if (done < total && now - last_ < std::chrono::seconds(1)) return;
  last_ = now;
  err_ << "tcpcal: solved " << done << "/" << total << " problems ("
       << (100 * done / total) << "%, " << static_cast<int>(elapsed) << " s)\n";
}

int PrintResults(const SolveFlags& flags, const v1::BatchResponse& response,
                 bool refused, std::ostream& out) {
  if (flags.json) {
    PrintBatchJson(response, flags.threads, out);
  } else {
    const std::string table = ToTable(response);
    out.write(table.data(), static_cast<std::streamsize>(table.size()));
  }
  if (refused) return kExitRefused;
  for (const v1::Result& r : response.results()) {
    // A tool frame the poses do not determine is not OK either (--free-spin
    // makes a 5D tool's frame OK).
    if (r.status() != v1::STATUS_OK ||
        (r.has_tool_frame() && r.tool_frame().status() != v1::STATUS_OK)) {
      return kExitNotOk;
    }
  }
  return kExitOk;
}

void SolveHere(const SolveFlags& flags, const SolveInput& input,
               std::ostream& err, v1::BatchResponse* response) {
  response->clear_results();
  for (size_t i = 0; i < input.problems.size(); ++i) response->add_results();
  Progress progress(err, !flags.quiet);
  BatchOptions batch;
  batch.threads = flags.threads;
  batch.progress = [&progress](int done, int total) {
    progress.Update(done, total);
  };
  ParallelFor(static_cast<int>(input.problems.size()), batch, [&](int i) {
    *response->mutable_results(i) =
        input.row_errors[i].empty()
            ? SolveProblem(input.problems[i], input.rotations[i])
            : InvalidInputResult(input.problems[i], input.row_errors[i]);
  });
}

int RunLocalSolve(const SolveFlags& flags, std::ostream& out, std::ostream& err,
                  Cleanup cleanup) {
  if (flags.cad_tcp.size() == 3 && !flags.files.empty()) {
    err << "tcpcal solve: note: --cad-tcp without SIGMA is taken as given; "
           "the poses of the logs are not used\n";
  }
  if (flags.cad_frame.size() == 6 && !flags.files.empty()) {
    err << "tcpcal solve: note: --cad-frame without the sigmas is taken as "
           "given; the poses of the logs are not used\n";
  }
  auto input_owner = std::make_unique<SolveInput>(ReadProblems(flags, err));
  auto response_owner = std::make_unique<v1::BatchResponse>();
  const SolveInput& input = *input_owner;
  v1::BatchResponse& response = *response_owner;
  if (cleanup == Cleanup::kLeaveToExit) {
    // Freed with the process, not message by message.
    input_owner.release();
    response_owner.release();
  }
  SolveHere(flags, input, err, &response);
  return PrintResults(flags, response, input.refused, out);
}

}  // namespace tcpcal::cli
