// Internal: direct input, the TCP from CAD or from a measured pin.
//
// CAD (Method::kDirectCad): t is given; nothing to solve, the value and its
// covariance (if any) are taken as they are (SolveDirectCad).
//
// CAD prior (any other method, a CAD TCP with a non-zero covariance C): the
// term |r|^2 = sigma^2 (t - t_cad)^T C^-1 (t - t_cad) joins the tip misses as
// a Gaussian log-likelihood, weighed with the touch noise sigma: the one
// given, or estimated from the data's own fit (EstimatePriorSigma). In
// closed form it adds sigma^2 C^-1 to the information and sigma^2 C^-1 t_cad
// to the right-hand side (linear_model.h), and it fixes the directions the
// poses leave free.
//
// Measured pin (Method::kDirectMeasured): the pin tip's world position q is
// known, so each pose gives the TCP directly, r = A_i^-1 q, i.e.
// t = R_i^T (q - p_i), the seed's inverse of eq. 2. Its rows
//
//     e_i = R_i t + p_i - q      (mm, world frame)
//
// are rows of the pivot model (pivot_model.h) without a pin to estimate;
// their information is sum R_i^T R_i = m I, so plain least squares is the
// mean of the m per-pose answers and its covariance sigma^2 / m I. A row's
// noise sensitivity is K_i = R_i.
#ifndef TCPCAL_SOLVER_INTERNAL_DIRECT_INPUT_H_
#define TCPCAL_SOLVER_INTERNAL_DIRECT_INPUT_H_

#include <ceres/autodiff_cost_function.h>
#include <ceres/cost_function.h>
#include <ceres/rotation.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

#include "solver/calibration.h"
#include "solver/internal/linear_model.h"
#include "solver/internal/model.h"

namespace ceres {
class Problem;
}  // namespace ceres

namespace tcpcal::internal {

// Ceres residual of a known-pin row: e = R t + (p - q), parameter t
// (tcp_in_flange); 3 residuals, mm, world frame.
struct KnownPinResidual {
  KnownPinResidual(const Eigen::Matrix3d& world_from_flange_rotation,
                   const Eigen::Vector3d& flange_in_world,
                   const Eigen::Vector3d& pin_in_world)
      : rotation(world_from_flange_rotation),
        position(flange_in_world),
        pin(pin_in_world) {}

  template <typename T>
  bool operator()(const T* tcp_in_flange, T* residual) const {
    for (int r = 0; r < 3; ++r) {
      residual[r] = rotation(r, 0) * tcp_in_flange[0] +
                    rotation(r, 1) * tcp_in_flange[1] +
                    rotation(r, 2) * tcp_in_flange[2] + (position[r] - pin[r]);
    }
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Matrix3d& rotation,
                                     const Eigen::Vector3d& position,
                                     const Eigen::Vector3d& pin_in_world) {
    return new ceres::AutoDiffCostFunction<KnownPinResidual, 3, 3>(
        new KnownPinResidual(rotation, position, pin_in_world));
  }

  const Eigen::Matrix3d rotation;
  const Eigen::Vector3d position;
  const Eigen::Vector3d pin;
};

// Ceres residual of the CAD prior, in the units of the touch residuals:
// r = U (t - t_cad) with U^T U = sigma^2 C^-1, so that |r|^2 = sigma^2
// (t - t_cad)^T C^-1 (t - t_cad); parameter t; 3 residuals, mm.
struct TcpPriorResidual {
  TcpPriorResidual(const Eigen::Matrix3d& sqrt_information_scaled,
                   const Eigen::Vector3d& prior_tcp)
      : sqrt_information(sqrt_information_scaled), prior_tcp(prior_tcp) {}

  template <typename T>
  bool operator()(const T* tcp_in_flange, T* residual) const {
    for (int r = 0; r < 3; ++r) {
      residual[r] = T(0.0);
      for (int c = 0; c < 3; ++c) {
        residual[r] +=
            sqrt_information(r, c) * (tcp_in_flange[c] - prior_tcp[c]);
      }
    }
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Matrix3d& sqrt_information,
                                     const Eigen::Vector3d& prior_tcp) {
    return new ceres::AutoDiffCostFunction<TcpPriorResidual, 3, 3>(
        new TcpPriorResidual(sqrt_information, prior_tcp));
  }

