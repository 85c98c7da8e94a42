// The approach-log grammar (datasets/FORMAT.md): the known columns and
// roles as tables, the header, the rows and the stream of lines. The text
// scanning under it (UTF-8, lines, fields, numbers) is text_scan.h.
#include "io/approach_log.h"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "io/text_scan.h"
#include "solver/calibration.h"
#include "solver/rotation.h"

static_assert(tcpcal::kJogOrientationToleranceDeg == 0.1,
              "the jog message below says 0.1 deg");

namespace tcpcal {
namespace {

using text::Cat;
using text::EqualsIgnoreCase;
using text::Join;
using text::NumberStatus;
using text::ParseNumber;

// ReadApproachLog reads the file in pieces of this size.
constexpr size_t kReadBufferBytes = 64 * 1024;

// At most this many row messages are kept per problem; the rest are counted
// in one closing "... and N more" line.
constexpr int kMaxErrorsPerProblem = 20;

// ------------------------------------------------------------ the columns

// The known columns, in the order of kColumns. The members of each
// orientation set are contiguous and in the set's order, so a set is
// (first column, size).
enum Column : int {
  kRobot,
  kTool,
  kGroup,
  kRole,
  kId,
  kX,
  kY,
  kZ,
  kQw,
  kQx,
  kQy,
  kQz,
  kA,
  kB,
  kC,
  kW,
  kP,
  kR,
  kRx,
  kRy,
  kRz,
  kR11,
  kR12,
  kR13,
  kR21,
  kR22,
  kR23,
  kR31,
  kR32,
  kR33,
  kColumnCount
};

// What a column holds, and so how a row's field of it is read.
enum class ColumnKind {
  kLabel,        // robot, tool, id: text, taken as it is
  kGroup,        // an integer; empty: 0
  kRole,         // one of kRoles; empty: the first
  kPosition,     // x, y, z: a number in the file's length unit
  kOrientation,  // a member of an orientation set: a number
};

struct ColumnSpec {
  std::string_view name;  // As in the header (ASCII case-insensitive).
  ColumnKind kind;
};

constexpr std::array<ColumnSpec, kColumnCount> kColumns = {{
    {"robot", ColumnKind::kLabel},     {"tool", ColumnKind::kLabel},
    {"group", ColumnKind::kGroup},     {"role", ColumnKind::kRole},
    {"id", ColumnKind::kLabel},        {"x", ColumnKind::kPosition},
    {"y", ColumnKind::kPosition},      {"z", ColumnKind::kPosition},
    {"qw", ColumnKind::kOrientation},  {"qx", ColumnKind::kOrientation},
    {"qy", ColumnKind::kOrientation},  {"qz", ColumnKind::kOrientation},
    {"a", ColumnKind::kOrientation},   {"b", ColumnKind::kOrientation},
    {"c", ColumnKind::kOrientation},   {"w", ColumnKind::kOrientation},
    {"p", ColumnKind::kOrientation},   {"r", ColumnKind::kOrientation},
    {"rx", ColumnKind::kOrientation},  {"ry", ColumnKind::kOrientation},
    {"rz", ColumnKind::kOrientation},  {"r11", ColumnKind::kOrientation},
    {"r12", ColumnKind::kOrientation}, {"r13", ColumnKind::kOrientation},
    {"r21", ColumnKind::kOrientation}, {"r22", ColumnKind::kOrientation},
    {"r23", ColumnKind::kOrientation}, {"r31", ColumnKind::kOrientation},
    {"r32", ColumnKind::kOrientation}, {"r33", ColumnKind::kOrientation},
}};

std::string_view ColumnName(int column) { return kColumns[column].name; }

// The known column a header field names, or -1.
int FindColumn(std::string_view name) {
  for (int column = 0; column < kColumnCount; ++column) {
    if (EqualsIgnoreCase(name, kColumns[column].name)) return column;
  }
  return -1;
}

// "j1", "J12": a joint-angle column.
bool IsJointColumn(std::string_view name) {
  if (name.size() < 2 || (name[0] != 'j' && name[0] != 'J')) return false;
  for (size_t i = 1; i < name.size(); ++i) {
    if (!text::IsDigit(name[i])) return false;
  }
  return true;
}

// ------------------------------------------------------------ the roles

struct RoleSpec {
  std::string_view name;  // As in the role column (ASCII case-insensitive).
  v1::PoseRole role;
  // Orientation roles (datasets/FORMAT.md, "Tool orientation"): the tool's
  // half-axis (axis and jog rows; a plane row's named side) and the plane.
  v1::ToolAxis tool_axis = v1::TOOL_AXIS_UNSPECIFIED;
  v1::ToolPlane tool_plane = v1::TOOL_PLANE_UNSPECIFIED;
};

// The values of the role column; an empty field is the first.
constexpr std::array<RoleSpec, 27> kRoles = {{
    {"tool", v1::POSE_ROLE_TOOL},
    {"reference", v1::POSE_ROLE_REFERENCE},
    {"origin", v1::POSE_ROLE_ORIGIN},
    {"axis+x", v1::POSE_ROLE_AXIS, v1::TOOL_AXIS_POS_X},
    {"axis-x", v1::POSE_ROLE_AXIS, v1::TOOL_AXIS_NEG_X},
    {"axis+y", v1::POSE_ROLE_AXIS, v1::TOOL_AXIS_POS_Y},
    {"axis-y", v1::POSE_ROLE_AXIS, v1::TOOL_AXIS_NEG_Y},
    {"axis+z", v1::POSE_ROLE_AXIS, v1::TOOL_AXIS_POS_Z},
    {"axis-z", v1::POSE_ROLE_AXIS, v1::TOOL_AXIS_NEG_Z},
    {"xy+x", v1::POSE_ROLE_PLANE, v1::TOOL_AXIS_POS_X, v1::TOOL_PLANE_XY},
    {"xy-x", v1::POSE_ROLE_PLANE, v1::TOOL_AXIS_NEG_X, v1::TOOL_PLANE_XY},
    {"xy+y", v1::POSE_ROLE_PLANE, v1::TOOL_AXIS_POS_Y, v1::TOOL_PLANE_XY},
    {"xy-y", v1::POSE_ROLE_PLANE, v1::TOOL_AXIS_NEG_Y, v1::TOOL_PLANE_XY},
    {"xz+x", v1::POSE_ROLE_PLANE, v1::TOOL_AXIS_POS_X, v1::TOOL_PLANE_XZ},
    {"xz-x", v1::POSE_ROLE_PLANE, v1::TOOL_AXIS_NEG_X, v1::TOOL_PLANE_XZ},
    {"xz+z", v1::POSE_ROLE_PLANE, v1::TOOL_AXIS_POS_Z, v1::TOOL_PLANE_XZ},
    {"xz-z", v1::POSE_ROLE_PLANE, v1::TOOL_AXIS_NEG_Z, v1::TOOL_PLANE_XZ},
    {"yz+y", v1::POSE_ROLE_PLANE, v1::TOOL_AXIS_POS_Y, v1::TOOL_PLANE_YZ},
    {"yz-y", v1::POSE_ROLE_PLANE, v1::TOOL_AXIS_NEG_Y, v1::TOOL_PLANE_YZ},
    {"yz+z", v1::POSE_ROLE_PLANE, v1::TOOL_AXIS_POS_Z, v1::TOOL_PLANE_YZ},
    {"yz-z", v1::POSE_ROLE_PLANE, v1::TOOL_AXIS_NEG_Z, v1::TOOL_PLANE_YZ},
    {"jog+x", v1::POSE_ROLE_JOG, v1::TOOL_AXIS_POS_X},
    {"jog-x", v1::POSE_ROLE_JOG, v1::TOOL_AXIS_NEG_X},
    {"jog+y", v1::POSE_ROLE_JOG, v1::TOOL_AXIS_POS_Y},
    {"jog-y", v1::POSE_ROLE_JOG, v1::TOOL_AXIS_NEG_Y},
    {"jog+z", v1::POSE_ROLE_JOG, v1::TOOL_AXIS_POS_Z},
    {"jog-z", v1::POSE_ROLE_JOG, v1::TOOL_AXIS_NEG_Z},
}};

// The role names for a message.
constexpr std::string_view kRoleNames =
    "tool, reference, origin, axis+x ... axis-z, a tool plane and side such "
    "as xy+y or xz-z, or jog+x ... jog-z";

// The role a field names; null for none.
const RoleSpec* FindRole(std::string_view field) {
  if (field.empty()) return &kRoles[0];
  for (const RoleSpec& spec : kRoles) {
    if (EqualsIgnoreCase(field, spec.name)) return &spec;
  }
  return nullptr;
}

// ------------------------------------------------------------ orientations

// Units the angles of a set are always in (FORMAT.md), for the check against
// an "# angle unit:" comment.
enum class AngleUnit { kNone, kDegrees, kRadians };

struct OrientationSet {
  Column first;
  int size;
  std::string_view label;  // As named in messages.
  AngleUnit angle_unit;
  // The set's numbers (o[0, size)) as a rotation; false with *error when
  // they are not one.
  bool (*to_rotation)(const double* o, Eigen::Matrix3d* rotation,
                      std::string* error);
  // The set's numbers into the pose, in the set's own convention.
  void (*store)(const double* o, v1::Pose* pose);
};

constexpr std::array<OrientationSet, 5> kOrientationSets = {{
    {kQw, 4, "qw,qx,qy,qz", AngleUnit::kNone,
     [](const double* o, Eigen::Matrix3d* rotation, std::string* error) {
       return RotationFromQuaternion(o[0], o[1], o[2], o[3], rotation, error);
     },
     [](const double* o, v1::Pose* pose) {
       v1::Quaternion* q = pose->mutable_quaternion();
       q->set_w(o[0]);
       q->set_x(o[1]);
       q->set_y(o[2]);
       q->set_z(o[3]);
     }},
    {kA, 3, "a,b,c", AngleUnit::kDegrees,
     [](const double* o, Eigen::Matrix3d* rotation, std::string* error) {
       return RotationFromKukaAbc(o[0], o[1], o[2], rotation, error);
     },
     [](const double* o, v1::Pose* pose) {
       v1::KukaAbc* abc = pose->mutable_kuka_abc();
       abc->set_a(o[0]);
       abc->set_b(o[1]);
       abc->set_c(o[2]);
     }},
    {kW, 3, "w,p,r", AngleUnit::kDegrees,
     [](const double* o, Eigen::Matrix3d* rotation, std::string* error) {
       return RotationFromFanucWpr(o[0], o[1], o[2], rotation, error);
     },
     [](const double* o, v1::Pose* pose) {
       v1::FanucWpr* wpr = pose->mutable_fanuc_wpr();
       wpr->set_w(o[0]);
       wpr->set_p(o[1]);
       wpr->set_r(o[2]);
     }},
    {kRx, 3, "rx,ry,rz", AngleUnit::kRadians,
     [](const double* o, Eigen::Matrix3d* rotation, std::string* error) {
       return RotationFromRotationVector(o[0], o[1], o[2], rotation, error);
     },
     [](const double* o, v1::Pose* pose) {
       v1::Vector3* v = pose->mutable_rotation_vector();
       v->set_x(o[0]);
       v->set_y(o[1]);
       v->set_z(o[2]);
     }},
    {kR11, 9, "r11..r33", AngleUnit::kNone,
     [](const double* o, Eigen::Matrix3d* rotation, std::string* error) {
       return RotationFromMatrix(o, rotation, error);
     },
     [](const double* o, v1::Pose* pose) {
       v1::RotationMatrix* m = pose->mutable_matrix();
       m->mutable_m()->Reserve(9);
       for (int k = 0; k < 9; ++k) m->add_m(o[k]);
     }},
}};

// ------------------------------------------------------------ the header

// What the header says about the columns, and so how each row is read.
struct Header {
  // One field a row's parse reads and checks.
  struct Read {
    int field;
    Column column;
  };

