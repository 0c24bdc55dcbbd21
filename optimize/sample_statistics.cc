#include "optimize/sample_statistics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "core/statistics.h"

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

double sample_mean(const std::vector<double>& values) { return core::statistics::mean(values); }

double sample_standard_deviation(const std::vector<double>& values) { return core::statistics::standard_deviation(values); }

double sample_percentile(const std::vector<double>& values, double percent) {
  if (values.empty()) return kNaN;
  if (!(percent > 0.0 && percent <= 100.0)) throw std::invalid_argument("percentile: p must be in (0, 100]");
  return core::statistics::quantile(values, percent / 100.0);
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
  if (degrees < 1) throw std::invalid_argument("student_t_975: degrees of freedom must be >= 1");
  return core::statistics::student_t_quantile(0.975, degrees);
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
