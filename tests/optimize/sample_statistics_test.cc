#include "optimize/sample_statistics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace autogyro::optimize {
namespace {

TEST(SampleStatistics, MeanPercentileMaxAndCvar) {
  const std::vector<double> values = {4, 1, 3, 2, 5};
  EXPECT_DOUBLE_EQ(sample_mean(values), 3.0);
  EXPECT_DOUBLE_EQ(sample_percentile(values, 50), 3.0);
  EXPECT_DOUBLE_EQ(sample_percentile(values, 95), 4.8);  // type 7: 4 + 0.8 * (5 - 4)
  EXPECT_DOUBLE_EQ(sample_percentile(values, 100), 5.0);
  EXPECT_DOUBLE_EQ(evaluate_statistic({StatisticKind::kMax}, values), 5.0);
  // CVaR at 0.6 of five equally likely values: the mean of the worst 40 %, (4 + 5) / 2.
  EXPECT_NEAR(sample_cvar(values, 0.6), 4.5, 1e-12);
  EXPECT_NEAR(sample_cvar(values, 0.0), 3.0, 1e-12);
  // Between atoms: the worst 30 % is 5 (20 %) and half of 4 (10 %): (5 * 0.2 + 4 * 0.1) / 0.3.
  EXPECT_NEAR(sample_cvar(values, 0.7), (1.0 + 0.4) / 0.3, 1e-12);
  EXPECT_TRUE(std::isnan(sample_mean({})));
  EXPECT_THROW(sample_cvar(values, 1.0), std::invalid_argument);
  EXPECT_THROW(sample_percentile(values, 0.0), std::invalid_argument);
}

TEST(SampleStatistics, DescriptionsNameTheStatistic) {
  EXPECT_EQ((Statistic{StatisticKind::kPercentile, 95.0, 0}).describe(), "p95");
  EXPECT_EQ((Statistic{StatisticKind::kCvar, 0, 0.8}).describe(), "cvar(0.8)");
  EXPECT_EQ(Statistic{}.describe(), "mean");
}

TEST(SampleStatistics, StudentIntervalsMatchTheTables) {
  EXPECT_NEAR(student_t_975(1), 12.706, 1e-3);
  EXPECT_NEAR(student_t_975(7), 2.365, 1e-3);
  EXPECT_NEAR(student_t_975(30), 2.042, 1e-3);
  EXPECT_NEAR(student_t_975(31), 2.0395, 1e-4);
  EXPECT_NEAR(student_t_975(60), 2.0003, 1e-4);
  EXPECT_NEAR(student_t_975(1000), 1.9623, 1e-4);
  const ConfidenceInterval interval = mean_confidence_interval({1, 2, 3, 4, 5, 6, 7, 8});
  EXPECT_DOUBLE_EQ(interval.mean, 4.5);
  EXPECT_NEAR(interval.half_width(), 2.365 * std::sqrt(6.0) / std::sqrt(8.0), 2e-3);
  EXPECT_TRUE(std::isnan(mean_confidence_interval({3}).lower));
}

}  // namespace
}  // namespace autogyro::optimize
