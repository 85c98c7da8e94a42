// The tcpcal binary as a user runs it: exit codes, JSON contract, messages.
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tcpcal/v1/calibration.pb.h"
#include "tests/support/command.h"
#include "tests/support/temp_dir.h"

namespace {

namespace fs = std::filesystem;

const std::string kDatasets = std::string(TCPCAL_DATASETS_DIR);

using CliRun = tcpcal::testing::CommandRun;
using tcpcal::testing::ReadFile;

CliRun Tcpcal(const std::string& args) {
  return tcpcal::testing::RunCommand(TCPCAL_CLI, args);
}

// The helpers behind the tcpcal command, beside it in the build tree.
const fs::path kCliDir = fs::path(TCPCAL_CLI).parent_path();
const fs::path kSolveHelper = kCliDir / "tcpcal-solve";
const fs::path kRemoteHelper = kCliDir / "tcpcal-remote";

// The shared libraries a binary loads, as the dynamic loader lists them.
std::string LoadedLibraries(const fs::path& binary) {
  return tcpcal::testing::RunCommand(
             "/usr/bin/env",
             "LD_TRACE_LOADED_OBJECTS=1 '" + binary.string() + "'")
      .out;
}

tcpcal::v1::BatchResponse ParseJson(const std::string& json) {
  tcpcal::v1::BatchResponse response;
  EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(json, &response).ok())
      << json.substr(0, 400);
  return response;
}

TEST(Cli, SolvesTheBundledExampleAsATable) {
  const CliRun run = Tcpcal("solve '" + kDatasets + "/four_point.csv'");
  EXPECT_EQ(run.code, 0) << run.err;
  EXPECT_NE(run.out.find("r1"), std::string::npos);
  EXPECT_NE(run.out.find("OK"), std::string::npos);
  EXPECT_NE(run.out.find("x [mm]"), std::string::npos);
}

TEST(Cli, JsonPrintsEveryFieldWithProtoNames) {
  const CliRun run =
      Tcpcal("solve --format json " + kDatasets + "/four_point.csv");
  ASSERT_EQ(run.code, 0) << run.err;
  for (const char* field :
       {"\"robot\"", "\"tool\"", "\"status\": \"STATUS_OK\"", "\"message\"",
        "\"tcp\"", "\"tcp_covariance\"", "\"unobservable_directions\": []",
        "\"outliers\": []", "\"rms_residual_mm\"", "\"max_residual_mm\""}) {
    EXPECT_NE(run.out.find(field), std::string::npos) << field;
  }
  const tcpcal::v1::BatchResponse response = ParseJson(run.out);
  ASSERT_EQ(response.results_size(), 1);
  EXPECT_EQ(response.results(0).tcp_covariance_size(), 9);
}

TEST(Cli, ExitOneWhenAProblemIsNotOk) {
  const CliRun run =
      Tcpcal("solve --format json " + kDatasets + "/two_approaches.csv");
  EXPECT_EQ(run.code, 1);
  const tcpcal::v1::BatchResponse response = ParseJson(run.out);
  ASSERT_EQ(response.results_size(), 1);
  EXPECT_EQ(response.results(0).status(), tcpcal::v1::STATUS_UNDERDETERMINED);
}

// A 5D log (one taught axis): the TCP is OK, the frame is not determined
// about the spin, and the run says so with exit 1, unless --free-spin says
// the tool is 5D on purpose.
TEST(Cli, AFrameNotDeterminedIsNotOkUnlessItsSpinIsFreeOnPurpose) {
  const std::string log = kDatasets + "/frame/z_axis_only.csv";
  const CliRun taught = Tcpcal("solve --format json " + log);
  EXPECT_EQ(taught.code, 1) << taught.err;
  tcpcal::v1::BatchResponse response = ParseJson(taught.out);
  ASSERT_EQ(response.results_size(), 1);
  EXPECT_EQ(response.results(0).status(), tcpcal::v1::STATUS_OK);
  EXPECT_EQ(response.results(0).tool_frame().status(),
            tcpcal::v1::STATUS_UNDERDETERMINED);
  const CliRun free_spin = Tcpcal("solve --free-spin --format json " + log);
  EXPECT_EQ(free_spin.code, 0) << free_spin.err;
  response = ParseJson(free_spin.out);
  ASSERT_EQ(response.results_size(), 1);
  const tcpcal::v1::ToolFrame& frame = response.results(0).tool_frame();
  EXPECT_EQ(frame.status(), tcpcal::v1::STATUS_OK);
  ASSERT_EQ(frame.unobservable_rotation_axes_size(), 1);
  EXPECT_NEAR(std::abs(frame.unobservable_rotation_axes(0).z()), 1.0, 1e-3);
  const CliRun table = Tcpcal("solve --free-spin " + log);
  EXPECT_NE(table.out.find("sd rz [deg]"), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("free"), std::string::npos) << table.out;
}

