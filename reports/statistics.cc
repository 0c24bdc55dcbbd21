#include "reports/statistics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>

#include "core/statistics.h"

namespace autogyro::reports {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfinity = std::numeric_limits<double>::infinity();

void require_finite(std::span<const double> values, const char* function) {
  for (std::size_t k = 0; k < values.size(); ++k) {
    if (!std::isfinite(values[k])) {
      throw std::invalid_argument(std::string(function) + ": value " + std::to_string(k) + " of the sample is " +
                                  std::to_string(values[k]) + "; only finite values are allowed");
    }
  }
}

void require_probability(double probability, const char* function) {
  if (!(probability >= 0.0 && probability <= 1.0)) {
    throw std::invalid_argument(std::string(function) + ": probability " + std::to_string(probability) +
                                " is outside [0, 1]");
  }
}

void require_confidence(double confidence, const char* function) {
  if (!(confidence > 0.0 && confidence < 1.0)) {
    throw std::invalid_argument(std::string(function) + ": confidence " + std::to_string(confidence) +
                                " is outside (0, 1)");
  }
}

std::vector<double> sorted_copy(std::span<const double> values) {
  std::vector<double> sorted(values.begin(), values.end());
  std::sort(sorted.begin(), sorted.end());
  return sorted;
}

}  // namespace

// ---- Descriptive statistics ------------------------------------------------------------------

double quantile_sorted(std::span<const double> sorted, double probability) {
  require_probability(probability, "quantile");
  return core::statistics::quantile_sorted(sorted, probability);
}

double quantile(std::span<const double> values, double probability) {
  require_finite(values, "quantile");
  const std::vector<double> sorted = sorted_copy(values);
  return quantile_sorted(sorted, probability);
}

double mean(std::span<const double> values) {
  require_finite(values, "mean");
  return core::statistics::mean(values);
}

double standard_deviation(std::span<const double> values) {
  require_finite(values, "standard_deviation");
  return core::statistics::standard_deviation(values);
}

// ---- Distributions ---------------------------------------------------------------------------

double normal_cdf(double x) {
  if (std::isnan(x)) return kNaN;
  if (std::isinf(x)) return x > 0 ? 1.0 : 0.0;
  return core::statistics::normal_cdf(x);
}

double normal_quantile(double p) {
  if (!(p > 0.0 && p < 1.0)) {
    throw std::invalid_argument("normal_quantile: p " + std::to_string(p) + " is outside (0, 1)");
  }
  return core::statistics::normal_quantile(p);
}

double regularized_incomplete_beta(double x, double a, double b) {
  if (!(a > 0.0 && b > 0.0) || !(x >= 0.0 && x <= 1.0)) {
    throw std::invalid_argument("regularized_incomplete_beta: needs a > 0, b > 0 and x in [0, 1], got x = " +
                                std::to_string(x) + ", a = " + std::to_string(a) + ", b = " + std::to_string(b));
  }
  return core::statistics::regularized_incomplete_beta(x, a, b);
}

double student_t_cdf(double t, double degrees_of_freedom) {
  if (!(degrees_of_freedom > 0.0)) {
    throw std::invalid_argument("student_t_cdf: degrees of freedom " + std::to_string(degrees_of_freedom) +
                                " must be > 0");
  }
  if (std::isnan(t)) return kNaN;
  if (std::isinf(t)) return t > 0 ? 1.0 : 0.0;
  return core::statistics::student_t_cdf(t, degrees_of_freedom);
}

double student_t_quantile(double p, double degrees_of_freedom) {
  if (!(p > 0.0 && p < 1.0)) {
    throw std::invalid_argument("student_t_quantile: p " + std::to_string(p) + " is outside (0, 1)");
  }
  if (!(degrees_of_freedom > 0.0)) {
    throw std::invalid_argument("student_t_quantile: degrees of freedom " + std::to_string(degrees_of_freedom) +
                                " must be > 0");
  }
  return core::statistics::student_t_quantile(p, degrees_of_freedom);
}

double binomial_cdf(std::int64_t k, std::int64_t trials, double probability) {
  if (trials < 0) throw std::invalid_argument("binomial_cdf: trials " + std::to_string(trials) + " must be >= 0");
  require_probability(probability, "binomial_cdf");
  if (k < 0) return 0.0;
  if (k >= trials) return 1.0;
  if (probability == 0.0) return 1.0;
  if (probability == 1.0) return 0.0;
  return core::statistics::binomial_cdf(k, trials, probability);
}

