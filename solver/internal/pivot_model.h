// Internal: the pivot model, the default formulation (DESIGN.md).
//
// Every tool pose i of approach group g touches that group's pin:
//
//     e_i = R_i t + p_i - q_g      (mm, world frame; t in the flange frame)
//
// The loss acts on each row's |e_i|^2: one residual term per row, so that a
// mis-touch is down-weighted as a whole. Reference rows (base_tool.h) and
// known-pin rows (direct_input.h) are rows of this model too.
//
// Closed form for fixed weights w_i. At a given t the pins are the weighted
// means q_g = (S_g t + c_g) / W_g, with W_g = sum w_i, S_g = sum w_i R_i and
// c_g = sum w_i p_i over the group's rows. Substituting them leaves
//
//     (sum_i w_i I - sum_g S_g^T S_g / W_g) t
//         = -sum_i w_i R_i^T p_i + sum_g S_g^T c_g / W_g,
//
// which is the stacked system [R_i -E_g] [t; q] = -p_i with the pins
// eliminated (its Schur complement), built in O(poses).
//
// Noise. A touch error eps_i on row i moves the right-hand side by
// -w_i K_i^T eps_i with K_i = R_i - S_g / W_g (the row's rotation less its
// group's mean), so B = sum_i w_i^2 K_i^T K_i (linear_model.h). A pin's
// covariance is sigma^2 / W_g I + A C_t A^T with A = S_g / W_g.
#ifndef TCPCAL_SOLVER_INTERNAL_PIVOT_MODEL_H_
#define TCPCAL_SOLVER_INTERNAL_PIVOT_MODEL_H_

#include <ceres/autodiff_cost_function.h>
#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "solver/internal/linear_model.h"
#include "solver/internal/model.h"

namespace tcpcal::internal {

// Ceres residual of a tool row: e = R t + p - q, parameters t
// (tcp_in_flange) and q (pin_in_world); 3 residuals, mm, world frame.
struct PivotResidual {
  PivotResidual(const Eigen::Matrix3d& world_from_flange_rotation,
                const Eigen::Vector3d& flange_in_world)
      : rotation(world_from_flange_rotation), position(flange_in_world) {}

  template <typename T>
  bool operator()(const T* tcp_in_flange, const T* pin_in_world,
                  T* residual) const {
    for (int r = 0; r < 3; ++r) {
      residual[r] = rotation(r, 0) * tcp_in_flange[0] +
                    rotation(r, 1) * tcp_in_flange[1] +
                    rotation(r, 2) * tcp_in_flange[2] + position[r] -
                    pin_in_world[r];
    }
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Matrix3d& rotation,
                                     const Eigen::Vector3d& position) {
    return new ceres::AutoDiffCostFunction<PivotResidual, 3, 3, 3>(
        new PivotResidual(rotation, position));
  }

  const Eigen::Matrix3d rotation;
  const Eigen::Vector3d position;
};

// A tool row's tip miss.
inline Eigen::Vector3d ToolRowResidual(
    const ModelRow& row, const Eigen::Vector3d& tcp,
    const std::vector<Eigen::Vector3d>& pins) {
  return row.rotation * tcp + row.position - pins[row.pin];
}

// A tool row's part of the reduced system: its weight on t and on its pin.
inline void AddToolRow(const ModelRow& row, double w, double* tcp_weight,
                       ReducedSystem* system) {
  *tcp_weight += w;
  system->rhs.noalias() -= w * row.rotation.transpose() * row.position;
  system->pin_weight[row.pin] += w;
  system->pin_rotation_sum[row.pin] += w * row.rotation;
  system->pin_offset_sum[row.pin] += w * row.position;
}

// The pivot model over all row kinds.
class PivotModel final : public Model {
 public:
  explicit PivotModel(ModelData data) : Model(std::move(data)) {}

  int TermCount() const override {
    return static_cast<int>(data().rows.size());
  }
  double TermScaleRatio() const override { return 1.0; }
  void TermNorms(const Eigen::Vector3d& tcp,
                 const std::vector<double>& row_norms,
                 std::vector<double>* norms) const override;
  void ExcludedTerms(const std::vector<bool>& excluded_rows,
                     std::vector<bool>* excluded_terms) const override;
  void BuildReducedSystem(const std::vector<double>& weights,
                          ReducedSystem* system) const override;
  double InformationScale(const std::vector<double>& weights) const override;
  void PinsAt(const ReducedSystem& system, const Eigen::Vector3d& tcp,
              std::vector<Eigen::Vector3d>* pins) const override;
  bool PinsFromInliers(const Eigen::Vector3d& tcp,
                       const std::vector<bool>& outlier,
                       std::vector<Eigen::Vector3d>* pins) const override;
  void AddResidualBlocks(const std::vector<bool>& excluded_rows,
                         ceres::LossFunction* loss,
                         const ParameterBlocks& parameters,
                         ceres::Problem* problem) const override;
  Eigen::Matrix3d TcpCovariance(const ReducedSystem& system,
                                const std::vector<double>& weights,
                                double sigma_mm,
                                double sigma_prior_mm) const override;
  Eigen::Matrix3d PinCovariance(const ReducedSystem& system, int pin,
                                const Eigen::Matrix3d& tcp_covariance,
                                double sigma_mm) const override;
  std::unique_ptr<Model> GroupAlone(
      int pin, const std::vector<bool>& outlier) const override;
};

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_PIVOT_MODEL_H_
