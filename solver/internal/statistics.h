// Internal: the distributions behind the outlier rule. A pose is an outlier
// when its tip miss is improbable for touch noise of the estimated size;
// with sigma estimated from few degrees of freedom the ratio |e| / sigma-hat
// has heavier tails than with sigma known (F instead of chi-square), and a
// rule that ignores it flags clean poses of small problems.
#ifndef TCPCAL_SOLVER_INTERNAL_STATISTICS_H_
#define TCPCAL_SOLVER_INTERNAL_STATISTICS_H_

namespace tcpcal::internal {

// P(X > x) for X chi-square with 3 degrees of freedom (the squared miss
// distance of a 3D isotropic Gaussian with unit sigma per axis). Upper
// tails throughout: outlier rules live where 1 - P would round to 0.
double ChiSquare3Survival(double x);

// I_x(a, b), the regularized incomplete beta function; a, b > 0,
// 0 <= x <= 1.
double RegularizedIncompleteBeta(double a, double b, double x);

// P(X > x) for X ~ F(d1, d2).
double FSurvival(double d1, double d2, double x);

// The x with P(X > x) = q for X ~ F(d1, d2), 0 < q < 1 (relative
// precision ~1e-12).
double FUpperQuantile(double d1, double d2, double q);

// The outlier threshold on |e| / sigma for sigma estimated with dof
// degrees of freedom, equivalent to threshold_sigma for sigma known: the
// same false-alarm probability P(|e| > threshold_sigma sigma) of a clean
// pose, with |e|^2 / (3 sigma-hat^2) distributed F(3, dof). Grows as dof
// falls (4.03 for sigma known is 5.69 at 12 dof, 8.43 at 6); threshold_sigma
// itself for dof above 10,000 (within 0.1%). Cached: cheap after the first
// call for a (threshold_sigma, dof). Thread-safe.
double StudentizedThreshold(double threshold_sigma, int dof);

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_STATISTICS_H_