  int line = 0;
  int field_count = 0;
  // Field index of each known column, -1 when absent.
  std::array<int, kColumnCount> field_of_column;
  // The fields each row's parse checks, left to right: group, role, and in
  // a pose log the position and the orientation set. Not read: robot, tool
  // and id (taken as they are), unknown columns, the members of orientation
  // sets other than the pose's (at most partial: two complete sets are
  // refused), pose columns in a joint log and joint columns beside a pose.
  std::vector<Read> reads;
  // The pose's orientation set; null in a joint log.
  const OrientationSet* orientation = nullptr;
  // A joint log (j1..jN and no complete flange pose): the field index of
  // j1, j2, ... in order, read after the fields of reads. Empty for a pose
  // log.
  std::vector<int> joint_fields;

  bool Has(Column column) const { return field_of_column[column] >= 0; }
};

std::string ListColumns(Column first, int size, bool present,
                        const Header& header) {
  std::vector<std::string_view> names;
  for (int k = 0; k < size; ++k) {
    const Column column = static_cast<Column>(first + k);
    if (header.Has(column) == present) names.push_back(ColumnName(column));
  }
  return Join(names, ", ");
}

std::string_view CountWord(int n) {
  static constexpr std::array<std::string_view, 6> kWords = {
      "zero", "one", "two", "three", "four", "five"};
  return n < static_cast<int>(kWords.size()) ? kWords[n] : "several";
}

// The joint columns of a joint log into header->joint_fields: they must be
// j1..jN, each once.
absl::Status ResolveJointColumns(
    const std::vector<std::string_view>& joint_columns,
    const std::vector<int>& joint_column_fields, std::string_view file_name,
    Header* header) {
  const int n = static_cast<int>(joint_columns.size());
  header->joint_fields.assign(n, -1);
  for (int k = 0; k < n; ++k) {
    const std::string_view digits = joint_columns[k].substr(1);
    int number = 0;
    for (char c : digits) {
      number = number > 1000 ? number : number * 10 + (c - '0');
    }
    if (number < 1 || number > n) {
      return absl::InvalidArgumentError(
          Cat(file_name, ": header: joint column '", joint_columns[k],
              "' (field ", joint_column_fields[k] + 1, "): with ", n,
              " joint column", n == 1 ? "" : "s", " they must be j1..j", n));
    }
    if (header->joint_fields[number - 1] >= 0) {
      return absl::InvalidArgumentError(
          Cat(file_name, ": header: column 'j", number,
              "' appears twice (fields ", header->joint_fields[number - 1] + 1,
              " and ", joint_column_fields[k] + 1, "); keep one"));
    }
    header->joint_fields[number - 1] = joint_column_fields[k];
  }
  return absl::OkStatus();
}

// The pose log's orientation set: exactly one complete set, beside x, y, z.
absl::Status ResolveOrientation(std::string_view file_name, Header* header) {
  std::vector<const OrientationSet*> complete;
  std::vector<std::string> partial;
  for (const OrientationSet& set : kOrientationSets) {
    int present = 0;
    for (int k = 0; k < set.size; ++k) {
      present += header->Has(static_cast<Column>(set.first + k)) ? 1 : 0;
    }
    if (present == set.size) {
      complete.push_back(&set);
    } else if (present > 0) {
      partial.push_back(Cat(
          "(have ", ListColumns(set.first, set.size, true, *header),
          "; missing ", ListColumns(set.first, set.size, false, *header), ")"));
    }
  }
  if (!header->Has(kX) || !header->Has(kY) || !header->Has(kZ)) {
    return absl::InvalidArgumentError(
        Cat(file_name, ": header: missing position column(s) ",
            ListColumns(kX, 3, false, *header),
            " (x, y, z of the flange are required)"));
  }
  if (complete.empty()) {
    if (partial.empty()) {
      return absl::InvalidArgumentError(
          Cat(file_name,
              ": header: no orientation columns (expected one of qw,qx,qy,qz | "
              "a,b,c | w,p,r | rx,ry,rz | r11..r33)"));
    }
    return absl::InvalidArgumentError(
        Cat(file_name, ": header: no complete orientation set ",
            Join(partial, " ")));
  }
  if (complete.size() > 1) {
    std::vector<std::string_view> labels;
    for (const OrientationSet* set : complete) labels.push_back(set->label);
    const std::string last(labels.back());
    labels.pop_back();
    return absl::InvalidArgumentError(Cat(
        file_name, ": header: ", CountWord(static_cast<int>(complete.size())),
        " orientation sets (", Join(labels, ", "), " and ", last,
        "); keep one"));
  }
  header->orientation = complete.front();
  return absl::OkStatus();
}

// Whether a row's parse reads the field of column (see Header::reads).
bool IsRead(Column column, const Header& header) {
  switch (kColumns[column].kind) {
    case ColumnKind::kLabel:
      return false;
    case ColumnKind::kGroup:
    case ColumnKind::kRole:
      return true;
    case ColumnKind::kPosition:
      return header.orientation != nullptr;
    case ColumnKind::kOrientation: {
      const OrientationSet* set = header.orientation;
      return set != nullptr && column >= set->first &&
             column < set->first + set->size;
    }
  }
  return false;
}

absl::Status ParseHeader(std::string_view line, int line_number,
                         std::string_view file_name, Header* header) {
  header->line = line_number;
  header->field_of_column.fill(-1);
  std::vector<std::string_view> fields;
  text::SplitFields(line, &fields);
  header->field_count = static_cast<int>(fields.size());
  // Known column of each field, -1 for others.
  std::vector<int> column_of_field(fields.size(), -1);
  std::vector<std::string_view> joint_columns;
  std::vector<int> joint_column_fields;
  for (size_t f = 0; f < fields.size(); ++f) {
    if (IsJointColumn(fields[f])) {
      joint_columns.push_back(fields[f]);
      joint_column_fields.push_back(static_cast<int>(f));
      continue;
    }
    const int column = FindColumn(fields[f]);
    if (column < 0) continue;  // Not a column tcpcal knows: not read.
    if (header->field_of_column[column] >= 0) {
      return absl::InvalidArgumentError(
          Cat(file_name, ": header: column '", ColumnName(column),
              "' appears twice (fields ", header->field_of_column[column] + 1,
              " and ", f + 1, "); keep one"));
    }
    header->field_of_column[column] = static_cast<int>(f);
    column_of_field[f] = column;
  }

  const bool has_position =
      header->Has(kX) && header->Has(kY) && header->Has(kZ);
  bool has_complete_set = false;
  for (const OrientationSet& set : kOrientationSets) {
    bool complete = true;
    for (int k = 0; k < set.size; ++k) {
      complete = complete && header->Has(static_cast<Column>(set.first + k));
    }
    has_complete_set = has_complete_set || complete;
  }
  // A joint log: joint columns and no complete flange pose. Pose columns
  // that do not make a complete flange pose are not read.
  const bool joint_log =
      !joint_columns.empty() && (!has_complete_set || !has_position);
  absl::Status status =
      joint_log ? ResolveJointColumns(joint_columns, joint_column_fields,
                                      file_name, header)
                : ResolveOrientation(file_name, header);
  if (!status.ok()) return status;

  for (size_t f = 0; f < fields.size(); ++f) {
    const int column = column_of_field[f];
    if (column >= 0 && IsRead(static_cast<Column>(column), *header)) {
      header->reads.push_back(
          {static_cast<int>(f), static_cast<Column>(column)});
    }
  }
  return absl::OkStatus();
}

// ------------------------------------------------------------ comments

// A "# key: value" comment the reader understands, or kind kNone.
struct Directive {
  enum Kind { kNone, kLengthUnit, kAngleUnit } kind = kNone;
  std::string value;  // Lower case, trimmed.
};

Directive ParseDirective(std::string_view comment_body) {
  Directive directive;
  const size_t colon = comment_body.find_first_of(":=");
  if (colon == std::string_view::npos) return directive;
  std::string key;
  for (char c : comment_body.substr(0, colon)) {
    if (!text::IsBlank(c) && c != '_' && c != '-') {
      key.push_back(text::ToLower(c));
    }
  }
  if (key == "lengthunit") {
    directive.kind = Directive::kLengthUnit;
  } else if (key == "angleunit") {
    directive.kind = Directive::kAngleUnit;
  } else {
    return directive;
  }
  for (char c : text::Trim(comment_body.substr(colon + 1))) {
    directive.value.push_back(text::ToLower(c));
  }
  return directive;
}

// ------------------------------------------------------------ the rows

// A number field's message, or empty when it is one; name is the column.
std::string NumberError(NumberStatus status, std::string_view name,
                        std::string_view field) {
  switch (status) {
    case NumberStatus::kOk:
      return "";
    case NumberStatus::kEmpty:
      return Cat("column ", name, ": empty, expected a number");
    case NumberStatus::kNotANumber:
      return Cat("column ", name, ": '", field, "' is not a number");
    case NumberStatus::kNotFinite:
      return Cat("column ", name, ": '", field, "' is not a finite number");
  }
  return "";
}

// State of the parse after the header.
class RowParser {
 public:
  RowParser(std::string_view file_name, const Header& header,
            double mm_per_unit, double rad_per_joint_unit, ApproachLog* log)
      : file_name_(file_name),
        header_(header),
        mm_per_unit_(mm_per_unit),
        rad_per_joint_unit_(rad_per_joint_unit),
        log_(log) {}

