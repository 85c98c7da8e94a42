// Internal: checks of the solver's input, and the refusal they lead to.
#ifndef TCPCAL_SOLVER_INTERNAL_VALIDATION_H_
#define TCPCAL_SOLVER_INTERNAL_VALIDATION_H_

#include <Eigen/Core>
#include <string>

#include "solver/calibration.h"

namespace tcpcal::internal {

// A pose is finite and its rotation orthonormal with determinant +1 (within
// 1e-6). Returns false with *error, the end of a sentence about the pose.
bool ValidatePose(const FlangePose& pose, std::string* error);

// A covariance is finite and symmetric positive definite, or zero where
// allow_zero. Returns false with *error, the end of a sentence about it.
bool ValidateCovariance(const Eigen::Matrix3d& c, bool allow_zero,
                        std::string* error);

// Marks the result invalid input, with the message.
void Refuse(std::string message, SolveResult* result);

// printf into a std::string (at most 511 characters).
std::string Printf(const char* format, ...)
    __attribute__((format(printf, 1, 2)));

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_VALIDATION_H_
