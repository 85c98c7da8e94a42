// The distributions behind the outlier rule, against published tables.
#include "solver/internal/statistics.h"

#include <gtest/gtest.h>

#include <cmath>

namespace tcpcal::internal {
namespace {

TEST(StatisticsTest, ChiSquare3SurvivalMatchesTheTable) {
  // 3 dof: 95%, 99% and 99.9% points (the tolerances are the tables'
  // rounding).
  EXPECT_NEAR(ChiSquare3Survival(7.814728), 0.05, 1e-7);
  EXPECT_NEAR(ChiSquare3Survival(11.34487), 0.01, 5e-8);
  EXPECT_NEAR(ChiSquare3Survival(16.26624), 0.001, 5e-9);
  EXPECT_DOUBLE_EQ(ChiSquare3Survival(0.0), 1.0);
  EXPECT_DOUBLE_EQ(ChiSquare3Survival(INFINITY), 0.0);
  // Far in the tail, where 1 - CDF would be 0: P(chi2_3 > 200) ~ 4e-43.
  EXPECT_GT(ChiSquare3Survival(200.0), 1e-44);
  EXPECT_LT(ChiSquare3Survival(200.0), 1e-42);
}

TEST(StatisticsTest, IncompleteBetaKnownValues) {
  // I_x(1, 1) = x; I_x(1, b) = 1 - (1 - x)^b; I_x(a, 1) = x^a.
  EXPECT_NEAR(RegularizedIncompleteBeta(1.0, 1.0, 0.3), 0.3, 1e-14);
  EXPECT_NEAR(RegularizedIncompleteBeta(1.0, 4.0, 0.2), 1.0 - std::pow(0.8, 4),
              1e-14);
  EXPECT_NEAR(RegularizedIncompleteBeta(2.5, 1.0, 0.7), std::pow(0.7, 2.5),
              1e-14);
  // Symmetry: I_x(a, b) = 1 - I_{1-x}(b, a).
  EXPECT_NEAR(RegularizedIncompleteBeta(1.5, 6.0, 0.35),
              1.0 - RegularizedIncompleteBeta(6.0, 1.5, 0.65), 1e-14);
  EXPECT_DOUBLE_EQ(RegularizedIncompleteBeta(3.0, 2.0, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(RegularizedIncompleteBeta(3.0, 2.0, 1.0), 1.0);
}

TEST(StatisticsTest, FUpperQuantileMatchesTheTable) {
  // F(3, d2) at alpha = 0.001, from the standard tables (three or four
  // significant digits).
  EXPECT_NEAR(FUpperQuantile(3, 6, 0.001), 23.70, 0.01);
  EXPECT_NEAR(FUpperQuantile(3, 10, 0.001), 12.55, 0.01);
  EXPECT_NEAR(FUpperQuantile(3, 12, 0.001), 10.80, 0.01);
  EXPECT_NEAR(FUpperQuantile(3, 20, 0.001), 8.10, 0.01);
  EXPECT_NEAR(FUpperQuantile(3, 60, 0.001), 6.17, 0.01);
  EXPECT_NEAR(FUpperQuantile(3, 120, 0.001), 5.78, 0.01);
  // And at alpha = 0.05.
  EXPECT_NEAR(FUpperQuantile(3, 12, 0.05), 3.49, 0.005);
  // The quantile is where the survival function says it is.
  const double x = FUpperQuantile(3, 17, 1e-6);
  EXPECT_NEAR(FSurvival(3, 17, x), 1e-6, 1e-15);
}

TEST(StatisticsTest, StudentizedThresholdGrowsAsTheDataThin) {
  // sqrt(3 F(3, dof; 0.999)) for the default 4.03 (= sqrt of the 3-dof
  // chi-square 99.9% point).
  EXPECT_NEAR(StudentizedThreshold(4.033, 12), std::sqrt(3 * 10.80), 0.01);
  EXPECT_NEAR(StudentizedThreshold(4.033, 6), std::sqrt(3 * 23.70), 0.01);
  EXPECT_GT(StudentizedThreshold(4.03, 100), 4.03);
  EXPECT_LT(StudentizedThreshold(4.03, 100), 4.03 * 1.05);
  EXPECT_LT(StudentizedThreshold(4.03, 10000), 4.03 * 1.001);
  // Many dof: sigma as good as known.
  EXPECT_DOUBLE_EQ(StudentizedThreshold(4.03, 50000), 4.03);
  // No redundancy: nothing can be told an outlier.
  EXPECT_TRUE(std::isinf(StudentizedThreshold(4.03, 0)));
  // Cached: the same answer twice.
  EXPECT_DOUBLE_EQ(StudentizedThreshold(3.0, 30),
                   StudentizedThreshold(3.0, 30));
}

}  // namespace
}  // namespace tcpcal::internal
