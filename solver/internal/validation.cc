#include "solver/internal/validation.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdarg>
#include <cstdio>

namespace tcpcal::internal {

bool ValidatePose(const FlangePose& pose, std::string* error) {
  const Eigen::Matrix3d& r = pose.world_from_flange_rotation;
  if (!r.allFinite() || !pose.flange_in_world.allFinite()) {
    *error = "is not finite";
    return false;
  }
  const double orthonormality =
      (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthonormality > 1e-6 || std::abs(r.determinant() - 1.0) > 1e-6) {
    *error = "has a rotation that is not orthonormal with determinant +1";
    return false;
  }
  return true;
}

bool ValidateCovariance(const Eigen::Matrix3d& c, bool allow_zero,
                        std::string* error) {
  if (!c.allFinite()) {
    *error = "is not finite";
    return false;
  }
  if (allow_zero && c.isZero(0.0)) return true;
  if ((c - c.transpose()).cwiseAbs().maxCoeff() >
      1e-9 * (1.0 + c.cwiseAbs().maxCoeff())) {
    *error = "is not symmetric";
    return false;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen;
  eigen.computeDirect(c);
  if (eigen.eigenvalues().minCoeff() <= 0.0) {
    *error = "is not positive definite";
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