// --jog-sigma weighs the jog rows: the rotation's standard deviation about
// the jogged axes grows with it.
TEST(Cli, JogSigmaWeighsTheJogRows) {
  const std::string log = kDatasets + "/frame/fanuc_six_point_xz.csv";
  const auto stddev = [&](const std::string& flags) {
    const CliRun run = Tcpcal("solve --format json " + flags + " " + log);
    EXPECT_EQ(run.code, 0) << run.err;
    const tcpcal::v1::BatchResponse response = ParseJson(run.out);
    EXPECT_EQ(response.results_size(), 1);
    const tcpcal::v1::ToolFrame& f = response.results(0).tool_frame();
    EXPECT_EQ(f.rotation_stddev_deg_size(), 3);
    return f.rotation_stddev_deg_size() == 3 ? f.rotation_stddev_deg(1) : 0.0;
  };
  const double fine = stddev("--jog-sigma 0.01");
  const double coarse = stddev("--jog-sigma 0.1");
  EXPECT_GT(coarse, 3.0 * fine);
}

// --cad-frame without its sigmas is the frame as given (the poses unused).
TEST(Cli, CadFrameWithoutSigmasIsTakenAsGiven) {
  const CliRun run = Tcpcal(
      "solve --format json --robot r --tool t --cad-frame 1,2,3,10,20,30");
  ASSERT_EQ(run.code, 0) << run.err;
  const tcpcal::v1::BatchResponse response = ParseJson(run.out);
  ASSERT_EQ(response.results_size(), 1);
  const tcpcal::v1::Result& r = response.results(0);
  EXPECT_DOUBLE_EQ(r.tcp().z(), 3.0);
  EXPECT_EQ(r.tool_frame().status(), tcpcal::v1::STATUS_OK);
  EXPECT_NEAR(r.tool_frame().kuka_abc().a(), 10.0, 1e-9);
  EXPECT_NEAR(r.tool_frame().kuka_abc().b(), 20.0, 1e-9);
  EXPECT_NEAR(r.tool_frame().kuka_abc().c(), 30.0, 1e-9);
}

TEST(Cli, ABadRowInvalidatesOnlyItsProblem) {
  const CliRun run =
      Tcpcal("solve --format json " + kDatasets + "/bad/fleet_one_bad_row.csv");
  EXPECT_EQ(run.code, 1);
  const tcpcal::v1::BatchResponse response = ParseJson(run.out);
  ASSERT_EQ(response.results_size(), 3);
  for (const auto& r : response.results()) {
    if (r.robot() == "cellB") {
      EXPECT_EQ(r.status(), tcpcal::v1::STATUS_INVALID_INPUT);
      EXPECT_NE(r.message().find(":7:"), std::string::npos) << r.message();
      EXPECT_NE(r.message().find("column z"), std::string::npos) << r.message();
    } else {
      EXPECT_EQ(r.status(), tcpcal::v1::STATUS_OK) << r.robot();
    }
  }
}

TEST(Cli, ExitTwoWhenTheInputIsRefused) {
  for (const char* file : {"empty.csv", "binary.csv", "missing_orientation.csv",
                           "two_orientations.csv"}) {
    const CliRun run = Tcpcal("solve " + kDatasets + "/bad/" + file);
    EXPECT_EQ(run.code, 2) << file;
    EXPECT_NE(run.err.find(file), std::string::npos) << run.err;
  }
  const CliRun missing = Tcpcal("solve /nonexistent/log.csv");
  EXPECT_EQ(missing.code, 2);
  EXPECT_NE(missing.err.find("/nonexistent/log.csv"), std::string::npos);
}

