// Robot model files into v1::RobotModel: the bundled models, and every
// refusal with the file (and line or field) named.
#include "io/robot_model_file.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "engine/convert.h"
#include "solver/kinematics.h"
#include "tests/support/temp_dir.h"

namespace tcpcal {
namespace {

namespace fs = std::filesystem;

const std::string kRobots = std::string(TCPCAL_DATASETS_DIR) + "/joints/robots";

bool Contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

std::string UrdfRefusal(const std::string& xml,
                        const RobotModelFileOptions& options = {}) {
  const absl::StatusOr<v1::RobotModel> model =
      ParseRobotModel(xml, "arm.urdf", options);
  EXPECT_FALSE(model.ok());
  if (model.ok()) return "";
  EXPECT_EQ(model.status().code(), absl::StatusCode::kInvalidArgument);
  return std::string(model.status().message());
}

std::string DhRefusal(const std::string& json) {
  const absl::StatusOr<v1::RobotModel> model =
      ParseRobotModel(json, "arm.dh.json");
  EXPECT_FALSE(model.ok());
  if (model.ok()) return "";
  EXPECT_EQ(model.status().code(), absl::StatusCode::kInvalidArgument);
  return std::string(model.status().message());
}

KinematicChain Chain(const v1::RobotModel& model) {
  KinematicChain chain;
  const absl::Status status = ChainFromProto(model, &chain);
  EXPECT_TRUE(status.ok()) << status;
  return chain;
}

Eigen::Vector3d ZeroPosition(const KinematicChain& chain) {
  std::vector<double> q(chain.joints.size(), 0.0);
  Eigen::Matrix3d r;
  Eigen::Vector3d p;
  ForwardKinematics(chain, q.data(), &r, &p);
  return p;
}

// A two-joint arm; PARTS replaced to make variants.
std::string Arm(const std::string& joint2_type = "revolute",
                const std::string& extra = "",
                const std::string& joint2_limit =
                    "<limit lower=\"-1\" upper=\"1\" effort=\"0\" "
                    "velocity=\"1\"/>") {
  return R"(<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <link name="l1"/>
  <link name="l2"/>
  <link name="tip"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.5"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="0" velocity="1"/>
  </joint>
  <joint name="j2" type=")" +
         joint2_type + R"(">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0.3 0 0"/>
    <axis xyz="0 1 0"/>
    )" + joint2_limit +
         R"(
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="l2"/><child link="tip"/>
    <origin xyz="0.1 0 0"/>
  </joint>
)" + extra +
         "</robot>\n";
}

TEST(UrdfModel, ReadsTheBundledKr6) {
  const absl::StatusOr<v1::RobotModel> model =
      ReadRobotModelFile(kRobots + "/kr6r900sixx.urdf");
  ASSERT_TRUE(model.ok()) << model.status();
  EXPECT_EQ(model->name(), "kr6r900sixx");
  EXPECT_EQ(model->base_link(), "base_link");
  EXPECT_EQ(model->flange_link(), "flange");
  EXPECT_EQ(model->source(), kRobots + "/kr6r900sixx.urdf");
  ASSERT_EQ(model->joints_size(), 6);
  EXPECT_EQ(model->joints(0).name(), "joint_1");
  EXPECT_EQ(model->joints(0).axis_z(), -1.0);
  EXPECT_EQ(model->joints(3).axis_x(), -1.0);
  EXPECT_NEAR(model->joints(0).parent_from_joint().z_mm(), 400.0, 1e-12);
  ASSERT_TRUE(model->joints(1).has_limits());
  EXPECT_EQ(model->joints(1).limits().lower_rad(), -6.2832);
  EXPECT_EQ(model->joints(1).limits().upper_rad(), 6.2832);
  EXPECT_TRUE(model->couplings().empty());
  const KinematicChain chain = Chain(*model);
  // Zero pose: the sum of the joint origins, m to mm.
  EXPECT_LE((ZeroPosition(chain) - Eigen::Vector3d(980.0, 0.0, 435.0)).norm(),
            1e-9);
  // The flange joint turns z onto the arm's x axis (rpy 0, pi/2, 0).
  std::vector<double> q(6, 0.0);
  Eigen::Matrix3d r;
  Eigen::Vector3d p;
  ForwardKinematics(chain, q.data(), &r, &p);
  EXPECT_LE((r.col(2) - Eigen::Vector3d(1, 0, 0)).norm(), 1e-9);
}