  void ParseRow(std::string_view line, int line_number) {
    ++log_->row_count;
    text::SplitFields(line, &fields_);
    const int problem_index = ProblemOf(Field(kRobot), Field(kTool));
    std::string error;
    if (!ParsePose(line_number, problem_index, &error)) {
      AddError(problem_index, line_number, error);
    }
  }

  void Finish() {
    for (size_t p = 0; p < log_->problems.size(); ++p) {
      CheckOriginsAndJogs(static_cast<int>(p));
    }
    for (size_t p = 0; p < error_counts_.size(); ++p) {
      const int more = error_counts_[p] - kMaxErrorsPerProblem;
      if (more > 0) {
        log_->problems[p].errors.push_back(
            Cat("... and ", more, " more bad row", more == 1 ? "" : "s", " in ",
                file_name_));
      }
    }
  }

 private:
  // The trimmed field of a known column; empty when the column is absent or
  // the row too short.
  std::string_view Field(Column column) const {
    const int f = header_.field_of_column[column];
    return f >= 0 && f < static_cast<int>(fields_.size()) ? fields_[f]
                                                          : std::string_view();
  }

  // The line a pose came from (its source's "FILE:LINE").
  static int LineOf(const v1::Pose& pose) {
    const std::string& source = pose.source();
    const size_t colon = source.rfind(':');
    return colon == std::string::npos ? 0
                                      : std::atoi(source.c_str() + colon + 1);
  }

