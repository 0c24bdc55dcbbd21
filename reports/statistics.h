// Statistics for robustness reports (engineering-notes A6, "What a robustness statistics report
// usually contains"): quantiles, means with confidence intervals, distribution-free confidence
// intervals for quantiles, Wilson intervals for failure rates, empirical exceedance curves,
// histograms and Spearman rank correlation. The distributions and the descriptive statistics are
// core/statistics.h's (Boost.Math); this layer checks its arguments and names them.
//
// Conventions:
//   - A sample is a span of finite doubles. A NaN or an infinity in it is a caller mistake and
//     throws std::invalid_argument (reports drop missing metrics, stored NULL, before calling).
//   - A confidence level is two-sided and in (0, 1), e.g. 0.95; a probability (quantile level) is
//     in [0, 1]. Anything else throws std::invalid_argument naming the argument and the value.
//   - What the data cannot define is NaN: the mean of no values, the standard deviation of one.
//     An interval bound the data cannot provide at this sample size is -inf or +inf (e.g. the upper
//     bound of a 95 % interval for P99 from 12 runs).
//
// Thread safety: every function is pure (bootstrap_interval() uses its own generator, seeded by
// its argument) and may be called from any number of threads.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

namespace autogyro::reports {

// A two-sided confidence interval. `confidence` is the level actually achieved: the requested
// one for t, normal, Wilson and bootstrap intervals; for order-statistic intervals of quantiles,
// the exact binomial coverage of the chosen order statistics (at least the requested level
// whenever both bounds are finite).
struct Interval {
  double lower = 0.0;
  double upper = 0.0;
  double confidence = 0.0;
};

// ---- Descriptive statistics ------------------------------------------------------------------

// The sample quantile at `probability` with linear interpolation between order statistics
// (Hyndman and Fan type 7, the default of R and NumPy): h = (n - 1) p, x_(floor h) + frac(h)
// (x_(floor h + 1) - x_(floor h)), 0-based. NaN for an empty sample.
double quantile(std::span<const double> values, double probability);
// As quantile() for a sample already sorted ascending (not checked).
double quantile_sorted(std::span<const double> sorted, double probability);

// Arithmetic mean; NaN for an empty sample.
double mean(std::span<const double> values);
// Sample standard deviation (divisor n - 1); NaN for fewer than two values.
double standard_deviation(std::span<const double> values);

// ---- Distributions ---------------------------------------------------------------------------

// Standard normal CDF and its inverse (quantile function); normal_quantile(0.975) = 1.95996...
// @throws std::invalid_argument unless 0 < p < 1.
double normal_cdf(double x);
double normal_quantile(double p);

// Student t CDF and quantile with `degrees_of_freedom` > 0 (real-valued).
// @throws std::invalid_argument unless degrees_of_freedom > 0 (and 0 < p < 1 for the quantile).
double student_t_cdf(double t, double degrees_of_freedom);
double student_t_quantile(double p, double degrees_of_freedom);

// Regularized incomplete beta function I_x(a, b), a, b > 0, x in [0, 1].
double regularized_incomplete_beta(double x, double a, double b);

// P(B <= k) for B ~ Binomial(trials, probability); 0 for k < 0, 1 for k >= trials.
// @throws std::invalid_argument unless trials >= 0 and probability in [0, 1].
double binomial_cdf(std::int64_t k, std::int64_t trials, double probability);

// ---- Confidence intervals --------------------------------------------------------------------

// Interval for the mean: mean -+ t_{(1+c)/2, n-1} sd / sqrt(n). NaN bounds for n < 2.
Interval mean_interval(std::span<const double> values, double confidence = 0.95);
// As mean_interval() with the normal quantile instead of Student's t (large samples).
Interval mean_interval_normal(std::span<const double> values, double confidence = 0.95);

// Percentile bootstrap interval of any statistic: `resamples` resamples of n values drawn with
// replacement (std::mt19937_64 seeded with `seed`, so the result is reproducible), the statistic
// of each, and the type-7 quantiles (1 - c)/2 and (1 + c)/2 of those. NaN bounds for an empty
// sample. @throws std::invalid_argument unless resamples >= 1.
Interval bootstrap_interval(std::span<const double> values,
                            const std::function<double(std::span<const double>)>& statistic,
                            double confidence = 0.95, int resamples = 2000, std::uint64_t seed = 1);

// Distribution-free interval for the quantile at `probability` from order statistics:
// [x_(l), x_(u)] (1-based) with B ~ Binomial(n, p), l the largest rank with P(B < l) <= (1-c)/2
// and u the smallest with P(B >= u) <= (1-c)/2; coverage P(l <= B < u) >= c for any continuous
// distribution. When no such l (u) exists at this n the bound is -inf (+inf); `confidence` is the
// exact coverage of the interval returned. NaN bounds for an empty sample.
Interval quantile_interval(std::span<const double> values, double probability, double confidence = 0.95);

// Wilson score interval for a proportion of `successes` (failures, exceedances) in `trials`.
// [0, 1] for trials == 0. @throws std::invalid_argument unless 0 <= successes <= trials.
Interval wilson_interval(std::int64_t successes, std::int64_t trials, double confidence = 0.95);

// ---- Distributions of a sample ---------------------------------------------------------------

// One point of the empirical exceedance curve: the fraction of the sample >= value.
struct ExceedancePoint {
  double value = 0.0;
  double probability = 0.0;  // in [1/n, 1]: positive, so the curve can be drawn with a log y axis
};
// The curve at every distinct value, ascending: (x, #{x_i >= x} / n). Empty for an empty sample.
std::vector<ExceedancePoint> exceedance_curve(std::span<const double> values);

// Equal-width bins [lower + k width, lower + (k + 1) width), the last bin closed on the right.
struct Histogram {
  double lower = 0.0;
  double bin_width = 0.0;
  std::vector<std::int64_t> counts;
  double bin_center(std::size_t bin) const { return lower + (static_cast<double>(bin) + 0.5) * bin_width; }
};
// The bins span [min, max] of the sample; a sample of equal values gets [v - 0.5, v + 0.5].
// Empty counts for an empty sample. @throws std::invalid_argument unless bin_count >= 1.
Histogram histogram(std::span<const double> values, int bin_count);
// The Rice rule, ceil(2 n^(1/3)), clamped to [5, 60].
int default_bin_count(std::size_t sample_size);

// ---- Rank correlation ------------------------------------------------------------------------

// Ranks 1..n of the values, ties given their average rank.
std::vector<double> average_ranks(std::span<const double> values);

struct RankCorrelation {
  double rho = 0.0;      // Spearman's rho: Pearson correlation of the average ranks; NaN if n < 2
                         // or either variable is constant
  double p_value = 0.0;  // two-sided, by p_method: exact (the n! rank permutations) for
                         // 3 <= n <= 9 without ties; the Edgeworth series of
                         // spearman_edgeworth_p_value() for n >= 10 without ties; with ties,
                         // from t = rho sqrt((n - 2) / (1 - rho^2)) with n - 2 degrees of
                         // freedom. NaN if n < 3 or rho is NaN
  bool exact_p_value = false;  // p_method == kExact
  enum class PMethod { kNone, kExact, kEdgeworth, kStudentT };
  PMethod p_method = PMethod::kNone;
  std::size_t n = 0;
};
// "exact", "Edgeworth", "t" ("" for kNone).
const char* to_string(RankCorrelation::PMethod method);

// The two-sided p-value of Spearman's rho for n >= 10 untied pairs under independence from the
// Edgeworth series of the distribution of S = sum of squared rank differences (Best and Roberts
// 1975, Applied Statistics algorithm AS 89): the upper tail P(S >= s) with a continuity
// correction, x = (6 (s - 1) / (n (n^2 - 1)) - 1) sqrt(n - 1), and the normal tail corrected by
// x/n (c1 + ... ) exp(-x^2 / 2) terms; the two-sided value is 2 min(P(S >= s), P(S <= s)), at
// most 1. S is rounded to the nearest even integer it can take. Accurate to about 1e-3 at n = 10
// (tests: against the enumerated distribution). NaN for n < 10 or a rho outside [-1, 1].
double spearman_edgeworth_p_value(double rho, std::size_t n);
// @throws std::invalid_argument if x and y differ in length.
RankCorrelation spearman(std::span<const double> x, std::span<const double> y);

// ---- A KPI summary ---------------------------------------------------------------------------

struct QuantileEstimate {
  double probability = 0.0;
  double value = 0.0;  // type 7
  Interval interval;   // quantile_interval()
};

struct Summary {
  std::size_t n = 0;
  double mean = 0.0;
  Interval mean_interval;  // Student t
  double standard_deviation = 0.0;
  double minimum = 0.0;
  double maximum = 0.0;
  std::vector<QuantileEstimate> quantiles;  // in the order of `probabilities`
};
// Everything the KPI table shows for one metric. NaN fields for an empty sample.
Summary summarize(std::span<const double> values, const std::vector<double>& probabilities,
                  double confidence = 0.95);

}  // namespace autogyro::reports
