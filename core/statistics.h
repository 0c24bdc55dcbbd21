// One statistics module for every folder (issue 13: the campaign, the reports, the regression
// comparison and the run metrics each had their own type-7 quantile or Student-t quantile). The
// distributions come from Boost.Math; the descriptive statistics are written here once.
//
// Conventions: no validation beyond what the mathematics needs (an empty sample gives NaN, a
// probability outside (0, 1) for a quantile function throws std::domain_error from Boost); the
// callers at the user's edge (reports/statistics.h, optimize/sample_statistics.h) check their
// arguments and name them.
//
// Thread safety: pure functions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace autogyro::core::statistics {

// The sample quantile at probability p in [0, 1] with linear interpolation between order
// statistics (Hyndman and Fan type 7, the default of R and NumPy): h = (n - 1) p,
// x_(floor h) + frac(h) (x_(floor h + 1) - x_(floor h)), 0-based. NaN for an empty sample.
// quantile_sorted() takes a sample already sorted ascending (not checked).
double quantile_sorted(std::span<const double> sorted, double p);
double quantile(std::vector<double> values, double p);

// Arithmetic mean (NaN for none) and sample standard deviation (divisor n - 1; NaN below two).
double mean(std::span<const double> values);
double standard_deviation(std::span<const double> values);

// Standard normal and Student t (real degrees of freedom > 0) CDFs and quantile functions.
double normal_cdf(double x);
double normal_quantile(double p);
double student_t_cdf(double t, double degrees_of_freedom);
double student_t_quantile(double p, double degrees_of_freedom);
// Regularized incomplete beta function I_x(a, b), a, b > 0, x in [0, 1].
double regularized_incomplete_beta(double x, double a, double b);
// P(B <= k) for B ~ Binomial(trials, probability); 0 for k < 0, 1 for k >= trials.
double binomial_cdf(std::int64_t k, std::int64_t trials, double probability);

// The exact two-sided p-value of Spearman's rho for n untied pairs under independence:
// P(|rho*| >= |rho|) over the n! equally likely rank permutations, enumerated
// (kExactSpearmanMaxN! = 362880 permutations at most). NaN for n < 3 or n > kExactSpearmanMaxN.
inline constexpr std::size_t kExactSpearmanMaxN = 9;
double spearman_exact_p_value(double rho, std::size_t n);

}  // namespace autogyro::core::statistics