  // FANUC six-point's structure: one origin per group at most, and each
  // jog starts from its group's origin with the origin's orientation. An
  // error names the row at fault, not the good ones.
  void CheckOriginsAndJogs(int p) {
    const LogProblem& problem = log_->problems[p];
    const auto& poses = problem.problem.poses();
    std::map<int, int> origin_of_group;
    std::set<int> several_origins;  // Their jogs' origin is not known.
    for (int i = 0; i < poses.size(); ++i) {
      if (poses[i].role() != v1::POSE_ROLE_ORIGIN) continue;
      auto [it, inserted] = origin_of_group.emplace(poses[i].group(), i);
      if (!inserted) {
        several_origins.insert(poses[i].group());
        AddError(p, LineOf(poses[i]),
                 Cat("a second origin pose in group ", poses[i].group(),
                     " (the first is line ", LineOf(poses[it->second]),
                     "): a group has one origin at most; give the other "
                     "group its own group number"));
      }
    }
    const bool rotations = problem.world_from_flange_rotations.size() ==
                           static_cast<size_t>(poses.size());
    for (int i = 0; i < poses.size(); ++i) {
      const v1::Pose& jog = poses[i];
      if (jog.role() != v1::POSE_ROLE_JOG) continue;
      auto it = origin_of_group.find(jog.group());
      if (it == origin_of_group.end()) {
        AddError(p, LineOf(jog),
                 Cat("a jog row needs its group's origin pose (role origin) "
                     "to start from; group ",
                     jog.group(), " has none"));
        continue;
      }
      // Joint logs: the solver checks it.
      if (!rotations || several_origins.count(jog.group()) > 0) continue;
      const double off_deg =
          AngleBetweenDeg(problem.world_from_flange_rotations[it->second],
                          problem.world_from_flange_rotations[i]);
      if (off_deg > kJogOrientationToleranceDeg) {
        char degrees[32];
        std::snprintf(degrees, sizeof(degrees), "%.3f", off_deg);
        AddError(p, LineOf(jog),
                 Cat("the jog's orientation differs from its group's origin "
                     "pose by ",
                     degrees,
                     " deg: a jog keeps the origin's orientation (at most "
                     "0.1 deg off)"));
      }
    }
  }