TEST(DhModel, ReadsTheBundledUr5e) {
  const absl::StatusOr<v1::RobotModel> model =
      ReadRobotModelFile(kRobots + "/ur5e.dh.json");
  ASSERT_TRUE(model.ok()) << model.status();
  EXPECT_EQ(model->name(), "UR5e");
  ASSERT_EQ(model->joints_size(), 6);
  EXPECT_EQ(model->joints(5).name(), "joint_6");
  EXPECT_FALSE(model->joints(0).has_limits());
  // Zero pose of the UR DH table: (a2 + a3, -(d4 + d6), d1 - d5), mm.
  EXPECT_LE((ZeroPosition(Chain(*model)) -
             Eigen::Vector3d(-425.0 - 392.2, -(133.3 + 99.6), 162.5 - 99.7))
                .norm(),
            1e-9);
}

TEST(UrdfModel, FixedJointsAreFoldedAndContinuousHasNoLimits) {
  const absl::StatusOr<v1::RobotModel> model =
      ParseRobotModel(Arm("continuous", "", ""), "arm.urdf");
  ASSERT_TRUE(model.ok()) << model.status();
  ASSERT_EQ(model->joints_size(), 2);
  EXPECT_TRUE(model->joints(0).has_limits());
  EXPECT_FALSE(model->joints(1).has_limits());
  EXPECT_NEAR(model->joint_from_flange().x_mm(), 100.0, 1e-12);
  EXPECT_LE((ZeroPosition(Chain(*model)) - Eigen::Vector3d(400, 0, 500)).norm(),
            1e-9);
}

TEST(UrdfModel, BranchesNeedTheFlangeNamed) {
  const std::string camera =
      "  <link name=\"camera\"/>\n"
      "  <joint name=\"camera_joint\" type=\"fixed\">\n"
      "    <parent link=\"l1\"/><child link=\"camera\"/>\n"
      "  </joint>\n";
  EXPECT_EQ(UrdfRefusal(Arm("revolute", camera)),
            "arm.urdf: the tree below link 'base' branches into 2 leaf links "
            "(camera, tip); name the flange link (--flange-link)");
  RobotModelFileOptions options;
  options.flange_link = "tip";
  const absl::StatusOr<v1::RobotModel> model =
      ParseRobotModel(Arm("revolute", camera), "arm.urdf", options);
  ASSERT_TRUE(model.ok()) << model.status();
  EXPECT_EQ(model->joints_size(), 2);
  EXPECT_EQ(model->flange_link(), "tip");
}

TEST(UrdfModel, BaseAndFlangeCanBeNamed) {
  RobotModelFileOptions options;
  options.base_link = "l1";
  options.flange_link = "l2";
  const absl::StatusOr<v1::RobotModel> model =
      ParseRobotModel(Arm(), "arm.urdf", options);
  ASSERT_TRUE(model.ok()) << model.status();
  ASSERT_EQ(model->joints_size(), 1);
  EXPECT_EQ(model->joints(0).name(), "j2");
  EXPECT_EQ(model->base_link(), "l1");
}

TEST(UrdfModel, UnknownOrMisplacedLinksAreRefused) {
  RobotModelFileOptions options;
  options.base_link = "nope";
  EXPECT_EQ(UrdfRefusal(Arm(), options),
            "arm.urdf: no link named 'nope' (the base link)");
  options = {};
  options.flange_link = "nope";
  EXPECT_EQ(UrdfRefusal(Arm(), options),
            "arm.urdf: no link named 'nope' (the flange link)");
  options.base_link = "l2";
  options.flange_link = "l1";
  EXPECT_EQ(UrdfRefusal(Arm(), options),
            "arm.urdf: link 'l1' (the flange) is not below link 'l2' (the "
            "base)");
  options.base_link = "l1";
  EXPECT_EQ(UrdfRefusal(Arm(), options),
            "arm.urdf: the base and the flange are the same link 'l1'");
  options.base_link = "l2";
  options.flange_link = "tip";
  EXPECT_EQ(UrdfRefusal(Arm(), options),
            "arm.urdf: no revolute joints between link 'l2' and link 'tip'");
}

