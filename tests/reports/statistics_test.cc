// Statistics of reports/statistics.h against values computed by hand (the derivations are in the
// comments) or from closed forms.
#include "reports/statistics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

namespace autogyro::reports {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

TEST(ReportStatistics, QuantileIsType7) {
  const std::vector<double> values = {4, 1, 3, 2};  // sorted 1 2 3 4
  EXPECT_DOUBLE_EQ(quantile(values, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(quantile(values, 1.0), 4.0);
  EXPECT_DOUBLE_EQ(quantile(values, 0.25), 1.75);  // h = 3 * 0.25 = 0.75
  EXPECT_DOUBLE_EQ(quantile(values, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(quantile(values, 0.9), 3.7);  // h = 2.7
  const std::vector<double> single = {7.5};
  EXPECT_DOUBLE_EQ(quantile(single, 0.99), 7.5);
  EXPECT_TRUE(std::isnan(quantile(std::vector<double>{}, 0.5)));
  EXPECT_THROW(quantile(values, 1.5), std::invalid_argument);
  EXPECT_THROW(quantile(std::vector<double>{1, NAN}, 0.5), std::invalid_argument);
}

TEST(ReportStatistics, MeanAndSampleStandardDeviation) {
  const std::vector<double> values = {2, 4, 4, 4, 5, 5, 7, 9};  // mean 5, sum of squares 32
  EXPECT_DOUBLE_EQ(mean(values), 5.0);
  EXPECT_DOUBLE_EQ(standard_deviation(values), std::sqrt(32.0 / 7.0));
  EXPECT_TRUE(std::isnan(standard_deviation(std::vector<double>{1.0})));
  EXPECT_TRUE(std::isnan(mean(std::vector<double>{})));
}

TEST(ReportStatistics, DistributionQuantilesMatchTables) {
  EXPECT_NEAR(normal_quantile(0.975), 1.959963984540054, 1e-13);
  EXPECT_NEAR(normal_quantile(0.025), -1.959963984540054, 1e-13);
  EXPECT_NEAR(normal_quantile(0.5), 0.0, 1e-15);
  EXPECT_NEAR(normal_quantile(1e-6), -4.753424308822899, 1e-11);
  EXPECT_NEAR(normal_cdf(1.0), 0.8413447460685429, 1e-15);
  // Student t: the table values t_{0.975, nu}.
  EXPECT_NEAR(student_t_quantile(0.975, 1), 12.706204736174707, 1e-9);
  EXPECT_NEAR(student_t_quantile(0.975, 4), 2.7764451051977987, 1e-11);
  EXPECT_NEAR(student_t_quantile(0.975, 11), 2.2009851600916384, 1e-11);
  EXPECT_NEAR(student_t_quantile(0.025, 11), -2.2009851600916384, 1e-11);
  // nu = 3 closed form: 1/2 + (1/pi) (t/sqrt3 / (1 + t^2/3) + atan(t/sqrt3)) at t = 2.
  EXPECT_NEAR(student_t_cdf(2.0, 3), 0.9303370157205785, 1e-13);
  EXPECT_NEAR(student_t_cdf(-2.0, 3), 1 - 0.9303370157205785, 1e-13);
  EXPECT_THROW(student_t_quantile(1.0, 3), std::invalid_argument);
  EXPECT_THROW(student_t_cdf(1.0, 0), std::invalid_argument);
}

TEST(ReportStatistics, IncompleteBetaAndBinomial) {
  EXPECT_NEAR(regularized_incomplete_beta(0.3, 1, 1), 0.3, 1e-15);
  EXPECT_NEAR(regularized_incomplete_beta(0.3, 2, 1), 0.09, 1e-15);
  EXPECT_NEAR(regularized_incomplete_beta(0.5, 7.5, 7.5), 0.5, 1e-14);
  // Binomial(12, 1/2): F(2) = (1 + 12 + 66) / 4096, F(9) = 1 - F(2).
  EXPECT_NEAR(binomial_cdf(2, 12, 0.5), 79.0 / 4096.0, 1e-15);
  EXPECT_NEAR(binomial_cdf(9, 12, 0.5), 1 - 79.0 / 4096.0, 1e-15);
  EXPECT_EQ(binomial_cdf(-1, 12, 0.5), 0.0);
  EXPECT_EQ(binomial_cdf(12, 12, 0.5), 1.0);
  // Binomial(12, 0.95): F(9) = 1 - P(10) - P(11) - P(12).
  const double p10 = 66 * std::pow(0.95, 10) * 0.05 * 0.05, p11 = 12 * std::pow(0.95, 11) * 0.05, p12 = std::pow(0.95, 12);
  EXPECT_NEAR(binomial_cdf(9, 12, 0.95), 1 - p10 - p11 - p12, 1e-14);
}

TEST(ReportStatistics, MeanIntervalUsesStudentT) {
  // 1..5: mean 3, sd sqrt(2.5), se sqrt(0.5), t_{0.975,4} = 2.7764451051977987.
  const std::vector<double> values = {1, 2, 3, 4, 5};
  const Interval interval = mean_interval(values, 0.95);
  const double half_width = 2.7764451051977987 * std::sqrt(0.5);
  EXPECT_NEAR(interval.lower, 3 - half_width, 1e-11);
  EXPECT_NEAR(interval.upper, 3 + half_width, 1e-11);
  EXPECT_EQ(interval.confidence, 0.95);
  const Interval normal = mean_interval_normal(values, 0.95);
  EXPECT_NEAR(normal.upper, 3 + 1.959963984540054 * std::sqrt(0.5), 1e-12);
  EXPECT_TRUE(std::isnan(mean_interval(std::vector<double>{1.0}).lower));
  EXPECT_THROW(mean_interval(values, 1.0), std::invalid_argument);
}

TEST(ReportStatistics, MedianIntervalFromOrderStatistics) {
  // n = 12, p = 1/2, alpha/2 = 0.025: F(2) = 0.0193 <= 0.025 < F(3) = 0.0730, so l = 3;
  // F(9) = 0.9807 >= 0.975 > F(8) = 0.9270, so u = 10. Coverage F(9) - F(2) = 0.96142578125.
  std::vector<double> values;
  for (int k = 12; k >= 1; --k) values.push_back(10.0 * k);  // x_(i) = 10 i
  const Interval median = quantile_interval(values, 0.5, 0.95);
  EXPECT_EQ(median.lower, 30.0);
  EXPECT_EQ(median.upper, 100.0);
  EXPECT_NEAR(median.confidence, 1 - 2 * 79.0 / 4096.0, 1e-14);
}

TEST(ReportStatistics, HighQuantileIntervalIsUnboundedAboveForSmallSamples) {
  // n = 12, p = 0.95: F(9) = 0.01957 <= 0.025 < F(10) = 0.118, so l = 10; F(11) = 0.46 < 0.975:
  // no finite u. Coverage 1 - F(9).
  std::vector<double> values;
  for (int k = 1; k <= 12; ++k) values.push_back(k);
  const Interval p95 = quantile_interval(values, 0.95, 0.95);
  EXPECT_EQ(p95.lower, 10.0);
  EXPECT_EQ(p95.upper, kInfinity);
  EXPECT_NEAR(p95.confidence, 1 - binomial_cdf(9, 12, 0.95), 1e-14);
  // P5 mirrors it.
  const Interval p5 = quantile_interval(values, 0.05, 0.95);
  EXPECT_EQ(p5.lower, -kInfinity);
  EXPECT_EQ(p5.upper, 3.0);
  // Large n: the interval brackets the estimate and has at least the requested coverage.
  std::vector<double> many;
  for (int k = 0; k < 2000; ++k) many.push_back(std::sin(k * 1.37) * 100);
  const Interval p99 = quantile_interval(many, 0.99, 0.95);
  EXPECT_LE(p99.lower, quantile(many, 0.99));
  EXPECT_GE(p99.upper, quantile(many, 0.99));
  EXPECT_GE(p99.confidence, 0.95);
  EXPECT_LT(p99.confidence, 0.97);
}

TEST(ReportStatistics, WilsonInterval) {
  // 0 of 12: lower 0, upper (z^2/n) / (1 + z^2/n) = 0.24249400665524087.
  const Interval none = wilson_interval(0, 12, 0.95);
  EXPECT_NEAR(none.lower, 0.0, 1e-15);
  EXPECT_NEAR(none.upper, 0.24249400665524087, 1e-12);
  // 3 of 12: centre (p + z^2/2n) / (1 + z^2/n), half-width z / (1 + z^2/n) sqrt(p q / n + z^2 / 4n^2).
  const Interval three = wilson_interval(3, 12, 0.95);
  EXPECT_NEAR(three.lower, 0.08894166839405476, 1e-12);
  EXPECT_NEAR(three.upper, 0.5323053349335656, 1e-12);
  const Interval all = wilson_interval(12, 12, 0.95);
  EXPECT_NEAR(all.lower, 1 - 0.24249400665524087, 1e-12);
  EXPECT_NEAR(all.upper, 1.0, 1e-15);
  const Interval nothing = wilson_interval(0, 0);
  EXPECT_EQ(nothing.lower, 0.0);
  EXPECT_EQ(nothing.upper, 1.0);
  EXPECT_THROW(wilson_interval(13, 12), std::invalid_argument);
}

TEST(ReportStatistics, ExceedanceCurveCountsValuesAtOrAbove) {
  const std::vector<double> values = {3, 1, 2, 2};
  const std::vector<ExceedancePoint> curve = exceedance_curve(values);
  ASSERT_EQ(curve.size(), 3u);
  EXPECT_EQ(curve[0].value, 1.0);
  EXPECT_EQ(curve[0].probability, 1.0);
  EXPECT_EQ(curve[1].value, 2.0);
  EXPECT_EQ(curve[1].probability, 0.75);
  EXPECT_EQ(curve[2].value, 3.0);
  EXPECT_EQ(curve[2].probability, 0.25);
  EXPECT_TRUE(exceedance_curve(std::vector<double>{}).empty());
}

TEST(ReportStatistics, HistogramBins) {
  const std::vector<double> values = {0, 1, 2, 3, 4, 4, 10};
  const Histogram bins = histogram(values, 5);  // width 2: [0,2) [2,4) [4,6) [6,8) [8,10]
  EXPECT_EQ(bins.lower, 0.0);
  EXPECT_EQ(bins.bin_width, 2.0);
  EXPECT_EQ(bins.counts, (std::vector<std::int64_t>{2, 2, 2, 0, 1}));
  EXPECT_EQ(bins.bin_center(0), 1.0);
  const Histogram flat = histogram(std::vector<double>{5, 5}, 2);
  EXPECT_EQ(flat.lower, 4.5);
  EXPECT_EQ(flat.counts, (std::vector<std::int64_t>{0, 2}));
  EXPECT_EQ(default_bin_count(12), 5);     // ceil(2 * 2.289) = 5
  EXPECT_EQ(default_bin_count(1000), 20);  // 2 * 10
  EXPECT_EQ(default_bin_count(10000000), 60);
}

TEST(ReportStatistics, SpearmanWithTies) {
  // y ranks (1, 2, 3.5, 5, 3.5) against (1..5): sum dx dy = 8, sum dx^2 = 10, sum dy^2 = 9.5.
  const std::vector<double> x = {1, 2, 3, 4, 5};
  const std::vector<double> y = {5, 6, 7, 8, 7};
  EXPECT_EQ(average_ranks(y), (std::vector<double>{1, 2, 3.5, 5, 3.5}));
  const RankCorrelation correlation = spearman(x, y);
  EXPECT_NEAR(correlation.rho, 8 / std::sqrt(95.0), 1e-15);
  EXPECT_EQ(correlation.n, 5u);
  // t = rho sqrt(3 / (1 - rho^2)), p = 2 P(T_3 > t).
  const double t = correlation.rho * std::sqrt(3 / (1 - correlation.rho * correlation.rho));
  EXPECT_NEAR(correlation.p_value, 2 * (1 - student_t_cdf(t, 3)), 1e-14);
  // Monotone but not linear: rho = -1 exactly.
  const std::vector<double> falling = {100, 10, 1, 0.1, 0.01};
  EXPECT_DOUBLE_EQ(spearman(x, falling).rho, -1.0);
  EXPECT_FALSE(correlation.exact_p_value);  // ties: Student's t
  // Untied and n <= 9: the exact permutation p-value, 2 of the 5! rank orders reach |rho| = 1.
  EXPECT_TRUE(spearman(x, falling).exact_p_value);
  EXPECT_DOUBLE_EQ(spearman(x, falling).p_value, 2.0 / 120.0);
  // Larger untied samples: the Edgeworth series; the exact value at |rho| = 1 is 2 / 12! = 4.2e-9.
  std::vector<double> wide(12), wide_falling(12);
  for (int k = 0; k < 12; ++k) wide[k] = k, wide_falling[k] = -k * k;
  EXPECT_FALSE(spearman(wide, wide_falling).exact_p_value);
  EXPECT_EQ(spearman(wide, wide_falling).p_method, RankCorrelation::PMethod::kEdgeworth);
  EXPECT_LT(spearman(wide, wide_falling).p_value, 1e-5);
  // Larger samples with ties: Student's t, 0 at |rho| = 1.
  std::vector<double> tied = wide, tied_falling = wide_falling;
  tied[1] = tied[0];
  tied_falling[1] = tied_falling[0];
  EXPECT_EQ(spearman(tied, tied_falling).p_method, RankCorrelation::PMethod::kStudentT);
  EXPECT_EQ(spearman(tied, tied_falling).p_value, 0.0);
  EXPECT_TRUE(std::isnan(spearman(x, std::vector<double>{2, 2, 2, 2, 2}).rho));
  EXPECT_THROW(spearman(x, std::vector<double>{1, 2}), std::invalid_argument);
}

TEST(ReportStatistics, BootstrapIsReproducibleAndAgreesWithTheTInterval) {
  std::vector<double> values;
  for (int k = 0; k < 400; ++k) values.push_back(std::sin(k * 0.731) * 3 + 10);
  auto statistic = [](std::span<const double> sample) { return mean(sample); };
  const Interval first = bootstrap_interval(values, statistic, 0.95, 2000, 7);
  const Interval again = bootstrap_interval(values, statistic, 0.95, 2000, 7);
  EXPECT_EQ(first.lower, again.lower);
  EXPECT_EQ(first.upper, again.upper);
  const Interval t = mean_interval(values, 0.95);
  const double width = t.upper - t.lower;
  EXPECT_NEAR(first.lower, t.lower, 0.1 * width);
  EXPECT_NEAR(first.upper, t.upper, 0.1 * width);
  EXPECT_THROW(bootstrap_interval(values, statistic, 0.95, 0), std::invalid_argument);
}

TEST(ReportStatistics, SummaryCollectsTheKpiColumns) {
  std::vector<double> values;
  for (int k = 1; k <= 12; ++k) values.push_back(k);
  const Summary summary = summarize(values, {0.05, 0.5, 0.95, 0.99});
  EXPECT_EQ(summary.n, 12u);
  EXPECT_DOUBLE_EQ(summary.mean, 6.5);
  EXPECT_DOUBLE_EQ(summary.standard_deviation, std::sqrt(13.0));  // sum (k - 6.5)^2 = 143, / 11
  EXPECT_EQ(summary.minimum, 1.0);
  EXPECT_EQ(summary.maximum, 12.0);
  ASSERT_EQ(summary.quantiles.size(), 4u);
  EXPECT_DOUBLE_EQ(summary.quantiles[1].value, 6.5);
  EXPECT_EQ(summary.quantiles[1].interval.lower, 3.0);
  EXPECT_EQ(summary.quantiles[1].interval.upper, 10.0);
  EXPECT_DOUBLE_EQ(summary.quantiles[3].value, 11.89);  // h = 11 * 0.99 = 10.89
  const Summary empty = summarize(std::vector<double>{}, {0.5});
  EXPECT_EQ(empty.n, 0u);
  EXPECT_TRUE(std::isnan(empty.mean));
  EXPECT_TRUE(std::isnan(empty.quantiles[0].value));
}

// The Edgeworth p-value of Spearman's rho against the exact distribution at n = 10, enumerated here
// (all 10! rank orders): S = sum d^2 counted per value, two-sided p = 2 min(P(S >= s), P(S <= s)).
TEST(ReportStatistics, SpearmanEdgeworthAgreesWithTheEnumeratedDistributionAtTen) {
  constexpr int n = 10;
  std::array<int, n> order{};
  for (int k = 0; k < n; ++k) order[k] = k;
  const int range = (n * n * n - n) / 3;  // the largest S
  std::vector<double> count(range + 1, 0.0);
  double total = 0;
  do {
    int s = 0;
    for (int k = 0; k < n; ++k) s += (order[k] - k) * (order[k] - k);
    count[s] += 1;
    total += 1;
  } while (std::next_permutation(order.begin(), order.end()));
  std::vector<double> at_most(range + 1, 0.0);  // P(S <= s)
  double running = 0;
  for (int s = 0; s <= range; ++s) at_most[s] = (running += count[s]) / total;
  double worst = 0, worst_relative = 0;  // relative: where the exact p >= 0.02
  int compared = 0;
  for (int s = 0; s <= range; s += 2) {
    const double lower = at_most[s], upper = 1.0 - (s > 0 ? at_most[s - 1] : 0.0);
    const double exact = std::min(1.0, 2 * std::min(lower, upper));
    const double rho = 1.0 - 6.0 * s / (n * n * n - n);
    const double approximate = spearman_edgeworth_p_value(rho, n);
    worst = std::max(worst, std::fabs(approximate - exact));
    if (exact >= 0.02) worst_relative = std::max(worst_relative, std::fabs(approximate - exact) / exact);
    ++compared;
  }
  EXPECT_EQ(compared, range / 2 + 1);
  EXPECT_LT(worst, 1.5e-3);
  EXPECT_LT(worst_relative, 0.05);
  // At the tables' two-sided critical values for n = 10 (5 %: |rho| = 0.648, S = 58; 1 %:
  // rho = -0.794, S = 296) the exact p-values are 0.04898 and 0.00878.
  EXPECT_NEAR(spearman_edgeworth_p_value(0.648, n), 0.04898, 5e-4);
  EXPECT_NEAR(spearman_edgeworth_p_value(-0.794, n), 0.00878, 1.5e-3);
  EXPECT_LT(spearman_edgeworth_p_value(0.648, n), 0.05);
  EXPECT_TRUE(std::isnan(spearman_edgeworth_p_value(0.5, 9)));
  EXPECT_TRUE(std::isnan(spearman_edgeworth_p_value(1.5, 20)));
}

}  // namespace
}  // namespace autogyro::reports
