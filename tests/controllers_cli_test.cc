// `tcpcal export`, `tcpcal tools export` and `tcpcal tools import` as a user
// runs them: the tcpcal binary, a real tcpcal-server on 127.0.0.1 with its
// SQLite library in a temporary folder, and every export parsed back by the
// controllers library (tcpcal::controllers) to the bounds.
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "controllers/tool_data.h"
#include "tcpcal/v1/calibration.pb.h"
#include "tcpcal/v1/tool_library.pb.h"
#include "tests/support/command.h"
#include "tests/support/server_process.h"
#include "tests/support/temp_dir.h"

namespace tcpcal {
namespace {

namespace fs = std::filesystem;
using controllers::Controller;
using testing::CommandRun;

const fs::path kDatasets = fs::path(TCPCAL_DATASETS_DIR);
// The bounds on an export parsed back.
constexpr double kMaxMm = 0.001;
constexpr double kMaxDeg = 0.001;

CommandRun Tcpcal(const std::string& args) {
  return testing::RunCommand(TCPCAL_CLI, args);
}

std::string Quoted(const fs::path& path) { return "'" + path.string() + "'"; }

double AngleDeg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd(a.inverse() * b).angle() * 180.0 / M_PI;
}

Eigen::Quaterniond Rotation(const v1::ToolFrame& frame) {
  const v1::Quaternion& q = frame.rotation();
  return Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z());
}

Eigen::Vector3d Tcp(const v1::Vector3& v) { return {v.x(), v.y(), v.z()}; }

v1::BatchResponse SolveJson(const std::string& args) {
  const CommandRun run = Tcpcal("solve --quiet --format json " + args);
  v1::BatchResponse response;
  EXPECT_TRUE(
      google::protobuf::util::JsonStringToMessage(run.out, &response).ok())
      << run.err;
  return response;
}

template <typename Message>
Message ParseJson(const std::string& json) {
  Message message;
  EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(json, &message).ok())
      << json.substr(0, 400);
  return message;
}

void WriteFile(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// One robot's log: the header and robot cell000's rows of datasets/fleet.csv
// (tools weld, grip, probe in that order); with bad_probe_row, one probe row's
// z is "abc".
std::string Cell000Log(bool bad_probe_row) {
  std::ifstream in(kDatasets / "fleet.csv");
  std::string text, line;
  std::getline(in, line);
  text += line + "\n";
  bool spoiled = !bad_probe_row;
  while (std::getline(in, line)) {
    if (line.rfind("cell000,", 0) != 0) continue;
    if (!spoiled && line.rfind("cell000,probe,", 0) == 0) {
      // robot,tool,group,x,y,z,...: the sixth field.
      size_t at = 0;
      for (int i = 0; i < 5; ++i) at = line.find(',', at) + 1;
      line.replace(at, line.find(',', at) - at, "abc");
      spoiled = true;
    }
    text += line + "\n";
  }
  return text;
}

// The text of an export's comments where a part of them is looked for: a
// FANUC listing's remarks are cut into 32-character lines, so their texts
// are put back together; the other controllers' text as it is.
std::string CommentText(Controller controller, const std::string& text) {
  if (controller != Controller::kFanuc) return text;
  std::string joined, line;
  std::istringstream lines(text);
  while (std::getline(lines, line)) {
    const size_t bang = line.find('!');
    const size_t end = line.rfind(" ;");
    if (bang == std::string::npos || end == std::string::npos || end < bang) {
      continue;
    }
    joined += line.substr(bang + 1, end - bang - 1);
  }
  return joined;
}

struct Case {
  Controller controller;
  std::string flags;
};

// Every controller, ABB with the load it requires.
const Case kControllers[] = {
    {Controller::kKuka, "--controller kuka"},
    {Controller::kAbb, "--controller abb --mass 2.5 --cog 0,10,80"},
    {Controller::kFanuc, "--controller fanuc"},
    {Controller::kUr, "--controller ur"},
};

// A server of the test's own, on 127.0.0.1 with a fresh SQLite library.
class ControllersCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(dir_.ok()) << dir_.error();
    server_ =
        std::make_unique<testing::ServerProcess>(TCPCAL_SERVER, dir_.path());
    ASSERT_TRUE(server_->started()) << server_->error();
  }
  void TearDown() override {
    if (HasFailure()) dir_.Keep();
    server_->Stop();
  }
  std::string Server() const { return " --server " + server_->address(); }

  testing::ScopedTempDir dir_{"tcpcal-controllers-cli-test"};
  std::unique_ptr<testing::ServerProcess> server_;
};

