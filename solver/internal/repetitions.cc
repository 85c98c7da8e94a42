#include "solver/internal/repetitions.h"

#include <cmath>
#include <memory>
#include <vector>

#include "solver/internal/observability.h"

namespace tcpcal::internal {

void SolveGroupsAlone(const SolveOptions& options, const FitState& fit,
                      SolveResult* result) {
  const ModelData& data = fit.model->data();
  if (data.pin_count < 2) return;
  std::vector<Eigen::Vector3d> observable_tcps;
  for (int g = 0; g < data.pin_count; ++g) {
    const std::unique_ptr<Model> alone = fit.model->GroupAlone(g, fit.outlier);
    if (alone == nullptr) return;
    GroupResult group;
    group.group = data.pin_group[g];
    group.pose_count = static_cast<int>(alone->data().rows.size());
    const ReducedSystem system = alone->ReducedSystemAt({});
    group.observable = Analyse(system.information, alone->InformationScale({}),
                               options.rank_tolerance)
                           .unobservable.empty();
    if (group.observable) {
      group.tcp_in_flange =
          SolveTcp(alone->data(), system, 0.0, options.rank_tolerance);
      observable_tcps.push_back(group.tcp_in_flange);
    }
    result->group_results.push_back(group);
  }
  if (observable_tcps.size() >= 2) {
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& t : observable_tcps) mean += t;
    mean /= observable_tcps.size();
    double spread = 0.0;
    for (const Eigen::Vector3d& t : observable_tcps) {
      spread += (t - mean).squaredNorm();
    }
    result->group_spread_mm = std::sqrt(spread / observable_tcps.size());
  }
}

}  // namespace tcpcal::internal