// ---- Confidence intervals --------------------------------------------------------------------

namespace {

Interval mean_interval_with(std::span<const double> values, double confidence, bool student) {
  require_confidence(confidence, "mean_interval");
  require_finite(values, "mean_interval");
  if (values.size() < 2) return {kNaN, kNaN, confidence};
  const double n = static_cast<double>(values.size());
  const double p = 0.5 * (1.0 + confidence);
  const double critical = student ? student_t_quantile(p, n - 1.0) : normal_quantile(p);
  const double half_width = critical * standard_deviation(values) / std::sqrt(n);
  const double centre = mean(values);
  return {centre - half_width, centre + half_width, confidence};
}

}  // namespace

Interval mean_interval(std::span<const double> values, double confidence) {
  return mean_interval_with(values, confidence, true);
}

Interval mean_interval_normal(std::span<const double> values, double confidence) {
  return mean_interval_with(values, confidence, false);
}

Interval bootstrap_interval(std::span<const double> values,
                            const std::function<double(std::span<const double>)>& statistic, double confidence,
                            int resamples, std::uint64_t seed) {
  require_confidence(confidence, "bootstrap_interval");
  require_finite(values, "bootstrap_interval");
  if (resamples < 1) {
    throw std::invalid_argument("bootstrap_interval: resamples " + std::to_string(resamples) + " must be >= 1");
  }
  if (values.empty()) return {kNaN, kNaN, confidence};
  std::mt19937_64 engine(seed);
  std::vector<double> resample(values.size());
  std::vector<double> statistics;
  statistics.reserve(static_cast<std::size_t>(resamples));
  for (int r = 0; r < resamples; ++r) {
    for (double& value : resample) value = values[engine() % values.size()];
    const double s = statistic(resample);
    if (std::isfinite(s)) statistics.push_back(s);
  }
  if (statistics.empty()) return {kNaN, kNaN, confidence};
  std::sort(statistics.begin(), statistics.end());
  const double alpha = 1.0 - confidence;
  return {quantile_sorted(statistics, 0.5 * alpha), quantile_sorted(statistics, 1.0 - 0.5 * alpha), confidence};
}

Interval quantile_interval(std::span<const double> values, double probability, double confidence) {
  require_probability(probability, "quantile_interval");
  require_confidence(confidence, "quantile_interval");
  require_finite(values, "quantile_interval");
  if (values.empty()) return {kNaN, kNaN, confidence};
  const std::vector<double> sorted = sorted_copy(values);
  const auto n = static_cast<std::int64_t>(sorted.size());
  const double tail = 0.5 * (1.0 - confidence);
  constexpr double kSlack = 1e-12;  // exact ties such as F(2) = alpha/2 must not flip on rounding
  auto F = [&](std::int64_t k) { return binomial_cdf(k, n, probability); };

  // Largest l in [1, n] with F(l - 1) <= tail; 0 if none.
  std::int64_t l = 0;
  if (F(0) <= tail + kSlack) {
    std::int64_t low = 1, high = n;
    while (low < high) {
      const std::int64_t middle = low + (high - low + 1) / 2;
      if (F(middle - 1) <= tail + kSlack) low = middle;
      else high = middle - 1;
    }
    l = low;
  }
  // Smallest u in [1, n] with F(u - 1) >= 1 - tail; n + 1 if none.
  std::int64_t u = n + 1;
  if (F(n - 1) >= 1.0 - tail - kSlack) {
    std::int64_t low = 1, high = n;
    while (low < high) {
      const std::int64_t middle = low + (high - low) / 2;
      if (F(middle - 1) >= 1.0 - tail - kSlack) high = middle;
      else low = middle + 1;
    }
    u = low;
  }
  const double coverage = (u > n ? 1.0 : F(u - 1)) - (l < 1 ? 0.0 : F(l - 1));
  return {l < 1 ? -kInfinity : sorted[static_cast<std::size_t>(l - 1)],
          u > n ? kInfinity : sorted[static_cast<std::size_t>(u - 1)], coverage};
}

