// Internal: checks of the solver's input, and the refusal they lead to.
#ifndef TCPCAL_SOLVER_INTERNAL_VALIDATION_H_
#define TCPCAL_SOLVER_INTERNAL_VALIDATION_H_

#include <Eigen/Core>
#include <string>

#include "solver/calibration.h"

namespace tcpcal::internal {

// A vector is finite and each coordinate within +-limit_mm (solver/limits.h).
// Returns false with *error, the end of a sentence about the vector.
bool ValidateVector(const Eigen::Vector3d& v, double limit_mm,
                    std::string* error);

// A pose is finite, its position within kMaxWorldCoordinateMm and its
// rotation orthonormal with determinant +1 (within 1e-6). Returns false with
// *error, the end of a sentence about the pose.
bool ValidatePose(const FlangePose& pose, std::string* error);

// How a covariance given with a problem is used: propagated into the
// answer's (a reference TCP's, a CAD TCP taken as given: zero, or singular
// along a direction known exactly, is fine) or inverted (a prior's
// information: it must be positive definite).
enum class CovarianceUse { kPropagated, kInverted };

// A covariance is finite, within kMaxCovarianceMm2, symmetric, and positive
// semi-definite (kPropagated) or positive definite (kInverted). Returns
// false with *error, the end of a sentence about it.
bool ValidateCovariance(const Eigen::Matrix3d& c, CovarianceUse use,
                        std::string* error);

// Marks the result invalid input, with the message.
void Refuse(std::string message, SolveResult* result);

// printf into a std::string (at most 511 characters).
std::string Printf(const char* format, ...)
    __attribute__((format(printf, 1, 2)));

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_VALIDATION_H_
