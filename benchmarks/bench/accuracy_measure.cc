// The measurement stage of `tcpcal-bench accuracy` (accuracy.h): finds the
// logs, reads each with its truth file (or robot model), and solves every
// problem by every estimator.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "benchmarks/bench/accuracy.h"
#include "benchmarks/bench/estimators.h"
#include "benchmarks/bench/report.h"
#include "engine/convert.h"
#include "io/approach_log.h"
#include "io/robot_model_file.h"

namespace tcpcal::bench {

bool FileRun::AnySolved() const {
  for (const ProblemRun& p : problems) {
    if (!p.estimates.empty()) return true;
  }
  return false;
}

namespace {

namespace fs = std::filesystem;

bool ReadText(const fs::path& path, std::string* text) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::stringstream s;
  s << in.rdbuf();
  *text = s.str();
  return true;
}

// The numbers of member key of object p, n of them (any count when n is 0);
// false when missing or not a list of numbers.
bool NumberList(const nlohmann::json& p, const char* key, size_t n,
                std::vector<double>* out) {
  auto it = p.find(key);
  if (it == p.end() || !it->is_array()) return false;
  if (n != 0 && it->size() != n) return false;
  out->clear();
  for (const nlohmann::json& v : *it) {
    if (!v.is_number()) return false;
    out->push_back(v.get<double>());
  }
  return true;
}

std::string StringField(const nlohmann::json& p, const char* key) {
  auto it = p.find(key);
  return it != p.end() && it->is_string() ? it->get<std::string>() : "";
}

// Reads a truth file into (robot, tool) -> truth and reference TCPs.
bool ReadTruth(
    const fs::path& path,
    std::map<std::pair<std::string, std::string>, Truth>* truths,
    std::map<std::pair<std::string, std::string>, Eigen::Vector3d>* references,
    std::string* error) {
  std::string text;
  if (!ReadText(path, &text)) {
    *error = "cannot read " + path.string();
    return false;
  }
  const nlohmann::json doc =
      nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) {
    *error = path.string() + ": not valid JSON";
    return false;
  }
  auto list = doc.is_object() ? doc.find("problems") : doc.end();
  if (list == doc.end() || !list->is_array()) {
    *error = path.string() + ": no \"problems\" list";
    return false;
  }
  for (const nlohmann::json& p : *list) {
    if (!p.is_object()) continue;
    Truth t;
    t.expect_status = StringField(p, "expect_status");
    std::vector<double> v;
    if (t.expect_status == "OK") {
      if (!NumberList(p, "tcp", 3, &v)) {
        *error = path.string() + ": an OK problem without \"tcp\"";
        return false;
      }
      t.tcp = Eigen::Vector3d(v[0], v[1], v[2]);
      if (NumberList(p, "crlb_tcp_cov", 9, &v)) {
        for (int k = 0; k < 9; ++k) t.crlb(k / 3, k % 3) = v[k];
        t.has_crlb = t.crlb.allFinite() && t.crlb.trace() > 0.0;
      }
    }
    if (NumberList(p, "tool_rotation_quat", 4, &v)) {
      t.has_rotation = true;
      t.rotation = Eigen::Quaterniond(v[0], v[1], v[2], v[3])
                       .normalized()
                       .toRotationMatrix();
      t.expect_frame_status = StringField(p, "expect_frame_status");
      if (NumberList(p, "crlb_rotation_cov_rad2", 9, &v)) {
        for (int k = 0; k < 9; ++k) t.crlb_rotation(k / 3, k % 3) = v[k];
        t.has_crlb_rotation =
            t.crlb_rotation.allFinite() && t.crlb_rotation.trace() > 0.0;
      }
    }
    if (NumberList(p, "outliers", 0, &v)) {
      for (double o : v) t.outliers.push_back(static_cast<int>(o));
      std::sort(t.outliers.begin(), t.outliers.end());
    }
    auto poses = p.find("poses");
    if (poses != p.end() && poses->is_number()) {
      t.poses = static_cast<int>(poses->get<double>());
    }
    const std::pair<std::string, std::string> key(StringField(p, "robot"),
                                                  StringField(p, "tool"));
    if (NumberList(p, "reference_tcp", 3, &v)) {
      (*references)[key] = Eigen::Vector3d(v[0], v[1], v[2]);
    }
    (*truths)[key] = t;
  }
  return true;
}