Interval wilson_interval(std::int64_t successes, std::int64_t trials, double confidence) {
  require_confidence(confidence, "wilson_interval");
  if (successes < 0 || successes > trials) {
    throw std::invalid_argument("wilson_interval: needs 0 <= successes <= trials, got " + std::to_string(successes) +
                                " of " + std::to_string(trials));
  }
  if (trials == 0) return {0.0, 1.0, confidence};
  const double n = static_cast<double>(trials);
  const double rate = static_cast<double>(successes) / n;
  const double z = normal_quantile(0.5 * (1.0 + confidence));
  const double z2 = z * z;
  const double denominator = 1.0 + z2 / n;
  const double centre = (rate + z2 / (2.0 * n)) / denominator;
  const double half_width = z / denominator * std::sqrt(rate * (1.0 - rate) / n + z2 / (4.0 * n * n));
  return {std::max(0.0, centre - half_width), std::min(1.0, centre + half_width), confidence};
}

// ---- Distributions of a sample ---------------------------------------------------------------

std::vector<ExceedancePoint> exceedance_curve(std::span<const double> values) {
  require_finite(values, "exceedance_curve");
  const std::vector<double> sorted = sorted_copy(values);
  const double n = static_cast<double>(sorted.size());
  std::vector<ExceedancePoint> curve;
  for (std::size_t k = 0; k < sorted.size(); ++k) {
    if (k > 0 && sorted[k] == sorted[k - 1]) continue;
    curve.push_back({sorted[k], static_cast<double>(sorted.size() - k) / n});
  }
  return curve;
}

Histogram histogram(std::span<const double> values, int bin_count) {
  require_finite(values, "histogram");
  if (bin_count < 1) throw std::invalid_argument("histogram: bin_count " + std::to_string(bin_count) + " must be >= 1");
  Histogram result;
  if (values.empty()) {
    result.lower = kNaN;
    result.bin_width = kNaN;
    return result;
  }
  const auto [smallest, largest] = std::minmax_element(values.begin(), values.end());
  double lower = *smallest, upper = *largest;
  if (!(upper > lower)) {
    lower -= 0.5;
    upper += 0.5;
  }
  result.lower = lower;
  result.bin_width = (upper - lower) / bin_count;
  result.counts.assign(static_cast<std::size_t>(bin_count), 0);
  for (double value : values) {
    auto bin = static_cast<std::int64_t>(std::floor((value - lower) / result.bin_width));
    bin = std::clamp<std::int64_t>(bin, 0, bin_count - 1);
    ++result.counts[static_cast<std::size_t>(bin)];
  }
  return result;
}

int default_bin_count(std::size_t sample_size) {
  const double rice = std::ceil(2.0 * std::cbrt(static_cast<double>(sample_size)));
  return static_cast<int>(std::clamp(rice, 5.0, 60.0));
}

// ---- Rank correlation ------------------------------------------------------------------------

std::vector<double> average_ranks(std::span<const double> values) {
  require_finite(values, "average_ranks");
  std::vector<std::size_t> order(values.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) { return values[i] < values[j]; });
  std::vector<double> ranks(values.size());
  for (std::size_t start = 0; start < order.size();) {
    std::size_t end = start + 1;
    while (end < order.size() && values[order[end]] == values[order[start]]) ++end;
    const double rank = 0.5 * static_cast<double>(start + 1 + end);  // average of ranks start+1..end
    for (std::size_t k = start; k < end; ++k) ranks[order[k]] = rank;
    start = end;
  }
  return ranks;
}