  int ProblemOf(std::string_view robot, std::string_view tool) {
    if (last_problem_ >= 0) {
      const v1::Problem& last = log_->problems[last_problem_].problem;
      if (last.robot() == robot && last.tool() == tool) return last_problem_;
    }
    key_.assign(robot);
    key_.push_back('\0');  // Cannot occur in the text: NUL bytes are refused.
    key_.append(tool);
    auto [it, inserted] =
        index_.try_emplace(key_, static_cast<int>(log_->problems.size()));
    if (inserted) {
      LogProblem& added = log_->problems.emplace_back();
      added.problem.set_robot(std::string(robot));
      added.problem.set_tool(std::string(tool));
      added.problem.set_source(std::string(file_name_));
      error_counts_.push_back(0);
    }
    last_problem_ = it->second;
    return last_problem_;
  }

  void AddError(int problem_index, int line_number, std::string_view error) {
    if (++error_counts_[problem_index] > kMaxErrorsPerProblem) return;
    log_->problems[problem_index].errors.push_back(
        Cat(file_name_, ":", line_number, ": ", error));
  }

  // Checks the row's fields left to right (Header::reads) and appends the
  // pose to its problem; false with *error (without the "FILE:LINE: "
  // prefix) at the first problem.
  bool ParsePose(int line_number, int problem_index, std::string* error) {
    if (static_cast<int>(fields_.size()) != header_.field_count) {
      *error = Cat(fields_.size(), " field", fields_.size() == 1 ? "" : "s",
                   ", header has ", header_.field_count);
      return false;
    }
    std::array<double, kColumnCount> value{};
    int group = 0;
    const RoleSpec* role = &kRoles[0];
    for (const Header::Read& read : header_.reads) {
      const std::string_view field = fields_[read.field];
      switch (kColumns[read.column].kind) {
        case ColumnKind::kLabel:
          break;
        case ColumnKind::kGroup: {
          if (field.empty()) break;  // Default group 0.
          double number;
          const NumberStatus status = ParseNumber(field, &number);
          if (status != NumberStatus::kOk || number != std::floor(number) ||
              std::abs(number) > 2147483647.0) {
            *error = Cat("column group: '", field, "' is not an integer");
            return false;
          }
          group = static_cast<int>(number);
          break;
        }
        case ColumnKind::kRole:
          role = FindRole(field);
          if (role == nullptr) {
            *error =
                Cat("column role: '", field, "' \u2014 expected ", kRoleNames);
            return false;
          }
          break;
        case ColumnKind::kPosition:
        case ColumnKind::kOrientation: {
          const NumberStatus status = ParseNumber(field, &value[read.column]);
          if (status != NumberStatus::kOk) {
            *error = NumberError(status, ColumnName(read.column), field);
            return false;
          }
          break;
        }
      }
    }

    if (header_.orientation == nullptr) {
      return ParseJoints(line_number, problem_index, group, role, error);
    }

    // The orientation must be a rotation. The proto keeps the file's own
    // convention; the rotation goes beside it, so that a local solve does
    // not convert it again.
    const OrientationSet& set = *header_.orientation;
    const double* o = &value[set.first];
    Eigen::Matrix3d world_from_flange_rotation;
    if (!set.to_rotation(o, &world_from_flange_rotation, error)) return false;

    LogProblem& problem = log_->problems[problem_index];
    v1::Pose* pose = problem.problem.add_poses();
    v1::Vector3* position = pose->mutable_position();
    position->set_x(value[kX] * mm_per_unit_);
    position->set_y(value[kY] * mm_per_unit_);
    position->set_z(value[kZ] * mm_per_unit_);
    set.store(o, pose);
    problem.world_from_flange_rotations.push_back(world_from_flange_rotation);
    FinishPose(line_number, group, role, pose);
    return true;
  }