// The approach logs named by the arguments: files as given, directories'
// *.csv (sorted; recursively with --recursive). Keys are file names, or
// paths relative to the directory given when recursing.
std::vector<std::pair<std::string, fs::path>> CollectLogs(
    const std::vector<std::string>& inputs, bool recursive,
    std::vector<std::pair<std::string, std::string>>* missing) {
  std::vector<std::pair<std::string, fs::path>> logs;
  for (const std::string& input : inputs) {
    std::error_code ec;
    const fs::path root(input);
    if (fs::is_regular_file(root, ec)) {
      logs.emplace_back(root.filename().string(), root);
      continue;
    }
    if (!fs::is_directory(root, ec)) {
      missing->emplace_back(input, "no such file or directory");
      continue;
    }
    std::vector<fs::path> found;
    if (recursive) {
      for (const auto& e : fs::recursive_directory_iterator(root, ec)) {
        if (e.is_regular_file() && e.path().extension() == ".csv") {
          found.push_back(e.path());
        }
      }
    } else {
      for (const auto& e : fs::directory_iterator(root, ec)) {
        if (e.is_regular_file() && e.path().extension() == ".csv") {
          found.push_back(e.path());
        }
      }
    }
    std::sort(found.begin(), found.end());
    for (const fs::path& p : found) {
      logs.emplace_back(
          recursive ? fs::relative(p, root).string() : p.filename().string(),
          p);
    }
  }
  // Keys must be unique: fall back to the path as given.
  std::map<std::string, int> count;
  for (const auto& l : logs) ++count[l.first];
  for (auto& l : logs) {
    if (count[l.first] > 1) l.first = l.second.string();
  }
  return logs;
}

bool HasReferencePoses(const v1::Problem& p) {
  for (const v1::Pose& pose : p.poses()) {
    if (pose.role() == v1::POSE_ROLE_REFERENCE) return true;
  }
  return false;
}

// A joint-angle log's robot model, from the `--robot-model FILE` (and
// `--base-link` / `--flange-link`) of the NAME.args file beside it, the
// convention of datasets/ (FILE relative to the log's folder).
absl::StatusOr<v1::RobotModel> RobotModelFromArgs(const fs::path& log) {
  const fs::path args_path =
      log.parent_path() / (log.stem().string() + ".args");
  std::ifstream in(args_path);
  std::vector<std::string> words;
  for (std::string word; in >> word;) words.push_back(word);
  std::string model;
  RobotModelFileOptions links;
  for (size_t i = 0; i + 1 < words.size(); ++i) {
    if (words[i] == "--robot-model") model = words[i + 1];
    if (words[i] == "--base-link") links.base_link = words[i + 1];
    if (words[i] == "--flange-link") links.flange_link = words[i + 1];
  }
  if (model.empty()) {
    return absl::InvalidArgumentError(
        log.string() +
        ": a joint-angle log needs its robot model: put "
        "`--robot-model FILE` in " +
        args_path.string());
  }
  fs::path model_path(model);
  if (model_path.is_relative()) model_path = log.parent_path() / model_path;
  return ReadRobotModelFile(model_path.string(), links);
}

// `--jog-sigma MM` of the NAME.args file beside a log, or 0.
double JogSigmaFromArgs(const fs::path& log) {
  std::ifstream in(log.parent_path() / (log.stem().string() + ".args"));
  std::vector<std::string> words;
  for (std::string word; in >> word;) words.push_back(word);
  for (size_t i = 0; i + 1 < words.size(); ++i) {
    if (words[i] == "--jog-sigma") return std::atof(words[i + 1].c_str());
  }
  return 0.0;
}