TEST(ControllersCli, ExportFromASolveParsesBackForEveryController) {
  const std::string log = Quoted(kDatasets / "twelve_noisy.csv");
  const v1::BatchResponse solved = SolveJson(log);
  ASSERT_EQ(solved.results_size(), 1);
  const v1::Result& result = solved.results(0);
  ASSERT_EQ(result.status(), v1::STATUS_OK);
  const Eigen::Vector3d tcp(result.tcp().x(), result.tcp().y(),
                            result.tcp().z());
  for (const Case& c : kControllers) {
    SCOPED_TRACE(c.flags);
    const CommandRun run = Tcpcal("export --quiet " + c.flags + " " + log);
    ASSERT_EQ(run.code, 0) << run.err;
    EXPECT_EQ(run.err, "");
    const controllers::ImportResult back =
        controllers::Import(c.controller, run.out, "export");
    EXPECT_TRUE(back.errors.empty()) << back.errors[0].ToString() << run.out;
    ASSERT_EQ(back.tools.size(), 1u) << run.out;
    const controllers::ToolData& tool = back.tools[0];
    EXPECT_LE((tool.tcp_mm - tcp).norm(), kMaxMm) << run.out;
    // No tool frame calibrated: the flange's orientation, said in a comment.
    EXPECT_LE(AngleDeg(tool.flange_from_tool, Eigen::Quaterniond::Identity()),
              kMaxDeg);
    EXPECT_NE(run.out.find("flange"), std::string::npos) << run.out;
    // The source comment: tool, robot, log, time, RMS.
    const std::string comments = CommentText(c.controller, run.out);
    for (const char* part : {"tool 'torch'", "robot 'r1'", "twelve_noisy.csv",
                             "calibrated", "RMS "}) {
      EXPECT_NE(comments.find(part), std::string::npos) << part << run.out;
    }
    if (c.controller == Controller::kAbb) {
      ASSERT_TRUE(tool.load.has_value());
      EXPECT_DOUBLE_EQ(tool.load->mass_kg, 2.5);
      EXPECT_NEAR(tool.load->cog_mm.z(), 80.0, 1e-9);
    }
  }
}

TEST(ControllersCli, ExportNumbersARobotsToolsInOrderAndWritesOut) {
  const tcpcal::testing::ScopedTempDir tmp("tcpcal-controllers-cli-out");
  ASSERT_TRUE(tmp.ok()) << tmp.error();
  const fs::path csv = tmp.path() / "cell000.csv";
  WriteFile(csv, Cell000Log(false));
  const std::string log = Quoted(csv);
  const v1::BatchResponse solved = SolveJson(log);
  ASSERT_EQ(solved.results_size(), 3);
  for (const auto& [flags, first] :
       std::vector<std::pair<std::string, int>>{{"", 1}, {" --number 4", 4}}) {
    const fs::path out = tmp.path() / "config.dat";
    const CommandRun run = Tcpcal("export --quiet --controller kuka --out " +
                                  Quoted(out) + flags + " " + log);
    ASSERT_EQ(run.code, 0) << run.err;
    EXPECT_EQ(run.out, "");
    EXPECT_NE(run.err.find("wrote 3 tools to " + out.string()),
              std::string::npos)
        << run.err;
    const controllers::ImportResult back = controllers::Import(
        Controller::kKuka, testing::ReadFile(out), "config.dat");
    ASSERT_EQ(back.tools.size(), 3u);
    for (int i = 0; i < 3; ++i) {
      const v1::Result& r = solved.results(i);
      EXPECT_EQ(back.tools[i].number, first + i);
      EXPECT_EQ(back.tools[i].name, r.tool());
      EXPECT_LE((back.tools[i].tcp_mm -
                 Eigen::Vector3d(r.tcp().x(), r.tcp().y(), r.tcp().z()))
                    .norm(),
                kMaxMm);
    }
  }
  // The tools of several robots are not one controller's.
  const CommandRun fleet = Tcpcal("export --quiet --controller kuka " +
                                  Quoted(kDatasets / "fleet.csv"));
  EXPECT_EQ(fleet.code, 2);
  EXPECT_NE(fleet.err.find("a controller's file is one robot's"),
            std::string::npos)
      << fleet.err;
}

