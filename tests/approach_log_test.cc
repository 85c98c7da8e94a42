// The approach-log reader against the contract of
// datasets/FORMAT.md: in-memory logs for each rule, then every stored
// dataset (the malformed ones of bad/ as EXPECTED.md lists them).
#include "io/approach_log.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "tests/support/temp_dir.h"

namespace tcpcal {
namespace {

namespace fs = std::filesystem;

constexpr char kQuaternionHeader[] = "robot,tool,group,x,y,z,qw,qx,qy,qz\n";
// A valid pose's numbers (x, y, z, qw, qx, qy, qz) from four_point.csv.
constexpr char kPose[] =
    "739.398947,-51.832408,284.668363,0.136292113,-0.983374494,0.118405795,"
    "0.019471305";

std::string Row(const std::string& robot, const std::string& tool,
                int group = 0) {
  return absl::StrCat(robot, ",", tool, ",", group, ",", kPose, "\n");
}

::testing::AssertionResult Contains(const std::string& text,
                                    const std::string& part) {
  if (text.find(part) != std::string::npos) {
    return ::testing::AssertionSuccess();
  }
  return ::testing::AssertionFailure()
         << "'" << text << "' does not contain '" << part << "'";
}

std::string JoinErrors(const ApproachLog& log) {
  std::string all;
  for (const LogProblem& p : log.problems) {
    for (const std::string& e : p.errors) absl::StrAppend(&all, e, "\n");
  }
  return all;
}

// Parses a log that must be readable as a whole.
ApproachLog Parse(std::string_view text, std::string_view name = "log.csv") {
  absl::StatusOr<ApproachLog> log = ParseApproachLog(text, name);
  EXPECT_TRUE(log.ok()) << log.status();
  return log.ok() ? *std::move(log) : ApproachLog();
}

// Parses a log whose single problem must have exactly one row error; returns
// that message.
std::string OneRowError(std::string_view text) {
  const ApproachLog log = Parse(text);
  if (log.problems.size() != 1 || log.problems[0].errors.size() != 1) {
    ADD_FAILURE() << "expected one problem with one error, got "
                  << log.problems.size() << " problems; errors:\n"
                  << JoinErrors(log);
    return "";
  }
  return log.problems[0].errors[0];
}

// The message of a file-level refusal (INVALID_ARGUMENT).
std::string Refusal(std::string_view text, std::string_view name = "log.csv") {
  absl::StatusOr<ApproachLog> log = ParseApproachLog(text, name);
  if (log.ok()) {
    ADD_FAILURE() << "expected the file to be refused; errors:\n"
                  << JoinErrors(*log);
    return "";
  }
  EXPECT_EQ(log.status().code(), absl::StatusCode::kInvalidArgument);
  return std::string(log.status().message());
}

// ---------------------------------------------------------------- good logs

TEST(ParseApproachLogTest, ReadsAQuaternionLog) {
  const ApproachLog log =
      Parse(absl::StrCat(kQuaternionHeader, Row("r1", "gripper"),
                         "r1,gripper,2,1,2,3,1,0,0,0\n"),
            "cell/four.csv");
  ASSERT_EQ(log.problems.size(), 1u);
  EXPECT_EQ(log.row_count, 2);
  const LogProblem& p = log.problems[0];
  EXPECT_TRUE(p.errors.empty()) << JoinErrors(log);
  EXPECT_EQ(p.problem.robot(), "r1");
  EXPECT_EQ(p.problem.tool(), "gripper");
  EXPECT_EQ(p.problem.source(), "cell/four.csv");
  ASSERT_EQ(p.problem.poses_size(), 2);
  const v1::Pose& pose = p.problem.poses(0);
  EXPECT_DOUBLE_EQ(pose.position().x(), 739.398947);
  EXPECT_DOUBLE_EQ(pose.position().y(), -51.832408);
  EXPECT_DOUBLE_EQ(pose.position().z(), 284.668363);
  ASSERT_TRUE(pose.has_quaternion());
  EXPECT_DOUBLE_EQ(pose.quaternion().w(), 0.136292113);
  EXPECT_DOUBLE_EQ(pose.quaternion().x(), -0.983374494);
  EXPECT_DOUBLE_EQ(pose.quaternion().y(), 0.118405795);
  EXPECT_DOUBLE_EQ(pose.quaternion().z(), 0.019471305);
  EXPECT_EQ(pose.group(), 0);
  EXPECT_EQ(pose.role(), v1::POSE_ROLE_TOOL);
  EXPECT_EQ(pose.id(), "");
  EXPECT_EQ(pose.source(), "cell/four.csv:2");
  EXPECT_EQ(p.problem.poses(1).group(), 2);
  EXPECT_EQ(p.problem.poses(1).source(), "cell/four.csv:3");
  EXPECT_DOUBLE_EQ(p.problem.poses(1).quaternion().w(), 1.0);
}

// ---------------------------------------------------------------- tool frame

TEST(ParseApproachLogTest, OrientationRolesCarryTheirAxisAndPlane) {
  const ApproachLog log = Parse(
      "group,role,x,y,z,qw,qx,qy,qz\n"
      "0,tool,1,2,3,1,0,0,0\n"
      "0,AXIS-X,1,2,3,1,0,0,0\n"
      "0,xy+y,1,2,3,1,0,0,0\n"
      "0,xz-z,1,2,3,1,0,0,0\n"
      "0,origin,1,2,3,1,0,0,0\n"
      "0,jog+z,5,2,3,1,0,0,0\n");
  ASSERT_EQ(log.problems.size(), 1u);
  const v1::Problem& p = log.problems[0].problem;
  EXPECT_TRUE(log.problems[0].errors.empty()) << JoinErrors(log);
  ASSERT_EQ(p.poses_size(), 6);
  EXPECT_EQ(p.poses(0).tool_axis(), v1::TOOL_AXIS_UNSPECIFIED);
  EXPECT_EQ(p.poses(1).role(), v1::POSE_ROLE_AXIS);
  EXPECT_EQ(p.poses(1).tool_axis(), v1::TOOL_AXIS_NEG_X);
  EXPECT_EQ(p.poses(2).role(), v1::POSE_ROLE_PLANE);
  EXPECT_EQ(p.poses(2).tool_plane(), v1::TOOL_PLANE_XY);
  EXPECT_EQ(p.poses(2).tool_axis(), v1::TOOL_AXIS_POS_Y);
  EXPECT_EQ(p.poses(3).tool_plane(), v1::TOOL_PLANE_XZ);
  EXPECT_EQ(p.poses(3).tool_axis(), v1::TOOL_AXIS_NEG_Z);
  EXPECT_EQ(p.poses(4).role(), v1::POSE_ROLE_ORIGIN);
  EXPECT_EQ(p.poses(5).role(), v1::POSE_ROLE_JOG);
  EXPECT_EQ(p.poses(5).tool_axis(), v1::TOOL_AXIS_POS_Z);
}

TEST(ParseApproachLogTest, AnUnknownAxisRoleNamesItsLineOnly) {
  const ApproachLog log = Parse(
      "role,x,y,z,qw,qx,qy,qz\ntool,1,2,3,1,0,0,0\naxis+q,1,2,3,1,0,0,0\n");
  ASSERT_EQ(log.problems[0].errors.size(), 1u);
  EXPECT_TRUE(Contains(log.problems[0].errors[0], "log.csv:3: column role"));
}

TEST(ParseApproachLogTest, AJogNeedsItsGroupsOrigin) {
  const std::string error = OneRowError(
      "group,role,x,y,z,qw,qx,qy,qz\n"
      "0,origin,1,2,3,1,0,0,0\n"
      "1,tool,1,2,3,1,0,0,0\n"
      "1,jog+x,1,2,3,1,0,0,0\n");
  EXPECT_TRUE(Contains(error, "log.csv:4:"));
  EXPECT_TRUE(Contains(error, "origin"));
}

TEST(ParseApproachLogTest, ASecondOriginInAGroupIsAnErrorOfThatRow) {
  const std::string error = OneRowError(
      "role,x,y,z,qw,qx,qy,qz\n"
      "origin,1,2,3,1,0,0,0\n"
      "origin,1,2,3,1,0,0,0\n"
      "jog+x,5,2,3,1,0,0,0\n");
  EXPECT_TRUE(Contains(error, "log.csv:3: a second origin"));
  EXPECT_TRUE(Contains(error, "line 2"));
}

TEST(ParseApproachLogTest, AJogKeepsItsOriginsOrientation) {
  const std::string error = OneRowError(
      "role,x,y,z,a,b,c\n"
      "origin,1,2,3,10,20,30\n"
      "jog+x,5,2,3,10,20,30.05\n"
      "jog+y,5,2,3,10,20,31\n");
  EXPECT_TRUE(Contains(error, "log.csv:4: the jog's orientation"));
  EXPECT_TRUE(Contains(error, "1.000 deg"));
}

TEST(ParseApproachLogTest, WithoutRobotAndToolTheFileIsOneProblem) {
  const ApproachLog log =
      Parse("x,y,z,qw,qx,qy,qz\n1,2,3,1,0,0,0\n4,5,6,0,1,0,0\n");
  ASSERT_EQ(log.problems.size(), 1u);
  EXPECT_EQ(log.problems[0].problem.robot(), "");
  EXPECT_EQ(log.problems[0].problem.tool(), "");
  EXPECT_EQ(log.problems[0].problem.poses_size(), 2);
  EXPECT_TRUE(log.problems[0].errors.empty());
}

TEST(ParseApproachLogTest, ColumnsInAnyOrderAndCase) {
  const ApproachLog log = Parse(
      " QZ ,Z, Id ,Y,qy,Role,QX,x,TOOL,qW,Group,Robot\n"
      "0.5, 3 ,p-7,2,0.5,REFERENCE,0.5,1,torch,0.5,4,r9\n");
  ASSERT_EQ(log.problems.size(), 1u);
  ASSERT_EQ(log.problems[0].problem.poses_size(), 1) << JoinErrors(log);
  const v1::Problem& problem = log.problems[0].problem;
  EXPECT_EQ(problem.robot(), "r9");
  EXPECT_EQ(problem.tool(), "torch");
  const v1::Pose& pose = problem.poses(0);
  EXPECT_EQ(pose.position().x(), 1);
  EXPECT_EQ(pose.position().y(), 2);
  EXPECT_EQ(pose.position().z(), 3);
  EXPECT_EQ(pose.quaternion().w(), 0.5);
  EXPECT_EQ(pose.group(), 4);
  EXPECT_EQ(pose.role(), v1::POSE_ROLE_REFERENCE);
  EXPECT_EQ(pose.id(), "p-7");
}

TEST(ParseApproachLogTest, UnknownColumnsAreIgnored) {
  const ApproachLog log = Parse(
      "timestamp,x,y,z,qw,qx,qy,qz,operator\n"
      "12:00:01,1,2,3,1,0,0,0,Jörg\n");
  ASSERT_EQ(log.problems.size(), 1u);
  EXPECT_TRUE(log.problems[0].errors.empty()) << JoinErrors(log);
  EXPECT_EQ(log.problems[0].problem.poses_size(), 1);
}

TEST(ParseApproachLogTest, EachOrientationIsKeptInItsOwnConvention) {
  {
    const ApproachLog log = Parse("x,y,z,a,b,c\n1,2,3,90,-10,45\n");
    ASSERT_EQ(log.problems.at(0).problem.poses_size(), 1);
    const v1::Pose& pose = log.problems[0].problem.poses(0);
    ASSERT_TRUE(pose.has_kuka_abc());
    EXPECT_EQ(pose.kuka_abc().a(), 90);
    EXPECT_EQ(pose.kuka_abc().b(), -10);
    EXPECT_EQ(pose.kuka_abc().c(), 45);
  }
  {
    const ApproachLog log = Parse("x,y,z,w,p,r\n1,2,3,180,0.5,-90\n");
    ASSERT_EQ(log.problems.at(0).problem.poses_size(), 1);
    const v1::Pose& pose = log.problems[0].problem.poses(0);
    ASSERT_TRUE(pose.has_fanuc_wpr());
    EXPECT_EQ(pose.fanuc_wpr().w(), 180);
    EXPECT_EQ(pose.fanuc_wpr().p(), 0.5);
    EXPECT_EQ(pose.fanuc_wpr().r(), -90);
  }
  {
    const ApproachLog log = Parse("x,y,z,rx,ry,rz\n1,2,3,0,0,1.5707963\n");
    ASSERT_EQ(log.problems.at(0).problem.poses_size(), 1);
    const v1::Pose& pose = log.problems[0].problem.poses(0);
    ASSERT_TRUE(pose.has_rotation_vector());
    EXPECT_EQ(pose.rotation_vector().x(), 0);
    EXPECT_EQ(pose.rotation_vector().z(), 1.5707963);
  }
  {
    const ApproachLog log = Parse(
        "x,y,z,r11,r12,r13,r21,r22,r23,r31,r32,r33\n1,2,3,0,-1,0,1,0,0,0,0,"
        "1\n");
    ASSERT_EQ(log.problems.at(0).problem.poses_size(), 1);
    const v1::Pose& pose = log.problems[0].problem.poses(0);
    ASSERT_TRUE(pose.has_matrix());
    const std::vector<double> m(pose.matrix().m().begin(),
                                pose.matrix().m().end());
    EXPECT_EQ(m, (std::vector<double>{0, -1, 0, 1, 0, 0, 0, 0, 1}));
  }
}

TEST(ParseApproachLogTest, QuaternionIsStoredAsLoggedNotNormalised) {
  const ApproachLog log = Parse("x,y,z,qw,qx,qy,qz\n1,2,3,1.0005,0,0,0\n");
  ASSERT_EQ(log.problems.at(0).problem.poses_size(), 1) << JoinErrors(log);
  EXPECT_EQ(log.problems[0].problem.poses(0).quaternion().w(), 1.0005);
}

TEST(ParseApproachLogTest, NumbersMayHaveSpacesSignsAndExponents) {
  const ApproachLog log = Parse(
      "x,y,z,qw,qx,qy,qz\n"
      "  +1.5 ,\t-2e1\t, .5 ,1,0,0,0\n"
      "1e-400,0,0,1,0,0,-0\n");
  ASSERT_EQ(log.problems.at(0).problem.poses_size(), 2) << JoinErrors(log);
  const v1::Pose& pose = log.problems[0].problem.poses(0);
  EXPECT_EQ(pose.position().x(), 1.5);
  EXPECT_EQ(pose.position().y(), -20);
  EXPECT_EQ(pose.position().z(), 0.5);
  // Below the smallest double: rounds to 0, which is a fine position.
  EXPECT_EQ(log.problems[0].problem.poses(1).position().x(), 0);
}

TEST(ParseApproachLogTest, NumbersAreReadExactlyAsStrtodReadsThem) {
  // Short decimals take a fast path, longer ones and exponents do not; all
  // must give the correctly rounded double.
  const std::vector<std::string> numbers = {"739.398947",
                                            "-0.983374494",
                                            "0.1",
                                            "0.30000000000000004",
                                            "123456789012345",
                                            "1234567890123456789",
                                            "-0.000000000000000000000012345",
                                            "9007199254740993",
                                            "1.7976931348623157e308",
                                            "4.9e-324",
                                            "00012.5000",
                                            "-0",
                                            "1.",
                                            "123456.789012345678"};
  std::string text = "x,y,z,qw,qx,qy,qz\n";
  for (const std::string& number : numbers) {
    absl::StrAppend(&text, number, ",0,0,1,0,0,0\n");
  }
  const ApproachLog log = Parse(text);
  ASSERT_EQ(log.problems.at(0).problem.poses_size(),
            static_cast<int>(numbers.size()))
      << JoinErrors(log);
  for (size_t i = 0; i < numbers.size(); ++i) {
    const double x = log.problems[0].problem.poses(i).position().x();
    const double expected = std::strtod(numbers[i].c_str(), nullptr);
    EXPECT_EQ(x, expected) << numbers[i];
    EXPECT_EQ(std::signbit(x), std::signbit(expected)) << numbers[i];
  }
}

TEST(ParseApproachLogTest, LengthUnitMetresIsConvertedToMillimetres) {
  for (const char* comment : {"# length unit: m", "#length unit:m",
                              "#  Length  Unit :  M  ", "# LENGTH_UNIT: m\r"}) {
    SCOPED_TRACE(comment);
    const ApproachLog log = Parse(absl::StrCat(
        comment, "\nx,y,z,qw,qx,qy,qz\n0.8220935,-0.05,1,1,0,0,0\n"));
    ASSERT_EQ(log.problems.at(0).problem.poses_size(), 1) << JoinErrors(log);
    const v1::Pose& pose = log.problems[0].problem.poses(0);
    EXPECT_DOUBLE_EQ(pose.position().x(), 822.0935);
    EXPECT_DOUBLE_EQ(pose.position().y(), -50);
    EXPECT_DOUBLE_EQ(pose.position().z(), 1000);
    // Orientation is not a length.
    EXPECT_EQ(pose.quaternion().w(), 1);
  }
}

TEST(ParseApproachLogTest, LengthUnitMillimetresIsTheDefault) {
  const ApproachLog log =
      Parse("# length unit: mm\nx,y,z,qw,qx,qy,qz\n0.5,2,3,1,0,0,0\n");
  ASSERT_EQ(log.problems.at(0).problem.poses_size(), 1);
  EXPECT_EQ(log.problems[0].problem.poses(0).position().x(), 0.5);
}

TEST(ParseApproachLogTest, UnknownLengthUnitRefusesTheFileNamingTheLine) {
  EXPECT_EQ(Refusal("# written by cell 4\n# length unit: inch\n"
                    "x,y,z,qw,qx,qy,qz\n1,2,3,1,0,0,0\n"),
            "log.csv:2: length unit 'inch' is not known (use mm or m)");
}

TEST(ParseApproachLogTest, LengthUnitAfterTheHeaderRefusesTheFile) {
  EXPECT_TRUE(Contains(Refusal("x,y,z,qw,qx,qy,qz\n1,2,3,1,0,0,0\n"
                               "# length unit: m\n4,5,6,1,0,0,0\n"),
                       "log.csv:3: the 'length unit' comment must come before "
                       "the header (line 1)"));
}

TEST(ParseApproachLogTest, ContradictingLengthUnitsRefuseTheFile) {
  EXPECT_TRUE(
      Contains(Refusal("# length unit: m\n# length unit: mm\n"
                       "x,y,z,qw,qx,qy,qz\n1,2,3,1,0,0,0\n"),
               "log.csv:2: length unit 'mm' contradicts 'm' on line 1"));
}

TEST(ParseApproachLogTest, AngleUnitIsStored) {
  EXPECT_FALSE(Parse("x,y,z,qw,qx,qy,qz\n1,2,3,1,0,0,0\n").joint_angles_in_rad);
  EXPECT_TRUE(Parse("# angle unit: rad\nx,y,z,qw,qx,qy,qz\n1,2,3,1,0,0,0\n")
                  .joint_angles_in_rad);
  EXPECT_FALSE(Parse("# Angle Unit: DEG\nx,y,z,a,b,c\n1,2,3,0,0,0\n")
                   .joint_angles_in_rad);
  EXPECT_TRUE(Parse("# angle unit: rad\nx,y,z,rx,ry,rz\n1,2,3,0,0,0\n")
                  .joint_angles_in_rad);
}

TEST(ParseApproachLogTest, AngleUnitContradictingTheOrientationIsRefused) {
  EXPECT_EQ(Refusal("# angle unit: rad\nx,y,z,a,b,c\n1,2,3,0,0,0\n"),
            "log.csv:1: angle unit 'rad', but a,b,c are always in degrees "
            "(the angle unit comment is for joint columns)");
  EXPECT_TRUE(Contains(
      Refusal("\n# angle unit: deg\nx,y,z,rx,ry,rz\n1,2,3,0,0,0\n"),
      "log.csv:2: angle unit 'deg', but rx,ry,rz are always in radians"));
  EXPECT_EQ(Refusal("# angle unit: grad\nx,y,z,qw,qx,qy,qz\n1,2,3,1,0,0,0\n"),
            "log.csv:1: angle unit 'grad' is not known (use deg or rad)");
}

TEST(ParseApproachLogTest, JointLogsAreReadInRadians) {
  const ApproachLog log = Parse(
      "robot,tool,group,id,j1,j2,j3,j4,j5,j6\n"
      "ur5e-1,gripper,2,p1,90,-45,180,0,1e1,-360\n");
  EXPECT_EQ(log.joint_count, 6);
  EXPECT_FALSE(log.joint_angles_in_rad);
  ASSERT_EQ(log.problems.size(), 1u);
  const v1::Pose& pose = log.problems[0].problem.poses(0);
  ASSERT_EQ(pose.joints_size(), 6);
  const double deg = M_PI / 180.0;
  EXPECT_DOUBLE_EQ(pose.joints(0), 90 * deg);
  EXPECT_DOUBLE_EQ(pose.joints(1), -45 * deg);
  EXPECT_DOUBLE_EQ(pose.joints(2), M_PI);
  EXPECT_EQ(pose.joints(3), 0.0);
  EXPECT_DOUBLE_EQ(pose.joints(4), 10 * deg);
  EXPECT_DOUBLE_EQ(pose.joints(5), -2 * M_PI);
  EXPECT_FALSE(pose.has_position());
  EXPECT_EQ(pose.orientation_case(), v1::Pose::ORIENTATION_NOT_SET);
  EXPECT_EQ(pose.group(), 2);
  EXPECT_EQ(pose.id(), "p1");
  EXPECT_EQ(pose.source(), "log.csv:2");
  EXPECT_EQ(log.problems[0].problem.robot(), "ur5e-1");
}

TEST(ParseApproachLogTest, JointAngleUnitRadIsKept) {
  const ApproachLog log = Parse("# angle unit: rad\nj1,j2\n0.5,-1.25\n");
  EXPECT_TRUE(log.joint_angles_in_rad);
  EXPECT_EQ(log.joint_count, 2);
  const v1::Pose& pose = log.problems.at(0).problem.poses(0);
  ASSERT_EQ(pose.joints_size(), 2);
  EXPECT_EQ(pose.joints(0), 0.5);
  EXPECT_EQ(pose.joints(1), -1.25);
}

TEST(ParseApproachLogTest, JointColumnsInAnyOrderAndCase) {
  const ApproachLog log = Parse("J3,j1,J2,tool\n30,10,20,t\n");
  const v1::Pose& pose = log.problems.at(0).problem.poses(0);
  ASSERT_EQ(pose.joints_size(), 3);
  EXPECT_DOUBLE_EQ(pose.joints(0) * 180.0 / M_PI, 10.0);
  EXPECT_DOUBLE_EQ(pose.joints(1) * 180.0 / M_PI, 20.0);
  EXPECT_DOUBLE_EQ(pose.joints(2) * 180.0 / M_PI, 30.0);
}

TEST(ParseApproachLogTest, PoseLogsHaveNoJointCount) {
  EXPECT_EQ(Parse("x,y,z,qw,qx,qy,qz\n1,2,3,1,0,0,0\n").joint_count, 0);
}

TEST(ParseApproachLogTest, JointColumnsMustBeOneToN) {
  EXPECT_EQ(Refusal("j1,j2,j4\n1,2,3\n"),
            "log.csv: header: joint column 'j4' (field 3): with 3 joint "
            "columns they must be j1..j3");
  EXPECT_EQ(Refusal("j0,j1\n1,2\n"),
            "log.csv: header: joint column 'j0' (field 1): with 2 joint "
            "columns they must be j1..j2");
  EXPECT_EQ(Refusal("j1,J1\n1,2\n"),
            "log.csv: header: column 'j1' appears twice (fields 1 and 2); "
            "keep one");
}

TEST(RowErrorTest, JointValuesAreParsedStrictlyNamingTheColumn) {
  EXPECT_EQ(OneRowError("j1,j2,j3\n1,2,3\n1,nan,3\n"),
            "log.csv:3: column j2: 'nan' is not a finite number");
  EXPECT_EQ(OneRowError("j1,j2,j3\n1,2,x\n"),
            "log.csv:2: column j3: 'x' is not a number");
  EXPECT_EQ(OneRowError("j1,j2,j3\n# c\n,2,3\n"),
            "log.csv:3: column j1: empty, expected a number");
  EXPECT_EQ(OneRowError("j1,j2,j3\n1,2,1e400\n"),
            "log.csv:2: column j3: '1e400' is not a finite number");
  EXPECT_EQ(OneRowError("j1,j2,j3\n1,2\n"),
            "log.csv:2: 2 fields, header has 3");
}

TEST(ParseApproachLogTest, JointColumnsBesideAPoseAreIgnored) {
  const ApproachLog log =
      Parse("x,y,z,qw,qx,qy,qz,j1,j2\n1,2,3,1,0,0,0,10,20\n");
  EXPECT_EQ(log.problems.at(0).problem.poses_size(), 1);
}

TEST(ParseApproachLogTest, CommentsAndBlankLinesAreCountedInLineNumbers) {
  const ApproachLog log =
      Parse(absl::StrCat("# cell 4, pin A\n"  // 1
                         "\n",                // 2
                         kQuaternionHeader,   // 3
                         "   \n",             // 4
                         Row("r1", "t"),      // 5
                         "# second approach\n"
                         "  # indented comment\n",     // 6, 7
                         "r1,t,0,1,2,oops,1,0,0,0\n",  // 8
                         ",,,,,,,,,\n",     // 9: a spreadsheet's empty row
                         Row("r1", "t")));  // 10
  EXPECT_EQ(log.row_count, 3);
  ASSERT_EQ(log.problems.size(), 1u);
  const LogProblem& p = log.problems[0];
  ASSERT_EQ(p.problem.poses_size(), 2);
  EXPECT_EQ(p.problem.poses(0).source(), "log.csv:5");
  EXPECT_EQ(p.problem.poses(1).source(), "log.csv:10");
  ASSERT_EQ(p.errors.size(), 1u);
  EXPECT_EQ(p.errors[0], "log.csv:8: column z: 'oops' is not a number");
}

TEST(ParseApproachLogTest, CrlfLineEndings) {
  const ApproachLog log = Parse(
      "# length unit: m\r\n"
      "x,y,z,qw,qx,qy,qz,id\r\n"
      "\r\n"
      "1,2,3,1,0,0,0,first\r\n"
      "1,2,x3,1,0,0,0,second\r\n"
      "4,5,6,1,0,0,0,third");  // No newline at the end.
  ASSERT_EQ(log.problems.size(), 1u);
  const LogProblem& p = log.problems[0];
  ASSERT_EQ(p.problem.poses_size(), 2);
  EXPECT_EQ(p.problem.poses(0).id(), "first");
  EXPECT_EQ(p.problem.poses(0).position().x(), 1000);
  EXPECT_EQ(p.problem.poses(1).id(), "third");
  EXPECT_EQ(p.problem.poses(1).source(), "log.csv:6");
  ASSERT_EQ(p.errors.size(), 1u);
  EXPECT_EQ(p.errors[0], "log.csv:5: column z: 'x3' is not a number");
}

TEST(ParseApproachLogTest, LoneCarriageReturnsEndLines) {
  const ApproachLog log =
      Parse("x,y,z,qw,qx,qy,qz\r1,2,3,1,0,0,0\r4,5,6,1,0,0,0");
  ASSERT_EQ(log.problems.at(0).problem.poses_size(), 2) << JoinErrors(log);
  EXPECT_EQ(log.problems[0].problem.poses(1).source(), "log.csv:3");
}

TEST(ParseApproachLogTest, Utf8TextAndAByteOrderMarkAreFine) {
  const ApproachLog log = Parse(
      "\xEF\xBB\xBFrobot,tool,x,y,z,qw,qx,qy,qz,id\n"
      "Zelle-3,Schwei\xC3\x9F"
      "brenner,1,2,3,1,0,0,0,Pose \xE2\x84\x96 1\n");
  ASSERT_EQ(log.problems.size(), 1u);
  EXPECT_EQ(log.problems[0].problem.tool(),
            "Schwei\xC3\x9F"
            "brenner");
  ASSERT_EQ(log.problems[0].problem.poses_size(), 1) << JoinErrors(log);
  EXPECT_EQ(log.problems[0].problem.poses(0).id(), "Pose \xE2\x84\x96 1");
}

// ------------------------------------------------------- refused as a whole

TEST(ParseApproachLogTest, InvalidUtf8RefusesTheFile) {
  EXPECT_EQ(
      Refusal("\x84\x99\x16u", "binary.csv"),
      "binary.csv: not a text CSV file (invalid UTF-8 at byte 0, line 1)");
  // Latin-1 'ß' on line 2, byte 25.
  EXPECT_EQ(Refusal("x,y,z,qw,qx,qy,qz,tool\n1,\xDF"),
            "log.csv: not a text CSV file (invalid UTF-8 at byte 25, line 2)");
  // Overlong encodings, surrogates and truncated sequences are not UTF-8.
  EXPECT_TRUE(Contains(Refusal("x\xC0\xAF"), "invalid UTF-8 at byte 1"));
  EXPECT_TRUE(Contains(Refusal("x\xED\xA0\x80"), "invalid UTF-8 at byte 1"));
  EXPECT_TRUE(Contains(Refusal("xy\xE2\x84"), "invalid UTF-8 at byte 2"));
}

TEST(ParseApproachLogTest, NulBytesRefuseTheFile) {
  const std::string text = absl::StrCat(kQuaternionHeader, "r1,t,0,1,2",
                                        std::string(1, '\0'), ",3\n");
  EXPECT_EQ(Refusal(text),
            "log.csv: not a text CSV file (NUL byte at byte 45, line 2)");
}

TEST(ParseApproachLogTest, EmptyOrCommentsOnlyHasNoHeader) {
  EXPECT_EQ(Refusal("", "empty.csv"), "empty.csv: no header line");
  EXPECT_EQ(Refusal("# nothing logged\n\n   \r\n# really\n"),
            "log.csv: no header line");
}

TEST(ParseApproachLogTest, HeaderWithoutRowsHasNoPoses) {
  EXPECT_EQ(Refusal(kQuaternionHeader, "header_only.csv"),
            "header_only.csv: no poses after the header (line 1)");
  EXPECT_EQ(Refusal(absl::StrCat("# c\n\n", kQuaternionHeader, "# c\n,,,\n")),
            "log.csv: no poses after the header (line 3)");
}

TEST(ParseApproachLogTest, PartialOrientationSetNamesWhatIsMissing) {
  EXPECT_EQ(Refusal("robot,tool,group,x,y,z,qw,qx,qy\n1,2,3,1,0,0,0\n"),
            "log.csv: header: no complete orientation set (have qw, qx, qy; "
            "missing qz)");
  EXPECT_EQ(Refusal("x,y,z,a,c,r11\n"),
            "log.csv: header: no complete orientation set (have a, c; missing "
            "b) (have r11; missing r12, r13, r21, r22, r23, r31, r32, r33)");
}

TEST(ParseApproachLogTest, NoOrientationColumnsAtAll) {
  EXPECT_EQ(Refusal("x,y,z\n1,2,3\n"),
            "log.csv: header: no orientation columns (expected one of "
            "qw,qx,qy,qz | a,b,c | w,p,r | rx,ry,rz | r11..r33)");
}

TEST(ParseApproachLogTest, TwoOrientationSetsAreRefused) {
  EXPECT_EQ(Refusal("x,y,z,qw,qx,qy,qz,a,b,c\n1,2,3,1,0,0,0,0,0,0\n"),
            "log.csv: header: two orientation sets (qw,qx,qy,qz and a,b,c); "
            "keep one");
  EXPECT_EQ(Refusal("x,y,z,rx,ry,rz,w,p,r,a,b,c\n"),
            "log.csv: header: three orientation sets (a,b,c, w,p,r and "
            "rx,ry,rz); keep one");
}

TEST(ParseApproachLogTest, PositionColumnsAreRequired) {
  EXPECT_EQ(Refusal("X,qw,qx,qy,qz\n1,1,0,0,0\n"),
            "log.csv: header: missing position column(s) y, z (x, y, z of the "
            "flange are required)");
}

TEST(ParseApproachLogTest, DuplicateKnownColumnIsAHeaderError) {
  EXPECT_EQ(Refusal("x,y,z,qw,qx,qy,qz,X\n"),
            "log.csv: header: column 'x' appears twice (fields 1 and 8); keep "
            "one");
  // Unknown columns may repeat.
  EXPECT_EQ(Parse("note,x,y,z,qw,qx,qy,qz,note\na,1,2,3,1,0,0,0,b\n")
                .problems.at(0)
                .problem.poses_size(),
            1);
}

// ----------------------------------------------------------------- row errors

TEST(RowErrorTest, FieldCountMustMatchTheHeader) {
  EXPECT_EQ(OneRowError(absl::StrCat(kQuaternionHeader, Row("r1", "t"),
                                     Row("r1", "t"), "r1,t,0,1,2,3\n")),
            "log.csv:4: 6 fields, header has 10");
  EXPECT_EQ(OneRowError(
                absl::StrCat(kQuaternionHeader, "r1,t,0,", kPose, ",extra\n")),
            "log.csv:2: 11 fields, header has 10");
}

TEST(RowErrorTest, ShortRowBelongsToItsRobotAndTool) {
  const ApproachLog log = Parse(absl::StrCat(kQuaternionHeader, Row("r1", "a"),
                                             Row("r2", "b"), "r2,b,0,1\n"));
  ASSERT_EQ(log.problems.size(), 2u);
  EXPECT_TRUE(log.problems[0].errors.empty());
  ASSERT_EQ(log.problems[1].errors.size(), 1u);
  EXPECT_EQ(log.problems[1].errors[0], "log.csv:4: 4 fields, header has 10");
  // One field: singular.
  EXPECT_EQ(OneRowError(absl::StrCat(kQuaternionHeader, "garbage\n")),
            "log.csv:2: 1 field, header has 10");
}

TEST(RowErrorTest, NumbersAreParsedStrictly) {
  const std::string header = "x,y,z,qw,qx,qy,qz\n";
  EXPECT_EQ(OneRowError(header + "739.39,-51.832408mm,284.6,1,0,0,0\n"),
            "log.csv:2: column y: '-51.832408mm' is not a number");
  EXPECT_EQ(OneRowError(header + "1,2,3,1,0,0,0x0\n"),
            "log.csv:2: column qz: '0x0' is not a number");
  EXPECT_EQ(OneRowError(header + "1.5.3,2,3,1,0,0,0\n"),
            "log.csv:2: column x: '1.5.3' is not a number");
  EXPECT_EQ(OneRowError(header + "1,2 3,3,1,0,0,0\n"),
            "log.csv:2: column y: '2 3' is not a number");
  EXPECT_EQ(OneRowError(header + "1,2,3,1,--0,0,0\n"),
            "log.csv:2: column qx: '--0' is not a number");
  EXPECT_EQ(OneRowError(header + "1,+-2,3,1,0,0,0\n"),
            "log.csv:2: column y: '+-2' is not a number");
  EXPECT_EQ(OneRowError(header + "1,2,,1,0,0,0\n"),
            "log.csv:2: column z: empty, expected a number");
}

TEST(RowErrorTest, NonFiniteNumbersAreRefused) {
  const std::string header = "x,y,z,qw,qx,qy,qz\n";
  EXPECT_EQ(OneRowError(header + "1,2,3,1,0,0,0\nnan,2,3,1,0,0,0\n"),
            "log.csv:3: column x: 'nan' is not a finite number");
  EXPECT_EQ(OneRowError(header + "1,2,3,1,0,0,0\n1,2,3,1,0,0,0\n1,1e999,3,1,0,"
                                 "0,0\n"),
            "log.csv:4: column y: '1e999' is not a finite number");
  EXPECT_EQ(OneRowError(header + "1,2,-inf,1,0,0,0\n"),
            "log.csv:2: column z: '-inf' is not a finite number");
  EXPECT_EQ(OneRowError(header + "1,2,3,INF,0,0,0\n"),
            "log.csv:2: column qw: 'INF' is not a finite number");
  EXPECT_EQ(OneRowError(header + "1,2,3,1,0,0,-1e400\n"),
            "log.csv:2: column qz: '-1e400' is not a finite number");
}

TEST(RowErrorTest, GroupMustBeAnInteger) {
  const std::string header = "group,x,y,z,qw,qx,qy,qz\n";
  EXPECT_EQ(OneRowError(header + "1.5,1,2,3,1,0,0,0\n"),
            "log.csv:2: column group: '1.5' is not an integer");
  EXPECT_EQ(OneRowError(header + "A,1,2,3,1,0,0,0\n"),
            "log.csv:2: column group: 'A' is not an integer");
  EXPECT_EQ(OneRowError(header + "1e10,1,2,3,1,0,0,0\n"),
            "log.csv:2: column group: '1e10' is not an integer");
  const ApproachLog log =
      Parse(header + " 3 ,1,2,3,1,0,0,0\n,1,2,3,1,0,0,0\n-1,1,2,3,1,0,0,0\n");
  ASSERT_EQ(log.problems.at(0).problem.poses_size(), 3) << JoinErrors(log);
  EXPECT_EQ(log.problems[0].problem.poses(0).group(), 3);
  EXPECT_EQ(log.problems[0].problem.poses(1).group(), 0);  // Empty: default.
  EXPECT_EQ(log.problems[0].problem.poses(2).group(), -1);
}

TEST(RowErrorTest, RoleIsToolOrReference) {
  const std::string header = "role,x,y,z,qw,qx,qy,qz\n";
  EXPECT_EQ(
      OneRowError(header + "tool,1,2,3,1,0,0,0\ntoolz,1,2,3,1,0,0,0\n"),
      "log.csv:3: column role: 'toolz' \u2014 expected tool, reference, "
      "origin, axis+x ... axis-z, a tool plane and side such as xy+y or xz-z, "
      "or jog+x ... jog-z");
  const ApproachLog log = Parse(header +
                                "Tool,1,2,3,1,0,0,0\n"
                                "REFERENCE,1,2,3,1,0,0,0\n"
                                ",1,2,3,1,0,0,0\n"
                                " reference ,1,2,3,1,0,0,0\n");
  ASSERT_EQ(log.problems.at(0).problem.poses_size(), 4) << JoinErrors(log);
  EXPECT_EQ(log.problems[0].problem.poses(0).role(), v1::POSE_ROLE_TOOL);
  EXPECT_EQ(log.problems[0].problem.poses(1).role(), v1::POSE_ROLE_REFERENCE);
  EXPECT_EQ(log.problems[0].problem.poses(2).role(), v1::POSE_ROLE_TOOL);
  EXPECT_EQ(log.problems[0].problem.poses(3).role(), v1::POSE_ROLE_REFERENCE);
}

TEST(RowErrorTest, FirstBadFieldFromTheLeftIsReported) {
  EXPECT_EQ(OneRowError("x,y,role,z,qw,qx,qy,qz\n1,a,b,c,1,0,0,0\n"),
            "log.csv:2: column y: 'a' is not a number");
}

TEST(RowErrorTest, QuaternionNormIsChecked) {
  const std::string header = "x,y,z,qw,qx,qy,qz\n";
  EXPECT_TRUE(Contains(
      OneRowError(header +
                  "1,2,3,1,0,0,0\n1,2,3,1,0,0,0\n\n1,2,3,0.9,1.2,0,0\n"),
      "log.csv:5: quaternion norm 1.5, expected 1"));
  EXPECT_TRUE(Contains(OneRowError(header + "1,2,3,0,0,0,0\n"),
                       "log.csv:2: quaternion norm 0"));
  // 1.0005 is within the tolerance of 1e-3.
  EXPECT_TRUE(
      Parse(header + "1,2,3,1.0005,0,0,0\n").problems.at(0).errors.empty());
}

TEST(RowErrorTest, MatrixMustBeARotation) {
  const ApproachLog log = Parse(
      "x,y,z,r11,r12,r13,r21,r22,r23,r31,r32,r33\n"
      "700,0,300,1,0,0,0,1,0,0,0,-1\n"
      "710,5,300,1,0,0,0,1,0,0,0,1\n"
      "705,-4,295,2,0,0,0,2,0,0,0,2\n"
      "705,-4,295,1.0000001,0,0,0,1,0,0,0,1\n");
  ASSERT_EQ(log.problems.size(), 1u);
  const LogProblem& p = log.problems[0];
  EXPECT_EQ(p.problem.poses_size(), 2);
  ASSERT_EQ(p.errors.size(), 2u);
  EXPECT_TRUE(Contains(p.errors[0],
                       "log.csv:2: not a rotation matrix (determinant -1"));
  EXPECT_TRUE(
      Contains(p.errors[1], "log.csv:4: not a rotation matrix (determinant 8"));
}

TEST(RowErrorTest, EveryBadRowIsReportedAndLaterRowsStillChecked) {
  const ApproachLog log = Parse(absl::StrCat(
      kQuaternionHeader, Row("r1", "t"), "r1,t,0,nan,0,0,1,0,0,0\n",
      Row("r1", "t"), "r1,t,zero,0,0,0,1,0,0,0\n", Row("r1", "t")));
  ASSERT_EQ(log.problems.size(), 1u);
  const LogProblem& p = log.problems[0];
  EXPECT_EQ(log.row_count, 5);
  EXPECT_EQ(p.problem.poses_size(), 3);
  ASSERT_EQ(p.errors.size(), 2u);
  EXPECT_EQ(p.errors[0], "log.csv:3: column x: 'nan' is not a finite number");
  EXPECT_EQ(p.errors[1], "log.csv:5: column group: 'zero' is not an integer");
  EXPECT_EQ(p.problem.poses(2).source(), "log.csv:6");
}

TEST(RowErrorTest, ManyBadRowsAreCappedWithACount) {
  std::string text = kQuaternionHeader;
  for (int i = 0; i < 25; ++i) absl::StrAppend(&text, "r1,t,0,x,1,2,1,0,0,0\n");
  absl::StrAppend(&text, Row("r1", "t"));
  const ApproachLog log = Parse(text);
  ASSERT_EQ(log.problems.size(), 1u);
  const LogProblem& p = log.problems[0];
  ASSERT_EQ(p.errors.size(), 21u);
  EXPECT_EQ(p.errors[0], "log.csv:2: column x: 'x' is not a number");
  EXPECT_EQ(p.errors[19], "log.csv:21: column x: 'x' is not a number");
  EXPECT_EQ(p.errors[20], "... and 5 more bad rows in log.csv");
  EXPECT_EQ(p.problem.poses_size(), 1);
  EXPECT_EQ(log.row_count, 26);
}

TEST(RowErrorTest, OneBadRowInvalidatesOnlyItsOwnProblem) {
  const ApproachLog log =
      Parse(absl::StrCat("robot,tool,group,x,y,z,qw,qx,qy,qz\n",  // 1
                         Row("cellA", "gripper"),                 // 2
                         Row("cellB", "gripper"),                 // 3
                         Row("cellA", "glue"),                    // 4
                         "cellB,gripper,0,1,2,oops,1,0,0,0\n",    // 5
                         Row("cellC", "gripper"),                 // 6
                         Row("cellA", "gripper"),                 // 7
                         Row("cellB", "gripper")),                // 8
            "fleet.csv");
  EXPECT_EQ(log.row_count, 7);
  ASSERT_EQ(log.problems.size(), 4u);
  // In order of first appearance.
  EXPECT_EQ(log.problems[0].problem.robot(), "cellA");
  EXPECT_EQ(log.problems[0].problem.tool(), "gripper");
  EXPECT_EQ(log.problems[1].problem.robot(), "cellB");
  EXPECT_EQ(log.problems[2].problem.robot(), "cellA");
  EXPECT_EQ(log.problems[2].problem.tool(), "glue");
  EXPECT_EQ(log.problems[3].problem.robot(), "cellC");
  for (int i : {0, 2, 3}) {
    EXPECT_TRUE(log.problems[i].errors.empty()) << JoinErrors(log);
  }
  EXPECT_EQ(log.problems[0].problem.poses_size(), 2);
  EXPECT_EQ(log.problems[0].problem.poses(1).source(), "fleet.csv:7");
  ASSERT_EQ(log.problems[1].errors.size(), 1u);
  EXPECT_EQ(log.problems[1].errors[0],
            "fleet.csv:5: column z: 'oops' is not a number");
  EXPECT_EQ(log.problems[1].problem.poses_size(), 2);
  for (const LogProblem& p : log.problems) {
    EXPECT_EQ(p.problem.source(), "fleet.csv");
  }
}

TEST(RowErrorTest, BadRowWithOnlyABadKeyFieldStillFindsItsProblem) {
  // The robot and tool are read before anything else on the row.
  const ApproachLog log = Parse(
      absl::StrCat("x,y,z,qw,qx,qy,qz,robot,tool\n", "1,2,3,1,0,0,0,r1,t\n",
                   "1,2,3,1,0,0,0,r2,t\n", "bad,2,3,1,0,0,0,r2,t\n"));
  ASSERT_EQ(log.problems.size(), 2u);
  EXPECT_TRUE(log.problems[0].errors.empty());
  ASSERT_EQ(log.problems[1].errors.size(), 1u);
  EXPECT_EQ(log.problems[1].errors[0],
            "log.csv:4: column x: 'bad' is not a number");
}

// ------------------------------------------------------------ ReadApproachLog

TEST(ReadApproachLogTest, MissingFileNamesThePath) {
  const absl::StatusOr<ApproachLog> log =
      ReadApproachLog("/nonexistent/tcpcal/log.csv");
  ASSERT_FALSE(log.ok());
  EXPECT_EQ(log.status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(log.status().message(),
            "cannot read /nonexistent/tcpcal/log.csv: No such file or "
            "directory");
}

TEST(ReadApproachLogTest, DirectoryIsNotALog) {
  const std::string dir = TCPCAL_DATASETS_DIR;
  const absl::StatusOr<ApproachLog> log = ReadApproachLog(dir);
  ASSERT_FALSE(log.ok());
  EXPECT_TRUE(Contains(std::string(log.status().message()),
                       "cannot read " + dir + ": "));
}

TEST(ReadApproachLogTest, MessagesUseThePathAsGiven) {
  const std::string path = TCPCAL_DATASETS_DIR "/bad/nan.csv";
  const absl::StatusOr<ApproachLog> log = ReadApproachLog(path);
  ASSERT_TRUE(log.ok()) << log.status();
  ASSERT_EQ(log->problems.size(), 1u);
  EXPECT_EQ(log->problems[0].problem.source(), path);
  ASSERT_EQ(log->problems[0].errors.size(), 1u);
  EXPECT_EQ(log->problems[0].errors[0],
            path + ":3: column x: 'nan' is not a finite number");
  EXPECT_EQ(log->problems[0].problem.poses(0).source(), path + ":2");
}

// ReadApproachLog reads through a buffer of 64 KB: files of several buffers,
// with each line ending, must read exactly as the same text parsed at once.
std::string WriteTempFile(const std::string& name, const std::string& text) {
  static const testing::ScopedTempDir scratch("tcpcal-approach-log-test");
  EXPECT_TRUE(scratch.ok()) << scratch.error();
  const std::string path = (scratch.path() / name).string();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  EXPECT_TRUE(out.good()) << path;
  return path;
}

std::string BigLog(const std::string& line_end, int rows) {
  std::string text =
      absl::StrCat("# length unit: mm", line_end,
                   "robot,tool,group,id,x,y,z,qw,qx,qy,qz", line_end);
  for (int i = 0; i < rows; ++i) {
    absl::StrAppend(&text, "cell", i % 7, ",t", i % 3, ",", i % 2, ",pose-", i,
                    ",", kPose, line_end);
    if (i % 97 == 0) absl::StrAppend(&text, "# checkpoint", line_end);
    if (i % 1013 == 0) absl::StrAppend(&text, "cell1,t1,0,bad,", i, line_end);
  }
  return text;
}

void ExpectSameLogs(const ApproachLog& read, const ApproachLog& parsed) {
  EXPECT_EQ(read.row_count, parsed.row_count);
  ASSERT_EQ(read.problems.size(), parsed.problems.size());
  for (size_t p = 0; p < read.problems.size(); ++p) {
    EXPECT_EQ(read.problems[p].errors, parsed.problems[p].errors);
    EXPECT_EQ(read.problems[p].problem.SerializeAsString(),
              parsed.problems[p].problem.SerializeAsString());
  }
}

TEST(ReadApproachLogTest, ReadsBigFilesInPiecesLikeTheWholeText) {
  struct Case {
    std::string name;
    std::string text;
  };
  std::vector<Case> cases = {{"lf.csv", BigLog("\n", 6000)},
                             {"crlf.csv", BigLog("\r\n", 6000)},
                             {"cr.csv", BigLog("\r", 6000)}};
  // No line end after the last row.
  cases.push_back({"no_last_newline.csv", BigLog("\n", 3000)});
  cases.back().text.pop_back();
  // A line longer than the read buffer (an unknown column).
  cases.push_back(
      {"long_line.csv",
       absl::StrCat("x,y,z,qw,qx,qy,qz,note\n1,2,3,1,0,0,0,",
                    std::string(200000, 'n'), "\n4,5,6,1,0,0,0,\n")});
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = WriteTempFile(c.name, c.text);
    const absl::StatusOr<ApproachLog> read = ReadApproachLog(path);
    ASSERT_TRUE(read.ok()) << read.status();
    const ApproachLog parsed = Parse(c.text, path);
    ExpectSameLogs(*read, parsed);
    EXPECT_GT(read->row_count, 1);
  }
  const ApproachLog lf = Parse(cases[0].text);
  EXPECT_EQ(lf.row_count, 6000 + 6);
  EXPECT_EQ(lf.problems.size(), 21u);
}

TEST(ReadApproachLogTest, TextCheckCoversTheWholeFile) {
  // Invalid UTF-8 far into the file, after rows were read: refused, with the
  // byte and line counted over the whole file.
  std::string text = BigLog("\r\n", 5000);
  const size_t bad_byte = text.size() - 10;
  text[bad_byte] = '\xFF';
  const int bad_line = static_cast<int>(std::count(
                           text.begin(), text.begin() + bad_byte, '\n')) +
                       1;
  const std::string path = WriteTempFile("late_binary.csv", text);
  const absl::StatusOr<ApproachLog> read = ReadApproachLog(path);
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().message(),
            absl::StrCat(path, ": not a text CSV file (invalid UTF-8 at byte ",
                         bad_byte, ", line ", bad_line, ")"));
  EXPECT_EQ(Refusal(text, path), std::string(read.status().message()));

