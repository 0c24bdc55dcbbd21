#include "optimize/nlopt_bridge.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace autogyro::optimize {
namespace {

double shifted_bowl(const std::vector<double>& x) {
  return std::pow(x[0] - 0.3, 2) + 10.0 * std::pow(x[1] + 0.2, 2);
}

TEST(NloptBridge, LocalAlgorithmsFindTheMinimumOfABowl) {
  for (const std::string algorithm : {"LN_BOBYQA", "LN_COBYLA", "LN_SBPLX"}) {
    OptimizerOptions options;
    options.algorithm = algorithm;
    options.lower_bounds = {-1, -1};
    options.upper_bounds = {1, 1};
    options.relative_x_tolerance = 1e-8;
    options.max_evaluations = 2000;
    const OptimizerResult result = minimize(shifted_bowl, {0.9, 0.9}, options);
    EXPECT_NEAR(result.best_point[0], 0.3, 1e-3) << algorithm;
    EXPECT_NEAR(result.best_point[1], -0.2, 1e-3) << algorithm;
    EXPECT_GT(result.evaluations, 0);
  }
}

TEST(NloptBridge, ObjectiveExceptionsComeBackAfterNloptStops) {
  OptimizerOptions options;
  options.lower_bounds = {-1};
  options.upper_bounds = {1};
  int calls = 0;
  auto throwing = [&](const std::vector<double>&) -> double {
    if (++calls == 3) throw std::domain_error("simulation blew up");
    return 1.0;
  };
  EXPECT_THROW(minimize(throwing, {0.5}, options), std::domain_error);
  EXPECT_EQ(calls, 3);
}

TEST(NloptBridge, NonFiniteValuesBecomeAFinitePenalty) {
  OptimizerOptions options;
  options.algorithm = "LN_COBYLA";
  options.lower_bounds = {-1};
  options.upper_bounds = {1};
  auto partly_nan = [](const std::vector<double>& x) {
    return x[0] > 0.2 ? std::numeric_limits<double>::quiet_NaN() : std::pow(x[0] + 0.5, 2);
  };
  const OptimizerResult result = minimize(partly_nan, {0.1}, options);
  EXPECT_GT(result.non_finite_evaluations, 0);
  EXPECT_TRUE(std::isfinite(result.best_objective));
  EXPECT_NEAR(result.best_point[0], -0.5, 1e-2);
}

TEST(NloptBridge, BadOptionsAreRefusedByName) {
  OptimizerOptions options;
  options.lower_bounds = {-1};
  options.upper_bounds = {1};
  options.algorithm = "LN_MAGIC";
  try {
    minimize(shifted_bowl, {0.0}, options);
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("algorithm = 'LN_MAGIC'"), std::string::npos);
  }
  options.algorithm = "G_MLSL_LDS";
  EXPECT_THROW(minimize(shifted_bowl, {0.0}, options), std::invalid_argument);
  EXPECT_EQ(nlopt_version(), "2.7.1");
}

}  // namespace
}  // namespace autogyro::optimize