TEST(ControllersCli, ANotOkToolIsNotExportedAndSaysWhy) {
  CommandRun run = Tcpcal("export --quiet --controller ur " +
                          Quoted(kDatasets / "two_approaches.csv"));
  EXPECT_EQ(run.code, 1);
  EXPECT_EQ(run.out, "");
  EXPECT_NE(run.err.find("UNDERDETERMINED, not exported"), std::string::npos)
      << run.err;
  // The OK tools of a log are exported all the same.
  const tcpcal::testing::ScopedTempDir tmp("tcpcal-controllers-cli-bad");
  ASSERT_TRUE(tmp.ok()) << tmp.error();
  const fs::path csv = tmp.path() / "cell000.csv";
  WriteFile(csv, Cell000Log(true));
  run = Tcpcal("export --quiet --controller fanuc " + Quoted(csv));
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.err.find("cell000/probe"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("INVALID_INPUT, not exported"), std::string::npos)
      << run.err;
  const controllers::ImportResult back =
      controllers::Import(Controller::kFanuc, run.out, "tp");
  ASSERT_EQ(back.tools.size(), 2u) << run.out;
  EXPECT_EQ(back.tools[0].name, "weld");
  EXPECT_EQ(back.tools[1].name, "grip");
}

TEST(ControllersCli, BadUsageIsRefusedWithWhy) {
  const std::string log = " " + Quoted(kDatasets / "twelve_noisy.csv");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"export" + log, "give --controller NAME"},
      {"export --controller abb" + log, "--mass KG and --cog X,Y,Z"},
      {"export --controller abb --mass 2" + log, "--mass KG and --cog X,Y,Z"},
      {"export --controller kuka --mass 2 --cog 0,0,1" + log,
       "ABB's load data"},
      {"export --controller kuka --register 7" + log, "FANUC's position"},
      {"export --controller ur --number 2" + log, "not numbers"},
      {"export --controller yaskawa" + log, "Yaskawa is not supported"},
      {"export --controller kuka --number 17" + log, "TOOL_DATA[1..16]"},
      {"tools export --controller kuka", "give --robot NAME"},
      {"tools import --controller kuka --robot r1", "missing FILE"},
      {"tools import --robot r1 x.dat", "give --controller NAME"},
  };
  for (const auto& [args, message] : cases) {
    const CommandRun run = Tcpcal(args);
    EXPECT_EQ(run.code, 2) << args << "\n" << run.err;
    EXPECT_NE(run.err.find(message), std::string::npos) << args << run.err;
  }
}

TEST_F(ControllersCliTest, ToolsExportWritesTheSavedRecords) {
  ASSERT_EQ(Tcpcal("solve --quiet --save " +
                   Quoted(kDatasets / "twelve_noisy.csv") + Server())
                .code,
            0);
  ASSERT_EQ(Tcpcal("solve --quiet --save " +
                   Quoted(kDatasets / "four_point.csv") + Server())
                .code,
            0);
  const v1::ToolRecord record = ParseJson<v1::ToolRecord>(
      Tcpcal("tools show --format json r1 torch" + Server()).out);
  const Eigen::Vector3d tcp(record.tcp().x(), record.tcp().y(),
                            record.tcp().z());
  for (const Case& c : kControllers) {
    SCOPED_TRACE(c.flags);
    const CommandRun run =
        Tcpcal("tools export --robot r1 torch " + c.flags + Server());
    ASSERT_EQ(run.code, 0) << run.err;
    const controllers::ImportResult back =
        controllers::Import(c.controller, run.out, "export");
    ASSERT_EQ(back.tools.size(), 1u) << run.out;
    EXPECT_LE((back.tools[0].tcp_mm - tcp).norm(), kMaxMm) << run.out;
    const std::string comments = CommentText(c.controller, run.out);
    EXPECT_NE(comments.find("revision 1"), std::string::npos) << run.out;
    EXPECT_NE(comments.find("twelve_noisy.csv"), std::string::npos) << run.out;
  }
  // A whole robot: every tool of r1, in the library's order.
  const v1::ListToolsResponse listed = ParseJson<v1::ListToolsResponse>(
      Tcpcal("tools list --format json r1" + Server()).out);
  const CommandRun all =
      Tcpcal("tools export --controller fanuc --robot r1" + Server());
  ASSERT_EQ(all.code, 0) << all.err;
  const controllers::ImportResult back =
      controllers::Import(Controller::kFanuc, all.out, "export");
  ASSERT_EQ(back.tools.size(), static_cast<size_t>(listed.tools_size()));
  ASSERT_GE(listed.tools_size(), 1);
  for (int i = 0; i < listed.tools_size(); ++i) {
    EXPECT_EQ(back.tools[i].number, i + 1);
    EXPECT_NEAR(back.tools[i].tcp_mm.z(), listed.tools(i).tcp().z(), kMaxMm);
  }
  // Unknown tools and robots.
  CommandRun run =
      Tcpcal("tools export --controller kuka --robot r1 nope" + Server());
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.err.find("no tool 'nope' on robot 'r1'"), std::string::npos)
      << run.err;
  run = Tcpcal("tools export --controller kuka --robot r9" + Server());
  EXPECT_EQ(run.code, 1);
  EXPECT_NE(run.err.find("no tools on robot 'r9'"), std::string::npos)
      << run.err;
}