  // The rest of a row of a joint log: j1..jN into the pose's joints, in
  // radians.
  bool ParseJoints(int line_number, int problem_index, int group,
                   const RoleSpec* role, std::string* error) {
    const size_t n = header_.joint_fields.size();
    joints_.resize(n);
    for (size_t k = 0; k < n; ++k) {
      const std::string_view field = fields_[header_.joint_fields[k]];
      const NumberStatus status = ParseNumber(field, &joints_[k]);
      if (status != NumberStatus::kOk) {
        *error = NumberError(status, Cat("j", k + 1), field);
        return false;
      }
    }
    v1::Pose* pose = log_->problems[problem_index].problem.add_poses();
    google::protobuf::RepeatedField<double>* joints = pose->mutable_joints();
    joints->Reserve(static_cast<int>(n));
    for (double value : joints_) joints->Add(value * rad_per_joint_unit_);
    FinishPose(line_number, group, role, pose);
    return true;
  }

  // Group, role, id and source ("FILE:LINE") of a pose.
  void FinishPose(int line_number, int group, const RoleSpec* role,
                  v1::Pose* pose) {
    pose->set_group(group);
    pose->set_role(role->role);
    pose->set_tool_axis(role->tool_axis);
    pose->set_tool_plane(role->tool_plane);
    const std::string_view id = Field(kId);
    if (!id.empty()) pose->set_id(std::string(id));
    char number[16];
    const auto [end, ec] =
        std::to_chars(number, number + sizeof(number), line_number);
    (void)ec;  // 16 bytes always hold an int.
    std::string* source = pose->mutable_source();
    source->reserve(file_name_.size() + 1 + (end - number));
    source->assign(file_name_.data(), file_name_.size());
    source->push_back(':');
    source->append(number, end);
  }

