// Internal: the last guard of Solve(), after every stage: no result carries
// a number that is not finite. The stages keep their numbers finite for
// every input within solver/limits.h (and refuse the rest), so the guard
// never fires on a correct solver; it is what stands between a numerical
// failure nobody foresaw and a NaN answered as OK. Every double of
// SolveResult is checked, each by name: a field added to SolveResult is
// added here too.
#ifndef TCPCAL_SOLVER_INTERNAL_RESULT_GUARD_H_
#define TCPCAL_SOLVER_INTERNAL_RESULT_GUARD_H_

#include <string>

#include "solver/calibration.h"

namespace tcpcal::internal {

// The first number of *result that is not finite, as "tcp_in_flange.y = nan"
// (condition_number may be +inf: the data alone leave a direction free, a
// prior fixes it); empty when every number is finite.
std::string FirstNonFinite(const SolveResult& result);

// Where FirstNonFinite finds a number, turns *result into kFailed with a
// message naming it, and leaves no other number in it (a failed result
// reports none).
void GuardFinite(SolveResult* result);

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_RESULT_GUARD_H_
