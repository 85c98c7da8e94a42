// Reader of the approach-log CSV format (datasets/FORMAT.md) into proto
// problems. One reader for the local CLI, the gRPC client and the benchmarks.
#ifndef TCPCAL_IO_APPROACH_LOG_H_
#define TCPCAL_IO_APPROACH_LOG_H_

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "tcpcal/v1/calibration.pb.h"

namespace tcpcal {

// One problem of a log: the rows sharing a (robot, tool) pair.
struct LogProblem {
  // robot, tool, source (the file name) and the poses that parsed, each
  // pose's source set to "FILE:LINE". Positions are converted to mm.
  v1::Problem problem;
  // One message per malformed row of this problem, each naming the file,
  // the line (1-based, counting every line) and the column:
  //   "nan.csv:3: column x: 'nan' is not a finite number"
  // Non-empty means the problem must be reported as INVALID_INPUT.
  std::vector<std::string> errors;
  // In a pose log, the world_from_flange rotation of each pose of problem,
  // in pose order: the reader converts every orientation to check it, and
  // hands the result on so that the local solve need not convert it again
  // (SolveProblem(problem, rotations) of engine/convert.h). Empty in a joint
  // log. Exactly what FromProto would convert from the pose's orientation.
  std::vector<Eigen::Matrix3d> world_from_flange_rotations;
};

struct ApproachLog {
  // Problems in order of first appearance in the file.
  std::vector<LogProblem> problems;
  // Number of data rows read (all problems), good and bad.
  int row_count = 0;
  // True after a "# angle unit: rad" comment before the header ("deg" or no
  // comment: false). It is the unit of the joint columns (j1..jN) in the
  // file; Pose.joints always holds radians. a,b,c and w,p,r are always
  // degrees and rx,ry,rz radians, and a comment contradicting those refuses
  // the file.
  bool joint_angles_in_rad = false;
  // N for a joint log (columns j1..jN and no complete flange pose), whose
  // poses carry joints (radians) instead of position and orientation and
  // need a robot model to be solved; 0 for a pose log.
  int joint_count = 0;
};

// Parses a whole log. Returns an INVALID_ARGUMENT status naming the file (and
// the line or "header") when the file as a whole is refused: not UTF-8 text
// (or a NUL byte), no header, a header with neither a flange pose (x,y,z and
// exactly one complete orientation set) nor joint columns, joint columns
// other than j1..jN (each once) in a log without a flange pose, a duplicated
// known column, an unknown or contradicting length / angle unit comment or
// one after the header, no data rows. Joint columns beside a complete flange
// pose are not read, nor pose columns short of a complete pose in a joint
// log. Row errors never refuse the file: they go to the row's
// problem (keyed by the row's robot and tool), at most 20 messages per
// problem and then one "... and N more bad rows in FILE". Blank lines,
// comments and rows of only commas are skipped. Pose orientations are stored
// in the file's own convention, unconverted; joint values in radians.
absl::StatusOr<ApproachLog> ParseApproachLog(std::string_view text,
                                             std::string_view file_name);

// Reads and parses the file at path; messages name the path as given. A file
// that cannot be read gives the errno's status (NOT_FOUND, PERMISSION_DENIED,
// ...) with "cannot read PATH: <strerror>".
absl::StatusOr<ApproachLog> ReadApproachLog(const std::string& path);

}  // namespace tcpcal

#endif  // TCPCAL_IO_APPROACH_LOG_H_