  const std::string_view file_name_;
  const Header& header_;
  const double mm_per_unit_;
  // Joint values are stored in radians.
  const double rad_per_joint_unit_;
  ApproachLog* const log_;
  std::vector<std::string_view> fields_;
  std::vector<double> joints_;
  std::unordered_map<std::string, int> index_;
  std::string key_;
  int last_problem_ = -1;
  // Row errors per problem, including those not kept.
  std::vector<int> error_counts_;
};

// ------------------------------------------------------------ the stream

// The whole-file part of the parse, fed the text in pieces that each end at
// a line end (or at the end of the file), so that a file can be read through
// a small buffer.
class LogParser {
 public:
  explicit LogParser(std::string_view file_name) : file_name_(file_name) {}

  void Feed(std::string_view text) {
    if (!text_refusal_.ok() || text.empty()) return;
    // Text first: a file that is not text is refused as such even when an
    // earlier line already refused it for another reason.
    bool is_nul = false;
    const size_t bad_byte = text::FirstNonTextByte(text, &is_nul);
    if (bad_byte != std::string_view::npos) {
      text_refusal_ = absl::InvalidArgumentError(
          Cat(file_name_, ": not a text CSV file (",
              is_nul ? "NUL byte" : "invalid UTF-8", " at byte ",
              bytes_fed_ + bad_byte, ", line ",
              lines_fed_ + text::LineOfOffset(text, bad_byte), ")"));
      return;
    }
    const size_t size = text.size();
    if (!refusal_.ok()) {
      bytes_fed_ += size;
      return;
    }
    // A UTF-8 byte order mark (spreadsheet exports) is not part of the
    // header.
    if (bytes_fed_ == 0 && text.substr(0, 3) == "\xEF\xBB\xBF") {
      text.remove_prefix(3);
    }
    text::LineReader lines(text);
    std::string_view line;
    while (lines.Next(&line)) {
      refusal_ = ParseLine(line, lines_fed_ + lines.line_number());
      if (!refusal_.ok()) break;
    }
    lines_fed_ += lines.line_number();
    bytes_fed_ += size;
  }

  absl::StatusOr<ApproachLog> Finish() {
    if (!text_refusal_.ok()) return text_refusal_;
    if (!refusal_.ok()) return refusal_;
    if (rows_ == nullptr) {
      return absl::InvalidArgumentError(Cat(file_name_, ": no header line"));
    }
    if (log_.row_count == 0) {
      return absl::InvalidArgumentError(Cat(
          file_name_, ": no poses after the header (line ", header_.line, ")"));
    }
    rows_->Finish();
    rows_.reset();
    return std::move(log_);
  }

 private:
  absl::Status ParseLine(std::string_view line, int line_number) {
    const std::string_view trimmed = text::Trim(line);
    if (trimmed.empty()) return absl::OkStatus();
    if (trimmed.front() == '#') {
      return ParseComment(trimmed.substr(1), line_number);
    }
    if (rows_ == nullptr) return ParseHeaderLine(line, line_number);
    if (!text::IsEmptyRow(line)) rows_->ParseRow(line, line_number);
    return absl::OkStatus();
  }

