#include "solver/internal/pairwise_model.h"

#include <ceres/problem.h>

#include <cmath>

namespace tcpcal::internal {
namespace {

double WeightAt(const std::vector<double>& weights, size_t i) {
  return weights.empty() ? 1.0 : weights[i];
}

// Each pin's tool rows, in pose order.
std::vector<std::vector<int>> RowsOfPin(const ModelData& data) {
  std::vector<std::vector<int>> rows_of_pin(data.pin_count);
  for (size_t i = 0; i < data.rows.size(); ++i) {
    const ModelRow& row = data.rows[i];
    if (row.kind == RowKind::kTool) {
      rows_of_pin[row.pin].push_back(static_cast<int>(i));
    }
  }
  return rows_of_pin;
}

}  // namespace

std::vector<RowPair> MakePairs(const ModelData& data) {
  std::vector<RowPair> pairs;
  for (const std::vector<int>& rows : RowsOfPin(data)) {
    const int n = static_cast<int>(rows.size());
    if (n <= kAllPairsMaxPoses) {
      for (int a = 0; a < n; ++a) {
        for (int b = a + 1; b < n; ++b) pairs.push_back({rows[a], rows[b]});
      }
    } else {
      const int half = n / 2;
      for (int a = 0; a + 1 < n; ++a) pairs.push_back({rows[a], rows[a + 1]});
      for (int a = 0; a + half < n; ++a) {
        if (half > 1) pairs.push_back({rows[a], rows[a + half]});
      }
    }
  }
  return pairs;
}

double PairwiseModel::TermScaleRatio() const { return std::sqrt(2.0); }

void PairwiseModel::TermNorms(const Eigen::Vector3d& tcp,
                              const std::vector<double>& /*row_norms*/,
                              std::vector<double>* norms) const {
  const std::vector<ModelRow>& rows = data().rows;
  norms->resize(pairs_.size());
  for (size_t k = 0; k < pairs_.size(); ++k) {
    const ModelRow& a = rows[pairs_[k].i];
    const ModelRow& b = rows[pairs_[k].j];
    (*norms)[k] =
        ((b.rotation - a.rotation) * tcp + b.position - a.position).norm();
  }
}

void PairwiseModel::ExcludedTerms(const std::vector<bool>& excluded_rows,
                                  std::vector<bool>* excluded_terms) const {
  excluded_terms->resize(pairs_.size());
  for (size_t k = 0; k < pairs_.size(); ++k) {
    (*excluded_terms)[k] =
        excluded_rows[pairs_[k].i] || excluded_rows[pairs_[k].j];
  }
}

void PairwiseModel::BuildReducedSystem(const std::vector<double>& weights,
                                       ReducedSystem* out) const {
  ReducedSystem& system = *out;
  system.information.setZero();
  system.rhs.setZero();
  system.pin_weight.clear();
  system.pin_rotation_sum.clear();
  system.pin_offset_sum.clear();
  system.pin_reference_rotation_sum.clear();
  const std::vector<ModelRow>& rows = data().rows;
  for (size_t k = 0; k < pairs_.size(); ++k) {
    const ModelRow& a = rows[pairs_[k].i];
    const ModelRow& b = rows[pairs_[k].j];
    const double w = WeightAt(weights, k);
    const Eigen::Matrix3d d = b.rotation - a.rotation;
    system.information.noalias() += w * d.transpose() * d;
    system.rhs.noalias() -= w * d.transpose() * (b.position - a.position);
  }
}

// A pair's (R_j - R_i)^T (R_j - R_i) is up to 4 I: twice the pair's weight.
double PairwiseModel::InformationScale(
    const std::vector<double>& weights) const {
  double total = 0.0;
  for (size_t k = 0; k < pairs_.size(); ++k) {
    total += 2.0 * (weights.empty() ? 1.0 : weights[k]);
  }
  return total;
}

void PairwiseModel::PinsAt(const ReducedSystem& /*system*/,
                           const Eigen::Vector3d& tcp,
                           std::vector<Eigen::Vector3d>* pins) const {
  MeanTips(tcp, {}, pins);
}

bool PairwiseModel::PinsFromInliers(const Eigen::Vector3d& tcp,
                                    const std::vector<bool>& outlier,
                                    std::vector<Eigen::Vector3d>* pins) const {
  std::vector<double> pose_weights(outlier.size());
  for (size_t i = 0; i < outlier.size(); ++i) pose_weights[i] = !outlier[i];
  MeanTips(tcp, pose_weights, pins);
  return true;
}

void PairwiseModel::MeanTips(const Eigen::Vector3d& tcp,
                             const std::vector<double>& pose_weights,
                             std::vector<Eigen::Vector3d>* out) const {
  const ModelData& d = data();
  std::vector<Eigen::Vector3d>& pins = *out;
  pins.assign(d.pin_count, Eigen::Vector3d::Zero());
  std::vector<double> total(d.pin_count, 0.0);
  for (size_t i = 0; i < d.rows.size(); ++i) {
    const ModelRow& row = d.rows[i];
    const double w = WeightAt(pose_weights, i);
    pins[row.pin] += w * (row.rotation * tcp + row.position);
    total[row.pin] += w;
  }
  for (int g = 0; g < d.pin_count; ++g) {
    if (total[g] > 0.0) pins[g] /= total[g];
  }
}

void PairwiseModel::AddResidualBlocks(const std::vector<bool>& excluded_rows,
                                      ceres::LossFunction* loss,
                                      const ParameterBlocks& parameters,
                                      ceres::Problem* problem) const {
  const std::vector<ModelRow>& rows = data().rows;
  for (const RowPair& pair : pairs_) {
    if (excluded_rows[pair.i] || excluded_rows[pair.j]) continue;
    const ModelRow& a = rows[pair.i];
    const ModelRow& b = rows[pair.j];
    problem->AddResidualBlock(PairwiseResidual::Create(b.rotation - a.rotation,
                                                       b.position - a.position),
                              loss, parameters.tcp_in_flange);
  }
}

Eigen::Matrix3d PairwiseModel::TcpCovariance(const ReducedSystem& system,
                                             const std::vector<double>& weights,
                                             double sigma_mm,
                                             double sigma_prior_mm) const {
  const ModelData& d = data();
  const Eigen::Matrix3d h_inverse =
      InverseTotalInformation(d, system, sigma_prior_mm);
  // B = sum_i T_i T_i^T, T_i pose i's sensitivity through its pairs.
  Eigen::Matrix3d b = Eigen::Matrix3d::Zero();
  std::vector<Eigen::Matrix3d> per_pose(d.rows.size(), Eigen::Matrix3d::Zero());
  for (size_t k = 0; k < pairs_.size(); ++k) {
    const RowPair& pair = pairs_[k];
    const double w = WeightAt(weights, k);
    const Eigen::Matrix3d dt =
        w * (d.rows[pair.j].rotation - d.rows[pair.i].rotation).transpose();
    per_pose[pair.j] -= dt;
    per_pose[pair.i] += dt;
  }
  for (const Eigen::Matrix3d& t : per_pose) b.noalias() += t * t.transpose();
  const Eigen::Matrix3d covariance =
      SandwichCovariance(d, h_inverse, b, sigma_mm, sigma_prior_mm);
  return 0.5 * (covariance + covariance.transpose());
}

Eigen::Matrix3d PairwiseModel::PinCovariance(
    const ReducedSystem& /*system*/, int /*pin*/,
    const Eigen::Matrix3d& /*tcp_covariance*/, double /*sigma_mm*/) const {
  return Eigen::Matrix3d::Zero();
}

std::unique_ptr<Model> PairwiseModel::GroupAlone(
    int /*pin*/, const std::vector<bool>& /*outlier*/) const {
  // The repetitions are reported for the pivot model only.
  return nullptr;
}

}  // namespace tcpcal::internal
