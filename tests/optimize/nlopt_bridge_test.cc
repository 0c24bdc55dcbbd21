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

double shifted_bowl_in_the_unit_box(const std::vector<double>& x) {
  return std::pow(x[0] - 0.3, 2) + 10.0 * std::pow(x[1] - 0.2, 2);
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

// min (x0 - 0.8)^2 + (x1 - 0.8)^2  subject to  x0 + x1 <= 1  ->  (0.5, 0.5)
ConstrainedValue disc_with_a_cut(const std::vector<double>& x) {
  return {std::pow(x[0] - 0.8, 2) + std::pow(x[1] - 0.8, 2), {x[0] + x[1] - 1.0}};
}

OptimizerOptions unit_box(const std::string& algorithm, int evaluations) {
  OptimizerOptions options;
  options.algorithm = algorithm;
  options.lower_bounds = {0, 0};
  options.upper_bounds = {1, 1};
  options.max_evaluations = evaluations;
  options.relative_x_tolerance = 0;
  options.absolute_x_tolerance = {1e-6, 1e-6};
  options.initial_step = {0.1, 0.1};
  return options;
}

TEST(NloptBridge, NativeConstraintsAreHonouredByCobylaIsresAndAuglag) {
  for (const std::string algorithm : {"LN_COBYLA", "GN_ISRES", "AUGLAG"}) {
    OptimizerOptions options = unit_box(algorithm, algorithm == "GN_ISRES" ? 4000 : 600);
    if (algorithm == "AUGLAG") options.local_algorithm = "LN_BOBYQA";
    options.constraint_tolerance = 1e-6;
    const OptimizerResult result = minimize_constrained(disc_with_a_cut, 1, {0.1, 0.2}, options);
    EXPECT_TRUE(result.constraints_native) << algorithm;
    EXPECT_TRUE(result.best_feasible) << algorithm;
    EXPECT_LE(result.best_constraints[0], 1e-6) << algorithm;
    const double tolerance = algorithm == "GN_ISRES" ? 0.05 : 2e-3;
    EXPECT_NEAR(result.best_point[0], 0.5, tolerance) << algorithm << " " << result.termination;
    EXPECT_NEAR(result.best_point[1], 0.5, tolerance) << algorithm;
  }
}

TEST(NloptBridge, BoundOnlyAlgorithmsUseTheQuadraticPenalty) {
  for (const std::string algorithm : {"LN_BOBYQA", "LN_SBPLX", "GN_DIRECT_L"}) {
    OptimizerOptions options = unit_box(algorithm, algorithm == "GN_DIRECT_L" ? 3000 : 800);
    options.penalty_weight = 1e6;
    const OptimizerResult result = minimize_constrained(disc_with_a_cut, 1, {0.1, 0.2}, options);
    EXPECT_FALSE(result.constraints_native) << algorithm;
    // The exterior penalty's optimum lies just outside: (0.5 + 0.3 / (1 + 2w)) in each coordinate.
    EXPECT_NEAR(result.best_point[0] + result.best_point[1], 1.0, 2e-3) << algorithm;
    EXPECT_NEAR(result.best_point[0], 0.5, 2e-2) << algorithm;
  }
  EXPECT_FALSE(handles_constraints_natively("LN_BOBYQA"));
  EXPECT_TRUE(handles_constraints_natively("LN_COBYLA"));
  EXPECT_TRUE(needs_local_algorithm("G_MLSL_LDS"));
  EXPECT_FALSE(needs_local_algorithm("LN_SBPLX"));
}

TEST(NloptBridge, MlslStopsThanksToTheLocalOptimizersOwnTolerances) {
  OptimizerOptions options = unit_box("G_MLSL_LDS", 400);
  options.local_algorithm = "LN_BOBYQA";
  options.local_max_evaluations = 60;
  options.local_absolute_x_tolerance = {1e-4, 1e-4};
  const OptimizerResult result = minimize(shifted_bowl_in_the_unit_box, {0.9, 0.9}, options);
  EXPECT_LE(result.evaluations, 400);
  EXPECT_NEAR(result.best_point[0], 0.3, 1e-2);
  EXPECT_NEAR(result.best_point[1], 0.2, 1e-2);
}

TEST(NloptBridge, EachPointIsComputedOnceForObjectiveAndConstraints) {
  int calls = 0;
  const ConstrainedObjective counted = [&](const std::vector<double>& x) {
    ++calls;
    return disc_with_a_cut(x);
  };
  const OptimizerResult result = minimize_constrained(counted, 1, {0.1, 0.2}, unit_box("LN_COBYLA", 50));
  EXPECT_EQ(calls, result.evaluations);
  EXPECT_LE(calls, 50);
}

TEST(NloptBridge, AnExternalStopEndsTheRunWithTheBestPointSoFar) {
  OptimizerOptions options = unit_box("LN_BOBYQA", 1000);
  int calls = 0;
  options.stop_requested = [&] { return calls >= 7; };
  const Objective counted = [&](const std::vector<double>& x) {
    ++calls;
    return shifted_bowl_in_the_unit_box(x);
  };
  const OptimizerResult result = minimize(counted, {0.9, 0.9}, options);
  EXPECT_EQ(result.termination, "FORCED_STOP");
  EXPECT_EQ(calls, 7);
  EXPECT_EQ(result.evaluations, 7);
  EXPECT_TRUE(std::isfinite(result.best_objective));
  EXPECT_LT(result.best_objective, shifted_bowl_in_the_unit_box({0.9, 0.9}));
}

TEST(NloptBridge, ConstraintExceptionsAndNaNsNeverCrossNlopt) {
  int calls = 0;
  const ConstrainedObjective throwing = [&](const std::vector<double>& x) -> ConstrainedValue {
    if (++calls == 4) throw std::out_of_range("constraint blew up");
    return disc_with_a_cut(x);
  };
  EXPECT_THROW(minimize_constrained(throwing, 1, {0.1, 0.2}, unit_box("LN_COBYLA", 50)), std::out_of_range);
  const ConstrainedObjective wrong_count = [](const std::vector<double>& x) { return ConstrainedValue{x[0], {}}; };
  EXPECT_THROW(minimize_constrained(wrong_count, 1, {0.1, 0.2}, unit_box("LN_COBYLA", 50)), std::invalid_argument);
  const ConstrainedObjective nan_constraint = [](const std::vector<double>& x) {
    ConstrainedValue value = disc_with_a_cut(x);
    if (x[0] > 0.7) value.constraints[0] = std::numeric_limits<double>::quiet_NaN();
    return value;
  };
  const OptimizerResult result = minimize_constrained(nan_constraint, 1, {0.1, 0.2}, unit_box("LN_COBYLA", 200));
  EXPECT_TRUE(result.best_feasible);
  EXPECT_NEAR(result.best_point[0], 0.5, 1e-2);
}

TEST(NloptBridge, StepsAndTolerancesMustMatchTheDimension) {
  OptimizerOptions options = unit_box("LN_BOBYQA", 10);
  options.initial_step = {0.1};
  try {
    minimize(shifted_bowl_in_the_unit_box, {0.5, 0.5}, options);
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("initial_step"), std::string::npos) << error.what();
  }
  options = unit_box("LN_BOBYQA", 10);
  EXPECT_THROW(minimize(shifted_bowl_in_the_unit_box, {1.5, 0.5}, options), std::invalid_argument);
}

}  // namespace
}  // namespace autogyro::optimize
