// The issue's crash inputs through the real processes: tcpcal-server (a
// child process on 127.0.0.1, real SQLite) answers every hostile problem of
// hostile_inputs.h, with every loss and formulation, by Calibrate and by one
// CalibrateBatch stream, refused naming the field (INVALID_ARGUMENT, and
// STATUS_INVALID_INPUT per item of the stream), and is
// still running and solving afterwards; the local CLI and the CLI through
// the server refuse the issue's command lines (sigma 1e155 with no loss, a
// row at x = 1e20, a row at 1e300 or a pin at 1e308 with Tukey) with exit 1
// and the field named, never an abort.
//
// (tests/hostile_test.cc, of the server's hardening, is about budgets and
// counts; this file is about the solver's crash inputs.)
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "client/client.h"
#include "tests/hostile_inputs.h"
#include "tests/support/command.h"
#include "tests/support/server_process.h"
#include "tests/support/temp_dir.h"

namespace tcpcal {
namespace {

namespace fs = std::filesystem;
using testing::AllFormulations;
using testing::AllLosses;
using testing::HostileCases;
using testing::WithLossAndFormulation;

const fs::path kFourPoint = fs::path(TCPCAL_DATASETS_DIR) / "four_point.csv";

std::string Label(v1::Loss loss, v1::Formulation formulation) {
  return v1::Loss_Name(loss) + " " + v1::Formulation_Name(formulation);
}

// The CLI's --loss value of a loss (LOSS_UNSPECIFIED: no flag).
std::string LossFlag(v1::Loss loss) {
  switch (loss) {
    case v1::LOSS_NONE:
      return "--loss none";
    case v1::LOSS_HUBER:
      return "--loss huber";
    case v1::LOSS_CAUCHY:
      return "--loss cauchy";
    case v1::LOSS_SOFT_L1:
      return "--loss soft_l1";
    case v1::LOSS_TUKEY:
      return "--loss tukey";
    default:
      return "";
  }
}

std::string FormulationFlag(v1::Formulation formulation) {
  return formulation == v1::FORMULATION_PAIRWISE ? "--formulation pairwise"
                                                 : "--formulation pivot";
}

class HostileServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(dir_.ok()) << dir_.error();
    server_ =
        std::make_unique<testing::ServerProcess>(TCPCAL_SERVER, dir_.path());
    ASSERT_TRUE(server_->started()) << server_->error();
    ClientOptions options;
    options.address = server_->address();
    options.timeout = std::chrono::milliseconds(60000);
    client_ = std::make_unique<Client>(options);
  }

  // The server has not exited, and still solves four_point.csv.
  void ExpectServing() {
    ASSERT_EQ(server_->Wait(std::chrono::milliseconds(0)), -1)
        << "tcpcal-server exited; its log:\n"
        << server_->LogTail();
    const absl::StatusOr<v1::CalibrateResponse> good =
        client_->Calibrate(testing::FourPointProblem());
    ASSERT_TRUE(good.ok()) << good.status();
    EXPECT_EQ(good->result().status(), v1::STATUS_OK)
        << good->result().message();
  }

  // A file of four_point.csv with its data row ROW (1-based, after the
  // header) replaced by LINE.
  fs::path WithRow(int row, const std::string& line) {
    std::ifstream in(kFourPoint);
    std::string text, l;
    for (int i = 0; std::getline(in, l); ++i)
      text += (i == row ? line : l) + "\n";
    const fs::path file =
        dir_.path() / ("row" + std::to_string(files_++) + ".csv");
    std::ofstream(file) << text;
    return file;
  }

  testing::ScopedTempDir dir_{"tcpcal-hostile-input-server-test"};
  std::unique_ptr<testing::ServerProcess> server_;
  std::unique_ptr<Client> client_;
  int files_ = 0;
};