  absl::Status ParseComment(std::string_view body, int line_number) {
    const Directive directive = ParseDirective(body);
    if (directive.kind == Directive::kNone) return absl::OkStatus();
    const std::string_view what =
        directive.kind == Directive::kLengthUnit ? "length unit" : "angle unit";
    if (rows_ != nullptr) {
      return absl::InvalidArgumentError(Cat(
          file_name_, ":", line_number, ": the '", what,
          "' comment must come before the header (line ", header_.line, ")"));
    }
    const bool is_length = directive.kind == Directive::kLengthUnit;
    if (is_length ? directive.value != "mm" && directive.value != "m"
                  : directive.value != "deg" && directive.value != "rad") {
      return absl::InvalidArgumentError(Cat(
          file_name_, ":", line_number, ": ", what, " '", directive.value,
          "' is not known (use ", is_length ? "mm or m" : "deg or rad", ")"));
    }
    std::string& unit = is_length ? length_unit_ : angle_unit_;
    int& unit_line = is_length ? length_unit_line_ : angle_unit_line_;
    if (unit_line > 0 && directive.value != unit) {
      return absl::InvalidArgumentError(
          Cat(file_name_, ":", line_number, ": ", what, " '", directive.value,
              "' contradicts '", unit, "' on line ", unit_line));
    }
    unit = directive.value;
    unit_line = line_number;
    return absl::OkStatus();
  }

  absl::Status ParseHeaderLine(std::string_view line, int line_number) {
    if (absl::Status status =
            ParseHeader(line, line_number, file_name_, &header_);
        !status.ok()) {
      return status;
    }
    log_.joint_angles_in_rad = angle_unit_ == "rad";
    log_.joint_count = static_cast<int>(header_.joint_fields.size());
    // The angle unit comment is for joint columns; an Euler or rotation
    // vector set has its unit fixed by the format, and a contradicting
    // comment means the file was not written the way it will be read.
    const AngleUnit fixed_unit = header_.orientation != nullptr
                                     ? header_.orientation->angle_unit
                                     : AngleUnit::kNone;
    if (angle_unit_line_ > 0 && fixed_unit != AngleUnit::kNone &&
        (fixed_unit == AngleUnit::kRadians) != log_.joint_angles_in_rad) {
      return absl::InvalidArgumentError(
          Cat(file_name_, ":", angle_unit_line_, ": angle unit '", angle_unit_,
              "', but ", header_.orientation->label, " are always in ",
              fixed_unit == AngleUnit::kRadians ? "radians" : "degrees",
              " (the angle unit comment is for joint columns)"));
    }
    const double mm_per_unit = length_unit_ == "m" ? 1000.0 : 1.0;
    const double rad_per_joint_unit =
        log_.joint_angles_in_rad ? 1.0 : M_PI / 180.0;
    rows_ = std::make_unique<RowParser>(file_name_, header_, mm_per_unit,
                                        rad_per_joint_unit, &log_);
    return absl::OkStatus();
  }

  const std::string_view file_name_;
  // Bytes and lines fed so far.
  size_t bytes_fed_ = 0;
  int lines_fed_ = 0;
  // The file is not text; wins over refusal_.
  absl::Status text_refusal_;
  // Any other reason to refuse the whole file; nothing more is parsed.
  absl::Status refusal_;
  std::string length_unit_ = "mm";
  int length_unit_line_ = 0;
  std::string angle_unit_;
  int angle_unit_line_ = 0;
  Header header_;
  ApproachLog log_;
  // Set once the header is read.
  std::unique_ptr<RowParser> rows_;
};

}  // namespace

absl::StatusOr<ApproachLog> ParseApproachLog(std::string_view text,
                                             std::string_view file_name) {
  LogParser parser(file_name);
  parser.Feed(text);
  return parser.Finish();
}

absl::StatusOr<ApproachLog> ReadApproachLog(const std::string& path) {
  auto read_error = [&path](int error_number) {
    return absl::Status(
        absl::ErrnoToStatusCode(error_number),
        Cat("cannot read ", path, ": ", std::strerror(error_number)));
  };
  const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return read_error(errno);
  // The file goes through one small buffer that stays in the cache, parsed a
  // piece of whole lines at a time, rather than into one buffer of its size.
  LogParser parser(path);
  std::string buffer(kReadBufferBytes, '\0');
  size_t filled = 0;  // Bytes in the buffer not yet fed: a partial line.
  int error_number = 0;
  while (true) {
    // A line longer than the buffer.
    if (filled == buffer.size()) buffer.resize(2 * buffer.size());
    const ssize_t n = read(fd, buffer.data() + filled, buffer.size() - filled);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) error_number = errno;
    if (n <= 0) break;
    filled += static_cast<size_t>(n);
    const size_t complete = text::CompleteLinesLength(buffer.data(), filled);
    if (complete == 0) continue;
    parser.Feed(std::string_view(buffer.data(), complete));
    std::memmove(buffer.data(), buffer.data() + complete, filled - complete);
    filled -= complete;
  }
  close(fd);
  if (error_number != 0) return read_error(error_number);
  parser.Feed(std::string_view(buffer.data(), filled));  // The last line.
  return parser.Finish();
}

}  // namespace tcpcal