FileRun ReadFile(const std::string& name, const fs::path& path,
                 const AccuracyOptions& options) {
  const std::optional<Eigen::Vector3d>& reference_flag = options.reference_tcp;
  const std::map<std::string, Eigen::Vector3d>& published = options.published;
  FileRun f;
  f.name = name;
  f.path = path.string();
  const std::string stem = path.stem().string();
  auto pub = published.find(stem);
  if (pub != published.end()) f.published = pub->second;
  std::map<std::pair<std::string, std::string>, Truth> truths;
  std::map<std::pair<std::string, std::string>, Eigen::Vector3d> references;
  const fs::path truth_path = path.parent_path() / (stem + ".truth.json");
  std::error_code ec;
  if (fs::exists(truth_path, ec)) {
    f.truth_path = truth_path.string();
    f.has_truth = ReadTruth(truth_path, &truths, &references, &f.truth_error);
  }
  absl::StatusOr<ApproachLog> log = ReadApproachLog(path.string());
  if (!log.ok()) {
    f.error = std::string(log.status().message());
    return f;
  }
  if (log->joint_count > 0) {
    absl::StatusOr<v1::RobotModel> model = RobotModelFromArgs(path);
    if (!model.ok()) {
      f.error = std::string(model.status().message());
      return f;
    }
    for (LogProblem& lp : log->problems) {
      *lp.problem.mutable_robot_model() = *model;
    }
  }
  for (LogProblem& lp : log->problems) {
    ProblemRun run;
    run.robot = lp.problem.robot();
    run.tool = lp.problem.tool();
    run.poses = lp.problem.poses_size();
    const std::pair<std::string, std::string> key(run.robot, run.tool);
    if (f.has_truth) {
      auto it = truths.find(key);
      if (it == truths.end() && truths.size() == 1 &&
          log->problems.size() == 1) {
        it = truths.begin();
      }
      if (it != truths.end()) {
        run.has_truth = true;
        run.truth = it->second;
        auto ref = references.find(it->first);
        if (ref != references.end() && HasReferencePoses(lp.problem)) {
          lp.problem.mutable_reference_tcp()->set_x(ref->second.x());
          lp.problem.mutable_reference_tcp()->set_y(ref->second.y());
          lp.problem.mutable_reference_tcp()->set_z(ref->second.z());
        }
      }
    }
    if (reference_flag && HasReferencePoses(lp.problem) &&
        !lp.problem.has_reference_tcp()) {
      lp.problem.mutable_reference_tcp()->set_x(reference_flag->x());
      lp.problem.mutable_reference_tcp()->set_y(reference_flag->y());
      lp.problem.mutable_reference_tcp()->set_z(reference_flag->z());
    }
    if (!lp.errors.empty()) {
      run.error = lp.errors.front();
      if (lp.errors.size() > 1) {
        run.error += " (and " + std::to_string(lp.errors.size() - 1) +
                     " more row errors)";
      }
      f.problems.push_back(std::move(run));
      continue;
    }
    // The jog noise a frame log was recorded with (its .args, as the CLI
    // reads it).
    const double jog_sigma = JogSigmaFromArgs(path);
    if (jog_sigma > 0.0) {
      lp.problem.mutable_options()->set_jog_sigma_mm(jog_sigma);
    }
    Problem problem;
    SolveOptions solve_options;
    const absl::Status status = FromProto(lp.problem, &problem, &solve_options);
    if (!status.ok()) {
      run.error = std::string(status.message());
      f.problems.push_back(std::move(run));
      continue;
    }
    // Solve now: the problems are small enough to hold the results only.
    for (const Estimator& est : AllEstimators()) {
      run.estimates.push_back(RunEstimator(est.id, problem, solve_options));
      if (run.has_truth) {
        run.judgements.push_back(Judge(run.estimates.back(), run.truth));
      }
    }
    f.problems.push_back(std::move(run));
  }
  return f;
}

}  // namespace

AccuracyRun MeasureAccuracy(const AccuracyOptions& options) {
  AccuracyRun run;
  const auto logs =
      CollectLogs(options.inputs, options.recursive, &run.missing);
  Progress progress("accuracy", static_cast<long>(logs.size()));
  for (size_t i = 0; i < logs.size(); ++i) {
    run.files.push_back(ReadFile(logs[i].first, logs[i].second, options));
    progress.Update(static_cast<long>(i + 1));
  }
  progress.Finish();
  return run;
}

}  // namespace tcpcal::bench