  const Eigen::Matrix3d sqrt_information;
  const Eigen::Vector3d prior_tcp;
};

// Ceres residual of the CAD frame prior, in the units of the touch
// residuals: r = weight * 2 vec(q_cad^-1 q) (the rotation error's vector,
// exact to first order: Log(R_cad^T R)), weight = sigma / sigma_rad;
// parameter the rotation (quaternion w, x, y, z); 3 residuals.
struct RotationPriorResidual {
  RotationPriorResidual(const Eigen::Quaterniond& prior, double weight)
      : prior_conjugate(prior.conjugate()), weight(weight) {}

  template <typename T>
  bool operator()(const T* q, T* residual) const {
    const T c[4] = {T(prior_conjugate.w()), T(prior_conjugate.x()),
                    T(prior_conjugate.y()), T(prior_conjugate.z())};
    T e[4];
    ceres::QuaternionProduct(c, q, e);
    const T sign = e[0] < T(0.0) ? T(-1.0) : T(1.0);
    for (int k = 0; k < 3; ++k) residual[k] = T(2.0 * weight) * sign * e[k + 1];
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Quaterniond& prior,
                                     double weight) {
    return new ceres::AutoDiffCostFunction<RotationPriorResidual, 3, 4>(
        new RotationPriorResidual(prior, weight));
  }

  const Eigen::Quaterniond prior_conjugate;
  const double weight;
};

// A CAD frame with sigma_rad > 0: takes it into *data as a prior on the
// rotation. Returns false with *error when it is not a rotation or its sigma
// is not finite.
bool TakeCadFramePrior(const Problem& problem, ModelData* data,
                       std::string* error);

// Adds the frame prior's residual block, weighed with sigma, over the
// rotation.
void AddFramePriorBlock(const ModelData& data, double sigma_mm,
                        double* tool_rotation, ceres::Problem* problem);

// Method::kDirectCad: the CAD TCP as the result, or a refusal when it is
// missing, not finite, or its covariance is invalid.
void SolveDirectCad(const Problem& problem, SolveResult* result);

// Method::kDirectMeasured: takes the measured pin into *data. Returns false
// with *error when it is missing, not finite or beyond kMaxWorldCoordinateMm.
bool TakeMeasuredPin(const Problem& problem, ModelData* data,
                     std::string* error);

// A CAD TCP with a non-zero covariance: takes it into *data as a prior
// (nothing to take without one). Returns false with *error when it is not
// finite or beyond kMaxTcpCoordinateMm, or its covariance is not symmetric
// positive definite with every variance at least kMinSigmaMm^2.
bool TakeCadPrior(const Problem& problem, ModelData* data, std::string* error);

// The touch noise that weighs the prior when no sigma is given: the RMS
// residual per degree of freedom of the data's own least-squares fit (the
// unobservable directions at the prior's value). Returns false when the
// poses leave no redundancy (data_dof <= 0, or an exact fit).
bool EstimatePriorSigma(const Model& model, const ReducedSystem& unweighted,
                        int data_dof, double rank_tolerance, double* sigma_mm);

// Adds the prior's residual block, weighed with sigma, over t.
void AddCadPriorBlock(const ModelData& data, double sigma_mm,
                      double* tcp_in_flange, ceres::Problem* problem);

// A known-pin row's tip miss.
inline Eigen::Vector3d KnownPinRowResidual(const ModelRow& row,
                                           const Eigen::Vector3d& tcp,
                                           const Eigen::Vector3d& pin) {
  return row.rotation * tcp + row.position - pin;
}

// A known-pin row's part of the reduced system: t only.
inline void AddKnownPinRow(const ModelRow& row, double w,
                           const Eigen::Vector3d& pin, double* tcp_weight,
                           ReducedSystem* system) {
  *tcp_weight += w;
  system->rhs.noalias() -= w * row.rotation.transpose() * (row.position - pin);
}

// A known-pin row's noise sensitivity K_i.
inline const Eigen::Matrix3d& KnownPinRowSensitivity(const ModelRow& row) {
  return row.rotation;
}

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_DIRECT_INPUT_H_
