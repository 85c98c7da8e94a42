// Writes the seed corpora of the proto-fed fuzzers from the project's
// datasets: solve_corpus/ (serialized tcpcal.v1.Problem) and
// service_corpus/ (service_fuzzer's input: an RPC byte, then the request's
// bytes). The text-fed fuzzers' corpora (approach_log_corpus/,
// robot_model_corpus/) are copies of dataset files, made by
// scripts/dev.sh fuzz-seeds beside this program's run.
//
//   make_fuzz_seeds DATASETS_DIR FUZZ_DIR
//
// Seeds: the first problem of every top-level, joint and real dataset (the
// joint logs with their robot model inline), each with every loss and both
// formulations on four_point, the measured-pin, base-tool and CAD-prior
// methods, and the hostile problems of tests/hostile_inputs.h (the issue's
// crash inputs). The output is deterministic, so that a re-run changes
// nothing that was committed.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "io/approach_log.h"
#include "io/robot_model_file.h"
#include "tcpcal/v1/service.pb.h"
#include "tests/hostile_inputs.h"

namespace {

namespace fs = std::filesystem;
using namespace tcpcal;

// The service fuzzer's RPC numbers (service_fuzzer.cc, kMethods).
enum Rpc : char {
  kCalibrate = 0,
  kCalibrateBatch = 1,
  kSaveTool = 2,
  kGetTool = 3,
  kListTools = 4,
  kToolHistory = 5,
  kDeleteTool = 6,
  kSaveRobotModel = 7,
  kGetRobotModel = 8,
  kListRobotModels = 9,
  kRobotModelHistory = 10,
  kDeleteRobotModel = 11,
};

void Write(const fs::path& file, const std::string& bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << bytes;
  if (!out) {
    std::fprintf(stderr, "cannot write %s\n", file.c_str());
    std::exit(1);
  }
}

// The first problem of a log (joint logs get the model their .args names).
bool FirstProblem(const fs::path& csv, v1::Problem* problem) {
  absl::StatusOr<ApproachLog> log = ReadApproachLog(csv.string());
  if (!log.ok() || log->problems.empty() || !log->problems[0].errors.empty()) {
    return false;
  }
  *problem = log->problems[0].problem;
  // Long logs are cut: big inputs cost time, not coverage.
  while (problem->poses_size() > 16) problem->mutable_poses()->RemoveLast();
  if (log->joint_count > 0) {
    std::ifstream args(fs::path(csv).replace_extension(".args"));
    std::string flag, model_file;
    args >> flag >> model_file;
    absl::StatusOr<v1::RobotModel> model =
        ReadRobotModelFile((csv.parent_path() / model_file).string());
    if (flag != "--robot-model" || !model.ok()) {
      model = ReadRobotModelFile(model_file);
      if (!model.ok()) return false;
    }
    *problem->mutable_robot_model() = *model;
  }
  return true;
}

std::string Framed(const std::vector<std::string>& messages) {
  std::string out;
  for (const std::string& m : messages) {
    const size_t n = std::min<size_t>(m.size(), 0xffff);
    out.push_back(static_cast<char>(n & 0xff));
    out.push_back(static_cast<char>(n >> 8));
    out.append(m, 0, n);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: make_fuzz_seeds DATASETS_DIR FUZZ_DIR\n");
    return 2;
  }
  const fs::path datasets = argv[1];
  const fs::path solve_dir = fs::path(argv[2]) / "solve_corpus";
  const fs::path service_dir = fs::path(argv[2]) / "service_corpus";
  fs::create_directories(solve_dir);
  fs::create_directories(service_dir);

  std::vector<std::pair<std::string, v1::Problem>> problems;
  std::vector<fs::path> logs;
  for (const char* folder : {"", "joints", "real"}) {
    for (const auto& entry : fs::directory_iterator(datasets / folder)) {
      if (entry.path().extension() == ".csv") logs.push_back(entry.path());
    }
  }
  std::sort(logs.begin(), logs.end());
  for (const fs::path& csv : logs) {
    v1::Problem problem;
    if (FirstProblem(csv, &problem)) {
      problems.emplace_back(csv.stem().string(), problem);
    }
  }
  const v1::Problem four = testing::FourPointProblem();
  for (v1::Loss loss : testing::AllLosses()) {
    for (v1::Formulation formulation : testing::AllFormulations()) {
      problems.emplace_back(
          absl::StrCat("four_point_", v1::Loss_Name(loss), "_",
                       v1::Formulation_Name(formulation)),
          testing::WithLossAndFormulation(four, loss, formulation));
    }
  }
  v1::Problem pin = four;
  pin.mutable_pin()->set_x(731.08);
  pin.mutable_pin()->set_y(-54.48);
  pin.mutable_pin()->set_z(164.88);
  problems.emplace_back("four_point_measured_pin", pin);
  v1::Problem prior = four;
  prior.mutable_cad_tcp()->mutable_tcp()->set_z(114.5);
  prior.mutable_cad_tcp()->set_sigma_mm(0.5);
  problems.emplace_back("four_point_cad_prior", prior);
  v1::Problem cad;
  cad.mutable_cad_tcp()->mutable_tcp()->set_z(114.5);
  problems.emplace_back("cad_only", cad);
  v1::Problem reference = four;
  reference.mutable_poses(0)->set_role(v1::POSE_ROLE_REFERENCE);
  reference.mutable_reference_tcp()->set_z(250.0);
  for (int i = 0; i < 9; ++i) {
    reference.add_reference_tcp_covariance(i % 4 == 0 ? 0.01 : 0.0);
  }
  problems.emplace_back("four_point_reference", reference);
  problems.emplace_back("joint_problem", testing::JointProblem());
  int hostile = 0;
  for (const testing::HostileCase& c : testing::HostileCases()) {
    problems.emplace_back(
        absl::StrCat("hostile_", hostile++),
        testing::WithLossAndFormulation(c.problem, v1::LOSS_TUKEY,
                                        v1::FORMULATION_PIVOT));
  }

  for (const auto& [name, problem] : problems) {
    Write(solve_dir / name, problem.SerializeAsString());
    v1::CalibrateRequest request;
    *request.mutable_problem() = problem;
    Write(service_dir / ("calibrate_" + name),
          std::string(1, kCalibrate) + request.SerializeAsString());
  }
  // A stream: three messages of two problems (four_point's variants, small
  // inputs mutate faster), the last with a hostile one.
  std::vector<std::string> chunks;
  for (int k = 0; k < 3; ++k) {
    v1::BatchRequestChunk chunk;
    *chunk.add_requests()->mutable_problem() = testing::WithLossAndFormulation(
        four, testing::AllLosses()[2 * k], v1::FORMULATION_PIVOT);
    *chunk.add_requests()->mutable_problem() =
        k < 2 ? testing::WithLossAndFormulation(four,
                                                testing::AllLosses()[2 * k + 1],
                                                v1::FORMULATION_PAIRWISE)
              : testing::HostileCases()[0].problem;
    chunks.push_back(chunk.SerializeAsString());
  }
  Write(service_dir / "batch",
        std::string(1, kCalibrateBatch) + Framed(chunks));
  // A save through Calibrate, and the library's own RPCs.
  v1::CalibrateRequest save;
  *save.mutable_problem() = four;
  save.mutable_save()->set_save(true);
  save.mutable_save()->set_note("fuzz seed");
  save.set_request_id("seed-1");
  Write(service_dir / "calibrate_save",
        std::string(1, kCalibrate) + save.SerializeAsString());
  v1::SaveToolRequest save_tool;
  v1::ToolRecord* record = save_tool.mutable_record();
  record->set_robot("r1");
  record->set_tool("gripper");
  record->set_kind(v1::RECORD_KIND_CAD);
  record->mutable_tcp()->set_z(114.5);
  for (int i = 0; i < 9; ++i) record->add_tcp_covariance(i % 4 == 0 ? 0.01 : 0);
  record->set_note("CAD");
  save_tool.mutable_drift_limit()->set_max_mm(1.0);
  Write(service_dir / "save_tool",
        std::string(1, kSaveTool) + save_tool.SerializeAsString());
  v1::GetToolRequest get_tool;
  get_tool.set_robot("r1");
  get_tool.set_tool("gripper");
  Write(service_dir / "get_tool",
        std::string(1, kGetTool) + get_tool.SerializeAsString());
  v1::ListToolsRequest list_tools;
  list_tools.set_robot("r1");
  Write(service_dir / "list_tools",
        std::string(1, kListTools) + list_tools.SerializeAsString());
  v1::ToolHistoryRequest history;
  history.set_robot("r1");
  history.set_tool("gripper");
  Write(service_dir / "tool_history",
        std::string(1, kToolHistory) + history.SerializeAsString());
  v1::DeleteToolRequest delete_tool;
  delete_tool.set_robot("r1");
  delete_tool.set_tool("gripper");
  delete_tool.set_note("retired");
  Write(service_dir / "delete_tool",
        std::string(1, kDeleteTool) + delete_tool.SerializeAsString());
  absl::StatusOr<v1::RobotModel> ur5e =
      ReadRobotModelFile((datasets / "joints/robots/ur5e.dh.json").string());
  if (!ur5e.ok()) {
    std::fprintf(stderr, "%s\n", std::string(ur5e.status().message()).c_str());
    return 1;
  }
  v1::SaveRobotModelRequest save_model;
  save_model.set_name("ur5e");
  *save_model.mutable_model() = *ur5e;
  Write(service_dir / "save_robot_model",
        std::string(1, kSaveRobotModel) + save_model.SerializeAsString());
  v1::GetRobotModelRequest get_model;
  get_model.set_name("ur5e");
  Write(service_dir / "get_robot_model",
        std::string(1, kGetRobotModel) + get_model.SerializeAsString());
  Write(service_dir / "list_robot_models",
        std::string(1, kListRobotModels) +
            v1::ListRobotModelsRequest().SerializeAsString());
  v1::RobotModelHistoryRequest model_history;
  model_history.set_name("ur5e");
  Write(service_dir / "robot_model_history",
        std::string(1, kRobotModelHistory) + model_history.SerializeAsString());
  v1::DeleteRobotModelRequest delete_model;
  delete_model.set_name("ur5e");
  Write(service_dir / "delete_robot_model",
        std::string(1, kDeleteRobotModel) + delete_model.SerializeAsString());
  v1::CalibrateRequest by_name;
  *by_name.mutable_problem() = problems[0].second;
  for (const auto& [name, problem] : problems) {
    if (problem.has_robot_model()) {
      *by_name.mutable_problem() = problem;
      by_name.mutable_problem()->clear_robot_model();
      by_name.mutable_problem()->set_robot_model_name("ur5e");
      break;
    }
  }
  Write(service_dir / "calibrate_by_model_name",
        std::string(1, kCalibrate) + by_name.SerializeAsString());
  std::printf("%zu problems into %s and %s\n", problems.size(),
              solve_dir.c_str(), service_dir.c_str());
  return 0;
}