// A link that is its own parent or ancestor is refused with the joint's
// line, before urdfdom sees it: urdfdom refused these too, but the cycle of
// shared_ptrs it had built leaked every link (LeakSanitizer, found by
// fuzz/robot_model_fuzzer; its input is in fuzz/robot_model_corpus).
TEST(UrdfModel, JointCyclesAreRefusedWithTheirLine) {
  std::string own_child = Arm();
  const std::string j2_child = "<parent link=\"l1\"/><child link=\"l2\"/>";
  ASSERT_NE(own_child.find(j2_child), std::string::npos);
  own_child.replace(own_child.find(j2_child), j2_child.size(),
                    "<parent link=\"l1\"/><child link=\"l1\"/>");
  EXPECT_EQ(UrdfRefusal(own_child),
            "arm.urdf:13: joint 'j2': link 'l1' is its own parent");

  const std::string back =
      "  <joint name=\"back\" type=\"fixed\">\n"
      "    <parent link=\"tip\"/><child link=\"base\"/>\n"
      "  </joint>\n";
  const std::string refusal = UrdfRefusal(Arm("revolute", back));
  EXPECT_TRUE(Contains(refusal,
                       "is its own ancestor (the joints form a "
                       "cycle)"))
      << refusal;
  EXPECT_TRUE(Contains(refusal, "arm.urdf:")) << refusal;

  // A second parent for l2 (and with it the cycle l2 -> tip -> l2 that
  // urdfdom built: found by the fuzzer too).
  const std::string second_parent =
      "  <joint name=\"again\" type=\"fixed\">\n"
      "    <parent link=\"tip\"/><child link=\"l2\"/>\n"
      "  </joint>\n";
  EXPECT_EQ(UrdfRefusal(Arm("revolute", second_parent)),
            "arm.urdf:23: joint 'again': link 'l2' is already the child of "
            "joint 'j2' (line 13); a link has one parent (the links form a "
            "tree)");
}

// Text that is not UTF-8 is refused before tinyxml reads it: a UTF-8 lead
// byte cut short at the end made tinyxml read past the text
// (AddressSanitizer, found by fuzz/robot_model_fuzzer; its input is in
// fuzz/robot_model_corpus).
TEST(UrdfModel, TextThatIsNotUtf8IsRefusedWithItsLine) {
  std::string xml = Arm();
  const size_t tip = xml.find("<link name=\"tip\"/>");
  ASSERT_NE(tip, std::string::npos);
  EXPECT_EQ(UrdfRefusal(xml.substr(0, tip) + "<link name=\"\xe9\xe9"),
            "arm.urdf:6: not a text URDF file (invalid UTF-8 at byte " +
                std::to_string(tip + 12) + "); save it as UTF-8 text");
  EXPECT_EQ(
      UrdfRefusal(xml.substr(0, tip) + std::string(1, '\0') + xml.substr(tip)),
      "arm.urdf:6: not a text URDF file (NUL byte at byte " +
          std::to_string(tip) + "); save it as UTF-8 text");
  // UTF-8 itself is fine (a name in it).
  xml.replace(xml.find("name=\"arm\""), 10, "name=\"bras \xc3\xa0\"");
  EXPECT_TRUE(ParseRobotModel(xml, "arm.urdf").ok());
}

TEST(UrdfModel, UnsupportedJointsAreRefusedWithTheirLine) {
  // j2 starts on line 13 of Arm().
  EXPECT_EQ(UrdfRefusal(Arm("prismatic")),
            "arm.urdf:13: joint 'j2' is prismatic; only revolute, continuous "
            "and fixed joints are supported");
  EXPECT_EQ(UrdfRefusal(Arm("floating", "", "")),
            "arm.urdf:13: joint 'j2' is floating; only revolute, continuous "
            "and fixed joints are supported");
  EXPECT_EQ(UrdfRefusal(Arm("planar", "", "")),
            "arm.urdf:13: joint 'j2' is planar; only revolute, continuous "
            "and fixed joints are supported");
  EXPECT_TRUE(Contains(UrdfRefusal(Arm("revolute", "",
                                       "<limit lower=\"0\" upper=\"0\" "
                                       "effort=\"0\" velocity=\"1\"/>")),
                       "arm.urdf:13: joint 'j2' is revolute with limits [0, "
                       "0] rad, not an interval"));
  EXPECT_TRUE(Contains(
      UrdfRefusal(Arm("revolute", "",
                      "<limit lower=\"-1\" upper=\"1\" effort=\"0\" "
                      "velocity=\"1\"/><mimic joint=\"j1\"/>")),
      "arm.urdf:13: joint 'j2' mimics joint 'j1'; mimic joints are not "
      "supported"));
}

TEST(UrdfModel, UrdfdomRefusalsCarryItsMessage) {
  // A revolute joint without <limit> is an error of the URDF itself.
  const std::string message = UrdfRefusal(Arm("revolute", "", ""));
  EXPECT_TRUE(Contains(message, "arm.urdf: not a valid URDF: ")) << message;
  EXPECT_TRUE(Contains(message, "j2")) << message;
}

