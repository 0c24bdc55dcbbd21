// core/statistics against independent references: R's type-7 quantiles, tabulated normal and
// Student t quantiles, the binomial CDF summed term by term, and Spearman's exact null
// distribution counted by hand for small n.
#include "core/statistics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace autogyro::core::statistics {
namespace {

TEST(Statistics, Type7QuantilesAreRsDefault) {
  // R: quantile(c(3, 1, 4, 1, 5, 9, 2, 6), c(0, 0.1, 0.5, 0.9, 1)) = 1, 1, 3.5, 6.9, 9.
  const std::vector<double> values = {3, 1, 4, 1, 5, 9, 2, 6};
  EXPECT_EQ(quantile(values, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(quantile(values, 0.1), 1.0);
  EXPECT_DOUBLE_EQ(quantile(values, 0.5), 3.5);
  EXPECT_DOUBLE_EQ(quantile(values, 0.9), 6.9);
  EXPECT_EQ(quantile(values, 1.0), 9.0);
  EXPECT_TRUE(std::isnan(quantile({}, 0.5)));
  EXPECT_DOUBLE_EQ(mean(values), 31.0 / 8.0);
  EXPECT_TRUE(std::isnan(standard_deviation(std::vector<double>{1.0})));
}

TEST(Statistics, DistributionsMatchTabulatedValues) {
  EXPECT_NEAR(normal_quantile(0.975), 1.959963984540054, 1e-15);
  EXPECT_NEAR(normal_cdf(1.959963984540054), 0.975, 1e-15);
  EXPECT_NEAR(student_t_quantile(0.975, 11), 2.2009851600916384, 1e-14);
  EXPECT_NEAR(student_t_quantile(0.975, 9), 2.262157162798205, 1e-14);
  EXPECT_NEAR(student_t_quantile(0.975, 1), 12.706204736174705, 1e-12);
  EXPECT_NEAR(student_t_cdf(2.262157162798205, 9), 0.975, 1e-14);
  EXPECT_NEAR(regularized_incomplete_beta(0.5, 2.0, 2.0), 0.5, 1e-15);
  // P(B <= 3) for Binomial(10, 0.3), summed term by term.
  double sum = 0, term = std::pow(0.7, 10);
  for (int k = 0; k <= 3; ++k) {
    sum += term;
    term *= (10.0 - k) / (k + 1.0) * 0.3 / 0.7;
  }
  EXPECT_NEAR(binomial_cdf(3, 10, 0.3), sum, 1e-14);
  EXPECT_EQ(binomial_cdf(-1, 10, 0.3), 0.0);
  EXPECT_EQ(binomial_cdf(10, 10, 0.3), 1.0);
}

TEST(Statistics, SpearmansExactPValueCountsThePermutations) {
  // n = 3: only the identity and the reversal reach |rho| = 1: 2 of 6.
  EXPECT_DOUBLE_EQ(spearman_exact_p_value(1.0, 3), 2.0 / 6.0);
  // n = 5: D = 0 (1 permutation) and D = 2 (4 permutations, rho = 0.9), and their mirror images.
  EXPECT_DOUBLE_EQ(spearman_exact_p_value(0.9, 5), 10.0 / 120.0);
  EXPECT_DOUBLE_EQ(spearman_exact_p_value(-0.9, 5), 10.0 / 120.0);
  EXPECT_DOUBLE_EQ(spearman_exact_p_value(0.0, 6), 1.0);
  EXPECT_TRUE(std::isnan(spearman_exact_p_value(0.5, 2)));
  EXPECT_TRUE(std::isnan(spearman_exact_p_value(0.5, kExactSpearmanMaxN + 1)));
}

}  // namespace
}  // namespace autogyro::core::statistics
