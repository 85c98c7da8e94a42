#include "solver/internal/statistics.h"

#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <utility>

namespace tcpcal::internal {
namespace {

// Above this many degrees of freedom sigma-hat is taken as known.
constexpr int kKnownSigmaDof = 10000;

// The continued fraction of I_x(a, b) (modified Lentz), converging fast for
// x < (a + 1) / (a + b + 2).
double BetaContinuedFraction(double a, double b, double x) {
  constexpr double kTiny = 1e-300;
  constexpr double kEpsilon = 1e-15;
  double c = 1.0;
  double d = 1.0 - (a + b) * x / (a + 1.0);
  if (std::fabs(d) < kTiny) d = kTiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= 1000; ++m) {
    const double m2 = 2.0 * m;
    // Even step.
    double term = m * (b - m) * x / ((a + m2 - 1.0) * (a + m2));
    d = 1.0 + term * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1.0 + term / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    h *= d * c;
    // Odd step.
    term = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1.0));
    d = 1.0 + term * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1.0 + term / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::fabs(delta - 1.0) < kEpsilon) break;
  }
  return h;
}

double LogBeta(double a, double b) {
  // lgamma_r: lgamma's sign goes to a global (signgam), a data race between
  // threads.
  int sign = 0;
  return lgamma_r(a, &sign) + lgamma_r(b, &sign) - lgamma_r(a + b, &sign);
}

}  // namespace

double ChiSquare3Survival(double x) {
  if (!(x > 0.0)) return 1.0;
  if (std::isinf(x)) return 0.0;
  const double s = std::sqrt(x);
  return std::erfc(s / std::sqrt(2.0)) +
         std::sqrt(2.0 / M_PI) * s * std::exp(-0.5 * x);
}

double RegularizedIncompleteBeta(double a, double b, double x) {
  if (!(x > 0.0)) return 0.0;
  if (!(x < 1.0)) return 1.0;
  const double front =
      std::exp(a * std::log(x) + b * std::log1p(-x) - LogBeta(a, b));
  if (x < (a + 1.0) / (a + b + 2.0)) {
    return front * BetaContinuedFraction(a, b, x) / a;
  }
  return 1.0 - front * BetaContinuedFraction(b, a, 1.0 - x) / b;
}

double FSurvival(double d1, double d2, double x) {
  if (!(x > 0.0)) return 1.0;
  if (std::isinf(x)) return 0.0;
  // P(F > x) = I_{d2 / (d2 + d1 x)}(d2 / 2, d1 / 2).
  return RegularizedIncompleteBeta(0.5 * d2, 0.5 * d1, d2 / (d2 + d1 * x));
}

double FUpperQuantile(double d1, double d2, double q) {
  double low = 0.0;
  double high = 1.0;
  while (FSurvival(d1, d2, high) > q) {
    low = high;
    high *= 2.0;
    if (high > 1e300) return std::numeric_limits<double>::infinity();
  }
  // Bisection: the survival function is monotone, and 200 halvings reach
  // the resolution of a double whatever the bracket.
  for (int i = 0; i < 200 && high - low > 1e-13 * high; ++i) {
    const double mid = 0.5 * (low + high);
    if (FSurvival(d1, d2, mid) > q) {
      low = mid;
    } else {
      high = mid;
    }
  }
  return 0.5 * (low + high);
}

double StudentizedThreshold(double threshold_sigma, int dof) {
  if (dof > kKnownSigmaDof || !(threshold_sigma > 0.0) ||
      !std::isfinite(threshold_sigma)) {
    return threshold_sigma;
  }
  if (dof <= 0) return std::numeric_limits<double>::infinity();
  // A solve asks for the same few values again and again: the last answer
  // per thread goes without the lock.
  thread_local double last_threshold_sigma = 0.0;
  thread_local int last_dof = 0;
  thread_local double last_threshold = 0.0;
  if (threshold_sigma == last_threshold_sigma && dof == last_dof) {
    return last_threshold;
  }
  static std::mutex mu;
  static std::map<std::pair<double, int>, double>* cache =
      new std::map<std::pair<double, int>, double>();
  std::lock_guard<std::mutex> lock(mu);
  const auto key = std::make_pair(threshold_sigma, dof);
  auto it = cache->find(key);
  if (it == cache->end()) {
    const double q = ChiSquare3Survival(threshold_sigma * threshold_sigma);
    const double threshold = q > 0.0
                                 ? std::sqrt(3.0 * FUpperQuantile(3.0, dof, q))
                                 : threshold_sigma;
    it = cache->emplace(key, threshold).first;
  }
  last_threshold_sigma = threshold_sigma;
  last_dof = dof;
  last_threshold = it->second;
  return last_threshold;
}

}  // namespace tcpcal::internal