TEST_F(HostileServerTest, CalibrateRefusesEveryCrashInputAndStaysUp) {
  for (const testing::HostileCase& c : HostileCases()) {
    for (v1::Loss loss : AllLosses()) {
      for (v1::Formulation formulation : AllFormulations()) {
        // README, "The server": an invalid problem is INVALID_ARGUMENT
        // with the message naming the field.
        const absl::StatusOr<v1::CalibrateResponse> response =
            client_->Calibrate(
                WithLossAndFormulation(c.problem, loss, formulation));
        ASSERT_EQ(response.status().code(), absl::StatusCode::kInvalidArgument)
            << c.name << " " << Label(loss, formulation) << ": "
            << response.status() << "; the server's log:\n"
            << server_->LogTail();
        const std::string message(response.status().message());
        EXPECT_EQ(message.rfind(c.field, 0), 0u)
            << c.name << ": '" << message << "' does not start with '"
            << c.field << "'";
      }
    }
  }
  ExpectServing();
}

TEST_F(HostileServerTest, OneBatchOfEveryCrashInputIsAnsweredInFull) {
  std::vector<v1::CalibrateRequest> requests;
  std::vector<std::string> fields;
  for (const testing::HostileCase& c : HostileCases()) {
    for (v1::Loss loss : AllLosses()) {
      for (v1::Formulation formulation : AllFormulations()) {
        v1::CalibrateRequest request;
        *request.mutable_problem() =
            WithLossAndFormulation(c.problem, loss, formulation);
        requests.push_back(request);
        fields.push_back(c.field);
      }
    }
  }
  v1::CalibrateRequest good;
  *good.mutable_problem() = testing::FourPointProblem();
  requests.push_back(good);
  std::vector<v1::Result> results(requests.size());
  std::vector<int> seen(requests.size(), 0);
  const absl::Status status = client_->CalibrateBatch(
      requests, [&](int64_t index, v1::CalibrateResponse&& response) {
        ASSERT_GE(index, 0);
        ASSERT_LT(index, static_cast<int64_t>(requests.size()));
        results[index] = response.result();
        ++seen[index];
      });
  ASSERT_TRUE(status.ok()) << status << "; the server's log:\n"
                           << server_->LogTail();
  for (size_t i = 0; i + 1 < requests.size(); ++i) {
    EXPECT_EQ(seen[i], 1) << i;
    EXPECT_EQ(results[i].status(), v1::STATUS_INVALID_INPUT)
        << i << ": " << results[i].message();
    EXPECT_EQ(results[i].message().rfind(fields[i], 0), 0u)
        << i << ": " << results[i].message();
  }
  EXPECT_EQ(results.back().status(), v1::STATUS_OK) << results.back().message();
  ExpectServing();
}

// The issue's command lines, each with every loss and formulation, locally
// and through the server: exit 1 (a result that is not OK), the field named,
// and no abort (exit 134) or NaN.
TEST_F(HostileServerTest, TheIssuesCommandLinesFailCleanly) {
  struct Line {
    std::string args;
    std::string field;
  };
  const std::vector<Line> lines = {
      {"--sigma 1e155 " + kFourPoint.string(), "options.sigma_mm: 1e+155 mm"},
      {WithRow(2,
               "r1,gripper,0,1e20,14.790051,261.938337,0.126552297,"
               "0.924462922,0.290412070,-0.212164211")
           .string(),
       "poses[1].position.x: 1e+20 mm"},
      {WithRow(2,
               "r1,gripper,0,1e300,1e300,1e300,0.126552297,0.924462922,"
               "0.290412070,-0.212164211")
           .string(),
       "poses[1].position.x: 1e+300 mm"},
      {"--pin 1e308,0,0 " + kFourPoint.string(), "pin.x: 1e+308 mm"},
  };
  for (const Line& line : lines) {
    for (v1::Loss loss : AllLosses()) {
      for (v1::Formulation formulation : AllFormulations()) {
        for (const std::string& where :
             {std::string(), "--server " + server_->address() + " "}) {
          const std::string args = "solve " + where + LossFlag(loss) + " " +
                                   FormulationFlag(formulation) + " " +
                                   line.args;
          const testing::CommandRun run = testing::RunCommand(TCPCAL_CLI, args);
          EXPECT_EQ(run.code, 1) << args << "\n" << run.out << run.err;
          // The table on stdout, the row's message after it.
          EXPECT_NE((run.out + run.err).find("INVALID_INPUT: " + line.field),
                    std::string::npos)
              << args << "\n"
              << run.out << run.err;
          EXPECT_EQ(run.out.find("nan"), std::string::npos) << args;
        }
      }
    }
  }
  ExpectServing();
}

}  // namespace
}  // namespace tcpcal
