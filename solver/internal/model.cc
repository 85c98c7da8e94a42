#include "solver/internal/model.h"

#include <map>
#include <utility>

#include "solver/internal/base_tool.h"
#include "solver/internal/direct_input.h"
#include "solver/internal/pairwise_model.h"
#include "solver/internal/pivot_model.h"
#include "solver/internal/validation.h"

namespace tcpcal::internal {
namespace {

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
  return true;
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
  if (!LayOutRows(problem, &data, error)) return nullptr;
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
