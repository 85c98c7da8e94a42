#include "solver/internal/direct_input.h"

#include <ceres/problem.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <vector>

#include "solver/internal/validation.h"
#include "solver/limits.h"

namespace tcpcal::internal {

void SolveDirectCad(const Problem& problem, SolveResult* result) {
  if (!problem.cad_tcp) {
    Refuse("the CAD method needs the CAD TCP", result);
    return;
  }
  std::string error;
  if (!ValidateVector(problem.cad_tcp->tcp_in_flange, kMaxTcpCoordinateMm,
                      &error)) {
    Refuse("the CAD TCP " + error, result);
    return;
  }
  if (!ValidateCovariance(problem.cad_tcp->covariance_mm2,
                          CovarianceUse::kPropagated, &error)) {
    Refuse("the CAD TCP's covariance " + error, result);
    return;
  }
  result->status = SolveStatus::kOk;
  result->tcp_in_flange = problem.cad_tcp->tcp_in_flange;
  result->tcp_covariance_mm2 = problem.cad_tcp->covariance_mm2;
  result->has_covariance = !result->tcp_covariance_mm2.isZero(0.0);
  result->message = "CAD TCP taken as given";
  if (!result->has_covariance) {
    result->warnings.push_back(
        "no uncertainty given with the CAD TCP: the covariance is unknown");
  }
}

bool TakeMeasuredPin(const Problem& problem, ModelData* data,
                     std::string* error) {
  if (!problem.pin_in_world) {
    *error =
        "the direct (measured pin) method needs the pin's measured "
        "world position";
    return false;
  }
  if (!ValidateVector(*problem.pin_in_world, kMaxWorldCoordinateMm, error)) {
    *error = "the measured pin " + *error;
    return false;
  }
  data->known_pin_in_world = *problem.pin_in_world;
  return true;
}

bool TakeCadPrior(const Problem& problem, ModelData* data, std::string* error) {
  if (!problem.cad_tcp || problem.cad_tcp->covariance_mm2.isZero(0.0)) {
    return true;  // No prior: a CAD TCP without uncertainty is not one.
  }
  std::string why;
  if (!ValidateVector(problem.cad_tcp->tcp_in_flange, kMaxTcpCoordinateMm,
                      &why) ||
      !ValidateCovariance(problem.cad_tcp->covariance_mm2,
                          CovarianceUse::kInverted, &why)) {
    *error = "the CAD TCP prior " + why;
    return false;
  }
  // Its inverse is the prior's information: a variance below 1 nm^2 would
  // make it overflow against the touches' (solver/limits.h).
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
  eigen.compute(problem.cad_tcp->covariance_mm2, Eigen::EigenvaluesOnly);
  const double smallest = eigen.eigenvalues().minCoeff();
  if (!(smallest >= kMinSigmaMm * kMinSigmaMm)) {
    *error = Printf(
        "the CAD TCP prior's covariance has a variance of %.6g mm^2, below "
        "%.6g mm^2 (a standard deviation of %g mm)",
        smallest, kMinSigmaMm * kMinSigmaMm, kMinSigmaMm);
    return false;
  }
  data->prior_tcp = problem.cad_tcp->tcp_in_flange;
  data->prior_information = problem.cad_tcp->covariance_mm2.inverse();
  return true;
}

bool EstimatePriorSigma(const Model& model, const ReducedSystem& unweighted,
                        int data_dof, double rank_tolerance, double* sigma_mm) {
  const Eigen::Vector3d free_tcp =
      SolveTcp(model.data(), unweighted, 0.0, rank_tolerance);
  std::vector<Eigen::Vector3d> pins;
  model.PinsAt(unweighted, free_tcp, &pins);
  std::vector<double> norms;
  ResidualNorms(model.data(), free_tcp, pins, &norms);
  double sum = 0.0;
  for (double r : norms) sum += r * r;
  if (data_dof <= 0 || sum <= 0.0) return false;
  *sigma_mm = std::sqrt(sum / data_dof);
  return true;
}

bool TakeCadFramePrior(const Problem& problem, ModelData* data,
                       std::string* error) {
  if (!problem.cad_frame) return true;
  const FramePrior& prior = problem.cad_frame.value();
  FlangePose as_pose;  // The same check as a pose's rotation.
  as_pose.world_from_flange_rotation = prior.tool_rotation;
  std::string why;
  if (!ValidatePose(as_pose, &why)) {
    *error = "the CAD frame's rotation " + why;
    return false;
  }
  if (!(prior.sigma_rad >= 0.0) || !std::isfinite(prior.sigma_rad)) {
    *error = "the CAD frame's sigma must be a finite number >= 0";
    return false;
  }
  data->prior_rotation = prior.tool_rotation;
  if (prior.sigma_rad > 0.0) {
    data->prior_rotation_information =
        1.0 / (prior.sigma_rad * prior.sigma_rad);
  }
  return true;
}

void AddFramePriorBlock(const ModelData& data, double sigma_mm,
                        double* tool_rotation, ceres::Problem* problem) {
  const double weight = sigma_mm * std::sqrt(data.prior_rotation_information);
  problem->AddResidualBlock(
      RotationPriorResidual::Create(Eigen::Quaterniond(data.prior_rotation),
                                    weight),
      nullptr, tool_rotation);
}

void AddCadPriorBlock(const ModelData& data, double sigma_mm,
                      double* tcp_in_flange, ceres::Problem* problem) {
  const Eigen::Matrix3d scaled = sigma_mm * sigma_mm * data.prior_information;
  const Eigen::Matrix3d sqrt_information =
      Eigen::LLT<Eigen::Matrix3d>(scaled).matrixU();
  problem->AddResidualBlock(
      TcpPriorResidual::Create(sqrt_information, data.prior_tcp), nullptr,
      tcp_in_flange);
}

}  // namespace tcpcal::internal