// A $config.dat excerpt: a good tool named as the log's tool, an unused
// (all-zero) slot, a malformed slot and another good tool.
constexpr char kConfigDat[] =
    "&ACCESS RVP\n"                                                // 1
    "DEFDAT $CONFIG\n"                                             // 2
    "DECL FRAME TOOL_DATA[16]\n"                                   // 3
    "TOOL_DATA[1]={X 22.2,Y 9.0,Z 300.0,A 0.0,B 0.0,C 0.0}\n"      // 4
    "TOOL_DATA[2]={X 0.0,Y 0.0,Z 0.0,A 0.0,B 0.0,C 0.0}\n"         // 5
    "TOOL_DATA[3]={X 1.0,Y 2.0,Z 3.0,A 4.0,B 5.0,C abc}\n"         // 6
    "TOOL_DATA[4]={X -1.5,Y 2.25,Z 150.125,A 90.0,B 0.0,C 0.0}\n"  // 7
    "DECL CHAR TOOL_NAME[16,24]\n"                                 // 8
    "TOOL_NAME[1,]=\"torch\"\n"                                    // 9
    "TOOL_NAME[4,]=\"gripper\"\n"                                  // 10
    "ENDDAT\n";                                                    // 11

TEST_F(ControllersCliTest, ImportSavesTheGoodDeclarationsAndNamesTheBadLine) {
  const fs::path file = dir_.path() / "config.dat";
  WriteFile(file, kConfigDat);
  const CommandRun run = Tcpcal("tools import --controller kuka --robot r1 " +
                                Quoted(file) + Server());
  EXPECT_EQ(run.code, 1) << run.err;
  EXPECT_NE(run.err.find(file.string() + ":6:"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("abc"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("not imported"), std::string::npos) << run.err;
  // The unused slot is listed as skipped; the rotated gripper keeps its
  // rotation (as the record's tool frame), so no note says otherwise.
  EXPECT_NE(run.err.find("skipped " + file.string() + ":5: TOOL_DATA[2]"),
            std::string::npos)
      << run.err;
  EXPECT_EQ(run.err.find("its rotation is not kept"), std::string::npos)
      << run.err;
  EXPECT_NE(run.out.find("torch"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("gripper"), std::string::npos) << run.out;

  const v1::ListToolsResponse listed = ParseJson<v1::ListToolsResponse>(
      Tcpcal("tools list --format json r1" + Server()).out);
  ASSERT_EQ(listed.tools_size(), 2) << listed.DebugString();
  const v1::ToolRecord& gripper = listed.tools(0);
  EXPECT_EQ(gripper.tool(), "gripper");
  EXPECT_EQ(gripper.kind(), v1::RECORD_KIND_IMPORTED);
  EXPECT_EQ(gripper.method(), v1::METHOD_DIRECT_CAD);
  EXPECT_EQ(gripper.source(), file.string());
  EXPECT_NEAR(gripper.tcp().x(), -1.5, 1e-9);
  EXPECT_NEAR(gripper.tcp().y(), 2.25, 1e-9);
  EXPECT_NEAR(gripper.tcp().z(), 150.125, 1e-9);
  // A 90: a quarter turn about the flange's z, kept as an OK tool frame.
  ASSERT_TRUE(gripper.tool_frame().has_rotation()) << gripper.DebugString();
  EXPECT_EQ(gripper.tool_frame().status(), v1::STATUS_OK);
  EXPECT_LE(AngleDeg(Rotation(gripper.tool_frame()),
                     Eigen::Quaterniond(Eigen::AngleAxisd(
                         M_PI / 2, Eigen::Vector3d::UnitZ()))),
            1e-9);
  EXPECT_NEAR(gripper.tool_frame().kuka_abc().a(), 90.0, 1e-9);
  // The torch's file rotation is the flange's: no tool frame.
  EXPECT_EQ(listed.tools(1).tool(), "torch");
  EXPECT_FALSE(listed.tools(1).has_tool_frame());
  const CommandRun shown = Tcpcal("tools show r1 torch" + Server());
  EXPECT_NE(shown.out.find("imported"), std::string::npos) << shown.out;

  // The tool's calibration drifts from the imported record.
  const CommandRun solved = Tcpcal(
      "solve --save " + Quoted(kDatasets / "twelve_noisy.csv") + Server());
  ASSERT_EQ(solved.code, 0) << solved.err;
  EXPECT_NE(solved.err.find("r1/torch: saved revision 2, drift"),
            std::string::npos)
      << solved.err;
  const v1::ToolRecord calibrated = ParseJson<v1::ToolRecord>(
      Tcpcal("tools show --format json r1 torch" + Server()).out);
  ASSERT_TRUE(calibrated.drift().has_previous());
  EXPECT_EQ(calibrated.drift().previous_revision(), 1);
  const Eigen::Vector3d delta(calibrated.tcp().x() - 22.2,
                              calibrated.tcp().y() - 9.0,
                              calibrated.tcp().z() - 300.0);
  EXPECT_NEAR(calibrated.drift().distance_mm(), delta.norm(), 1e-9);
}

TEST_F(ControllersCliTest, DryRunSavesNothing) {
  const fs::path file = dir_.path() / "config.dat";
  WriteFile(file, kConfigDat);
  const CommandRun run = Tcpcal(
      "tools import --dry-run --controller kuka "
      "--robot r1 " +
      Quoted(file) + Server());
  EXPECT_EQ(run.code, 1) << run.err;  // the malformed slot
  EXPECT_NE(run.out.find("would save"), std::string::npos) << run.out;
  EXPECT_NE(run.out.find("gripper"), std::string::npos) << run.out;
  const CommandRun listed = Tcpcal("tools list r1" + Server());
  EXPECT_EQ(listed.code, 0) << listed.err;
  EXPECT_EQ(listed.out, "no tools on robot 'r1'\n");
}

TEST_F(ControllersCliTest, EveryControllersExportImportsBack) {
  const std::string log = Quoted(kDatasets / "twelve_noisy.csv");
  const v1::BatchResponse solved = SolveJson(log);
  ASSERT_EQ(solved.results_size(), 1);
  const v1::Vector3& tcp = solved.results(0).tcp();
  for (const Case& c : kControllers) {
    const std::string name = controllers::ControllerName(c.controller);
    SCOPED_TRACE(name);
    const fs::path file = dir_.path() / ("export." + name);
    ASSERT_EQ(Tcpcal("export --quiet --out " + Quoted(file) + " " + c.flags +
                     " " + log)
                  .code,
              0);
    const std::string robot = "cell_" + name;
    const CommandRun run =
        Tcpcal("tools import --controller " + name + " --robot " + robot + " " +
               Quoted(file) + Server());
    ASSERT_EQ(run.code, 0) << run.err;
    const v1::ToolRecord record = ParseJson<v1::ToolRecord>(
        Tcpcal("tools show --format json " + robot + " torch" + Server()).out);
    EXPECT_EQ(record.kind(), v1::RECORD_KIND_IMPORTED);
    EXPECT_NEAR(record.tcp().x(), tcp.x(), kMaxMm);
    EXPECT_NEAR(record.tcp().y(), tcp.y(), kMaxMm);
    EXPECT_NEAR(record.tcp().z(), tcp.z(), kMaxMm);
  }
}

TEST_F(ControllersCliTest, AFileWithoutDeclarationsIsRefused) {
  const fs::path file = dir_.path() / "empty.src";
  WriteFile(file, "DEF main()\nEND\n");
  CommandRun run = Tcpcal("tools import --controller kuka --robot r1 " +
                          Quoted(file) + Server());
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("no kuka tool declarations found; is --controller "
                         "right?"),
            std::string::npos)
      << run.err;
  run = Tcpcal("tools import --controller kuka --robot r1 /nonexistent/x.dat" +
               Server());
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("/nonexistent/x.dat"), std::string::npos) << run.err;
}

// datasets/frame/: each log (frame_fleet.csv: its first robot's rows, a
// controller's file being one robot's) with the flags of its .args file.
struct FrameLog {
  std::string name;
  fs::path log;
  std::string args;
};

std::vector<FrameLog> FrameLogs(const fs::path& tmp) {
  std::vector<FrameLog> logs;
  for (const fs::directory_entry& entry :
       fs::directory_iterator(kDatasets / "frame")) {
    const fs::path path = entry.path();
    if (!entry.is_regular_file() || path.extension() != ".csv") continue;
    FrameLog log{path.stem().string(), path, ""};
    fs::path args = path;
    args.replace_extension(".args");
    if (fs::exists(args)) {
      std::string line;
      std::getline(std::ifstream(args) >> std::ws, line);
      log.args = " " + line;
    }
    if (log.name == "frame_fleet") {
      std::ifstream in(path);
      std::string text, line;
      while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#' || line.rfind("robot,", 0) == 0 ||
            line.rfind("cell000,", 0) == 0) {
          text += line + "\n";
        }
      }
      log.log = tmp / "frame_fleet_cell000.csv";
      WriteFile(log.log, text);
    }
    logs.push_back(log);
  }
  std::sort(logs.begin(), logs.end(), [](const FrameLog& a, const FrameLog& b) {
    return a.name < b.name;
  });
  return logs;
}

