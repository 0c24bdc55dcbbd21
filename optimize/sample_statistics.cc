#include "optimize/sample_statistics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace autogyro::optimize {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

std::string Statistic::describe() const {
  char text[48];
  switch (kind) {
    case StatisticKind::kMean: return "mean";
    case StatisticKind::kPercentile: std::snprintf(text, sizeof text, "p%g", percent); return text;
    case StatisticKind::kMax: return "max";
    case StatisticKind::kCvar: std::snprintf(text, sizeof text, "cvar(%g)", alpha); return text;
  }
  return "?";
}

double sample_mean(const std::vector<double>& values) {
  if (values.empty()) return kNaN;
  double sum = 0.0;
  for (double value : values) sum += value;
  return sum / static_cast<double>(values.size());
}

double sample_standard_deviation(const std::vector<double>& values) {
  if (values.size() < 2) return kNaN;
  const double mean = sample_mean(values);
  double sum = 0.0;
  for (double value : values) sum += (value - mean) * (value - mean);
  return std::sqrt(sum / static_cast<double>(values.size() - 1));
}

double sample_percentile(const std::vector<double>& values, double percent) {
  if (values.empty()) return kNaN;
  if (!(percent > 0.0 && percent <= 100.0)) throw std::invalid_argument("percentile: p must be in (0, 100]");
  std::vector<double> sorted = values;
  std::sort(sorted.begin(), sorted.end());
  const double position = percent / 100.0 * static_cast<double>(sorted.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, sorted.size() - 1);
  return sorted[below] + (position - static_cast<double>(below)) * (sorted[above] - sorted[below]);
}

double sample_cvar(const std::vector<double>& values, double alpha) {
  if (values.empty()) return kNaN;
  if (!(alpha >= 0.0 && alpha < 1.0)) throw std::invalid_argument("cvar: alpha must be in [0, 1)");
  // The minimum of the convex, piecewise-linear t + E[(X - t)+] / (1 - alpha) is at a sample value.
  std::vector<double> sorted = values;
  std::sort(sorted.begin(), sorted.end());
  const double n = static_cast<double>(sorted.size());
  double best = std::numeric_limits<double>::infinity();
  for (double t : sorted) {
    double excess = 0.0;
    for (double value : sorted) excess += std::max(0.0, value - t);
    best = std::min(best, t + excess / (n * (1.0 - alpha)));
  }
  return best;
}

double evaluate_statistic(const Statistic& statistic, const std::vector<double>& values) {
  if (values.empty()) return kNaN;
  switch (statistic.kind) {
    case StatisticKind::kMean: return sample_mean(values);
    case StatisticKind::kPercentile: return sample_percentile(values, statistic.percent);
    case StatisticKind::kMax: return *std::max_element(values.begin(), values.end());
    case StatisticKind::kCvar: return sample_cvar(values, statistic.alpha);
  }
  return kNaN;
}

double student_t_975(int degrees) {
  static const double table[] = {12.7062, 4.30265, 3.18245, 2.77645, 2.57058, 2.44691, 2.36462, 2.30600,
                                 2.26216, 2.22814, 2.20099, 2.17881, 2.16037, 2.14479, 2.13145, 2.11991,
                                 2.10982, 2.10092, 2.09302, 2.08596, 2.07961, 2.07387, 2.06866, 2.06390,
                                 2.05954, 2.05553, 2.05183, 2.04841, 2.04523, 2.04227};
  if (degrees < 1) throw std::invalid_argument("student_t_975: degrees of freedom must be >= 1");
  if (degrees <= 30) return table[degrees - 1];
  // Cornish-Fisher expansion around the normal quantile (error < 1e-5 above 30 degrees).
  const double z = 1.959963984540054, v = degrees;
  const double z3 = z * z * z, z5 = z3 * z * z, z7 = z5 * z * z;
  return z + (z3 + z) / (4 * v) + (5 * z5 + 16 * z3 + 3 * z) / (96 * v * v) +
         (3 * z7 + 19 * z5 + 17 * z3 - 15 * z) / (384 * v * v * v);
}

ConfidenceInterval mean_confidence_interval(const std::vector<double>& values) {
  ConfidenceInterval interval;
  interval.mean = sample_mean(values);
  if (values.size() < 2) {
    interval.lower = interval.upper = kNaN;
    return interval;
  }
  const double half = student_t_975(static_cast<int>(values.size()) - 1) * sample_standard_deviation(values) /
                      std::sqrt(static_cast<double>(values.size()));
  interval.lower = interval.mean - half;
  interval.upper = interval.mean + half;
  return interval;
}

}  // namespace autogyro::optimize
