// The controllers' tool-data formats (controllers/): export -> import round
// trips on many frames, the frames of datasets/frame/*.truth.json, the
// malformed declarations each named by line, and examples published in the
// makers' own documentation parsed to the values they state.
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "controllers/abb.h"
#include "controllers/conventions.h"
#include "controllers/fanuc.h"
#include "controllers/kuka.h"
#include "controllers/tool_data.h"
#include "controllers/ur.h"
#include "solver/rotation.h"

namespace tcpcal {
namespace controllers {
namespace {

namespace fs = std::filesystem;

constexpr double kDegToRad = M_PI / 180.0;
// The issue's bounds on a round trip.
constexpr double kMaxMm = 0.001;
constexpr double kMaxDeg = 0.001;

const Controller kAll[] = {Controller::kKuka, Controller::kAbb,
                           Controller::kFanuc, Controller::kUr};

Eigen::Matrix3d Zyx(double z_deg, double y_deg, double x_deg) {
  return (Eigen::AngleAxisd(z_deg * kDegToRad, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(y_deg * kDegToRad, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(x_deg * kDegToRad, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// The angle of a^T b in degrees, accurate to ~1e-14 degree (through the
// quaternion; solver's AngleBetweenDeg, through acos, resolves ~1e-6 degree
// near 0, enough for the 0.001-degree bounds but not for the conversions'
// own tests).
double AngleDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(Eigen::Quaterniond(a.transpose() * b)).angle() /
         kDegToRad;
}

double AngleDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return AngleDeg(a.toRotationMatrix(), b.toRotationMatrix());
}

ToolData MakeTool(const Eigen::Vector3d& tcp_mm, const Eigen::Matrix3d& r,
                  std::string name) {
  ToolData tool;
  tool.tcp_mm = tcp_mm;
  tool.flange_from_tool = Eigen::Quaterniond(r).normalized();
  tool.orientation_taught = true;
  tool.load = Load{2.5, Eigen::Vector3d(1, 2, 80)};
  tool.source.tool = std::move(name);
  tool.source.robot = "r1";
  tool.source.revision = 3;
  tool.source.time = "2024-05-02T10:00:00Z";
  tool.source.rms_mm = 0.0421;
  return tool;
}

// Random rotations (uniform quaternions) and TCPs within +-600 mm, seed 7.
std::vector<ToolData> RandomTools(int count) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> mm(-600.0, 600.0);
  std::vector<ToolData> tools;
  for (int i = 0; i < count; ++i) {
    Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
    q.normalize();
    tools.push_back(MakeTool(Eigen::Vector3d(mm(rng), mm(rng), mm(rng)),
                             q.toRotationMatrix(),
                             "tool_" + std::to_string(i)));
  }
  return tools;
}

// Frames at and near the singularities B = +-90 (KUKA) and P = +-90
// (FANUC): the same Z-Y-X convention.
std::vector<ToolData> SingularTools() {
  std::vector<ToolData> tools;
  const double offsets[] = {0.0,   1e-9, -1e-9, 1e-6, -1e-6, 1e-4,
                            -1e-4, 1e-2, -1e-2, 0.5,  -0.5};
  int i = 0;
  for (double sign : {1.0, -1.0}) {
    for (double offset : offsets) {
      tools.push_back(MakeTool(Eigen::Vector3d(10.0 * i, -5.5, 200.25),
                               Zyx(-37.5 + i, sign * 90.0 + offset, 121.0 - i),
                               "sing_" + std::to_string(i)));
      ++i;
    }
  }
  tools.push_back(MakeTool(Eigen::Vector3d(0, 0, 150), Zyx(0, 90, 0), "b90"));
  tools.push_back(
      MakeTool(Eigen::Vector3d(0, 0, 150), Zyx(180, -90, 180), "bm90_flip"));
  return tools;
}

// Exports the tools, imports the text, and checks every tool within the
// bounds; tools must fit the controller's slots (at most 10 at a time).
void ExpectRoundTrip(Controller controller, const std::vector<ToolData>& in,
                     const std::string& what) {
  SCOPED_TRACE(std::string(ControllerName(controller)) + ": " + what);
  for (size_t start = 0; start < in.size(); start += 10) {
    std::vector<ToolData> batch(in.begin() + start,
                                in.begin() + std::min(in.size(), start + 10));
    absl::StatusOr<std::string> text = Export(controller, batch);
    ASSERT_TRUE(text.ok()) << text.status();
    const ImportResult back = Import(controller, *text, "export.txt");
    EXPECT_TRUE(back.errors.empty()) << back.errors[0].ToString() << "\n"
                                     << *text;
    ASSERT_EQ(back.tools.size(), batch.size()) << *text;
    for (size_t i = 0; i < batch.size(); ++i) {
      const ToolData& a = batch[i];
      const ToolData& b = back.tools[i];
      EXPECT_LE((a.tcp_mm - b.tcp_mm).norm(), kMaxMm) << a.source.tool;
      EXPECT_LE(AngleDeg(a.flange_from_tool, b.flange_from_tool), kMaxDeg)
          << a.source.tool << "\n"
          << *text;
      EXPECT_EQ(b.name, LegalName(controller, a.source.tool, i + 1));
      EXPECT_EQ(b.number, static_cast<int>(i) + 1);
      if (controller == Controller::kAbb) {
        ASSERT_TRUE(b.load.has_value());
        EXPECT_NEAR(b.load->mass_kg, a.load->mass_kg, 1e-9);
        EXPECT_LE((b.load->cog_mm - a.load->cog_mm).norm(), 1e-9);
      }
    }
  }
}

TEST(EulerZyx, InvertsTheSolversConversionOnRandomRotations) {
  for (const ToolData& tool : RandomTools(2000)) {
    const Eigen::Matrix3d r = tool.flange_from_tool.toRotationMatrix();
    const EulerZyxDeg e = EulerZyxDegFromRotation(r);
    EXPECT_GE(e.y, -90.0);
    EXPECT_LE(e.y, 90.0);
    EXPECT_GT(e.z, -180.0);
    EXPECT_LE(e.z, 180.0);
    Eigen::Matrix3d back;
    std::string error;
    ASSERT_TRUE(RotationFromKukaAbc(e.z, e.y, e.x, &back, &error));
    EXPECT_LE(AngleDeg(r, back), 1e-9);
    ASSERT_TRUE(RotationFromFanucWpr(e.x, e.y, e.z, &back, &error));
    EXPECT_LE(AngleDeg(r, back), 1e-9);
  }
}

TEST(EulerZyx, AtAndNearTheSingularity) {
  for (const ToolData& tool : SingularTools()) {
    const Eigen::Matrix3d r = tool.flange_from_tool.toRotationMatrix();
    const EulerZyxDeg e = EulerZyxDegFromRotation(r);
    Eigen::Matrix3d back;
    std::string error;
    ASSERT_TRUE(RotationFromKukaAbc(e.z, e.y, e.x, &back, &error));
    // Within 1e-6 degree, however close to B = +-90 (asin-based formulas
    // lose ~1e-4 degree here).
    EXPECT_LE(AngleDeg(r, back), 1e-6) << tool.source.tool;
  }
  // Exactly singular: C is 0 and A carries the turn.
  const EulerZyxDeg at = EulerZyxDegFromRotation(Zyx(30, 90, 10));
  EXPECT_NEAR(at.y, 90.0, 1e-9);
  EXPECT_EQ(at.x, 0.0);
  EXPECT_NEAR(at.z, 20.0, 1e-9);  // only A - C is defined at B = +90
  const EulerZyxDeg at_minus = EulerZyxDegFromRotation(Zyx(30, -90, 10));
  EXPECT_NEAR(at_minus.y, -90.0, 1e-9);
  EXPECT_EQ(at_minus.x, 0.0);
  EXPECT_NEAR(at_minus.z, 40.0, 1e-9);  // A + C at B = -90
}

TEST(EulerZyx, IdentityIsAllZero) {
  const EulerZyxDeg e = EulerZyxDegFromRotation(Eigen::Matrix3d::Identity());
  EXPECT_EQ(e.z, 0.0);
  EXPECT_EQ(e.y, 0.0);
  EXPECT_EQ(e.x, 0.0);
  EXPECT_FALSE(std::signbit(e.z) || std::signbit(e.y) || std::signbit(e.x));
}

TEST(Conventions, QuaternionScalarNonNegativeAndRotationVectorAtMostPi) {
  for (const ToolData& tool : RandomTools(500)) {
    const Eigen::Matrix3d r = tool.flange_from_tool.toRotationMatrix();
    const Eigen::Quaterniond q = CanonicalQuaternion(r);
    EXPECT_GE(q.w(), 0.0);
    const Eigen::Vector3d v = RotationVectorFromRotation(r);
    EXPECT_LE(v.norm(), M_PI + 1e-12);
    Eigen::Matrix3d back;
    std::string error;
    ASSERT_TRUE(RotationFromRotationVector(v.x(), v.y(), v.z(), &back, &error));
    EXPECT_LE(AngleDeg(r, back), 1e-9);
  }
  // Half turns: the rotation vector's length is pi, either sign is right.
  for (const Eigen::Vector3d& axis :
       {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 1).normalized()}) {
    const Eigen::Matrix3d r = Eigen::AngleAxisd(M_PI, axis).toRotationMatrix();
    const Eigen::Vector3d v = RotationVectorFromRotation(r);
    EXPECT_NEAR(v.norm(), M_PI, 1e-9);
    EXPECT_NEAR(std::abs(v.normalized().dot(axis)), 1.0, 1e-9);
  }
}

TEST(RoundTrip, RandomFramesEveryController) {
  const std::vector<ToolData> tools = RandomTools(200);
  for (Controller c : kAll) ExpectRoundTrip(c, tools, "random, seed 7");
}

TEST(RoundTrip, SingularFramesEveryController) {
  for (Controller c : kAll) ExpectRoundTrip(c, SingularTools(), "B/P = +-90");
}

TEST(RoundTrip, IdentityAndHalfTurnsEveryController) {
  std::vector<ToolData> tools = {
      MakeTool(Eigen::Vector3d(0, 0, 250), Eigen::Matrix3d::Identity(), "id"),
      MakeTool(Eigen::Vector3d(1, 2, 3), Zyx(180, 0, 0), "half_z"),
      MakeTool(Eigen::Vector3d(1, 2, 3), Zyx(0, 0, 180), "half_x"),
      MakeTool(Eigen::Vector3d(-1, 2, 3), Zyx(0, 180, 0), "half_y"),
      MakeTool(Eigen::Vector3d(-1, 2, 3), Zyx(-180, 0, -180), "minus_180"),
      MakeTool(Eigen::Vector3d(9999.5, -9999.5, 0.00049), Zyx(179.9995, 0, 0),
               "near_180"),
  };
  for (Controller c : kAll) ExpectRoundTrip(c, tools, "identity, half turns");
}

// The frames of the tool-frame datasets (tcp, tool_rotation_quat w,x,y,z).
TEST(RoundTrip, TheFramesOfTheFrameDatasets) {
  std::vector<ToolData> tools;
  std::vector<Eigen::Vector3d> abc;
  for (const auto& entry :
       fs::directory_iterator(fs::path(TCPCAL_DATASETS_DIR) / "frame")) {
    const std::string file = entry.path().filename().string();
    if (file.size() < 11 || file.substr(file.size() - 11) != ".truth.json") {
      continue;
    }
    std::ifstream in(entry.path());
    std::stringstream text;
    text << in.rdbuf();
    google::protobuf::Struct doc;
    ASSERT_TRUE(
        google::protobuf::util::JsonStringToMessage(text.str(), &doc).ok())
        << file;
    for (const auto& problem :
         doc.fields().at("problems").list_value().values()) {
      const auto& fields = problem.struct_value().fields();
      if (!fields.count("tool_rotation_quat") || !fields.count("tcp")) continue;
      const auto& t = fields.at("tcp").list_value().values();
      const auto& q = fields.at("tool_rotation_quat").list_value().values();
      const auto& k =
          fields.at("tool_rotation_kuka_abc_deg").list_value().values();
      const Eigen::Quaterniond rotation(
          q[0].number_value(), q[1].number_value(), q[2].number_value(),
          q[3].number_value());
      tools.push_back(
          MakeTool(Eigen::Vector3d(t[0].number_value(), t[1].number_value(),
                                   t[2].number_value()),
                   rotation.normalized().toRotationMatrix(),
                   "f" + std::to_string(tools.size()) + "_" +
                       fields.at("tool").string_value()));
      abc.emplace_back(k[0].number_value(), k[1].number_value(),
                       k[2].number_value());
    }
  }
  ASSERT_GE(tools.size(), 120u);  // frame_fleet alone has 120
  for (Controller c : kAll) ExpectRoundTrip(c, tools, "datasets/frame");
  // The KUKA angles written are the truth files' own A, B, C.
  for (size_t i = 0; i < tools.size(); ++i) {
    const EulerZyxDeg e =
        EulerZyxDegFromRotation(tools[i].flange_from_tool.toRotationMatrix());
    EXPECT_NEAR(e.z, abc[i].x(), 1e-6) << tools[i].source.tool;
    EXPECT_NEAR(e.y, abc[i].y(), 1e-6) << tools[i].source.tool;
    EXPECT_NEAR(e.x, abc[i].z(), 1e-6) << tools[i].source.tool;
  }
}

TEST(Export, EveryExportBeginsWithItsSourceInTheControllersCommentSyntax) {
  std::vector<ToolData> tools = {
      MakeTool(Eigen::Vector3d(1, 2, 3), Zyx(10, 20, 30), "gripper")};
  tools[0].source.log_file = "cell4.csv";
  ExportOptions options;
  options.generated_at = "2024-05-03T08:00:00Z";
  const struct {
    Controller controller;
    const char* first;  // the first line's start
    char comment;       // the comment character of a source line
  } kCases[] = {{Controller::kKuka, "; tcpcal", ';'},
                {Controller::kAbb, "! tcpcal", '!'},
                {Controller::kFanuc, "/PROG  TCPTOOLS", '!'},
                {Controller::kUr, "# tcpcal", '#'}};
  for (const auto& c : kCases) {
    SCOPED_TRACE(ControllerName(c.controller));
    absl::StatusOr<std::string> text = Export(c.controller, tools, options);
    ASSERT_TRUE(text.ok()) << text.status();
    EXPECT_EQ(text->rfind(c.first, 0), 0u) << *text;
    EXPECT_NE(text->find("2024-05-03T08:00:00Z"), std::string::npos);
    // The source, on comment lines of the controller's syntax.
    std::string source_lines;
    std::istringstream lines(*text);
    for (std::string line; std::getline(lines, line);) {
      const size_t mark = line.find(c.comment);
      if (mark != std::string::npos &&
          (c.controller != Controller::kFanuc ||
           line.find(":  !") != std::string::npos)) {
        source_lines += line.substr(mark + 1) + " ";
      }
    }
    for (const char* part : {"gripper", "r1", "revision 3", "cell4.csv",
                             "2024-05-02T10:00:00Z", "RMS 0.0421 mm"}) {
      EXPECT_NE(source_lines.find(part), std::string::npos) << part << " in\n"
                                                            << *text;
    }
  }
}

TEST(Export, SamplesOfTheOutput) {
  ToolData tool = MakeTool(Eigen::Vector3d(12.3456, -0.5, 180.25),
                           Zyx(90, 0, 180), "gripper");
  tool.source.log_file = "cell4.csv";
  ExportOptions options;
  options.generated_at = "2024-05-03T08:00:00Z";
  absl::StatusOr<std::string> kuka = Export(Controller::kKuka, {tool}, options);
  ASSERT_TRUE(kuka.ok());
  EXPECT_EQ(*kuka,
            "; tcpcal tool data for KUKA KR C ($config.dat), exported "
            "2024-05-03T08:00:00Z\n"
            "; X, Y, Z: TCP in the flange frame, mm; A, B, C: degrees, R = "
            "Rz(A) Ry(B) Rx(C)\n"
            "; TOOL_DATA[1] gripper: tool 'gripper', robot 'r1', revision 3, "
            "log cell4.csv, calibrated 2024-05-02T10:00:00Z, RMS 0.0421 mm\n"
            "TOOL_DATA[1]={X 12.3456,Y -0.5000,Z 180.2500,A 90.0000,B "
            "0.0000,C 180.0000}\n"
            "TOOL_NAME[1,]=\"gripper\"\n");
  absl::StatusOr<std::string> abb = Export(Controller::kAbb, {tool}, options);
  ASSERT_TRUE(abb.ok());
  EXPECT_NE(abb->find("PERS tooldata gripper:=[TRUE,[[12.3456,-0.5,180.25],"
                      "[0,0.707107,0.707107,0]],[2.5,[1,2,80],[1,0,0,0],0,0,"
                      "0]];\n"),
            std::string::npos)
      << *abb;
  absl::StatusOr<std::string> fanuc =
      Export(Controller::kFanuc, {tool}, options);
  ASSERT_TRUE(fanuc.ok());
  for (const char* line : {"   1:  !tcpcal tool data ;\n",
                           "CREATE\t\t= DATE 24-05-03  TIME "
                           "08:00:00;\n",
                           "  !UTOOL[1] gripper ;\n", "  PR[50]=LPOS-LPOS ;\n",
                           "  PR[50,1]=12.3456 ;\n", "  PR[50,4]=180.0000 ;\n",
                           "  PR[50,5]=0.0000 ;\n", "  PR[50,6]=90.0000 ;\n",
                           "  UTOOL[1]=PR[50] ;\n/POS\n/END\n"}) {
    EXPECT_NE(fanuc->find(line), std::string::npos) << line << *fanuc;
  }
  absl::StatusOr<std::string> ur = Export(Controller::kUr, {tool}, options);
  ASSERT_TRUE(ur.ok());
  EXPECT_NE(ur->find("# tcp 1: gripper\n"), std::string::npos);
  EXPECT_NE(
      ur->find("set_tcp(p[0.0123456, -0.0005, 0.18025, 2.2214415, 2.2214415, "
               "0])\n"),
      std::string::npos)
      << *ur;
}

TEST(Export, AToolWithoutOrientationExportsTheFlangesWithAComment) {
  ToolData tool = MakeTool(Eigen::Vector3d(0, 0, 200), Zyx(10, 20, 30), "pin");
  tool.orientation_taught = false;  // the rotation is ignored
  for (Controller c : kAll) {
    SCOPED_TRACE(ControllerName(c));
    absl::StatusOr<std::string> text = Export(c, {tool});
    ASSERT_TRUE(text.ok());
    EXPECT_NE(text->find("orientation not calibrated"), std::string::npos)
        << *text;
    const ImportResult back = Import(c, *text, "pin.txt");
    ASSERT_EQ(back.tools.size(), 1u);
    EXPECT_TRUE(
        back.tools[0].flange_from_tool.toRotationMatrix().isIdentity(1e-12));
    EXPECT_FALSE(back.tools[0].orientation_taught);
    EXPECT_LE((back.tools[0].tcp_mm - tool.tcp_mm).norm(), kMaxMm);
  }
}

TEST(Export, TheSingularityIsNamedInAComment) {
  const ToolData tool =
      MakeTool(Eigen::Vector3d(0, 0, 200), Zyx(10, 90, 30), "torch");
  absl::StatusOr<std::string> kuka = Export(Controller::kKuka, {tool});
  ASSERT_TRUE(kuka.ok());
  EXPECT_NE(kuka->find("; B = 90: A and C turn about one axis, C is set to 0"),
            std::string::npos)
      << *kuka;
  EXPECT_NE(kuka->find("A -20.0000,B 90.0000,C 0.0000}"), std::string::npos)
      << *kuka;
  absl::StatusOr<std::string> fanuc = Export(Controller::kFanuc, {tool});
  ASSERT_TRUE(fanuc.ok());
  EXPECT_NE(fanuc->find("!P = 90: W and R turn about one ;"), std::string::npos)
      << *fanuc;
}

TEST(Export, AbbRefusesAToolWithoutLoadAndSaysWhatToGive) {
  ToolData tool = MakeTool(Eigen::Vector3d(0, 0, 200), Zyx(0, 0, 0), "gun");
  tool.load.reset();
  absl::StatusOr<std::string> text = Export(Controller::kAbb, {tool});
  ASSERT_FALSE(text.ok());
  EXPECT_EQ(text.status().message(),
            "tool 1 ('gun'): ABB controllers refuse a tool without load "
            "data; give its mass (--mass KG) and centre of gravity in the "
            "flange frame (--cog X,Y,Z, mm)");
  tool.load = Load{0.0, Eigen::Vector3d::Zero()};
  text = Export(Controller::kAbb, {tool});
  ASSERT_FALSE(text.ok());
  EXPECT_NE(text.status().message().find("--mass KG"), std::string::npos);
}

TEST(Export, RefusesNumbersOutsideTheSlotsOrUsedTwice) {
  ToolData a = MakeTool(Eigen::Vector3d(0, 0, 100), Zyx(0, 0, 0), "a");
  ToolData b = MakeTool(Eigen::Vector3d(0, 0, 100), Zyx(0, 0, 0), "b");
  a.number = 17;
  absl::StatusOr<std::string> text = Export(Controller::kKuka, {a});
  ASSERT_FALSE(text.ok());
  EXPECT_EQ(text.status().message(),
            "tool 1 ('a'): number 17 is outside TOOL_DATA[1..16]; give a "
            "number in that range");
  a.number = 11;
  EXPECT_FALSE(Export(Controller::kFanuc, {a}).ok());
  a.number = 2;
  b.number = 2;
  text = Export(Controller::kFanuc, {a, b});
  ASSERT_FALSE(text.ok());
  EXPECT_EQ(text.status().message(),
            "tool 2 ('b'): UTOOL[2] is already taken by an earlier tool; give "
            "each tool its own number");
  // Numbers left 0 count 1, 2, ... in order.
  a.number = 0;
  b.number = 0;
  text = Export(Controller::kKuka, {a, b});
  ASSERT_TRUE(text.ok());
  EXPECT_NE(text->find("TOOL_DATA[2]={"), std::string::npos);
  ExportOptions options;
  options.fanuc_register = 0;
  EXPECT_FALSE(Export(Controller::kFanuc, {a}, options).ok());
  options.fanuc_register = 50;
  options.fanuc_program = "9LIVES";
  EXPECT_FALSE(Export(Controller::kFanuc, {a}, options).ok());
  a.tcp_mm.x() = std::nan("");
  for (Controller c : kAll) EXPECT_FALSE(Export(c, {a}).ok());
  EXPECT_FALSE(Export(Controller::kUr, {}).ok());
}

TEST(LegalName, EachControllersRules) {
  EXPECT_EQ(
      LegalName(Controller::kKuka, "Welding \"torch\" #2, long name here", 1),
      "Welding _torch_ #2, long");  // 24 characters, no quotes
  EXPECT_EQ(LegalName(Controller::kAbb, "3D probe-tip", 1), "t3D_probe_tip");
  EXPECT_EQ(LegalName(Controller::kAbb, "PERS", 1), "PERS_t");
  EXPECT_EQ(LegalName(Controller::kAbb, "Tool0", 1), "Tool0_t");
  EXPECT_EQ(LegalName(Controller::kAbb, std::string(40, 'a'), 1),
            std::string(32, 'a'));
  EXPECT_EQ(LegalName(Controller::kAbb, "Greifer ü", 1), "Greifer_");
  EXPECT_EQ(LegalName(Controller::kFanuc, "gripper; left!", 1),
            "gripper_ left_");
  EXPECT_EQ(LegalName(Controller::kFanuc, "a very long tool name", 1),
            "a very long tool");
  EXPECT_EQ(LegalName(Controller::kUr, "2 finger", 1), "tcp2_finger");
  for (Controller c : kAll) EXPECT_EQ(LegalName(c, "", 4), "tool4");
  EXPECT_EQ(LegalName(Controller::kAbb, "ü", 3), "tool3");
  EXPECT_EQ(ControllerFromName("FANUC"), Controller::kFanuc);
  EXPECT_FALSE(ControllerFromName("yaskawa").has_value());
}

std::vector<std::string> Messages(const std::vector<ImportIssue>& issues) {
  std::vector<std::string> out;
  for (const ImportIssue& issue : issues) out.push_back(issue.ToString());
  return out;
}

TEST(ImportKuka, ConfigDatWithMalformedDeclarationsKeepsTheGoodOnes) {
  const std::string text =
      "&ACCESS RVP\n"               // 1
      "DEFDAT  $CONFIG\n"           // 2
      "DECL FRAME TOOL_DATA[16]\n"  // 3
      "TOOL_DATA[1]={X 0.0,Y 0.0,Z 380.790,A -90.0000,B -90.0000,C -90.0}\n"
      "tool_data[2]={ c 1.5 , z 100,y -2,X 3.25 ,A 0 ,B 0 } ; any order\n"
      "TOOL_DATA[3]={X 1,Y 2,Z 3,A 4,B 5,C abc}\n"            // 6
      "TOOL_DATA[4]={X 1,Y 2,Z 3,A 4,B 5}\n"                  // 7
      "TOOL_DATA[5]={X 1,Y 2,Z 3,\n"                          // 8
      "A 4,B 5,C 6}\n"                                        // 9
      "TOOL_DATA[6]={X 0.0,Y 0.0,Z 0.0,A 0.0,B 0.0,C 0.0}\n"  // 10
      "DECL FRAME TOOL_DATA[7]={FRAME: X 5,Y 6,Z 7,A 0,B 0,C 0}\n"
      "$TOOL_DATA[8]={X 6.2E-05,Y -1e1,Z +300,A 180,B 0,C 0}\n"  // 12
      "DECL CHAR TOOL_NAME[16,24]\n"                             // 13
      "TOOL_NAME[1,]=\"TOOL 1\"\n"                               // 14
      "TOOL_NAME[2,]=\" \"\n"                                    // 15
      "TOOL_NAME[8,]=\"gun; with semicolon\" ; the comment\n"    // 16
      "ENDDAT\n";
  const ImportResult r = Import(Controller::kKuka, text, "config.dat");
  EXPECT_EQ(Messages(r.errors),
            (std::vector<std::string>{
                "config.dat:6: TOOL_DATA[3]: C is 'abc', not a number",
                "config.dat:7: TOOL_DATA[4]: C is missing (a tool frame needs "
                "X, Y, Z, A, B, C)",
                "config.dat:8: TOOL_DATA[5]: the frame has no closing '}' on "
                "this line (a KRL declaration is one line: the declaration is "
                "truncated or split across lines)"}));
  EXPECT_EQ(Messages(r.skipped),
            (std::vector<std::string>{
                "config.dat:10: TOOL_DATA[6]: unused tool slot (all zero)"}));
  ASSERT_EQ(r.tools.size(), 4u);
  EXPECT_EQ(r.tools[0].number, 1);
  EXPECT_EQ(r.tools[0].name, "TOOL 1");
  EXPECT_LE((r.tools[0].tcp_mm - Eigen::Vector3d(0, 0, 380.79)).norm(), 1e-12);
  EXPECT_LE(AngleDeg(r.tools[0].flange_from_tool.toRotationMatrix(),
                     Zyx(-90, -90, -90)),
            1e-9);
  EXPECT_EQ(r.tools[1].name, "tool2");  // " " is no name
  EXPECT_LE((r.tools[1].tcp_mm - Eigen::Vector3d(3.25, -2, 100)).norm(), 1e-12);
  EXPECT_LE(
      AngleDeg(r.tools[1].flange_from_tool.toRotationMatrix(), Zyx(0, 0, 1.5)),
      1e-9);
  EXPECT_EQ(r.tools[2].number, 7);
  EXPECT_FALSE(r.tools[2].orientation_taught);
  EXPECT_EQ(r.tools[3].number, 8);
  EXPECT_EQ(r.tools[3].name, "gun; with semicolon");
  EXPECT_LE((r.tools[3].tcp_mm - Eigen::Vector3d(6.2e-5, -10, 300)).norm(),
            1e-12);
}

TEST(ImportKuka, MoreMalformedForms) {
  const std::string text =
      "TOOL_DATA[x]={X 1,Y 2,Z 3,A 4,B 5,C 6}\n"
      "TOOL_DATA[2]={X 1,Y 2,Z 3,A 4,B 5,C 6,D 7}\n"
      "TOOL_DATA[3]={X 1,X 2,Z 3,A 4,B 5,C 6}\n"
      "TOOL_DATA[4]={X 1,,Z 3,A 4,B 5,C 6}\n"
      "TOOL_DATA[5]={X ,Y 2,Z 3,A 4,B 5,C 6}\n"
      "TOOL_DATA[6]=TOOL_DATA[1]\n"
      "TOOL_DATA[7]={X 1,Y 2,Z 3,A 4,B 5,C 6} X\n"
      "TOOL_DATA[8]={X 1,Y 2,Z 3,A 4,B 5,C 6}\n"
      "TOOL_DATA[8]={X 9,Y 2,Z 3,A 4,B 5,C 6}\n"
      "TOOL_DATA[9]={X nan,Y 2,Z 3,A 4,B 5,C 6}\n"
      "TOOL_NAME[8,]=unquoted\n";
  const ImportResult r = Import(Controller::kKuka, text, "c.dat");
  EXPECT_EQ(Messages(r.errors),
            (std::vector<std::string>{
                "c.dat:1: TOOL_DATA[x]: the index is not a tool number (1, 2, "
                "...)",
                "c.dat:2: TOOL_DATA[2]: field 'D' is not one of X, Y, Z, A, "
                "B, C",
                "c.dat:3: TOOL_DATA[3]: X is given twice",
                "c.dat:4: TOOL_DATA[4]: an empty field (two commas, or a "
                "comma at an end)",
                "c.dat:5: TOOL_DATA[5]: X has no value",
                "c.dat:6: TOOL_DATA[6]: the value is not a literal frame {X "
                "x,Y y,Z z,A a,B b,C c}",
                "c.dat:7: TOOL_DATA[7]: unexpected text after the frame: 'X'",
                "c.dat:9: TOOL_DATA[8] is declared again (first at line 8); "
                "the first is kept",
                "c.dat:10: TOOL_DATA[9]: X is 'nan', not a number",
                "c.dat:11: TOOL_NAME[8,]: the name is not one quoted string "
                "(\"...\")"}));
  ASSERT_EQ(r.tools.size(), 1u);
  EXPECT_EQ(r.tools[0].tcp_mm.x(), 1.0);
}

TEST(ImportAbb, ModuleWithMalformedDeclarationsKeepsTheGoodOnes) {
  const std::string text =
      "MODULE tools\n"                                // 1
      "  ! a comment: PERS tooldata fake:=[TRUE];\n"  // 2
      "  PERS tooldata "
      "t_ok:=[TRUE,[[1,2,3],[1,0,0,0]],[1,[0,0,1],[1,0,0,0],0,0,0]];\n"
      "  TASK PERS tooldata tMulti := [ TRUE,\n"                    // 4
      "      [[97.4, 0, 223.1], [0.924, 0, 0.383, 0]], ! tframe\n"  // 5
      "      [5, [23, 0, 75], [1, 0, 0, 0], 0, 0, 0]];\n"           // 6
      "  CONST tooldata "
      "tBadNum:=[TRUE,[[1,2,abc],[1,0,0,0]],[1,[0,0,1],[1,0,0,0],0,0,0]];\n"
      "  VAR tooldata "
      "tMissing:=[TRUE,[[1,2],[1,0,0,0]],[1,[0,0,1],[1,0,0,0],0,0,0]];\n"
      "  PERS tooldata tCut:=[TRUE,[[1,2,3],[1,0,0,0]],\n"  // 9
      "  PERS tooldata "
      "tAfter:=[FALSE,[[10,0,0],[1,0,0,0]],[1,[0,0,1],[1,0,0,0],0,0,0]];\n"
      "  LOCAL PERS tooldata "
      "tZero:=[TRUE,[[0,0,0],[1,0,0,0]],[0.001,[0,0,0.001],[1,0,0,0],0,0,0]];\n"
      "  PERS tooldata "
      "tNorm:=[TRUE,[[1,2,3],[0.5,0,0,0]],[1,[0,0,1],[1,0,0,0],0,0,0]];\n"
      "  pers TOOLDATA "
      "tLower:=[true,[[-1.5E+1,2,3],[0,0,0,1]],[1,[0,0,1],[1,0,0,0],0,0,0]];\n"
      "  PERS tooldata "
      "tHold:=[MAYBE,[[1,2,3],[1,0,0,0]],[1,[0,0,1],[1,0,0,0],0,0,0]];\n"
      "  PERS tooldata "
      "tNoSemi:=[TRUE,[[1,2,3],[1,0,0,0]],[1,[0,0,1],[1,0,0,0],0,0,0]]\n"
      "  PROC main()\n"  // 16
      "    MoveL p10, v100, fine, t_ok;\n"
      "  ENDPROC\n"
      "  PROC useTool(PERS tooldata tool)\n"
      "  ENDPROC\n"
      "ENDMODULE\n";
  const ImportResult r = Import(Controller::kAbb, text, "tools.mod");
  EXPECT_EQ(Messages(r.errors),
            (std::vector<std::string>{
                "tools.mod:7: tooldata tBadNum: tframe.trans.z is 'abc', not "
                "a number",
                "tools.mod:8: tooldata tMissing: tframe.trans is a list of 2, "
                "not a list of 3 numbers",
                "tools.mod:9: tooldata tCut: the declaration is truncated: it "
                "ends (line 10) before its closing ']' and ';'",
                "tools.mod:12: tooldata tNorm: tframe.rot: quaternion norm "
                "0.5, expected 1 (within 0.001)",
                "tools.mod:14: tooldata tHold: robhold is 'MAYBE', not TRUE "
                "or FALSE",
                "tools.mod:16: tooldata tNoSemi: expected ';' after the value, "
                "found 'PROC'"}));
  EXPECT_EQ(Messages(r.skipped),
            (std::vector<std::string>{
                "tools.mod:10: tooldata tAfter: a stationary tool (robhold "
                "FALSE): its tframe is in world coordinates, not a TCP in the "
                "flange frame",
                "tools.mod:11: tooldata tZero: the flange itself (tframe all "
                "zero, as tool0)"}));
  ASSERT_EQ(r.tools.size(), 3u);
  EXPECT_EQ(r.tools[0].name, "t_ok");
  EXPECT_EQ(r.tools[1].name, "tMulti");
  EXPECT_LE((r.tools[1].tcp_mm - Eigen::Vector3d(97.4, 0, 223.1)).norm(),
            1e-12);
  EXPECT_EQ(r.tools[1].load->mass_kg, 5.0);
  EXPECT_EQ(r.tools[2].name, "tLower");
  EXPECT_EQ(r.tools[2].tcp_mm.x(), -15.0);
  EXPECT_LE(
      AngleDeg(r.tools[2].flange_from_tool.toRotationMatrix(), Zyx(180, 0, 0)),
      1e-9);
}

TEST(ImportFanuc, ListingWithMalformedLinesKeepsTheGoodOnes) {
  const std::string text =
      "/PROG  TOOLS\n"                // 1
      "/MN\n"                         // 2
      "   1:  !UTOOL[1] gripper ;\n"  // 3
      "   2:  PR[50]=LPOS-LPOS ;\n"   // 4
      "   3:  PR[50,1]=12.5 ;\n"      // 5
      "   4:  PR[50,2]=-3 ;\n"        // 6
      "   5:  PR[50,3]=180.25 ;\n"    // 7
      "   6:  PR[50,4]=0 ;\n"         // 8
      "   7:  PR[50,5]=90 ;\n"        // 9
      "   8:  PR[50,6]=45 ;\n"        // 10
      "   9:  UTOOL[1]=PR[50] ;\n"    // 11
      "  10:  PR[50,3]=abc ;\n"       // 12
      "  11:  UTOOL[2]=PR[50] ;\n"    // 13
      "  12:  PR[60,1]=1 ;\n"         // 14
      "  13:  UTOOL[3]=PR[60] ;\n"    // 15
      "  14:  PR[50,3]=\n"            // 16
      "  100.5 ;\n"                   // 17
      "  15:  PR[50]=LPOS-LPOS ;\n"   // 18
      "  16:  UTOOL[4]=PR[50] ;\n"    // 19
      "PR[GP1:70:spare,1]=1 ;\n"      // 20
      "PR[70,2]=2 ;\nPR[70,3]=3 ;\nPR[70,4]=0 ;\nPR[70,5]=0 ;\nPR[70,6]=0 ;\n"
      "UTOOL[5]=PR[70:spare] ;\n"  // 26
      "/POS\n/END\n";
  const ImportResult r = Import(Controller::kFanuc, text, "tools.ls");
  EXPECT_EQ(Messages(r.errors),
            (std::vector<std::string>{
                "tools.ls:12: PR[50,3] (Z) is 'abc', not a number",
                "tools.ls:13: UTOOL[2]=PR[50]: PR[50,3] (Z) has no number "
                "(line 12)",
                "tools.ls:15: UTOOL[3]=PR[60]: PR[60,2] (Y) is not set before "
                "this line",
                "tools.ls:16: PR[50,3]: no value (the line is truncated or "
                "split across lines)"}));
  EXPECT_EQ(Messages(r.skipped),
            (std::vector<std::string>{
                "tools.ls:19: UTOOL[4]: unused tool frame (all zero)"}));
  ASSERT_EQ(r.tools.size(), 2u);
  EXPECT_EQ(r.tools[0].number, 1);
  EXPECT_EQ(r.tools[0].name, "gripper");
  EXPECT_LE((r.tools[0].tcp_mm - Eigen::Vector3d(12.5, -3, 180.25)).norm(),
            1e-12);
  EXPECT_LE(
      AngleDeg(r.tools[0].flange_from_tool.toRotationMatrix(), Zyx(45, 90, 0)),
      1e-9);
  EXPECT_EQ(r.tools[1].number, 5);
  EXPECT_EQ(r.tools[1].name, "tool5");
}

TEST(ImportUr, ScriptWithMalformedCallsKeepsTheGoodOnes) {
  const std::string text =
      "def prog():\n"                                               // 1
      "  # tcp 1: gripper\n"                                        // 2
      "  set_tcp(p[0.1, -0.02, 0.15, 0, 0, 1.5707963])\n"           // 3
      "  set_tcp(p[0.1, 0.2, abc, 0, 0, 0])\n"                      // 4
      "  set_tcp(p[0.1, 0.2, 0.3, 0, 0])\n"                         // 5
      "  set_tcp(p[0.1, 0.2,\n"                                     // 6
      "     0.3, 0, 0, 0])\n"                                       // 7
      "  set_tcp(p[0, 0, 0, 0, 0, 0])  # the flange\n"              // 8
      "  set_tcp(my_tcp)\n"                                         // 9
      "  set_tcp(p[.1,0.,.3,0.,3.14,0.], tcp_name=\"long_one\")\n"  // 10
      "  x = get_set_tcp(p[1,1,1,1,1,1])\n"                         // 11
      "end\n";
  const ImportResult r = Import(Controller::kUr, text, "prog.script");
  EXPECT_EQ(Messages(r.errors),
            (std::vector<std::string>{
                "prog.script:4: set_tcp: z is 'abc', not a number",
                "prog.script:5: set_tcp: the pose has 5 values, not 6 (x, y, "
                "z in m, rx, ry, rz in rad)",
                "prog.script:6: set_tcp: no closing ')' on this line (the "
                "call is truncated or split across lines)",
                "prog.script:9: set_tcp(my_tcp): the argument is not a "
                "literal pose p[x, y, z, rx, ry, rz]"}));
  EXPECT_EQ(Messages(r.skipped),
            (std::vector<std::string>{
                "prog.script:8: set_tcp: the flange itself (all zero)"}));
  ASSERT_EQ(r.tools.size(), 2u);
  EXPECT_EQ(r.tools[0].name, "gripper");
  EXPECT_LE((r.tools[0].tcp_mm - Eigen::Vector3d(100, -20, 150)).norm(), 1e-9);
  EXPECT_EQ(r.tools[1].name, "long_one");
}

TEST(Import, AFrameThatOverflowsIsAnErrorNotANan) {
  // 1e306 m is a finite number but not a finite number of mm; a rotation
  // vector of 1e241 rad is refused by RotationFromRotationVector itself
  // (solver/limits.h: beyond 1000 turns a double cannot say which rotation
  // is meant), with the angle named.
  ImportResult r = Import(Controller::kUr,
                          "set_tcp(p[1e306, 0, 0, 0, 0, 0])\n"
                          "set_tcp(p[0, 0, 0.1, -0.9632e241, 0, 0])\n",
                          "big.script");
  EXPECT_EQ(Messages(r.errors),
            (std::vector<std::string>{
                "big.script:1: set_tcp: the frame is not finite (a value is "
                "too large to be a tool frame)",
                "big.script:2: set_tcp: rotation vector angle 9.632e+240 rad "
                "is beyond 6283 rad (1000 turns): not an angle a controller "
                "logs"}));
  EXPECT_TRUE(r.tools.empty());
}

TEST(ImportFile, AnUnreadableFileIsAStatusNamingIt) {
  absl::StatusOr<ImportResult> r =
      ImportFile(Controller::kKuka, "/nonexistent/config.dat");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(),
            "/nonexistent/config.dat: cannot be opened; check the path");
}

// Seeded mutations of exported files (characters deleted, inserted,
// replaced; the text cut anywhere): every import returns, every tool it
// gives is finite with a unit rotation, every issue names a line of the file.
TEST(Import, MutatedFilesNeverCrashAndNameRealLines) {
  std::vector<ToolData> tools = RandomTools(4);
  tools[1].orientation_taught = false;
  std::mt19937 rng(11);
  const std::string alphabet = "0123456789.-+eE,;:=[](){}\"!# \nXYZABCWPRp";
  for (Controller c : kAll) {
    absl::StatusOr<std::string> text = Export(c, tools);
    ASSERT_TRUE(text.ok());
    for (int trial = 0; trial < 3000; ++trial) {
      std::string mutated = *text;
      const int edits = 1 + static_cast<int>(rng() % 4);
      for (int e = 0; e < edits && !mutated.empty(); ++e) {
        const size_t at = rng() % mutated.size();
        const char ch = alphabet[rng() % alphabet.size()];
        switch (rng() % 4) {
          case 0:
            mutated.erase(at, 1);
            break;
          case 1:
            mutated.insert(at, 1, ch);
            break;
          case 2:
            mutated[at] = ch;
            break;
          default:
            mutated.resize(at);
        }
      }
      const ImportResult r = Import(c, mutated, "m");
      const int lines =
          static_cast<int>(std::count(mutated.begin(), mutated.end(), '\n')) +
          1;
      for (const ToolData& tool : r.tools) {
        ASSERT_TRUE(tool.tcp_mm.allFinite()) << mutated;
        ASSERT_NEAR(tool.flange_from_tool.norm(), 1.0, 1e-9) << mutated;
      }
      for (const auto* issues : {&r.errors, &r.skipped}) {
        for (const ImportIssue& issue : *issues) {
          ASSERT_GE(issue.line, 1) << issue.ToString() << "\n" << mutated;
          ASSERT_LE(issue.line, lines) << issue.ToString() << "\n" << mutated;
          ASSERT_FALSE(issue.message.empty());
        }
      }
    }
  }
}

// ---------------------------------------------------------------------------
// Examples published by the makers, quoted as their documents print them.

// ABB, "RAPID Reference Manual" (BaseWare; RAPID reference part 2, data
// types: tooldata, section "Examples", page 7-tooldata-3), seen at
// https://www.yumpu.com/en/document/view/5679047/basic-characteristics-rapid/227
// The manual states: the robot holds the tool; the TCP is 223.1 mm straight
// out from axis 6 and 97.4 mm along the X axis of the wrist frame; the X and
// Z directions of the tool are rotated 45 degrees in relation to the wrist
// frame; the tool weighs 5 kg; its centre of gravity is 75 mm out from axis
// 6 and 23 mm along X; a point load. tool0 (the wrist frame itself) is
// predefined as below.
TEST(PublishedExamples, AbbRapidReferenceManualTooldata) {
  const std::string text =
      "PERS tooldata gripper := [ TRUE, [[97.4, 0, 223.1], [0.924, 0, 0.383 "
      ",0]],\n"
      "[5, [23, 0, 75], [1, 0, 0, 0], 0, 0, 0]];\n"
      "PERS tooldata tool0 := [ TRUE, [ [0, 0, 0], [1, 0, 0 ,0] ],\n"
      "[0, [0, 0, 0], [1, 0, 0, 0], 0, 0, 0] ];\n";
  const ImportResult r = Import(Controller::kAbb, text, "rapid_manual.mod");
  EXPECT_TRUE(r.errors.empty()) << r.errors[0].ToString();
  ASSERT_EQ(r.tools.size(), 1u);  // tool0 is the flange: skipped
  EXPECT_EQ(Messages(r.skipped),
            (std::vector<std::string>{
                "rapid_manual.mod:3: tooldata tool0: the flange itself "
                "(tframe all zero, as tool0)"}));
  const ToolData& g = r.tools[0];
  EXPECT_EQ(g.name, "gripper");
  EXPECT_EQ(g.tcp_mm, Eigen::Vector3d(97.4, 0, 223.1));
  // 45 degrees about the wrist's Y axis: X and Z turned, Y kept.
  const Eigen::Matrix3d r45 =
      Eigen::AngleAxisd(45 * kDegToRad, Eigen::Vector3d::UnitY())
          .toRotationMatrix();
  // 0.924 and 0.383 are cos and sin of 22.5 degrees to 3 digits.
  EXPECT_LE(AngleDeg(g.flange_from_tool.toRotationMatrix(), r45), 0.05);
  ASSERT_TRUE(g.load.has_value());
  EXPECT_EQ(g.load->mass_kg, 5.0);
  EXPECT_EQ(g.load->cog_mm, Eigen::Vector3d(23, 0, 75));
}

// Universal Robots, "The URScript Programming Language", e-Series, Script
// Directory, section 15.47 "set_tcp(pose, tcp_name="")" (module internals):
//   Example command: set_tcp(p[0.,.2,.3,0.,3.14,0.], "custom_tcp_name")
//   pose = p[0.,.2,.3,0.,3.14,0.] -> tool center point is set to x=0mm,
//   y=200mm, z=300mm, rotation vector is rx=0 deg, ry=180 deg, rz=0 deg.
//   tcp_name = "custom_tcp_name" -> the name assigned to the TCP.
TEST(PublishedExamples, UrScriptManualSetTcp) {
  const ImportResult r = Import(
      Controller::kUr, "set_tcp(p[0.,.2,.3,0.,3.14,0.], \"custom_tcp_name\")\n",
      "manual");
  EXPECT_TRUE(r.errors.empty()) << r.errors[0].ToString();
  ASSERT_EQ(r.tools.size(), 1u);
  EXPECT_EQ(r.tools[0].name, "custom_tcp_name");
  EXPECT_LE((r.tools[0].tcp_mm - Eigen::Vector3d(0, 200, 300)).norm(), 1e-9);
  // ry = 3.14 rad, which the manual calls 180 degrees (179.909).
  const Eigen::Matrix3d ry =
      Eigen::AngleAxisd(3.14, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_LE(AngleDeg(r.tools[0].flange_from_tool.toRotationMatrix(), ry), 1e-9);
  EXPECT_LE(
      AngleDeg(r.tools[0].flange_from_tool.toRotationMatrix(), Zyx(0, 180, 0)),
      0.1);
}

}  // namespace
}  // namespace controllers
}  // namespace tcpcal
