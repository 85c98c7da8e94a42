#include "solver/internal/validation.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdarg>
#include <cstdio>

#include "solver/limits.h"

namespace tcpcal::internal {

bool ValidateVector(const Eigen::Vector3d& v, double limit_mm,
                    std::string* error) {
  if (!v.allFinite()) {
    *error = "is not finite";
    return false;
  }
  for (int k = 0; k < 3; ++k) {
    if (!WithinLimit(v[k], limit_mm)) {
      *error = Printf("has %c = %.6g mm, beyond +-%.6g mm", "xyz"[k], v[k],
                      limit_mm);
      return false;
    }
  }
  return true;
}

bool ValidatePose(const FlangePose& pose, std::string* error) {
  const Eigen::Matrix3d& r = pose.world_from_flange_rotation;
  if (!r.allFinite() || !pose.flange_in_world.allFinite()) {
    *error = "is not finite";
    return false;
  }
  if (!ValidateVector(pose.flange_in_world, kMaxWorldCoordinateMm, error)) {
    *error = "position " + *error;
    return false;
  }
  // Entries beyond 1 could overflow R^T R into a NaN, which no comparison
  // below would catch.
  if (!(r.cwiseAbs().maxCoeff() <= 1.0 + 1e-6)) {
    *error = "has a rotation that is not orthonormal with determinant +1";
    return false;
  }
  const double orthonormality =
      (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(orthonormality <= 1e-6) || !(std::abs(r.determinant() - 1.0) <= 1e-6)) {
    *error = "has a rotation that is not orthonormal with determinant +1";
    return false;
  }
  return true;
}

bool ValidateCovariance(const Eigen::Matrix3d& c, CovarianceUse use,
                        std::string* error) {
  if (!c.allFinite()) {
    *error = "is not finite";
    return false;
  }
  if (!(c.cwiseAbs().maxCoeff() <= kMaxCovarianceMm2)) {
    *error = Printf(
        "has an entry beyond %.6g mm^2 (a standard deviation of "
        "%.6g mm)",
        kMaxCovarianceMm2, std::sqrt(kMaxCovarianceMm2));
    return false;
  }
  if (use == CovarianceUse::kPropagated && c.isZero(0.0)) return true;
  const double largest = c.cwiseAbs().maxCoeff();
  if (!((c - c.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * (1.0 + largest))) {
    *error = "is not symmetric";
    return false;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
  eigen.compute(c, Eigen::EigenvaluesOnly);
  const double smallest = eigen.eigenvalues().minCoeff();
  if (use == CovarianceUse::kInverted) {
    if (!(smallest > 0.0)) {
      *error = "is not positive definite";
      return false;
    }
  } else if (!(smallest >= -1e-9 * largest)) {
    // Rounding may leave a zero eigenvalue slightly negative.
    *error = Printf(
        "is not positive semi-definite (an eigenvalue of %.6g "
        "mm^2)",
        smallest);
    return false;
  }
  return true;
}

void Refuse(std::string message, SolveResult* result) {
  result->status = SolveStatus::kInvalidInput;
  result->message = std::move(message);
}

std::string Printf(const char* format, ...) {
  char buffer[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buffer, sizeof(buffer), format, args);
  va_end(args);
  return buffer;
}

}  // namespace tcpcal::internal
