// `tcpcal solve`: reading the logs into problems, solving them here, and
// printing the results; the pieces the remote solve (remote.h) shares.
#ifndef TCPCAL_CLI_SOLVE_H_
#define TCPCAL_CLI_SOLVE_H_

#include <chrono>
#include <ostream>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "cli/commands.h"
#include "tcpcal/v1/calibration.pb.h"

namespace tcpcal::cli {

// The problems of the flags' files, in file order, with the command line's
// knowns and options applied; a problem with bad rows has their messages in
// row_errors (it is answered INVALID_INPUT without a solve). A file refused
// as a whole is reported on err and sets refused.
struct SolveInput {
  std::vector<v1::Problem> problems;
  std::vector<std::string> row_errors;
  // The rotations the reader converted, so that a local solve does not
  // convert them again (empty for a joint log).
  std::vector<std::vector<Eigen::Matrix3d>> rotations;
  bool refused = false;
};
// command names the command in those messages.
SolveInput ReadProblems(const SolveFlags& flags, std::ostream& err,
                        const std::string& command = "tcpcal solve");

// Progress on stderr for batches that take more than a second: one line
// per second, and a last line.
class Progress {
 public:
  Progress(std::ostream& err, bool enabled) : err_(err), enabled_(enabled) {}
  void Update(int done, int total);

 private:
  std::ostream& err_;
  const bool enabled_;
  const std::chrono::steady_clock::time_point start_ =
      std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_ = start_;
};

// Prints the results (a table, or JSON with --format json); the exit code
// they call for.
int PrintResults(const SolveFlags& flags, const v1::BatchResponse& response,
                 bool refused, std::ostream& out);

// What a run does with the memory of its problems and results at its end:
// free it (for a caller that goes on), or leave it to the process's exit,
// which ends right after (tens of thousands of messages for a big log,
// about 5% of a fleet's run).
enum class Cleanup { kFree, kLeaveToExit };

// Solves input's problems here (bad rows answered INVALID_INPUT), one result
// per problem in input order, with progress on err unless --quiet.
void SolveHere(const SolveFlags& flags, const SolveInput& input,
               std::ostream& err, v1::BatchResponse* response);

// `tcpcal solve` without --server.
int RunLocalSolve(const SolveFlags& flags, std::ostream& out, std::ostream& err,
                  Cleanup cleanup = Cleanup::kFree);

}  // namespace tcpcal::cli

#endif  // TCPCAL_CLI_SOLVE_H_
