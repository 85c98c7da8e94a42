#include "solver/internal/model.h"

#include <map>
#include <utility>

#include "solver/internal/base_tool.h"
#include "solver/internal/direct_input.h"
#include "solver/internal/pairwise_model.h"
#include "solver/internal/pivot_model.h"
#include "solver/internal/validation.h"
#include "solver/rotation.h"

namespace tcpcal::internal {
namespace {

// A jog keeps its origin's orientation; a row further off than this was
// not recorded as a jog.
constexpr double kJogOrientationToleranceDeg = 0.1;

bool ValidAxis(int axis) { return axis >= 0 && axis <= 2; }

// An orientation row's kind, axes and offsets; false with *error for a
// malformed one.
bool LayOutOrientationRow(const FlangePose& pose, size_t i, ModelData* data,
                          ModelRow* row, std::string* error) {
  if (!ValidAxis(pose.tool_axis) ||
      (pose.axis_sign != 1 && pose.axis_sign != -1)) {
    *error = Printf(
        "pose %zu (%s): its tool axis must be x, y or z with a sign + or -", i,
        RoleName(pose).c_str());
    return false;
  }
  row->tool_axis = pose.tool_axis;
  row->axis_sign = pose.axis_sign;
  row->offset = data->offset_count;
  if (pose.role == PoseRole::kPlane) {
    if (!ValidAxis(pose.plane_normal_axis) ||
        pose.plane_normal_axis == pose.tool_axis) {
      *error = Printf(
          "pose %zu (%s): a plane row names a tool plane (xy, xz or yz) and "
          "a side along one of its two axes",
          i, RoleName(pose).c_str());
      return false;
    }
    row->kind = RowKind::kPlane;
    row->other_axis = 3 - pose.tool_axis - pose.plane_normal_axis;
    data->offset_count += 2;
  } else {
    row->kind = pose.role == PoseRole::kAxis ? RowKind::kAxis : RowKind::kJog;
    data->offset_count += 1;
  }
  data->has_frame = true;
  return true;
}

// Each jog row's origin: its group's one origin pose, with its orientation.
bool LinkJogsToOrigins(const Problem& problem, ModelData* data,
                       std::string* error) {
  std::map<int, size_t> origin_of_group;
  for (size_t i = 0; i < problem.poses.size(); ++i) {
    const FlangePose& pose = problem.poses[i];
    if (pose.role != PoseRole::kOrigin) continue;
    auto [it, inserted] = origin_of_group.emplace(pose.group, i);
    if (!inserted) {
      *error = Printf(
          "poses %zu and %zu are both the origin of group %d: a group has "
          "one origin pose at most (its jogs start there)",
          it->second, i, pose.group);
      return false;
    }
  }
  for (size_t i = 0; i < problem.poses.size(); ++i) {
    const FlangePose& pose = problem.poses[i];
    if (pose.role != PoseRole::kJog) continue;
    auto it = origin_of_group.find(pose.group);
    if (it == origin_of_group.end()) {
      *error = Printf(
          "pose %zu (%s) of group %d has no origin pose to start from: a "
          "jog needs its group's origin (role origin)",
          i, RoleName(pose).c_str(), pose.group);
      return false;
    }
    const double off_deg =
        AngleBetweenDeg(problem.poses[it->second].world_from_flange_rotation,
                        pose.world_from_flange_rotation);
    if (off_deg > kJogOrientationToleranceDeg) {
      *error = Printf(
          "pose %zu (%s): its orientation differs from its origin's (pose "
          "%zu) by %.3f deg; a jog keeps the origin's orientation (at most "
          "%.1f deg off)",
          i, RoleName(pose).c_str(), it->second, off_deg,
          kJogOrientationToleranceDeg);
      return false;
    }
    data->rows[i].origin_row = static_cast<int>(it->second);
  }
  return true;
}

// The rows in pose order, one pin per approach group (in order of first
// appearance) except for known-pin rows.
bool LayOutRows(const Problem& problem, ModelData* data, std::string* error) {
  const bool known_pin = problem.method == Method::kDirectMeasured;
  std::map<int, int> pin_of_group;
  data->rows.reserve(problem.poses.size());
  bool any_reference = false;
  for (size_t i = 0; i < problem.poses.size(); ++i) {
    const FlangePose& pose = problem.poses[i];
    ModelRow row;
    row.rotation = pose.world_from_flange_rotation;
    row.position = pose.flange_in_world;
    if (pose.role == PoseRole::kReference) {
      any_reference = true;
      if (problem.method != Method::kBaseTool) {
        *error = Printf(
            "pose %zu is a reference-tool pose: it needs the base-tool "
            "method and the reference tool's TCP",
            i);
        return false;
      }
      row.kind = RowKind::kReference;
    } else if (pose.role == PoseRole::kAxis || pose.role == PoseRole::kPlane ||
               pose.role == PoseRole::kJog) {
      if (known_pin) {
        *error = Printf(
            "pose %zu (%s) teaches the tool's orientation: the direct "
            "(measured pin) method takes tool poses only; use the "
            "multi-approach or base-tool method",
            i, RoleName(pose).c_str());
        return false;
      }
      if (!LayOutOrientationRow(pose, i, data, &row, error)) return false;
    } else {
      row.kind = known_pin ? RowKind::kKnownPin : RowKind::kTool;
    }
    if (row.kind != RowKind::kKnownPin) {
      auto it = pin_of_group.find(pose.group);
      if (it == pin_of_group.end()) {
        it = pin_of_group.emplace(pose.group, data->pin_count).first;
        data->pin_group.push_back(pose.group);
        ++data->pin_count;
      }
      row.pin = it->second;
    }
    data->rows.push_back(row);
  }
  if (problem.method == Method::kBaseTool && !any_reference) {
    *error =
        "the base-tool method needs poses of the reference tool "
        "(role reference)";
    return false;
  }
  return LinkJogsToOrigins(problem, data, error);
}

}  // namespace

std::unique_ptr<Model> MakeModel(const Problem& problem,
                                 const SolveOptions& options,
                                 std::string* error) {
  ModelData data;
  if (problem.method == Method::kDirectMeasured &&
      !TakeMeasuredPin(problem, &data, error)) {
    return nullptr;
  }
  if (problem.method == Method::kBaseTool &&
      !TakeReferenceTool(problem, &data, error)) {
    return nullptr;
  }
  if (!TakeCadPrior(problem, &data, error)) return nullptr;
  if (!TakeCadFramePrior(problem, &data, error)) return nullptr;
  if (!LayOutRows(problem, &data, error)) return nullptr;
  data.free_spin = problem.free_spin;
  if (options.formulation == Formulation::kPairwise && data.has_frame) {
    for (size_t i = 0; i < problem.poses.size(); ++i) {
      if (IsOrientationRow(data.rows[i].kind)) {
        *error = Printf(
            "pose %zu (%s) teaches the tool's orientation: the pairwise "
            "formulation takes approach rows only; use the pivot "
            "formulation for the tool frame",
            i, RoleName(problem.poses[i]).c_str());
        return nullptr;
      }
    }
  }
  if (options.formulation == Formulation::kPairwise) {
    if (problem.method != Method::kMultiApproach) {
      *error = std::string(
                   "the pairwise formulation applies to the "
                   "multi-approach method only, not ") +
               ToString(problem.method);
      return nullptr;
    }
    std::vector<RowPair> pairs = MakePairs(data);
    // With one pose per group there is no pair to form: the pivot model
    // then stands in (its pins absorb every pose, and it says so).
    if (!pairs.empty()) {
      return std::make_unique<PairwiseModel>(std::move(data), std::move(pairs));
    }
  }
  return std::make_unique<PivotModel>(std::move(data));
}

std::unique_ptr<Model> TouchRowsModel(const ModelData& full,
                                      std::vector<int>* rows) {
  ModelData touch = full;
  touch.rows.clear();
  touch.has_frame = false;
  touch.offset_count = 0;
  rows->clear();
  for (size_t i = 0; i < full.rows.size(); ++i) {
    if (IsOrientationRow(full.rows[i].kind)) continue;
    rows->push_back(static_cast<int>(i));
    touch.rows.push_back(full.rows[i]);
  }
  return std::make_unique<PivotModel>(std::move(touch));
}

Eigen::Vector3d RowResidual(const ModelData& data, int row_index,
                            const Eigen::Vector3d& tcp,
                            const std::vector<Eigen::Vector3d>& pins) {
  const ModelRow& row = data.rows[row_index];
  switch (row.kind) {
    case RowKind::kTool:
      return ToolRowResidual(row, tcp, pins);
    case RowKind::kReference:
      return ReferenceRowResidual(row, data.reference_tcp, pins);
    case RowKind::kKnownPin:
      return KnownPinRowResidual(row, tcp, data.known_pin_in_world);
    case RowKind::kAxis:
    case RowKind::kPlane:
    case RowKind::kJog:
      // Orientation rows need the rotation: frame_rows.h has them. The
      // closed-form stages run on the touch rows alone (TouchRowsModel).
      break;
  }
  return Eigen::Vector3d::Zero();
}

void ResidualNorms(const ModelData& data, const Eigen::Vector3d& tcp,
                   const std::vector<Eigen::Vector3d>& pins,
                   std::vector<double>* norms) {
  norms->resize(data.rows.size());
  for (size_t i = 0; i < data.rows.size(); ++i) {
    (*norms)[i] = RowResidual(data, i, tcp, pins).norm();
  }
}

}  // namespace tcpcal::internal
