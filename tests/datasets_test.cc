// Every stored dataset with a truth file, through the reader and the engine:
// the expected status; for OK problems the TCP error within the chi-square
// bound of the Cramer-Rao covariance; for underdetermined ones the reported
// direction within 8 degrees of the truth; planted outliers all flagged.
// Plus the real recordings against their published answers.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "engine/convert.h"
#include "io/approach_log.h"
#include "io/robot_model_file.h"

namespace tcpcal {
namespace {

namespace fs = std::filesystem;
using google::protobuf::Struct;
using google::protobuf::Value;

const fs::path kDatasets = fs::path(TCPCAL_DATASETS_DIR);
// The name of a test that stands for a folder that could not be listed.
constexpr char kUnreadable[] = "unreadable:";

// Chi-square, 3 dof: p = 0.001 for single problems, 1e-5 for files of many.
constexpr double kChi2P001 = 16.27;
constexpr double kChi2P1e5 = 25.90;

Struct ReadJson(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  Struct doc;
  EXPECT_TRUE(
      google::protobuf::util::JsonStringToMessage(text.str(), &doc).ok())
      << path;
  return doc;
}

Eigen::Vector3d Vec(const Value& list) {
  const auto& v = list.list_value().values();
  return Eigen::Vector3d(v[0].number_value(), v[1].number_value(),
                         v[2].number_value());
}

Eigen::Vector3d Vec(const v1::Vector3& v) {
  return Eigen::Vector3d(v.x(), v.y(), v.z());
}

// The robot model a NAME.args file beside a log names ("--robot-model
// PATH", relative to the log's folder), or none.
std::optional<v1::RobotModel> ModelOfArgs(const fs::path& csv) {
  fs::path args = csv;
  args.replace_extension(".args");
  std::ifstream in(args);
  std::string word;
  while (in >> word) {
    if (word != "--robot-model" || !(in >> word)) continue;
    absl::StatusOr<v1::RobotModel> model =
        ReadRobotModelFile((csv.parent_path() / word).string());
    EXPECT_TRUE(model.ok()) << model.status();
    if (model.ok()) return *model;
  }
  return std::nullopt;
}

std::vector<v1::Result> SolveFile(const fs::path& csv,
                                  const Struct* first_truth) {
  absl::StatusOr<ApproachLog> log = ReadApproachLog(csv.string());
  EXPECT_TRUE(log.ok()) << log.status();
  std::vector<v1::Result> results;
  if (!log.ok()) return results;
  const std::optional<v1::RobotModel> model = ModelOfArgs(csv);
  EXPECT_EQ(model.has_value(), log->joint_count > 0) << csv;
  for (LogProblem& p : log->problems) {
    if (model) *p.problem.mutable_robot_model() = *model;
    EXPECT_TRUE(p.errors.empty()) << csv << ": " << p.errors.front();
    if (first_truth != nullptr &&
        first_truth->fields().count("reference_tcp") > 0) {
      const Eigen::Vector3d ref =
          Vec(first_truth->fields().at("reference_tcp"));
      p.problem.mutable_reference_tcp()->set_x(ref.x());
      p.problem.mutable_reference_tcp()->set_y(ref.y());
      p.problem.mutable_reference_tcp()->set_z(ref.z());
    }
    results.push_back(SolveProblem(p.problem));
  }
  return results;
}

class DatasetTest : public testing::TestWithParam<std::string> {};

TEST_P(DatasetTest, MatchesTruth) {
  if (GetParam().rfind(kUnreadable, 0) == 0) {
    FAIL() << "cannot list the datasets folder "
           << kDatasets / GetParam().substr(sizeof(kUnreadable) - 1);
  }
  const fs::path csv = kDatasets / (GetParam() + ".csv");
  const Struct truth = ReadJson(kDatasets / (GetParam() + ".truth.json"));
  const auto& problems = truth.fields().at("problems").list_value().values();
  ASSERT_FALSE(problems.empty());
  const std::vector<v1::Result> results =
      SolveFile(csv, &problems[0].struct_value());
  std::map<std::pair<std::string, std::string>, const v1::Result*> by_key;
  for (const v1::Result& r : results) by_key[{r.robot(), r.tool()}] = &r;
  const double bound = problems.size() < 20 ? kChi2P001 : kChi2P1e5;
  double worst = 0.0;
  for (const Value& item : problems) {
    const auto& t = item.struct_value().fields();
    const std::string who =
        t.at("robot").string_value() + "/" + t.at("tool").string_value();
    auto it = by_key.find(
        {t.at("robot").string_value(), t.at("tool").string_value()});
    ASSERT_NE(it, by_key.end()) << who;
    const v1::Result& r = *it->second;
    const std::string expected = t.at("expect_status").string_value();
    ASSERT_EQ(v1::Status_Name(r.status()), "STATUS_" + expected)
        << who << ": " << r.message();
    if (expected == "OK") {
      Eigen::Matrix3d crlb;
      const auto& c = t.at("crlb_tcp_cov").list_value().values();
      for (int k = 0; k < 9; ++k) crlb(k / 3, k % 3) = c[k].number_value();
      const Eigen::Vector3d error = Vec(r.tcp()) - Vec(t.at("tcp"));
      const double chi2 = error.dot(crlb.ldlt().solve(error));
      worst = std::max(worst, chi2);
      EXPECT_LE(chi2, bound) << who << ": error " << error.norm() << " mm";
      ASSERT_EQ(r.tcp_covariance_size(), 9) << who;
      double trace = 0.0;
      for (int k : {0, 4, 8}) trace += r.tcp_covariance(k);
      const double ratio = trace / crlb.trace();
      // Few poses leave few degrees of freedom for sigma: a wider band.
      const bool few = t.at("poses").number_value() <= 6;
      EXPECT_GE(ratio, few ? 0.15 : 0.4) << who;
      EXPECT_LE(ratio, few ? 6.0 : 2.5) << who;
      std::set<int> planted;
      for (const Value& o : t.at("outliers").list_value().values()) {
        planted.insert(static_cast<int>(o.number_value()));
      }
      std::set<int> flagged(r.outliers().begin(), r.outliers().end());
      for (int o : planted) EXPECT_TRUE(flagged.count(o)) << who << " " << o;
      int extra = 0;
      for (int o : flagged) extra += planted.count(o) == 0;
      EXPECT_LE(extra, std::max(2.0, 0.02 * t.at("poses").number_value()))
          << who;
    } else {
      const Eigen::Vector3d axis = Vec(t.at("unobservable_axis_flange"));
      double best = 0.0;
      for (const v1::Vector3& d : r.unobservable_directions()) {
        best = std::max(best, std::abs(Vec(d).normalized().dot(axis)));
      }
      EXPECT_GE(best, std::cos(8.0 * M_PI / 180.0)) << who;
      EXPECT_FALSE(r.has_tcp()) << who;
    }
  }
  RecordProperty("worst_chi2", std::to_string(worst));
}

// The logs with truth files, top level and joints/ (joint-angle logs, their
// robot models named by the .args files). Read when the tests are listed, so
// it never throws: a folder that cannot be read becomes one test that fails
// naming it.
std::vector<std::string> DatasetNames() {
  std::vector<std::string> names;
  for (const std::string sub : {"", "joints/"}) {
    std::error_code error;
    fs::directory_iterator it(kDatasets / sub, error);
    if (error) {
      names.push_back(kUnreadable + sub);
      continue;
    }
    for (const auto& entry : it) {
      const std::string name = entry.path().filename().string();
      const std::string suffix = ".truth.json";
      if (name.size() > suffix.size() &&
          name.compare(name.size() - suffix.size(), suffix.size(), suffix) ==
              0) {
        names.push_back(sub + name.substr(0, name.size() - suffix.size()));
      }
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

INSTANTIATE_TEST_SUITE_P(Shared, DatasetTest, testing::ValuesIn(DatasetNames()),
                         [](const testing::TestParamInfo<std::string>& info) {
                           std::string name = info.param;
                           std::replace(name.begin(), name.end(), '/', '_');
                           std::replace(name.begin(), name.end(), ':', '_');
                           return name;
                         });

// The published least-squares answer for the LSQRRecipes recordings.
const Eigen::Vector3d kPublishedTcp(-17.7799, 1.1113, -156.865);

v1::Result SolveReal(const std::string& name, v1::Loss loss) {
  absl::StatusOr<ApproachLog> log =
      ReadApproachLog((kDatasets / "real" / (name + ".csv")).string());
  EXPECT_TRUE(log.ok()) << log.status();
  EXPECT_EQ(log->problems.size(), 1u);
  v1::Problem problem = log->problems[0].problem;
  problem.mutable_options()->set_loss(loss);
  return SolveProblem(problem);
}

// The reader converts every rotation to check it and hands the result on
// (LogProblem::world_from_flange_rotations) so that the local solve does not
// convert it again: over every stored log, those are exactly the rotations
// FromProto converts from the poses, and the solve that takes them gives
// the same result as the one that does not.
TEST(ReaderRotations, AreWhatFromProtoConvertsOnEveryDataset) {
  int logs = 0;
  int compared = 0;
  for (const fs::directory_entry& entry :
       fs::recursive_directory_iterator(kDatasets)) {
    if (entry.path().extension() != ".csv") continue;
    const absl::StatusOr<ApproachLog> log =
        ReadApproachLog(entry.path().string());
    if (!log.ok()) continue;  // A refused file of bad/.
    ++logs;
    for (const LogProblem& p : log->problems) {
      SCOPED_TRACE(entry.path().string() + " " + p.problem.robot() + "/" +
                   p.problem.tool());
      const std::vector<Eigen::Matrix3d>& rotations =
          p.world_from_flange_rotations;
      if (log->joint_count > 0) {
        EXPECT_TRUE(rotations.empty());
        continue;
      }
      ASSERT_EQ(static_cast<int>(rotations.size()), p.problem.poses_size());
      Problem problem;
      SolveOptions options;
      if (!FromProto(p.problem, &problem, &options).ok()) continue;
      for (size_t i = 0; i < rotations.size(); ++i) {
        // Exactly, not nearly: the same conversion of the same numbers.
        ASSERT_TRUE(rotations[i] == problem.poses[i].world_from_flange_rotation)
            << "pose " << i;
      }
      if (!p.errors.empty()) continue;
      const v1::Result converted = SolveProblem(p.problem);
      const v1::Result given = SolveProblem(p.problem, rotations);
      EXPECT_TRUE(
          google::protobuf::util::MessageDifferencer::Equals(converted, given));
      ++compared;
    }
  }
  EXPECT_GT(logs, 20);
  EXPECT_GT(compared, 300);
}

TEST(ReaderRotations, ARotationOfAnotherSizeIsConvertedAgain) {
  absl::StatusOr<ApproachLog> log =
      ReadApproachLog((kDatasets / "four_point.csv").string());
  ASSERT_TRUE(log.ok()) << log.status();
  const LogProblem& p = log->problems.at(0);
  // One short, and not the poses' rotations at all: not taken.
  const std::vector<Eigen::Matrix3d> short_by_one(p.problem.poses_size() - 1,
                                                  Eigen::Matrix3d::Identity());
  Problem problem;
  SolveOptions options;
  ASSERT_TRUE(
      FromProto(p.problem, &problem, &options, nullptr, short_by_one).ok());
  ASSERT_EQ(problem.poses.size(), p.world_from_flange_rotations.size());
  for (size_t i = 0; i < problem.poses.size(); ++i) {
    EXPECT_TRUE(problem.poses[i].world_from_flange_rotation ==
                p.world_from_flange_rotations[i]);
    EXPECT_FALSE(problem.poses[i].world_from_flange_rotation.isIdentity());
  }
}

TEST(RealRecordings, LeastSquaresMatchesThePublishedAnswer) {
  for (v1::Loss loss : {v1::LOSS_NONE, v1::LOSS_UNSPECIFIED}) {
    const v1::Result r = SolveReal("lsqr_pivot_481", loss);
    ASSERT_EQ(r.status(), v1::STATUS_OK) << r.message();
    EXPECT_LE((Vec(r.tcp()) - kPublishedTcp).norm(), 0.3)
        << v1::Loss_Name(loss);
  }
}

TEST(RealRecordings, RobustSurvivesThirtyPercentOutliers) {
  const v1::Result plain = SolveReal("lsqr_pivot_outliers_480", v1::LOSS_NONE);
  ASSERT_EQ(plain.status(), v1::STATUS_OK);
  EXPECT_GT((Vec(plain.tcp()) - kPublishedTcp).norm(), 5.0);
  for (v1::Loss loss : {v1::LOSS_UNSPECIFIED, v1::LOSS_HUBER, v1::LOSS_CAUCHY,
                        v1::LOSS_SOFT_L1, v1::LOSS_TUKEY}) {
    const v1::Result r = SolveReal("lsqr_pivot_outliers_480", loss);
    ASSERT_EQ(r.status(), v1::STATUS_OK) << r.message();
    EXPECT_LE((Vec(r.tcp()) - kPublishedTcp).norm(), 0.6)
        << v1::Loss_Name(loss);
    EXPECT_GT(r.outliers_size(), 100) << v1::Loss_Name(loss);
  }
}

TEST(RealRecordings, ScikitSurgeryPointerSolvesWithOutliersFlagged) {
  const v1::Result r = SolveReal("sks_pivot_1151", v1::LOSS_UNSPECIFIED);
  ASSERT_EQ(r.status(), v1::STATUS_OK) << r.message();
  // No published TCP here: the robust answer must agree with least squares
  // to within the spread the outliers can cause, and flag some poses.
  const v1::Result plain = SolveReal("sks_pivot_1151", v1::LOSS_NONE);
  EXPECT_LE((Vec(r.tcp()) - Vec(plain.tcp())).norm(), 3.0);
  EXPECT_GT(r.outliers_size(), 0);
  EXPECT_LT(r.outliers_size(), 1151 / 5);
}

}  // namespace
}  // namespace tcpcal
