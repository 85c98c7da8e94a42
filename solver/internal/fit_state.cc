#include "solver/internal/fit_state.h"

#include <Eigen/Geometry>
#include <string>

#include "solver/internal/observability.h"
#include "solver/internal/validation.h"

namespace tcpcal::internal {

bool PrepareFit(const Problem& problem, const SolveOptions& options,
                FitState* fit, SolveResult* result) {
  if (problem.poses.empty()) {
    Refuse("no poses", result);
    return false;
  }
  std::string error;
  for (size_t i = 0; i < problem.poses.size(); ++i) {
    if (!ValidatePose(problem.poses[i], &error)) {
      Refuse(Printf("pose %zu ", i) + error, result);
      return false;
    }
  }
  fit->model = MakeModel(problem, options, &error);
  if (fit->model == nullptr) {
    Refuse(error, result);
    return false;
  }
  const std::vector<ModelRow>& rows = fit->model->data().rows;
  fit->pose_count = static_cast<int>(rows.size());
  std::vector<Eigen::Quaterniond> tool_orientations;
  tool_orientations.reserve(rows.size());
  for (const ModelRow& row : rows) {
    if (row.kind != RowKind::kReference) {
      tool_orientations.emplace_back(row.rotation);
    }
  }
  if (tool_orientations.empty()) {
    Refuse("no poses of the tool to calibrate", result);
    return false;
  }
  result->max_orientation_spread_deg = OrientationSpreadDeg(tool_orientations);
  fit->tool_poses = static_cast<int>(tool_orientations.size());
  return true;
}

}  // namespace tcpcal::internal
