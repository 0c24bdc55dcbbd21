#include "core/statistics.h"

#include <algorithm>
#include <boost/math/distributions/binomial.hpp>
#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/students_t.hpp>
#include <boost/math/special_functions/beta.hpp>
#include <cmath>
#include <limits>
#include <numeric>

namespace autogyro::core::statistics {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

double quantile_sorted(std::span<const double> sorted, double p) {
  if (sorted.empty()) return kNaN;
  const double position = p * static_cast<double>(sorted.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, sorted.size() - 1);
  const double fraction = position - static_cast<double>(below);
  if (fraction == 0.0) return sorted[below];
  return sorted[below] + fraction * (sorted[above] - sorted[below]);
}

double quantile(std::vector<double> values, double p) {
  std::sort(values.begin(), values.end());
  return quantile_sorted(values, p);
}

double mean(std::span<const double> values) {
  if (values.empty()) return kNaN;
  double sum = 0.0;
  for (double value : values) sum += value;
  return sum / static_cast<double>(values.size());
}

double standard_deviation(std::span<const double> values) {
  if (values.size() < 2) return kNaN;
  const double average = mean(values);
  double sum_squares = 0.0;
  for (double value : values) sum_squares += (value - average) * (value - average);
  return std::sqrt(sum_squares / static_cast<double>(values.size() - 1));
}

double normal_cdf(double x) { return boost::math::cdf(boost::math::normal_distribution<double>(), x); }

double normal_quantile(double p) { return boost::math::quantile(boost::math::normal_distribution<double>(), p); }

double student_t_cdf(double t, double degrees_of_freedom) {
  return boost::math::cdf(boost::math::students_t_distribution<double>(degrees_of_freedom), t);
}

double student_t_quantile(double p, double degrees_of_freedom) {
  return boost::math::quantile(boost::math::students_t_distribution<double>(degrees_of_freedom), p);
}

double regularized_incomplete_beta(double x, double a, double b) { return boost::math::ibeta(a, b, x); }

double binomial_cdf(std::int64_t k, std::int64_t trials, double probability) {
  if (k < 0) return 0.0;
  if (k >= trials) return 1.0;
  return boost::math::cdf(boost::math::binomial_distribution<double>(static_cast<double>(trials), probability),
                          static_cast<double>(k));
}

double spearman_exact_p_value(double rho, std::size_t n) {
  if (n < 3 || n > kExactSpearmanMaxN || !std::isfinite(rho)) return kNaN;
  // rho* = 1 - 6 D / (n (n^2 - 1)) with D = sum of squared rank differences: count the
  // permutations whose |rho*| reaches |rho| (a small tolerance for rho computed in floating point).
  const double scale = 6.0 / (static_cast<double>(n) * (static_cast<double>(n * n) - 1.0));
  std::vector<int> ranks(n);
  std::iota(ranks.begin(), ranks.end(), 0);
  std::uint64_t extreme = 0, total = 0;
  const double threshold = std::abs(rho) - 1e-12;
  do {
    long long d = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const long long difference = ranks[i] - static_cast<long long>(i);
      d += difference * difference;
    }
    if (std::abs(1.0 - scale * static_cast<double>(d)) >= threshold) ++extreme;
    ++total;
  } while (std::next_permutation(ranks.begin(), ranks.end()));
  return static_cast<double>(extreme) / static_cast<double>(total);
}

}  // namespace autogyro::core::statistics