  // Not text wins over a header error that comes first.
  const std::string header_error =
      absl::StrCat("x,y,z\n", BigLog("\n", 3000), std::string(1, '\0'));
  const std::string path2 = WriteTempFile("header_then_nul.csv", header_error);
  const absl::StatusOr<ApproachLog> read2 = ReadApproachLog(path2);
  ASSERT_FALSE(read2.ok());
  EXPECT_TRUE(Contains(std::string(read2.status().message()),
                       ": not a text CSV file (NUL byte at byte "));
}

// ------------------------------------------------------------ stored datasets

std::vector<std::string> CsvFilesIn(const std::string& dir) {
  std::vector<std::string> names;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    if (entry.is_regular_file() && entry.path().extension() == ".csv") {
      names.push_back(entry.path().filename().string());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

// What EXPECTED.md asks of each malformed log.
struct BadExpectation {
  // Non-empty: the file is refused with a message containing this.
  std::string refusal;
  // Otherwise the per-problem errors, by robot: each a list of messages the
  // problem's errors must contain in order (after "FILE").
  std::map<std::string, std::vector<std::string>> errors;
  // Poses each problem keeps.
  std::map<std::string, int> poses;
};

const std::map<std::string, BadExpectation>& BadExpectations() {
  static const auto* expectations = new std::map<std::string, BadExpectation>{
      {"nan.csv",
       {"",
        {{"r1", {":3: column x: 'nan' is not a finite number"}}},
        {{"r1", 3}}}},
      {"overflow.csv",
       {"",
        {{"r1", {":4: column y: '1e999' is not a finite number"}}},
        {{"r1", 3}}}},
      {"not_a_number.csv",
       {"",
        {{"r1", {":2: column y: '-51.832408mm' is not a number"}}},
        {{"r1", 3}}}},
      {"short_row.csv",
       {"", {{"r1", {":4: 6 fields, header has 10"}}}, {{"r1", 3}}}},
      {"missing_orientation.csv",
       {"missing_orientation.csv: header: no complete orientation set (have "
        "qw, qx, qy; missing qz)",
        {},
        {}}},
      {"two_orientations.csv",
       {"two_orientations.csv: header: two orientation sets (qw,qx,qy,qz and "
        "a,b,c); keep one",
        {},
        {}}},
      {"bad_quaternion.csv",
       {"", {{"r1", {":5: quaternion norm 1.5, expected 1"}}}, {{"r1", 3}}}},
      {"zero_quaternion.csv",
       {"", {{"r1", {":2: quaternion norm 0"}}}, {{"r1", 3}}}},
      {"not_rotation.csv",
       {"",
        {{"",
          {":2: not a rotation matrix (determinant -1",
           ":4: not a rotation matrix (determinant -1",
           ":5: not a rotation matrix (determinant 0.9"}}},
        {{"", 1}}}},
      {"unknown_role.csv",
       {"",
        {{"r1",
          {":3: column role: 'toolz' \u2014 expected tool, reference, "
           "origin, axis+x ... axis-z, a tool plane and side such as xy+y or "
           "xz-z, "
           "or jog+x ... jog-z"}}},
        {{"r1", 3}}}},
      {"empty.csv", {"empty.csv: no header line", {}, {}}},
      {"header_only.csv",
       {"header_only.csv: no poses after the header (line 1)", {}, {}}},
      {"binary.csv",
       {"binary.csv: not a text CSV file (invalid UTF-8 at byte 0", {}, {}}},
      {"fleet_one_bad_row.csv",
       {"",
        {{"cellA", {}},
         {"cellB", {":7: column z: 'oops' is not a number"}},
         {"cellC", {}}},
        {{"cellA", 4}, {"cellB", 3}, {"cellC", 4}}}},
      {"identical_poses.csv", {"", {{"r1", {}}}, {{"r1", 5}}}},
  };
  return *expectations;
}

TEST(DatasetsTest, EveryMalformedLogGetsWhatExpectedMdLists) {
  const std::string dir = TCPCAL_DATASETS_DIR "/bad";
  const std::vector<std::string> names = CsvFilesIn(dir);
  ASSERT_FALSE(names.empty()) << dir;
  std::set<std::string> seen;
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    const auto expected_it = BadExpectations().find(name);
    ASSERT_NE(expected_it, BadExpectations().end())
        << "no expectation for " << name << "; add it from EXPECTED.md";
    seen.insert(name);
    const BadExpectation& expected = expected_it->second;
    const std::string path = dir + "/" + name;
    const absl::StatusOr<ApproachLog> log = ReadApproachLog(path);
    if (!expected.refusal.empty()) {
      ASSERT_FALSE(log.ok());
      EXPECT_EQ(log.status().code(), absl::StatusCode::kInvalidArgument);
      EXPECT_TRUE(Contains(std::string(log.status().message()),
                           dir + "/" + expected.refusal));
      continue;
    }
    ASSERT_TRUE(log.ok()) << log.status();
    ASSERT_EQ(log->problems.size(), expected.errors.size()) << JoinErrors(*log);
    for (const LogProblem& p : log->problems) {
      SCOPED_TRACE(p.problem.robot());
      const auto errors_it = expected.errors.find(p.problem.robot());
      ASSERT_NE(errors_it, expected.errors.end());
      ASSERT_EQ(p.errors.size(), errors_it->second.size()) << JoinErrors(*log);
      for (size_t i = 0; i < p.errors.size(); ++i) {
        EXPECT_TRUE(Contains(p.errors[i], path + errors_it->second[i]));
      }
      EXPECT_EQ(p.problem.poses_size(), expected.poses.at(p.problem.robot()));
    }
  }
  EXPECT_EQ(seen.size(), BadExpectations().size())
      << "a file EXPECTED.md lists is missing from " << dir;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The values of "key": "value" or "key": 123 in a JSON text, in order.
std::vector<std::string> JsonValues(const std::string& text,
                                    const std::string& key) {
  std::vector<std::string> values;
  const std::string quoted_key = "\"" + key + "\"";
  for (size_t at = text.find(quoted_key); at != std::string::npos;
       at = text.find(quoted_key, at + 1)) {
    size_t begin = text.find_first_not_of(" \t\n:", at + quoted_key.size());
    if (begin == std::string::npos) break;
    if (text[begin] == '"') ++begin;
    const size_t end = text.find_first_of("\",}\n", begin);
    values.push_back(text.substr(begin, end - begin));
  }
  return values;
}

// "robot tool poses" of each problem of a truth file, in order.
std::vector<std::string> TruthProblems(const std::string& truth_path) {
  const std::string text = ReadText(truth_path);
  const std::vector<std::string> robots = JsonValues(text, "robot");
  const std::vector<std::string> tools = JsonValues(text, "tool");
  const std::vector<std::string> poses = JsonValues(text, "poses");
  EXPECT_EQ(robots.size(), poses.size()) << truth_path;
  EXPECT_EQ(tools.size(), poses.size()) << truth_path;
  std::vector<std::string> problems;
  for (size_t i = 0; i < std::min({robots.size(), tools.size(), poses.size()});
       ++i) {
    problems.push_back(robots[i] + " " + tools[i] + " " + poses[i]);
  }
  return problems;
}

TEST(DatasetsTest, EveryStoredLogParsesWithoutErrors) {
  // Data rows and problems of each stored log (FORMAT.md, the truth files).
  const std::map<std::string, std::pair<int, int>> expected = {
      {"base_tool.csv", {7, 1}},
      {"fleet.csv", {1800, 300}},
      {"four_point.csv", {4, 1}},
      {"long_stream.csv", {20000, 1}},
      {"metres.csv", {8, 1}},
      {"outliers_15pct.csv", {40, 1}},
      {"repetitions.csv", {20, 1}},
      {"spin_only.csv", {6, 1}},
      {"twelve_noisy.csv", {12, 1}},
      {"two_approaches.csv", {2, 1}},
      {"real/lsqr_pivot_481.csv", {481, 1}},
      {"real/lsqr_pivot_outliers_480.csv", {480, 1}},
      {"real/sks_pivot_1151.csv", {1151, 1}},
      {"joints/joints_ur5e.csv", {6, 1}},
      {"joints/joints_kr6.csv", {16, 1}},
  };
  const std::string root = TCPCAL_DATASETS_DIR "/";
  int files = 0;
  for (const std::string sub : {"", "real/", "joints/"}) {
    for (const std::string& name : CsvFilesIn(root + sub)) {
      const std::string relative = sub + name;
      SCOPED_TRACE(relative);
      ++files;
      const std::string path = root + relative;
      const absl::StatusOr<ApproachLog> log = ReadApproachLog(path);
      ASSERT_TRUE(log.ok()) << log.status();
      EXPECT_EQ(JoinErrors(*log), "");
      int poses = 0;
      for (const LogProblem& p : log->problems) poses += p.problem.poses_size();
      EXPECT_EQ(poses, log->row_count);
      const auto it = expected.find(relative);
      if (it == expected.end()) {
        ADD_FAILURE() << "no expected row count for " << relative;
        continue;
      }
      EXPECT_EQ(log->row_count, it->second.first);
      EXPECT_EQ(static_cast<int>(log->problems.size()), it->second.second);
      // The truth file, where there is one, agrees problem by problem.
      const std::string truth = path.substr(0, path.size() - 4) + ".truth.json";
      if (fs::exists(truth)) {
        std::vector<std::string> problems;
        for (const LogProblem& p : log->problems) {
          problems.push_back(p.problem.robot() + " " + p.problem.tool() + " " +
                             std::to_string(p.problem.poses_size()));
        }
        EXPECT_EQ(problems, TruthProblems(truth));
      }
    }
  }
  EXPECT_EQ(files, static_cast<int>(expected.size()));
}

TEST(DatasetsTest, MetresAreReadAsMillimetres) {
  const absl::StatusOr<ApproachLog> log =
      ReadApproachLog(TCPCAL_DATASETS_DIR "/metres.csv");
  ASSERT_TRUE(log.ok()) << log.status();
  const v1::Pose& pose = log->problems.at(0).problem.poses(0);
  EXPECT_DOUBLE_EQ(pose.position().x(), 822.093);
  EXPECT_DOUBLE_EQ(pose.position().y(), 166.510);
  EXPECT_DOUBLE_EQ(pose.position().z(), 360.649);
  EXPECT_EQ(pose.source(), TCPCAL_DATASETS_DIR "/metres.csv:3");
}

TEST(DatasetsTest, JointLogsAreReadAsJoints) {
  const absl::StatusOr<ApproachLog> log =
      ReadApproachLog(TCPCAL_DATASETS_DIR "/joints/joints_ur5e.csv");
  ASSERT_TRUE(log.ok()) << log.status();
  EXPECT_EQ(log->joint_count, 6);
  const v1::Pose& pose = log->problems.at(0).problem.poses(0);
  ASSERT_EQ(pose.joints_size(), 6);
  EXPECT_DOUBLE_EQ(pose.joints(0), 157.953483 * M_PI / 180.0);
  EXPECT_EQ(pose.source(), TCPCAL_DATASETS_DIR "/joints/joints_ur5e.csv:2");
}

}  // namespace
}  // namespace tcpcal