RankCorrelation spearman(std::span<const double> x, std::span<const double> y) {
  if (x.size() != y.size()) {
    throw std::invalid_argument("spearman: x has " + std::to_string(x.size()) + " values and y " +
                                std::to_string(y.size()));
  }
  RankCorrelation result;
  result.n = x.size();
  result.rho = kNaN;
  result.p_value = kNaN;
  if (x.size() < 2) {
    require_finite(x, "spearman");
    require_finite(y, "spearman");
    return result;
  }
  const std::vector<double> rx = average_ranks(x);
  const std::vector<double> ry = average_ranks(y);
  const double centre = 0.5 * static_cast<double>(x.size() + 1);  // the mean of the ranks 1..n
  double sxy = 0.0, sxx = 0.0, syy = 0.0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    sxy += (rx[k] - centre) * (ry[k] - centre);
    sxx += (rx[k] - centre) * (rx[k] - centre);
    syy += (ry[k] - centre) * (ry[k] - centre);
  }
  if (sxx <= 0.0 || syy <= 0.0) return result;
  result.rho = std::clamp(sxy / std::sqrt(sxx * syy), -1.0, 1.0);
  // Untied ranks of a small sample: the exact permutation p-value (the t approximation is poor
  // there); otherwise Student's t with n - 2 degrees of freedom.
  auto untied = [](const std::vector<double>& ranks) {
    std::vector<double> sorted = ranks;
    std::sort(sorted.begin(), sorted.end());
    return std::adjacent_find(sorted.begin(), sorted.end()) == sorted.end();
  };
  const bool no_ties = untied(rx) && untied(ry);
  if (x.size() >= 3 && x.size() <= core::statistics::kExactSpearmanMaxN && no_ties) {
    result.p_value = core::statistics::spearman_exact_p_value(result.rho, x.size());
    result.exact_p_value = true;
    result.p_method = RankCorrelation::PMethod::kExact;
  } else if (x.size() > core::statistics::kExactSpearmanMaxN && no_ties) {
    result.p_value = spearman_edgeworth_p_value(result.rho, x.size());
    result.p_method = RankCorrelation::PMethod::kEdgeworth;
  } else if (x.size() >= 3) {
    result.p_method = RankCorrelation::PMethod::kStudentT;
    const double dof = static_cast<double>(x.size() - 2);
    if (std::fabs(result.rho) >= 1.0) {
      result.p_value = 0.0;
    } else {
      const double t = result.rho * std::sqrt(dof / (1.0 - result.rho * result.rho));
      result.p_value = std::min(1.0, 2.0 * student_t_cdf(-std::fabs(t), dof));
    }
  }
  return result;
}

const char* to_string(RankCorrelation::PMethod method) {
  switch (method) {
    case RankCorrelation::PMethod::kExact: return "exact";
    case RankCorrelation::PMethod::kEdgeworth: return "Edgeworth";
    case RankCorrelation::PMethod::kStudentT: return "t";
    case RankCorrelation::PMethod::kNone: break;
  }
  return "";
}

namespace {

// P(S >= s) for Spearman's S = sum d^2 of n untied pairs: the Edgeworth series of Best and Roberts
// (1975, AS 89), whose coefficients are those of the published algorithm.
double spearman_s_upper_tail(double s, double n) {
  const double b = 1.0 / n;
  const double x = (6.0 * (s - 1.0) * b / (n * n - 1.0) - 1.0) * std::sqrt(n - 1.0);
  const double y = x * x;
  const double u =
      x * b *
      (0.2274 + b * (0.2531 + 0.1745 * b) +
       y * (-0.0758 + b * (0.1033 + 0.3932 * b) -
            y * b * (0.0879 + 0.0151 * b - y * (0.0072 - 0.0831 * b + y * b * (0.0131 - 4.6e-4 * y)))));
  return std::clamp(u / std::exp(y / 2.0) + (1.0 - normal_cdf(x)), 0.0, 1.0);
}

}  // namespace

double spearman_edgeworth_p_value(double rho, std::size_t n) {
  if (n < 10 || !(rho >= -1.0 && rho <= 1.0)) return kNaN;
  const double m = static_cast<double>(n);
  const double range = (m * m * m - m) / 3.0;  // S runs over the even integers in [0, range]
  const double s = 2.0 * std::round((1.0 - rho) * range / 4.0);
  const double upper = spearman_s_upper_tail(s, m);               // P(S >= s): rho this low or lower
  const double lower = spearman_s_upper_tail(range - s, m);       // P(S <= s) by the symmetry of S
  return std::min(1.0, 2.0 * std::min(upper, lower));
}

// ---- A KPI summary ---------------------------------------------------------------------------

Summary summarize(std::span<const double> values, const std::vector<double>& probabilities, double confidence) {
  require_finite(values, "summarize");
  require_confidence(confidence, "summarize");
  Summary summary;
  summary.n = values.size();
  summary.mean = mean(values);
  summary.mean_interval = mean_interval(values, confidence);
  summary.standard_deviation = standard_deviation(values);
  const std::vector<double> sorted = sorted_copy(values);
  summary.minimum = sorted.empty() ? kNaN : sorted.front();
  summary.maximum = sorted.empty() ? kNaN : sorted.back();
  for (double probability : probabilities) {
    summary.quantiles.push_back(
        {probability, quantile_sorted(sorted, probability), quantile_interval(sorted, probability, confidence)});
  }
  return summary;
}

}  // namespace autogyro::reports
