// Internal: the paper's pairwise formulation, kept to compare against the
// pivot model (Formulation::kPairwise; multi-approach problems only).
//
// Two tool poses i, j of one group touch the same pin, so the difference of
// their tip misses (pivot_model.h) has no pin in it:
//
//     d_ij = e_j - e_i = (R_j - R_i) t + (p_j - p_i),
//
// i.e. (A_j - A_i) [t; 1] = 0, the seed's eq. 7. The loss acts on each pair's
// |d_ij|^2; a pair's difference of two touch errors spreads sqrt(2) times as
// much as one, and so does its loss scale. Pairs: every pair of a group of up
// to kAllPairsMaxPoses poses, else each pose with its successor and with the
// pose half a group ahead (O(poses) pairs).
//
// Closed form for fixed pair weights w_k, D_k = R_j - R_i:
//
//     (sum_k w_k D_k^T D_k) t = -sum_k w_k D_k^T (p_j - p_i).
//
// The pins are not unknowns: each is reported as the mean tip position
// R_i t + p_i of its group's (inlier) poses, without a covariance.
//
// Noise. The pairs share poses, so their errors correlate: pose i's touch
// error moves the right-hand side by T_i eps_i, T_i = sum over the pairs k
// that contain i of -w_k D_k^T (as j) or +w_k D_k^T (as i), and
// B = sum_i T_i T_i^T (linear_model.h).
#ifndef TCPCAL_SOLVER_INTERNAL_PAIRWISE_MODEL_H_
#define TCPCAL_SOLVER_INTERNAL_PAIRWISE_MODEL_H_

#include <ceres/autodiff_cost_function.h>
#include <ceres/cost_function.h>

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "solver/internal/linear_model.h"
#include "solver/internal/model.h"

namespace tcpcal::internal {

// Above this many poses in a group the pairwise form pairs each pose with
// its successor and with the pose half a group ahead, not with every pose.
inline constexpr int kAllPairsMaxPoses = 32;

// Ceres residual of a pair of tool poses i, j of one group:
// d = (R_j - R_i) t + (p_j - p_i), parameter t; 3 residuals, mm, world frame.
struct PairwiseResidual {
  PairwiseResidual(const Eigen::Matrix3d& rotation_difference,
                   const Eigen::Vector3d& position_difference)
      : rotation_difference(rotation_difference),
        position_difference(position_difference) {}

  template <typename T>
  bool operator()(const T* tcp_in_flange, T* residual) const {
    for (int r = 0; r < 3; ++r) {
      residual[r] = rotation_difference(r, 0) * tcp_in_flange[0] +
                    rotation_difference(r, 1) * tcp_in_flange[1] +
                    rotation_difference(r, 2) * tcp_in_flange[2] +
                    position_difference[r];
    }
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Matrix3d& d_rotation,
                                     const Eigen::Vector3d& d_position) {
    return new ceres::AutoDiffCostFunction<PairwiseResidual, 3, 3>(
        new PairwiseResidual(d_rotation, d_position));
  }

  const Eigen::Matrix3d rotation_difference;
  const Eigen::Vector3d position_difference;
};

// Two tool rows of one group: d = (R_j - R_i) t + (p_j - p_i).
struct RowPair {
  int i = 0;
  int j = 0;
};

// The pairs of each group's tool rows, as above, group by group in pose
// order. Empty when every group has one pose.
std::vector<RowPair> MakePairs(const ModelData& data);

// The pairwise formulation over tool rows (no reference or known-pin rows).
class PairwiseModel final : public Model {
 public:
  // pairs: MakePairs(data), not empty.
  PairwiseModel(ModelData data, std::vector<RowPair> pairs)
      : Model(std::move(data)), pairs_(std::move(pairs)) {}

  const std::vector<RowPair>& pairs() const { return pairs_; }

  int TermCount() const override { return static_cast<int>(pairs_.size()); }
  double TermScaleRatio() const override;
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

 private:
  // The weighted mean tip position of each group's rows (pose_weights per
  // row; empty: all 1).
  void MeanTips(const Eigen::Vector3d& tcp,
                const std::vector<double>& pose_weights,
                std::vector<Eigen::Vector3d>* pins) const;

  const std::vector<RowPair> pairs_;
};

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_PAIRWISE_MODEL_H_