TEST(Cli, ExitTwoOnBadUsage) {
  EXPECT_EQ(Tcpcal("").code, 2);
  EXPECT_EQ(Tcpcal("frobnicate").code, 2);
  EXPECT_EQ(Tcpcal("solve").code, 2);
  for (const char* flag :
       {"--loss wobbly", "--format xml", "--sigma -1", "--pin 1,2",
        "--cad-tcp 1,2,x", "--formulation twisted", "--no-such-flag 1",
        "--jog-sigma 0", "--cad-frame 1,2,3,4,5", "--cad-frame 1,2,3,4,5,6,7",
        "--cad-frame 1,2,3,4,5,6,-1,1",
        "--cad-tcp 1,2,3 --cad-frame "
        "1,2,3,4,5,6"}) {
    const CliRun run = Tcpcal(std::string("solve ") + flag + " " + kDatasets +
                              "/four_point.csv");
    EXPECT_EQ(run.code, 2) << flag;
    EXPECT_NE(run.err.find("tcpcal solve:"), std::string::npos) << flag;
  }
}

TEST(Cli, HelpNamesEveryOption) {
  const CliRun run = Tcpcal("solve --help");
  EXPECT_EQ(run.code, 0);
  for (const char* flag :
       {"--reference-tcp", "--pin", "--cad-tcp", "--loss", "--loss-scale",
        "--sigma", "--formulation", "--format", "--threads", "--quiet",
        "--outlier-threshold", "--cad-frame", "--jog-sigma", "--free-spin"}) {
    EXPECT_NE(run.out.find(flag), std::string::npos) << flag;
  }
  EXPECT_EQ(Tcpcal("--help").code, 0);
  EXPECT_EQ(Tcpcal("--version").code, 0);
}

TEST(Cli, AMisspeltFlagOrCommandGetsDidYouMean) {
  CliRun run = Tcpcal("solve --lsos none " + kDatasets + "/four_point.csv");
  EXPECT_EQ(run.code, 2);
  EXPECT_EQ(run.err,
            "tcpcal solve: unknown option --lsos; did you mean --loss?\n"
            "Run `tcpcal solve --help` for usage.\n");
  run = Tcpcal("solve --outlier-treshold 3 " + kDatasets + "/four_point.csv");
  EXPECT_NE(run.err.find("did you mean --outlier-threshold?"),
            std::string::npos)
      << run.err;
  run = Tcpcal("slove " + kDatasets + "/four_point.csv");
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("tcpcal: unknown command 'slove'; did you mean "
                         "'solve'?"),
            std::string::npos)
      << run.err;
  run = Tcpcal("tools lsit");
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("tcpcal tools: unknown subcommand 'lsit'; did you "
                         "mean 'list'?"),
            std::string::npos)
      << run.err;
  run = Tcpcal("tools show r1");
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("tcpcal tools show: missing TOOL"), std::string::npos)
      << run.err;
}

TEST(Cli, EveryCommandsHelpComesFromItsFlags) {
  for (const char* command :
       {"solve", "export", "tools", "tools list", "tools show", "tools history",
        "tools delete", "tools export", "tools import", "models", "models save",
        "models list", "models show", "models history", "models delete"}) {
    const CliRun help = Tcpcal(std::string("help ") + command);
    EXPECT_EQ(help.code, 0) << command;
    EXPECT_EQ(help.out.find(std::string("usage: tcpcal ") + command), 0u)
        << help.out;
    const CliRun dashed = Tcpcal(std::string(command) + " --help");
    EXPECT_EQ(dashed.out, help.out) << command;
    std::istringstream lines(help.out);
    for (std::string line; std::getline(lines, line);) {
      EXPECT_LE(line.size(), 80u) << command << ": " << line;
    }
  }
  // Each flag with its unit and its default.
  const CliRun solve = Tcpcal("solve --help");
  for (const char* entry :
       {"--sigma MM", "--loss-scale MM", "--timeout S", "--threads N",
        "default: cauchy", "default: pivot", "default: text",
        "--server HOST[:PORT]", "port 50051 when none is given"}) {
    EXPECT_NE(solve.out.find(entry), std::string::npos) << entry;
  }
}