// An export's tools parsed back against the results: each TCP within
// 0.001 mm and each rotation within 0.001 degree of the tool frame's.
void ExpectParsesBack(const Case& c, const std::string& text,
                      const std::vector<v1::Result>& results) {
  const controllers::ImportResult back =
      controllers::Import(c.controller, text, "export");
  EXPECT_TRUE(back.errors.empty()) << back.errors[0].ToString() << text;
  ASSERT_EQ(back.tools.size(), results.size()) << text;
  for (size_t i = 0; i < results.size(); ++i) {
    const controllers::ToolData& tool = back.tools[i];
    EXPECT_LE((tool.tcp_mm - Tcp(results[i].tcp())).norm(), kMaxMm) << text;
    EXPECT_LE(
        AngleDeg(tool.flange_from_tool, Rotation(results[i].tool_frame())),
        kMaxDeg)
        << text;
  }
  // The calibrated orientation is written, not the flange's.
  EXPECT_EQ(text.find("orientation not calibrated"), std::string::npos) << text;
}

TEST(ControllersCli, ACalibratedToolFrameExportsAndParsesBack) {
  const tcpcal::testing::ScopedTempDir tmp("tcpcal-controllers-cli-frame");
  ASSERT_TRUE(tmp.ok()) << tmp.error();
  const std::vector<FrameLog> logs = FrameLogs(tmp.path());
  ASSERT_GE(logs.size(), 8u);
  int exported = 0;
  for (const FrameLog& log : logs) {
    SCOPED_TRACE(log.name);
    const std::string args = log.args + " " + Quoted(log.log);
    const v1::BatchResponse solved = SolveJson(args);
    ASSERT_GE(solved.results_size(), 1);
    std::vector<v1::Result> results(solved.results().begin(),
                                    solved.results().end());
    bool frames_ok = true;
    for (const v1::Result& r : results) {
      ASSERT_EQ(r.status(), v1::STATUS_OK) << r.message();
      ASSERT_TRUE(r.has_tool_frame());
      frames_ok = frames_ok && r.tool_frame().status() == v1::STATUS_OK;
    }
    for (const Case& c : kControllers) {
      SCOPED_TRACE(c.flags);
      // ABB's load is one tool's: a log of several tools is left to the
      // other controllers.
      if (c.controller == Controller::kAbb && results.size() != 1) continue;
      const CommandRun run = Tcpcal("export --quiet " + c.flags + args);
      if (!frames_ok) {
        // z_axis_only: one taught axis, its spin not determined.
        EXPECT_EQ(run.code, 1) << run.err;
        EXPECT_EQ(run.out, "");
        EXPECT_NE(run.err.find("not exported, its tool frame is "
                               "UNDERDETERMINED"),
                  std::string::npos)
            << run.err;
        continue;
      }
      ASSERT_EQ(run.code, 0) << run.err;
      ExpectParsesBack(c, run.out, results);
      ++exported;
    }
  }
  // Seven logs with an OK frame, on every controller but ABB for the
  // fleet's two tools.
  EXPECT_EQ(exported, 7 * 4 - 1);
  // --free-spin makes the 5D tool's frame OK: it is exported then, with the
  // convention's spin.
  const std::string free_spin =
      " --free-spin " + Quoted(kDatasets / "frame" / "z_axis_only.csv");
  const v1::BatchResponse solved = SolveJson(free_spin);
  ASSERT_EQ(solved.results_size(), 1);
  ASSERT_EQ(solved.results(0).tool_frame().status(), v1::STATUS_OK);
  const CommandRun run = Tcpcal("export --quiet --controller kuka" + free_spin);
  ASSERT_EQ(run.code, 0) << run.err;
  ExpectParsesBack(kControllers[0], run.out, {solved.results(0)});
}

