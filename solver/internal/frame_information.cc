#include "solver/internal/frame_information.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace tcpcal::internal {
namespace {

// Fixed-point rounds of the touch sigma (the jog rows' share of the hat
// matrix depends on it); the prototype converged in fewer.
constexpr int kSigmaRounds = 4;

}  // namespace

FrameLinearisation::FrameLinearisation(const ModelData& data,
                                       const Estimate& estimate)
    : data_(data), layout_(LayoutOf(data)) {
  const int rows = static_cast<int>(data.rows.size());
  jacobians_.resize(rows);
  norms_.resize(rows);
  RowJacobian rj;
  for (int i = 0; i < rows; ++i) {
    FrameRowJacobian(data, i, estimate, &rj);
    DenseRowJacobian(data, layout_, i, rj, &jacobians_[i]);
    norms_[i] = rj.residual.norm();
  }
}

Eigen::MatrixXd FrameLinearisation::Information(
    const std::vector<double>& weights, int power, double sigma_mm,
    double jog_sigma_mm) const {
  const int n = layout_.size();
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(n, n);
  for (size_t i = 0; i < jacobians_.size(); ++i) {
    double w = weights.empty() ? 1.0 : weights[i];
    if (w <= 0.0) continue;
    if (power == 2) w *= w;
    const double s =
        IsTouchingRow(data_.rows[i].kind) ? sigma_mm : jog_sigma_mm;
    h.selfadjointView<Eigen::Lower>().rankUpdate(jacobians_[i].transpose(),
                                                 w / (s * s));
  }
  h.triangularView<Eigen::StrictlyUpper>() = h.transpose();
  if (data_.has_prior()) h.block<3, 3>(0, 0) += data_.prior_information;
  if (data_.prior_rotation_information > 0.0) {
    h.block<3, 3>(layout_.rotation(), layout_.rotation()) +=
        data_.prior_rotation_information * Eigen::Matrix3d::Identity();
  }
  return h;
}

double FrameLinearisation::TouchSigma(const std::vector<bool>& inlier,
                                      double start, double jog_sigma_mm,
                                      int* dof) const {
  std::vector<double> weights(jacobians_.size(), 0.0);
  double sum = 0.0;
  int touches = 0;
  for (size_t i = 0; i < jacobians_.size(); ++i) {
    if (!inlier[i]) continue;
    weights[i] = 1.0;
    if (IsTouchingRow(data_.rows[i].kind)) {
      sum += norms_[i] * norms_[i];
      ++touches;
    }
  }
  double sigma = std::max(start, 1e-9);
  double d = 0.0;
  for (int round = 0; round < kSigmaRounds; ++round) {
    const Eigen::MatrixXd h_inverse =
        PseudoInverse(Information(weights, 1, sigma, jog_sigma_mm));
    double leverage = 0.0;
    for (size_t i = 0; i < jacobians_.size(); ++i) {
      if (!inlier[i] || !IsTouchingRow(data_.rows[i].kind)) continue;
      const Eigen::MatrixXd& j = jacobians_[i];
      leverage += (j * h_inverse * j.transpose()).trace() / (sigma * sigma);
    }
    d = 3.0 * touches - leverage;
    if (d <= 0.5 || sum <= 0.0) {
      *dof = -1;
      return -1.0;
    }
    const double next = std::sqrt(sum / d);
    const bool settled = std::abs(next - sigma) <= 1e-6 * next;
    sigma = next;
    if (settled) break;
  }
  *dof = static_cast<int>(std::floor(d + 1e-6));
  return sigma;
}

Eigen::MatrixXd PseudoInverse(const Eigen::MatrixXd& h) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(h);
  const Eigen::VectorXd& values = eigen.eigenvalues();
  const double largest = values.size() > 0 ? values.maxCoeff() : 0.0;
  Eigen::VectorXd inverse = Eigen::VectorXd::Zero(values.size());
  for (int k = 0; k < values.size(); ++k) {
    if (values[k] > 1e-12 * largest) inverse[k] = 1.0 / values[k];
  }
  return eigen.eigenvectors() * inverse.asDiagonal() *
         eigen.eigenvectors().transpose();
}

Eigen::Matrix3d MarginalInformation(const Eigen::MatrixXd& h, int start) {
  const int n = static_cast<int>(h.rows());
  std::vector<int> others;
  for (int k = 0; k < n; ++k) {
    if (k < start || k >= start + 3) others.push_back(k);
  }
  const int m = static_cast<int>(others.size());
  Eigen::MatrixXd h_oo(m, m), h_bo(3, m);
  for (int a = 0; a < m; ++a) {
    for (int b = 0; b < m; ++b) h_oo(a, b) = h(others[a], others[b]);
    for (int r = 0; r < 3; ++r) h_bo(r, a) = h(start + r, others[a]);
  }
  Eigen::Matrix3d s = h.block<3, 3>(start, start) -
                      h_bo * PseudoInverse(h_oo) * h_bo.transpose();
  return 0.5 * (s + s.transpose());
}

}  // namespace tcpcal::internal
