// The seeded synthetic generator of the tests (tests/support/synthetic.h):
// exact data satisfies the model, outliers are planted as stated, a seed
// gives the same problem, its Cramer-Rao bound matches the datasets' truth
// files, and its CSV and truth JSON read back.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "solver/calibration.h"
#include "tests/solver_test_util.h"

namespace tcpcal {
namespace {

using testing::CramerRaoTcp;
using testing::Geometry;
using testing::kExactMm;
using testing::kRadToDeg;
using testing::Make;
using testing::RelativeDifference;
using testing::RelativeRotationAxis;
using testing::SyntheticProblem;
using testing::SyntheticSpec;

TEST(Synthetic, ExactDataSatisfiesTheModel) {
  SyntheticSpec spec;
  spec.sigma_mm = 0.0;
  spec.groups = 3;
  spec.poses_per_group = 5;
  spec.reference_poses_per_group = 2;
  const SyntheticProblem s = Make(spec, 1601);
  ASSERT_EQ(s.problem.poses.size(), 21u);
  EXPECT_EQ(s.problem.method, Method::kBaseTool);
  ASSERT_TRUE(s.reference_tcp.has_value());
  ASSERT_EQ(s.pins_in_world.size(), 3u);
  for (size_t i = 0; i < s.problem.poses.size(); ++i) {
    const FlangePose& pose = s.problem.poses[i];
    EXPECT_EQ(pose.group, static_cast<int>(i / 7));
    EXPECT_EQ(pose.role, i % 7 < 2 ? PoseRole::kReference : PoseRole::kTool);
    const Eigen::Matrix3d& r = pose.world_from_flange_rotation;
    EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
    const Eigen::Vector3d& tip =
        pose.role == PoseRole::kTool ? s.tcp_in_flange : *s.reference_tcp;
    EXPECT_LT(
        (r * tip + pose.flange_in_world - s.pins_in_world[pose.group]).norm(),
        kExactMm);
    // The tool points down at the pin, tilted by 20-50 degrees.
    const double tilt_deg = std::acos(-(r * tip.normalized()).z()) * kRadToDeg;
    EXPECT_GE(tilt_deg, 20.0 - 1e-9);
    EXPECT_LE(tilt_deg, 50.0 + 1e-9);
  }
  EXPECT_GE(s.tcp_in_flange.norm(), 50.0);
  EXPECT_LE(s.tcp_in_flange.norm(), 300.0);
  EXPECT_EQ(s.crlb_tcp_cov, Eigen::Matrix3d::Zero());
  EXPECT_TRUE(s.unobservable_directions_in_flange.empty());
}

TEST(Synthetic, PlantsOutliersOfTheStatedSize) {
  SyntheticSpec spec;
  spec.poses_per_group = 40;
  spec.sigma_mm = 0.1;
  spec.outlier_fraction = 0.15;
  const SyntheticProblem s = Make(spec, 1602);
  ASSERT_EQ(s.outliers.size(), 6u);
  EXPECT_TRUE(std::is_sorted(s.outliers.begin(), s.outliers.end()));
  for (size_t i = 0; i < s.problem.poses.size(); ++i) {
    const double miss_mm = s.touch_error_in_world[i].norm();
    if (s.is_inlier[i]) {
      EXPECT_LT(miss_mm, 6.0 * 0.1);
    } else {
      EXPECT_GE(miss_mm, 3.0);
      EXPECT_LE(miss_mm, 15.0);
    }
  }
  EXPECT_EQ(std::count(s.is_inlier.begin(), s.is_inlier.end(), false), 6);
  // The bound is over the 34 inliers.
  std::vector<bool> all(40, true);
  EXPECT_GT(s.crlb_tcp_cov.trace(), CramerRaoTcp(s.problem, all, 0.1).trace());
}

TEST(Synthetic, SameSeedSameProblemAndRedrawKeepsPoses) {
  SyntheticSpec spec;
  spec.outlier_fraction = 0.25;
  spec.poses_per_group = 8;
  const SyntheticProblem a = Make(spec, 1603);
  SyntheticProblem b = Make(spec, 1603);
  for (size_t i = 0; i < a.problem.poses.size(); ++i) {
    EXPECT_EQ(a.problem.poses[i].world_from_flange_rotation,
              b.problem.poses[i].world_from_flange_rotation);
    EXPECT_EQ(a.problem.poses[i].flange_in_world,
              b.problem.poses[i].flange_in_world);
  }
  std::mt19937_64 rng(7);
  testing::RedrawTouchErrors(spec, rng, &b);
  EXPECT_EQ(a.outliers, b.outliers);
  EXPECT_EQ(a.crlb_tcp_cov, b.crlb_tcp_cov);
  for (size_t i = 0; i < a.problem.poses.size(); ++i) {
    EXPECT_EQ(a.problem.poses[i].world_from_flange_rotation,
              b.problem.poses[i].world_from_flange_rotation);
    EXPECT_NE(a.problem.poses[i].flange_in_world,
              b.problem.poses[i].flange_in_world);
  }
}

// A minimal reader of quaternion approach logs (one problem per file), for
// checking the generator against the shared datasets and its own writer.
Problem ReadQuaternionLog(std::istream& in) {
  Problem problem;
  std::vector<std::string> columns;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> fields;
    std::stringstream row(line);
    std::string field;
    while (std::getline(row, field, ',')) fields.push_back(field);
    if (columns.empty()) {
      columns = fields;
      continue;
    }
    auto get = [&](const std::string& name) -> std::string {
      for (size_t k = 0; k < columns.size(); ++k) {
        if (columns[k] == name) return fields[k];
      }
      return "";
    };
    FlangePose pose;
    pose.flange_in_world = Eigen::Vector3d(
        std::stod(get("x")), std::stod(get("y")), std::stod(get("z")));
    pose.world_from_flange_rotation =
        Eigen::Quaterniond(std::stod(get("qw")), std::stod(get("qx")),
                           std::stod(get("qy")), std::stod(get("qz")))
            .normalized()
            .toRotationMatrix();
    pose.group = get("group").empty() ? 0 : std::stoi(get("group"));
    if (get("role") == "reference") pose.role = PoseRole::kReference;
    problem.poses.push_back(pose);
  }
  return problem;
}

// The numbers of the JSON array after "key": in text.
std::vector<double> JsonNumbers(const std::string& text,
                                const std::string& key) {
  std::vector<double> numbers;
  size_t at = text.find("\"" + key + "\":");
  if (at == std::string::npos) return numbers;
  at = text.find('[', at);
  const size_t end = text.find(']', at);
  std::stringstream list(text.substr(at + 1, end - at - 1));
  std::string item;
  while (std::getline(list, item, ',')) numbers.push_back(std::stod(item));
  return numbers;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(Synthetic, CramerRaoMatchesDatasetTruthFiles) {
  const std::string dir = std::string(TCPCAL_DATASETS_DIR) + "/";
  for (const std::string name :
       {"four_point", "outliers_15pct", "repetitions", "base_tool"}) {
    SCOPED_TRACE(name);
    std::ifstream csv(dir + name + ".csv");
    ASSERT_TRUE(csv.good()) << dir + name + ".csv";
    Problem problem = ReadQuaternionLog(csv);
    const std::string truth = ReadText(dir + name + ".truth.json");
    const std::vector<double> reference = JsonNumbers(truth, "reference_tcp");
    if (reference.size() == 3) {
      problem.method = Method::kBaseTool;
      TcpPrior reference_tcp;
      reference_tcp.tcp_in_flange =
          Eigen::Vector3d(reference[0], reference[1], reference[2]);
      problem.reference_tcp = reference_tcp;
    }
    std::vector<bool> use(problem.poses.size(), true);
    for (double index : JsonNumbers(truth, "outliers")) {
      use[static_cast<int>(index)] = false;
    }
    const double sigma_mm = std::stod(truth.substr(
        truth.find("\"sigma_mm\":") + std::strlen("\"sigma_mm\":")));
    const std::vector<double> expected = JsonNumbers(truth, "crlb_tcp_cov");
    ASSERT_EQ(expected.size(), 9u);
    const Eigen::Matrix3d crlb = CramerRaoTcp(problem, use, sigma_mm);
    EXPECT_LT(
        RelativeDifference(
            crlb,
            Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(
                expected.data())),
        1e-6)
        << crlb;
  }
}

TEST(Synthetic, WrittenLogReadsBackAndTruthNamesTheAnswer) {
  SyntheticSpec spec;
  spec.groups = 2;
  spec.reference_poses_per_group = 1;
  spec.outlier_fraction = 0.25;
  const SyntheticProblem s = Make(spec, 1604);
  SyntheticSpec two;
  two.geometry = Geometry::kTwoApproaches;
  two.poses_per_group = 2;
  const SyntheticProblem underdetermined = Make(two, 1605);

  std::stringstream csv;
  testing::WriteApproachLogCsv({{"r1", "gripper", &s}}, csv);
  const Problem read = ReadQuaternionLog(csv);
  ASSERT_EQ(read.poses.size(), s.problem.poses.size());
  for (size_t i = 0; i < read.poses.size(); ++i) {
    EXPECT_EQ(read.poses[i].flange_in_world,
              s.problem.poses[i].flange_in_world);
    EXPECT_LT((read.poses[i].world_from_flange_rotation -
               s.problem.poses[i].world_from_flange_rotation)
                  .cwiseAbs()
                  .maxCoeff(),
              1e-15);
    EXPECT_EQ(read.poses[i].group, s.problem.poses[i].group);
    EXPECT_EQ(read.poses[i].role, s.problem.poses[i].role);
  }

  std::stringstream json;
  testing::WriteTruthJson(
      {{"r1", "gripper", &s}, {"r2", "probe", &underdetermined}}, json);
  const std::string text = json.str();
  const std::vector<double> tcp = JsonNumbers(text, "tcp");
  ASSERT_EQ(tcp.size(), 3u);
  EXPECT_EQ(Eigen::Vector3d(tcp[0], tcp[1], tcp[2]), s.tcp_in_flange);
  const std::vector<double> outliers = JsonNumbers(text, "outliers");
  ASSERT_EQ(outliers.size(), s.outliers.size());
  const std::vector<double> crlb = JsonNumbers(text, "crlb_tcp_cov");
  ASSERT_EQ(crlb.size(), 9u);
  EXPECT_EQ(crlb[5], s.crlb_tcp_cov(1, 2));
  EXPECT_NE(text.find("\"expect_status\": \"OK\""), std::string::npos);
  EXPECT_NE(text.find("\"expect_status\": \"UNDERDETERMINED\""),
            std::string::npos);
  const std::vector<double> axis =
      JsonNumbers(text, "unobservable_axis_flange");
  ASSERT_EQ(axis.size(), 3u);
  EXPECT_GT(
      std::abs(
          Eigen::Vector3d(axis[0], axis[1], axis[2])
              .dot(RelativeRotationAxis(
                  underdetermined.problem.poses[0].world_from_flange_rotation,
                  underdetermined.problem.poses[1]
                      .world_from_flange_rotation))),
      1.0 - 1e-9);
}

}  // namespace
}  // namespace tcpcal