TEST(Cli, AnUnreachableServerIsOnePlainSentence) {
  for (const std::string& command : std::vector<std::string>{
           "tools list --timeout 2", "models list --timeout 2",
           "solve --quiet --timeout 2 " + kDatasets + "/four_point.csv"}) {
    const CliRun run = Tcpcal(command + " --server 127.0.0.1:1");
    EXPECT_EQ(run.code, 3) << command << run.err;
    EXPECT_NE(run.err.find("cannot reach tcpcal-server at 127.0.0.1:1: check "
                           "that it is running on 127.0.0.1 and listening on "
                           "port 1"),
              std::string::npos)
        << run.err;
    // No gRPC jargon, one line.
    EXPECT_EQ(run.err.find("failed to connect"), std::string::npos) << run.err;
    EXPECT_EQ(run.err.find("handshaker"), std::string::npos) << run.err;
    EXPECT_EQ(run.err.find('\n'), run.err.size() - 1) << run.err;
  }
}

TEST(Cli, SeveralServersEachGetTheDefaultPortAndOneSentence) {
  // Neither 127.0.0.3 nor 127.0.0.1:1 listens: the message names both
  // addresses as tried, the first with the default port.
  const CliRun run =
      Tcpcal("tools list --server 127.0.0.3,127.0.0.1:1 --timeout 2");
  EXPECT_EQ(run.code, 3) << run.err;
  EXPECT_NE(run.err.find("cannot reach any of the tcpcal-servers at "
                         "127.0.0.3:50051,127.0.0.1:1: check that they are "
                         "running"),
            std::string::npos)
      << run.err;
  EXPECT_EQ(run.err.find('\n'), run.err.size() - 1) << run.err;
}

TEST(Cli, AServerWithoutAPortIsOnTheServersDefaultPort) {
  // Nothing listens on 127.0.0.3 (a server on 127.0.0.1:50051 is not there
  // either): the message names the address tried.
  const CliRun run = Tcpcal("tools list --server 127.0.0.3 --timeout 2");
  EXPECT_EQ(run.code, 3) << run.err;
  EXPECT_NE(run.err.find("at 127.0.0.3:50051:"), std::string::npos) << run.err;
}

TEST(Cli, BaseToolAndDirectMethods) {
  const CliRun base = Tcpcal("solve --format json --reference-tcp 0,0,250 " +
                             kDatasets + "/base_tool.csv");
  EXPECT_EQ(base.code, 0) << base.err;
  EXPECT_EQ(ParseJson(base.out).results(0).method(),
            tcpcal::v1::METHOD_BASE_TOOL);
  const CliRun cad = Tcpcal("solve --format json --cad-tcp 1,2,200,0.1");
  EXPECT_EQ(cad.code, 0) << cad.err;
  const tcpcal::v1::BatchResponse response = ParseJson(cad.out);
  ASSERT_EQ(response.results_size(), 1);
  EXPECT_EQ(response.results(0).method(), tcpcal::v1::METHOD_DIRECT_CAD);
  EXPECT_DOUBLE_EQ(response.results(0).tcp().z(), 200.0);
  EXPECT_NEAR(response.results(0).tcp_covariance(0), 0.01, 1e-15);
}

TEST(Cli, PairwiseFormulationAgreesWithPivot) {
  const tcpcal::v1::BatchResponse pivot = ParseJson(
      Tcpcal("solve --format json " + kDatasets + "/twelve_noisy.csv").out);
  const tcpcal::v1::BatchResponse pairwise =
      ParseJson(Tcpcal("solve --format json --formulation pairwise " +
                       kDatasets + "/twelve_noisy.csv")
                    .out);
  ASSERT_EQ(pivot.results_size(), 1);
  ASSERT_EQ(pairwise.results_size(), 1);
  EXPECT_EQ(pairwise.results(0).formulation(),
            tcpcal::v1::FORMULATION_PAIRWISE);
  // Both efficient-ish estimators of the same TCP: within a few sigma.
  const auto& a = pivot.results(0).tcp();
  const auto& b = pairwise.results(0).tcp();
  EXPECT_NEAR(a.x(), b.x(), 0.3);
  EXPECT_NEAR(a.y(), b.y(), 0.3);
  EXPECT_NEAR(a.z(), b.z(), 0.3);
}