TEST_F(ControllersCliTest, AToolFrameRoundTripsThroughTheLibrary) {
  const std::string log = Quoted(kDatasets / "frame" / "kuka_abc_2point.csv");
  ASSERT_EQ(Tcpcal("solve --quiet --save " + log + Server()).code, 0);
  const v1::ToolRecord saved = ParseJson<v1::ToolRecord>(
      Tcpcal("tools show --format json kr1 gun" + Server()).out);
  ASSERT_EQ(saved.tool_frame().status(), v1::STATUS_OK);
  v1::Result as_result;
  *as_result.mutable_tcp() = saved.tcp();
  *as_result.mutable_tool_frame() = saved.tool_frame();
  for (const Case& c : kControllers) {
    const std::string name = controllers::ControllerName(c.controller);
    SCOPED_TRACE(name);
    // The saved record exported...
    const fs::path file = dir_.path() / ("frame." + name);
    const CommandRun exported = Tcpcal("tools export --robot kr1 gun --out " +
                                       Quoted(file) + " " + c.flags + Server());
    ASSERT_EQ(exported.code, 0) << exported.err;
    const std::string text = testing::ReadFile(file);
    ExpectParsesBack(c, text, {as_result});
    // ... imported under another robot keeps its frame ...
    const std::string robot = "copy_" + name;
    const CommandRun imported =
        Tcpcal("tools import --controller " + name + " --robot " + robot + " " +
               Quoted(file) + Server());
    ASSERT_EQ(imported.code, 0) << imported.err;
    EXPECT_NE(imported.out.find("rotated"), std::string::npos) << imported.out;
    const v1::ListToolsResponse listed = ParseJson<v1::ListToolsResponse>(
        Tcpcal("tools list --format json " + robot + Server()).out);
    ASSERT_EQ(listed.tools_size(), 1);
    const v1::ToolRecord& copy = listed.tools(0);
    EXPECT_EQ(copy.kind(), v1::RECORD_KIND_IMPORTED);
    EXPECT_LE((Tcp(copy.tcp()) - Tcp(saved.tcp())).norm(), kMaxMm);
    ASSERT_EQ(copy.tool_frame().status(), v1::STATUS_OK);
    EXPECT_LE(
        AngleDeg(Rotation(copy.tool_frame()), Rotation(saved.tool_frame())),
        kMaxDeg);
    // ... and exported again, the same frame.
    const CommandRun again =
        Tcpcal("tools export --robot " + robot + " " + c.flags + Server());
    ASSERT_EQ(again.code, 0) << again.err;
    ExpectParsesBack(c, again.out, {as_result});
  }
  // A record whose frame is UNDERDETERMINED (saved all the same: its TCP is
  // OK, the solve's exit status 1) is not exported, and says why.
  ASSERT_EQ(Tcpcal("solve --quiet --save " +
                   Quoted(kDatasets / "frame" / "z_axis_only.csv") + Server())
                .code,
            1);
  const CommandRun run =
      Tcpcal("tools export --controller kuka --robot irb2" + Server());
  EXPECT_EQ(run.code, 1) << run.err;
  EXPECT_EQ(run.out, "");
  EXPECT_NE(run.err.find("irb2/nozzle revision 1: not exported, its tool "
                         "frame is UNDERDETERMINED"),
            std::string::npos)
      << run.err;
}

}  // namespace
}  // namespace tcpcal