TEST(UrdfModel, XmlErrorsNameLineAndColumn) {
  EXPECT_TRUE(Contains(UrdfRefusal("<robot name=\"x\">\n  <link name=\"a\">\n"
                                   "</robot>\n"),
                       "arm.urdf:3:1: not valid XML: "));
  EXPECT_EQ(UrdfRefusal("<robt name=\"x\"/>"),
            "arm.urdf: not a URDF file (no <robot> element)");
}

TEST(DhModel, EveryRequiredFieldIsNamed) {
  const std::string head =
      R"({"name": "x", "convention": "dh", "length_unit": "m", )"
      R"("angle_unit": "deg", "joints": [)";
  EXPECT_EQ(DhRefusal(head + R"({"a": 0, "alpha": 90}]})"),
            "arm.dh.json: joints[0]: missing 'd'");
  EXPECT_EQ(DhRefusal(head + R"({"a": 0, "d": 1, "alpha": 90}, {"d": 0, )"
                             R"("alpha": 0}]})"),
            "arm.dh.json: joints[1]: missing 'a'");
  EXPECT_EQ(DhRefusal(head + R"({"a": 0, "d": 1}]})"),
            "arm.dh.json: joints[0]: missing 'alpha'");
  EXPECT_EQ(DhRefusal(head + R"({"a": 0, "d": 1, "alpha": 0, "sign": 2}]})"),
            "arm.dh.json: joints[0]: 'sign' is 2, expected 1 or -1");
  EXPECT_EQ(DhRefusal(head + R"({"a": 0, "d": 1, "alpha": 0, "lower": 1}]})"),
            "arm.dh.json: joints[0]: give both 'lower' and 'upper' or neither");
  EXPECT_EQ(DhRefusal(head + R"({"a": 0, "d": 1, "alpha": 0, "lower": 1, )"
                             R"("upper": 0}]})"),
            "arm.dh.json: joints[0]: 'lower' and 'upper' are not an interval");
  EXPECT_EQ(DhRefusal(head + "]}"), "arm.dh.json: joints: none given");
}

TEST(DhModel, ConventionAndUnitsMustBeKnown) {
  EXPECT_EQ(DhRefusal(R"({"convention": "sdh", "length_unit": "m", )"
                      R"("angle_unit": "deg", "joints": []})"),
            "arm.dh.json: convention: 'sdh', expected dh or mdh");
  EXPECT_EQ(DhRefusal(R"({"convention": "dh", "length_unit": "in", )"
                      R"("angle_unit": "deg", "joints": []})"),
            "arm.dh.json: length_unit: 'in', expected m or mm");
  EXPECT_EQ(DhRefusal(R"({"convention": "dh", "length_unit": "m", )"
                      R"("joints": []})"),
            "arm.dh.json: angle_unit: '', expected deg or rad");
}

TEST(DhModel, UnknownKeysAndBadJsonAreRefused) {
  EXPECT_TRUE(Contains(DhRefusal(R"({"convention": "dh", "lenght_unit": "m"})"),
                       "arm.dh.json: not a DH table (JSON of FORMAT.md): "));
  EXPECT_TRUE(Contains(DhRefusal(R"({"convention": "dh", "lenght_unit": "m"})"),
                       "lenght_unit"));
  EXPECT_TRUE(Contains(DhRefusal("{\"joints\": [1, 2"),
                       "arm.dh.json: not a DH table (JSON of FORMAT.md): "));
}

TEST(DhModel, CouplingsMustNameTwoJointsOfTheTable) {
  const std::string table =
      R"({"convention": "dh", "length_unit": "m", "angle_unit": "deg", )"
      R"("joints": [{"a": 0, "d": 0, "alpha": 0}, {"a": 0, "d": 0, )"
      R"("alpha": 0}], "couplings": [)";
  EXPECT_TRUE(Contains(
      DhRefusal(table + R"({"joint_number": 3, "source_joint_number": 2, )"
                        R"("factor": 1}]})"),
      "arm.dh.json: couplings[0]: joint_number 3, source_joint_number 2"));
  EXPECT_TRUE(Contains(
      DhRefusal(table + R"({"joint_number": 2, "source_joint_number": 2, )"
                        R"("factor": 1}]})"),
      "expected two different joints of 1..2"));
  const absl::StatusOr<v1::RobotModel> ok = ParseRobotModel(
      table + R"({"joint_number": 2, "source_joint_number": 1, "factor": 1}]})",
      "arm.dh.json");
  ASSERT_TRUE(ok.ok()) << ok.status();
  EXPECT_EQ(ok->couplings_size(), 1);
}

