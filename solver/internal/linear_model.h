// Internal: the model in closed form. For fixed per-term weights w the tip
// misses are linear in (t, q), and the pins eliminate in closed form (each
// pin's normal block is a scaled identity), leaving a 3x3 system in the TCP:
//
//     information * t = rhs.
//
// A formulation fills it (pivot_model.h: the Schur complement of the pins
// in the stacked system [R_i -E_g] [t; q] = -p_i; pairwise_model.h: the
// pairs, which have no pins). The system gives the closed-form
// least-squares estimate (the initial guess, and the answer without a loss),
// the observability analysis (its eigenvectors are directions in the flange
// frame) and the covariance, all in O(poses) 3x3 arithmetic. A CAD prior
// with information Lambda, weighed with a touch noise sigma, adds
// sigma^2 Lambda to the information and sigma^2 Lambda t_cad to the rhs.
#ifndef TCPCAL_SOLVER_INTERNAL_LINEAR_MODEL_H_
#define TCPCAL_SOLVER_INTERNAL_LINEAR_MODEL_H_

#include <Eigen/Core>
#include <vector>

namespace tcpcal::internal {

struct ModelData;  // model.h

// The weighted least-squares system reduced onto t:
//   information * t = rhs   (+ sigma^2 * prior terms, see SolveTcp)
// with the pins eliminated (pivot form) or absent (pairwise form).
struct ReducedSystem {
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  // Pivot form, per pin: W_g = sum of weights, S_g = sum of w R over tool
  // rows, c_g = sum of w k (k = p for tool rows, R t_ref + p for references).
  std::vector<double> pin_weight;
  std::vector<Eigen::Matrix3d> pin_rotation_sum;
  std::vector<Eigen::Vector3d> pin_offset_sum;
  // Sum of w R over the pin's reference rows (for the reference TCP's
  // uncertainty).
  std::vector<Eigen::Matrix3d> pin_reference_rotation_sum;
};

// Solves (information + sigma^2 prior_information) t = rhs + sigma^2 prior
// term. Directions the data leave undetermined (eigenvalues below
// rank_tolerance^2 of the largest) take the prior's value, or zero when there
// is no prior.
Eigen::Vector3d SolveTcp(const ModelData& data, const ReducedSystem& system,
                         double sigma_mm, double rank_tolerance);

// H^-1 for H = information + sigma_prior^2 Lambda, the information of the
// estimate SolveTcp gives (eigenvalues below 1e-14 of the largest count as
// zero).
Eigen::Matrix3d InverseTotalInformation(const ModelData& data,
                                        const ReducedSystem& system,
                                        double sigma_prior_mm);

// The covariance of that estimate for isotropic touch noise sigma per axis:
//   C = H^-1 (sigma^2 B + sigma_prior^4 Lambda) H^-1
// where B = sum_i w_i^2 K_i^T K_i is the formulation's noise information
// (K_i: how pose i's touch error moves the reduced right-hand side). With
// 0/1 weights and sigma_prior = sigma it is sigma^2 H^-1.
Eigen::Matrix3d SandwichCovariance(const ModelData& data,
                                   const Eigen::Matrix3d& h_inverse,
                                   const Eigen::Matrix3d& noise_information,
                                   double sigma_mm, double sigma_prior_mm);

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_LINEAR_MODEL_H_
