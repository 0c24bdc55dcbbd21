// Statistics of a Monte Carlo sample for campaign objectives, constraints and reports. Every
// function reads its input in the order given and is a pure function of it, so a campaign that
// reduces its per-seed values in seed order gets bit-identical results whatever the thread count.
//
//   mean          (1/N) sum x_i
//   percentile p  the type-7 quantile at p / 100 (linear between order statistics, as R and NumPy)
//   max           the largest value
//   cvar alpha    conditional value at risk of the upper tail (larger is worse):
//                 CVaR_a = min_t { t + E[(X - t)+] / (1 - a) } over the empirical distribution
//                 (Rockafellar & Uryasev 2000); a = 0 gives the mean, a -> 1 the maximum.
//   confidence    the Student-t interval mean +- t_{0.975, N-1} s / sqrt(N) (N >= 2)
//
// Thread safety: pure functions.
#pragma once

#include <string>
#include <vector>

namespace autogyro::optimize {

enum class StatisticKind { kMean, kPercentile, kMax, kCvar };

struct Statistic {
  StatisticKind kind = StatisticKind::kMean;
  double percent = 95.0;  // kPercentile: p in (0, 100]
  double alpha = 0.9;     // kCvar: tail level in [0, 1)
  // "mean", "p95", "max", "cvar(0.9)"
  std::string describe() const;
};

// The statistic of `values`; NaN for an empty sample.
double evaluate_statistic(const Statistic& statistic, const std::vector<double>& values);

double sample_mean(const std::vector<double>& values);
double sample_standard_deviation(const std::vector<double>& values);  // N - 1 in the denominator
double sample_percentile(const std::vector<double>& values, double percent);
double sample_cvar(const std::vector<double>& values, double alpha);

// The two-sided 97.5 % quantile of Student's t with `degrees` degrees of freedom (>= 1).
double student_t_975(int degrees);

struct ConfidenceInterval {
  double mean = 0.0;
  double lower = 0.0;  // NaN for fewer than two values
  double upper = 0.0;
  double half_width() const { return 0.5 * (upper - lower); }
};
// The 95 % confidence interval of the mean of `values` (Student t).
ConfidenceInterval mean_confidence_interval(const std::vector<double>& values);

}  // namespace autogyro::optimize