// Each binary behind the command loads only what its commands need:
// gRPC only where a server is used, nothing heavy for help and usage.
TEST(CliBinaries, GrpcOnlyWhereAServerIsUsed) {
  const std::string front = LoadedLibraries(TCPCAL_CLI);
  const std::string solve = LoadedLibraries(kSolveHelper);
  const std::string remote = LoadedLibraries(kRemoteHelper);
  ASSERT_NE(front.find("libc.so"), std::string::npos) << front;
  for (const char* library : {"libprotobuf", "libgrpc", "libceres", "libabsl",
                              "libglog", "liburdfdom", "libstdc++"}) {
    EXPECT_EQ(front.find(library), std::string::npos) << library << front;
  }
  ASSERT_NE(solve.find("libc.so"), std::string::npos) << solve;
  EXPECT_EQ(solve.find("libgrpc"), std::string::npos) << solve;
  EXPECT_NE(remote.find("libgrpc"), std::string::npos) << remote;
}

TEST(CliBinaries, EachRunsTheWholeCommandLineOnItsOwn) {
  const std::string args = "solve --format json " + kDatasets + "/fleet.csv";
  const CliRun front = Tcpcal(args);
  ASSERT_EQ(front.code, 0) << front.err;
  for (const fs::path& helper : {kSolveHelper, kRemoteHelper}) {
    const CliRun run = tcpcal::testing::RunCommand(helper.string(), args);
    EXPECT_EQ(run.code, 0) << helper << run.err;
    EXPECT_EQ(run.out, front.out) << helper;
    const CliRun help =
        tcpcal::testing::RunCommand(helper.string(), "solve --help");
    EXPECT_EQ(help.out, Tcpcal("solve --help").out) << helper;
  }
}

// Copies the command's binaries into an installed tree: PREFIX/bin/tcpcal
// and its helpers in PREFIX/libexec/tcpcal (or wherever `helpers` says).
void Install(const fs::path& prefix, bool helpers) {
  fs::create_directories(prefix / "bin");
  fs::copy_file(TCPCAL_CLI, prefix / "bin" / "tcpcal");
  if (!helpers) return;
  fs::create_directories(prefix / "libexec" / "tcpcal");
  for (const fs::path& helper : {kSolveHelper, kRemoteHelper}) {
    fs::copy_file(helper, prefix / "libexec" / "tcpcal" / helper.filename());
  }
}

TEST(CliBinaries, WorksInstalledElsewhereAndThroughALink) {
  const tcpcal::testing::ScopedTempDir tmp("tcpcal-cli-test-install");
  ASSERT_TRUE(tmp.ok()) << tmp.error();
  const fs::path prefix = tmp.path() / "opt" / "tcpcal";
  Install(prefix, true);
  fs::create_directories(tmp.path() / "links");
  fs::create_symlink(prefix / "bin" / "tcpcal",
                     tmp.path() / "links" / "tcpcal");
  const std::string args =
      "solve --format json " + kDatasets + "/twelve_noisy.csv";
  const CliRun expected = Tcpcal(args);
  ASSERT_EQ(expected.code, 0) << expected.err;
  for (const fs::path& tcpcal :
       {prefix / "bin" / "tcpcal", tmp.path() / "links" / "tcpcal"}) {
    const CliRun run = tcpcal::testing::RunCommand(tcpcal.string(), args);
    EXPECT_EQ(run.code, 0) << tcpcal << run.err;
    EXPECT_EQ(run.out, expected.out) << tcpcal;
  }
}

TEST(CliBinaries, AMissingHelperIsNamed) {
  const tcpcal::testing::ScopedTempDir tmp("tcpcal-cli-test-no-helpers");
  ASSERT_TRUE(tmp.ok()) << tmp.error();
  Install(tmp.path(), false);
  const std::string tcpcal = (tmp.path() / "bin" / "tcpcal").string();
  // Help needs no helper.
  EXPECT_EQ(tcpcal::testing::RunCommand(tcpcal, "help solve").code, 0);
  CliRun run = tcpcal::testing::RunCommand(
      tcpcal, "solve " + kDatasets + "/four_point.csv");
  EXPECT_EQ(run.code, 127);
  EXPECT_NE(run.err.find("tcpcal-solve"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find((tmp.path() / "bin" / "tcpcal-solve").string()),
            std::string::npos)
      << run.err;
  EXPECT_NE(run.err.find("libexec/tcpcal/tcpcal-solve"), std::string::npos)
      << run.err;
  run = tcpcal::testing::RunCommand(tcpcal, "tools list");
  EXPECT_EQ(run.code, 127);
  EXPECT_NE(run.err.find("tcpcal-remote"), std::string::npos) << run.err;
}

}  // namespace
