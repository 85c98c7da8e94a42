#include "solver/internal/linear_model.h"

#include <Eigen/Eigenvalues>

#include "solver/internal/model.h"

namespace tcpcal::internal {
namespace {

Eigen::Matrix3d SymmetricInverse(const Eigen::Matrix3d& m) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
  eigen.computeDirect(m);
  const Eigen::Vector3d values = eigen.eigenvalues();
  const double floor = values.cwiseAbs().maxCoeff() * 1e-14;
  Eigen::Vector3d inverse_values;
  for (int k = 0; k < 3; ++k) {
    inverse_values[k] = values[k] > floor ? 1.0 / values[k] : 0.0;
  }
  return eigen.eigenvectors() * inverse_values.asDiagonal() *
         eigen.eigenvectors().transpose();
}

Eigen::Matrix3d TotalInformation(const ModelData& data,
                                 const ReducedSystem& system, double sigma_mm) {
  return system.information + sigma_mm * sigma_mm * data.prior_information;
}

}  // namespace

Eigen::Vector3d SolveTcp(const ModelData& data, const ReducedSystem& system,
                         double sigma_mm, double rank_tolerance) {
  const double s2 = sigma_mm * sigma_mm;
  const Eigen::Matrix3d h = TotalInformation(data, system, sigma_mm);
  const Eigen::Vector3d b =
      system.rhs + s2 * data.prior_information * data.prior_tcp;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
  eigen.computeDirect(h);
  const Eigen::Vector3d values = eigen.eigenvalues();
  const double threshold = values.maxCoeff() * rank_tolerance * rank_tolerance;
  const Eigen::Vector3d fallback =
      data.has_prior() ? data.prior_tcp : Eigen::Vector3d::Zero();
  Eigen::Vector3d tcp = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d v = eigen.eigenvectors().col(k);
    tcp += values[k] > threshold && values[k] > 0.0 ? v * (v.dot(b) / values[k])
                                                    : v * v.dot(fallback);
  }
  return tcp;
}

Eigen::Matrix3d InverseTotalInformation(const ModelData& data,
                                        const ReducedSystem& system,
                                        double sigma_prior_mm) {
  return SymmetricInverse(TotalInformation(data, system, sigma_prior_mm));
}

Eigen::Matrix3d SandwichCovariance(const ModelData& data,
                                   const Eigen::Matrix3d& h_inverse,
                                   const Eigen::Matrix3d& noise_information,
                                   double sigma_mm, double sigma_prior_mm) {
  const double s2 = sigma_mm * sigma_mm;
  const double p2 = sigma_prior_mm * sigma_prior_mm;
  return h_inverse *
         (s2 * noise_information + p2 * p2 * data.prior_information) *
         h_inverse;
}

}  // namespace tcpcal::internal