TEST(DhModel, LinkNamesApplyToUrdfOnly) {
  RobotModelFileOptions options;
  options.flange_link = "tool0";
  const absl::StatusOr<v1::RobotModel> model =
      ReadRobotModelFile(kRobots + "/ur5e.dh.json", options);
  ASSERT_FALSE(model.ok());
  EXPECT_EQ(std::string(model.status().message()),
            kRobots +
                "/ur5e.dh.json: a DH table runs from its base to its flange; "
                "base and flange link names apply to URDF models only");
}

TEST(RobotModelFile, MissingAndUnreadableFilesNameThePath) {
  absl::StatusOr<v1::RobotModel> model =
      ReadRobotModelFile("/nonexistent.urdf");
  ASSERT_FALSE(model.ok());
  EXPECT_EQ(model.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(std::string(model.status().message()),
            "cannot read robot model /nonexistent.urdf: No such file or "
            "directory");
  model = ReadRobotModelFile(kRobots);  // a directory
  ASSERT_FALSE(model.ok());
  EXPECT_TRUE(Contains(std::string(model.status().message()),
                       "cannot read robot model " + kRobots + ": "));
}

TEST(RobotModelFile, NeitherUrdfNorJsonIsRefused) {
  EXPECT_EQ(UrdfRefusal("name,a,d\n"),
            "arm.urdf: not a robot model (expected a URDF document "
            "'<robot ...>' or a DH table in JSON '{...}')");
  EXPECT_EQ(UrdfRefusal(""),
            "arm.urdf: not a robot model (expected a URDF document "
            "'<robot ...>' or a DH table in JSON '{...}')");
  const testing::ScopedTempDir tmp("tcpcal-robot-model-file-test");
  ASSERT_TRUE(tmp.ok()) << tmp.error();
  const fs::path binary = tmp.path() / "nul.urdf";
  {
    std::ofstream out(binary, std::ios::binary);
    out << "<robot" << '\0' << ">";
  }
  const absl::StatusOr<v1::RobotModel> model =
      ReadRobotModelFile(binary.string());
  ASSERT_FALSE(model.ok());
  EXPECT_EQ(std::string(model.status().message()),
            binary.string() + ": not a text file (NUL byte)");
}

TEST(ChainFromProto, RefusesBrokenModelsNamingTheField) {
  absl::StatusOr<v1::RobotModel> model =
      ReadRobotModelFile(kRobots + "/ur5e.dh.json");
  ASSERT_TRUE(model.ok());
  KinematicChain chain;
  v1::RobotModel bad = *model;
  bad.mutable_joints(2)->set_axis_z(0.0);
  absl::Status status = ChainFromProto(bad, &chain);
  EXPECT_EQ(std::string(status.message()),
            "robot_model.joints[2].axis: zero or not finite (" + kRobots +
                "/ur5e.dh.json)");
  bad = *model;
  bad.mutable_joints(1)->mutable_parent_from_joint()->set_qw(2.0);
  status = ChainFromProto(bad, &chain);
  EXPECT_TRUE(Contains(std::string(status.message()),
                       "robot_model.joints[1].parent_from_joint: quaternion "
                       "norm"));
  bad = *model;
  bad.mutable_joint_from_flange()->set_x_mm(NAN);
  status = ChainFromProto(bad, &chain);
  EXPECT_TRUE(Contains(std::string(status.message()),
                       "robot_model.joint_from_flange: not a finite number"));
  bad = *model;
  bad.clear_joints();
  status = ChainFromProto(bad, &chain);
  EXPECT_TRUE(Contains(std::string(status.message()),
                       "robot_model.joints: none given"));
  bad = *model;
  v1::JointCoupling* c = bad.add_couplings();
  c->set_joint_number(7);
  c->set_source_joint_number(1);
  status = ChainFromProto(bad, &chain);
  EXPECT_TRUE(Contains(std::string(status.message()),
                       "robot_model.couplings[0]: joint_number 7"));
  bad = *model;
  bad.mutable_joints(0)->mutable_limits()->set_lower_rad(1.0);
  status = ChainFromProto(bad, &chain);
  EXPECT_TRUE(Contains(std::string(status.message()),
                       "robot_model.joints[0].limits: [1, 0] rad is not an "
                       "interval"));
}

}  // namespace
}  // namespace tcpcal
