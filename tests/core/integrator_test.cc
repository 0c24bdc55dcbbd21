// Tests of core/integrator.h against exact solutions, for every method.
#include "core/integrator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <ostream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

// ---- Heap-allocation counter ---------------------------------------------------------------------
// advance_to() must not allocate. With glibc, malloc/calloc/realloc defined here interpose the C
// library's for the whole test program (SUNDIALS and operator new included); they forward to
// glibc's __libc_* entry points and count the calls of the current thread. Disabled under
// sanitizers, which bring their own allocator.
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
#define AUTOGYRO_INTEGRATOR_TEST_COUNTS_ALLOCATIONS 1
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* pointer, std::size_t size);
}
namespace {
thread_local long allocation_count = 0;
}  // namespace
extern "C" void* malloc(std::size_t size) noexcept {
  ++allocation_count;
  return __libc_malloc(size);
}
extern "C" void* calloc(std::size_t count, std::size_t size) noexcept {
  ++allocation_count;
  return __libc_calloc(count, size);
}
extern "C" void* realloc(void* pointer, std::size_t size) noexcept {
  ++allocation_count;
  return __libc_realloc(pointer, size);
}
#endif

namespace autogyro::core {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---- Test systems --------------------------------------------------------------------------------

// x' = v, v' = -omega^2 x; from (1, 0) at t = 0: x = cos(omega t), v = -omega sin(omega t).
class Oscillator : public OdeSystem {
 public:
  explicit Oscillator(double omega = 1.0) : omega_(omega) {}
  int dimension() const override { return 2; }
  int right_hand_side(double, const double* y, double* dy) noexcept override {
    dy[0] = y[1];
    dy[1] = -omega_ * omega_ * y[0];
    return 0;
  }

 private:
  double omega_;
};

// y' = -k y.
class Decay : public OdeSystem {
 public:
  explicit Decay(double rate) : rate_(rate) {}
  int dimension() const override { return 1; }
  int right_hand_side(double, const double* y, double* dy) noexcept override {
    dy[0] = -rate_ * y[0];
    return 0;
  }

 private:
  double rate_;
};

// y' = A y with eigenvalues -1 (eigenvector (1, 1)) and -1e4 (eigenvector (1, -1)).
// From (2, 0): y = e^-t (1, 1) + e^(-1e4 t) (1, -1).
class StiffLinear : public OdeSystem {
 public:
  int dimension() const override { return 2; }
  int right_hand_side(double, const double* y, double* dy) noexcept override {
    dy[0] = -5000.5 * y[0] + 4999.5 * y[1];
    dy[1] = 4999.5 * y[0] - 5000.5 * y[1];
    return 0;
  }
};

// 14 damped oscillators (28 states) with weak nearest-neighbour coupling, like the plant's size.
class LinearChain : public OdeSystem {
 public:
  static constexpr int kOscillators = 14;
  int dimension() const override { return 2 * kOscillators; }
  int right_hand_side(double time_s, const double* y, double* dy) noexcept override {
    for (int k = 0; k < kOscillators; ++k) {
      const double omega = 1.0 + 0.7 * k;
      const double left = k > 0 ? y[2 * k - 2] : 0.0;
      const double right = k + 1 < kOscillators ? y[2 * k + 2] : 0.0;
      dy[2 * k] = y[2 * k + 1];
      dy[2 * k + 1] = -omega * omega * y[2 * k] - 0.04 * omega * y[2 * k + 1] + 0.3 * (left + right - 2 * y[2 * k]) +
                      (k == 0 ? std::sin(3.0 * time_s) : 0.0);
    }
    return 0;
  }
};

// Wraps another system and misbehaves for t > fault_time_s.
class Faulty : public OdeSystem {
 public:
  enum class Mode { kNegative, kNaN, kRecoverableOnce, kRecoverableAlways };
  Faulty(OdeSystem& inner, Mode mode, double fault_time_s) : inner_(inner), mode_(mode), fault_time_s_(fault_time_s) {}
  int dimension() const override { return inner_.dimension(); }
  int right_hand_side(double time_s, const double* y, double* dy) noexcept override {
    const int code = inner_.right_hand_side(time_s, y, dy);
    if (time_s <= fault_time_s_) return code;
    switch (mode_) {
      case Mode::kNegative:
        return -1;
      case Mode::kNaN:
        dy[0] = kNaN;
        return 0;
      case Mode::kRecoverableOnce:
        if (recoverable_failures_ == 0) {
          ++recoverable_failures_;
          return 1;
        }
        return code;
      case Mode::kRecoverableAlways:
        ++recoverable_failures_;
        return 1;
    }
    return code;
  }
  int recoverable_failures() const { return recoverable_failures_; }

 private:
  OdeSystem& inner_;
  Mode mode_;
  double fault_time_s_;
  int recoverable_failures_ = 0;
};

// ---- Helpers -------------------------------------------------------------------------------------

struct MethodCase {
  const char* name;
  IntegratorMethod method;
  bool use_verner;
};

void PrintTo(const MethodCase& method, std::ostream* out) { *out << method.name; }

const MethodCase kDormandPrince{"dormand_prince", IntegratorMethod::kAdaptiveRungeKutta, false};
const MethodCase kVerner{"verner", IntegratorMethod::kAdaptiveRungeKutta, true};
const MethodCase kRk4{"rk4", IntegratorMethod::kFixedStepRk4, false};
const MethodCase kBdf{"bdf", IntegratorMethod::kBdf, false};

IntegratorOptions options_for(const MethodCase& method, int dimension, double relative_tolerance,
                              double absolute_tolerance, double fixed_step_s = 1e-3) {
  IntegratorOptions options;
  options.method = method.method;
  options.use_verner = method.use_verner;
  options.relative_tolerance = relative_tolerance;
  options.absolute_tolerances.assign(static_cast<std::size_t>(dimension), absolute_tolerance);
  options.fixed_step_s = fixed_step_s;
  return options;
}

// Advances in intervals of interval_s (stop times k * interval_s, not accumulated) to end_s; every
// advance must succeed and land exactly on its stop time.
void advance_in_intervals(Integrator& integrator, double start_s, double end_s, double interval_s) {
  const long count = std::lround((end_s - start_s) / interval_s);
  for (long k = 1; k <= count; ++k) {
    const double stop = k == count ? end_s : start_s + static_cast<double>(k) * interval_s;
    const IntegrationStatus status = integrator.advance_to(stop);
    ASSERT_EQ(status, IntegrationStatus::kOk) << integrator.failure_message();
    ASSERT_EQ(integrator.time_s(), stop);
  }
}

double oscillator_error(const Integrator& integrator, double omega, double time_s) {
  return std::hypot(integrator.state()[0] - std::cos(omega * time_s),
                    (integrator.state()[1] + omega * std::sin(omega * time_s)) / omega);
}

// ---- Options -------------------------------------------------------------------------------------

std::string rejection(const IntegratorOptions& options, OdeSystem& system) {
  const std::vector<double> y0(static_cast<std::size_t>(system.dimension()), 1.0);
  try {
    Integrator integrator(system, options, 0.0, y0.data());
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "";
}

TEST(IntegratorOptions, DefaultsAreValidOnceTolerancesAreGiven) {
  IntegratorOptions options;
  EXPECT_NE(options.validate(2), "");  // the adaptive default needs one absolute tolerance per state
  options.absolute_tolerances = {1e-8, 1e-8};
  EXPECT_EQ(options.validate(2), "");
  EXPECT_EQ(options.validate(), "");
  IntegratorOptions rk4;
  rk4.method = IntegratorMethod::kFixedStepRk4;
  EXPECT_EQ(rk4.validate(5), "");  // fixed step: tolerances unused, may be empty
}

TEST(IntegratorOptions, BadValuesAreRefusedWithFieldValueAndRange) {
  Oscillator system;
  const IntegratorOptions good = options_for(kDormandPrince, 2, 1e-6, 1e-9);
  ASSERT_EQ(rejection(good, system), "");

  struct Case {
    IntegratorOptions options;
    std::vector<std::string> expected_parts;
  };
  std::vector<Case> cases;
  {
    IntegratorOptions o = good;
    o.relative_tolerance = -1.0;
    cases.push_back({o, {"relative_tolerance", "-1", "[0, 0.1]"}});
  }
  {
    IntegratorOptions o = good;
    o.relative_tolerance = kNaN;
    cases.push_back({o, {"relative_tolerance", "nan"}});
  }
  {
    IntegratorOptions o = good;
    o.absolute_tolerances = {1e-9};
    cases.push_back({o, {"absolute_tolerances", "1 entries", "exactly 2"}});
  }
  {
    IntegratorOptions o = good;
    o.absolute_tolerances = {1e-9, 0.0};
    cases.push_back({o, {"absolute_tolerances[1]", "= 0", "> 0"}});
  }
  {
    IntegratorOptions o = good;
    o.absolute_tolerances = {-1e-9, 1e-9};
    cases.push_back({o, {"absolute_tolerances[0]", "-1e-09"}});
  }
  {
    IntegratorOptions o = good;
    o.no_relative_tolerance = {true};
    cases.push_back({o, {"no_relative_tolerance", "1 entries", "exactly 2"}});
  }
  {
    IntegratorOptions o = options_for(kRk4, 2, 1e-6, 1e-9);
    o.fixed_step_s = 0.0;
    cases.push_back({o, {"fixed_step_s", "= 0", "> 0"}});
  }
  {
    IntegratorOptions o = good;
    o.max_step_s = -0.5;
    cases.push_back({o, {"max_step_s", "-0.5", ">= 0"}});
  }
  {
    IntegratorOptions o = good;
    o.max_steps_per_advance = 0;
    cases.push_back({o, {"max_steps_per_advance", "= 0", ">= 1"}});
  }
  {
    IntegratorOptions o = good;
    o.method = static_cast<IntegratorMethod>(7);
    cases.push_back({o, {"method", "7"}});
  }
  for (const Case& c : cases) {
    const std::string message = rejection(c.options, system);
    EXPECT_EQ(message, c.options.validate(2));
    for (const std::string& part : c.expected_parts) {
      EXPECT_NE(message.find(part), std::string::npos) << "'" << part << "' not in: " << message;
    }
  }
  // A fixed step that is unused by the method is not checked.
  IntegratorOptions unused = good;
  unused.fixed_step_s = -1.0;
  EXPECT_EQ(rejection(unused, system), "");
}

TEST(IntegratorOptions, ConstructorRefusesBadArguments) {
  Oscillator system;
  const IntegratorOptions options = options_for(kDormandPrince, 2, 1e-6, 1e-9);
  const double y0[2] = {1.0, 0.0};
  EXPECT_THROW(Integrator(system, options, 0.0, nullptr), std::invalid_argument);
  EXPECT_THROW(Integrator(system, options, kNaN, y0), std::invalid_argument);
  Decay one_state(1.0);
  EXPECT_THROW(Integrator(one_state, options, 0.0, y0), std::invalid_argument);  // 2 tolerances for 1 state
}

TEST(IntegratorNames, ToStringCoversEveryValue) {
  EXPECT_STREQ(to_string(IntegrationStatus::kOk), "ok");
  EXPECT_STREQ(to_string(IntegrationStatus::kRightHandSideFailed), "right_hand_side_failed");
  EXPECT_STREQ(to_string(IntegrationStatus::kNonFiniteState), "non_finite_state");
  EXPECT_STREQ(to_string(IntegrationStatus::kTooMuchWork), "too_much_work");
  EXPECT_STREQ(to_string(IntegrationStatus::kSolverFailure), "solver_failure");
  EXPECT_STREQ(to_string(IntegratorMethod::kAdaptiveRungeKutta), "adaptive_runge_kutta");
  EXPECT_STREQ(to_string(IntegratorMethod::kFixedStepRk4), "fixed_step_rk4");
  EXPECT_STREQ(to_string(IntegratorMethod::kBdf), "bdf");
}

// ---- Accuracy against exact solutions ------------------------------------------------------------

TEST(IntegratorAccuracy, HarmonicOscillatorAdaptiveDormandPrince) {
  Oscillator system;
  const double y0[2] = {1.0, 0.0};
  Integrator integrator(system, options_for(kDormandPrince, 2, 1e-10, 1e-12), 0.0, y0);
  advance_in_intervals(integrator, 0.0, 10.0, 0.01);
  EXPECT_LT(oscillator_error(integrator, 1.0, 10.0), 1e-9);  // measured 2.8e-13
}

TEST(IntegratorAccuracy, HarmonicOscillatorAdaptiveVerner) {
  Oscillator system;
  const double y0[2] = {1.0, 0.0};
  Integrator integrator(system, options_for(kVerner, 2, 1e-10, 1e-12), 0.0, y0);
  advance_in_intervals(integrator, 0.0, 10.0, 0.01);
  EXPECT_LT(oscillator_error(integrator, 1.0, 10.0), 1e-9);  // measured 9e-15
}

TEST(IntegratorAccuracy, HarmonicOscillatorBdf) {
  Oscillator system;
  const double y0[2] = {1.0, 0.0};
  Integrator integrator(system, options_for(kBdf, 2, 1e-10, 1e-12), 0.0, y0);
  advance_in_intervals(integrator, 0.0, 10.0, 0.01);
  EXPECT_LT(oscillator_error(integrator, 1.0, 10.0), 1e-7);  // measured 2.4e-10
  const IntegratorStatistics statistics = integrator.statistics();
  EXPECT_GT(statistics.jacobian_evaluations, 0);
  // One evaluation per step plus n per difference-quotient Jacobian plus a few for convergence.
  EXPECT_GE(statistics.rhs_evaluations, statistics.steps + 2 * statistics.jacobian_evaluations);
  EXPECT_LT(statistics.rhs_evaluations, 2 * statistics.steps);
}

// RK4's global error is O(h^4): halving the step divides it by about 16. (With SUNDIALS 6.4.1's
// false-FSAL reuse of the classical table this ratio would be 8.)
TEST(IntegratorAccuracy, FixedStepRk4ConvergesAtOrderFour) {
  const double omega = 10.0;
  Oscillator system(omega);
  const double y0[2] = {1.0, 0.0};
  std::vector<double> errors;
  for (const double h : {0.01, 0.005, 0.0025}) {
    Integrator integrator(system, options_for(kRk4, 2, 1e-6, 1e-9, h), 0.0, y0);
    advance_in_intervals(integrator, 0.0, 10.0, 0.01);
    errors.push_back(oscillator_error(integrator, omega, 10.0));
  }
  EXPECT_GT(errors[0] / errors[1], 14.0);
  EXPECT_LT(errors[0] / errors[1], 18.0);
  EXPECT_GT(errors[1] / errors[2], 14.0);
  EXPECT_LT(errors[1] / errors[2], 18.0);
  EXPECT_LT(errors[2], 1e-5);
}

// Each 0.01 s interval with h = 2e-3 is exactly 5 RK4 steps of 4 evaluations (the padded FSAL stage
// is reused by the next step; only the very first step evaluates f(t0, y0) in addition).
TEST(IntegratorAccuracy, FixedStepRk4StepsAndEvaluationsPerInterval) {
  Oscillator system;
  const double y0[2] = {1.0, 0.0};
  Integrator integrator(system, options_for(kRk4, 2, 1e-6, 1e-9, 2e-3), 0.0, y0);
  advance_in_intervals(integrator, 0.0, 1.0, 0.01);
  const IntegratorStatistics statistics = integrator.statistics();
  EXPECT_EQ(statistics.steps, 500);
  EXPECT_EQ(statistics.rhs_evaluations, 4 * 500 + 1);
  EXPECT_EQ(statistics.error_test_failures, 0);
  EXPECT_EQ(statistics.jacobian_evaluations, 0);
  EXPECT_NEAR(statistics.last_step_s, 2e-3, 1e-15);
  // An interval that is not a multiple of the step: ceil(0.013 / 0.002) = 7 equal steps.
  ASSERT_EQ(integrator.advance_to(1.013), IntegrationStatus::kOk);
  EXPECT_EQ(integrator.statistics().steps, 507);
  EXPECT_NEAR(integrator.statistics().last_step_s, 0.013 / 7.0, 1e-12);
}

// Verner 6(5) must beat Dormand-Prince 5(4) at a tight tolerance (with SUNDIALS 6.4.1's false-FSAL
// bug it silently degrades to order 3 and needs far more steps).
TEST(IntegratorAccuracy, VernerNeedsFewerStepsThanDormandPrinceAtTightTolerance) {
  Oscillator system;
  const double y0[2] = {1.0, 0.0};
  Integrator dormand_prince(system, options_for(kDormandPrince, 2, 1e-11, 1e-13), 0.0, y0);
  Integrator verner(system, options_for(kVerner, 2, 1e-11, 1e-13), 0.0, y0);
  ASSERT_EQ(dormand_prince.advance_to(100.0), IntegrationStatus::kOk);
  ASSERT_EQ(verner.advance_to(100.0), IntegrationStatus::kOk);
  EXPECT_LT(oscillator_error(verner, 1.0, 100.0), 1e-8);
  EXPECT_LT(verner.statistics().steps, dormand_prince.statistics().steps * 3 / 4);
}

// Every 0.01 s interval ends on a stop time. DP 5(4) is FSAL (6 new stages per step) and the
// padded Verner 6(5) too (8); the stop-time output must not cost extra evaluations (SUNDIALS 6.4.1
// would spend 1 (DP) or 4 (Verner) more per advance in its default quartic/quintic interpolant).
TEST(IntegratorAccuracy, AdaptiveEvaluationsPerStep) {
  Oscillator system;
  const double y0[2] = {1.0, 0.0};
  for (const auto& [method, stages] : {std::pair{kDormandPrince, 6L}, std::pair{kVerner, 8L}}) {
    Integrator integrator(system, options_for(method, 2, 1e-10, 1e-12), 0.0, y0);
    advance_in_intervals(integrator, 0.0, 10.0, 0.01);
    const IntegratorStatistics statistics = integrator.statistics();
    const long attempts = statistics.steps + statistics.error_test_failures;
    EXPECT_GE(statistics.steps, 1000) << method.name;
    EXPECT_GE(statistics.rhs_evaluations, stages * attempts) << method.name;
    EXPECT_LE(statistics.rhs_evaluations, stages * attempts + 10) << method.name;
    EXPECT_GT(statistics.last_step_s, 0.0) << method.name;
  }
}

class IntegratorEachMethod : public ::testing::TestWithParam<MethodCase> {};

TEST_P(IntegratorEachMethod, ExponentialDecay) {
  Decay system(2.0);
  const double y0[1] = {3.0};
  Integrator integrator(system, options_for(GetParam(), 1, 1e-9, 1e-12), 0.0, y0);
  advance_in_intervals(integrator, 0.0, 5.0, 0.01);
  const double exact = 3.0 * std::exp(-10.0);
  EXPECT_NEAR(integrator.state()[0], exact, 1e-6 * exact);
}

// Irregular stop times, including ones that are not representable sums of the previous interval.
TEST_P(IntegratorEachMethod, StopTimesLandExactly) {
  Oscillator system;
  const double y0[2] = {1.0, 0.0};
  Integrator integrator(system, options_for(GetParam(), 2, 1e-9, 1e-12), 0.0, y0);
  double stop = 0.0;
  for (int k = 1; k <= 400; ++k) {
    stop += 0.0137 + 1e-3 * (k % 3) + (k % 7 == 0 ? 1.0 / 3.0 : 0.0);
    ASSERT_EQ(integrator.advance_to(stop), IntegrationStatus::kOk) << integrator.failure_message();
    ASSERT_EQ(integrator.time_s(), stop);
  }
  EXPECT_LT(oscillator_error(integrator, 1.0, stop), 1e-5);
  EXPECT_TRUE(integrator.failure_message().empty());
  // Advancing to the current time is a no-op; a stop time in the past is refused without harm.
  EXPECT_EQ(integrator.advance_to(stop), IntegrationStatus::kOk);
  EXPECT_EQ(integrator.advance_to(stop - 1.0), IntegrationStatus::kSolverFailure);
  EXPECT_NE(integrator.failure_message().find("stop time"), std::string::npos);
  EXPECT_EQ(integrator.time_s(), stop);
  EXPECT_EQ(integrator.advance_to(stop + 0.01), IntegrationStatus::kOk);
}

TEST_P(IntegratorEachMethod, RightHandSideFailureIsReportedAndSticky) {
  Oscillator inner;
  Faulty system(inner, Faulty::Mode::kNegative, 0.5);
  const double y0[2] = {1.0, 0.0};
  Integrator integrator(system, options_for(GetParam(), 2, 1e-8, 1e-10), 0.0, y0);
  EXPECT_EQ(integrator.advance_to(0.4), IntegrationStatus::kOk);
  EXPECT_EQ(integrator.advance_to(1.0), IntegrationStatus::kRightHandSideFailed);
  EXPECT_NE(integrator.failure_message().find("returned -1"), std::string::npos) << integrator.failure_message();
  // Stopped near the fault (an FSAL method fails in the evaluation at the end of its last step).
  EXPECT_GE(integrator.time_s(), 0.4);
  EXPECT_LT(integrator.time_s(), 0.6);
  // Sticky until reset_state.
  const long evaluations = integrator.statistics().rhs_evaluations;
  EXPECT_EQ(integrator.advance_to(1.0), IntegrationStatus::kRightHandSideFailed);
  EXPECT_EQ(integrator.statistics().rhs_evaluations, evaluations);
  integrator.reset_state(0.0, y0);
  EXPECT_TRUE(integrator.failure_message().empty());
  EXPECT_EQ(integrator.advance_to(0.3), IntegrationStatus::kOk);
}

TEST_P(IntegratorEachMethod, NanDerivativeIsANonFiniteState) {
  Oscillator inner;
  Faulty system(inner, Faulty::Mode::kNaN, 0.5);
  const double y0[2] = {1.0, 0.0};
  Integrator integrator(system, options_for(GetParam(), 2, 1e-8, 1e-10), 0.0, y0);
  EXPECT_EQ(integrator.advance_to(1.0), IntegrationStatus::kNonFiniteState);
  EXPECT_NE(integrator.failure_message().find("derivative[0]"), std::string::npos) << integrator.failure_message();
  EXPECT_TRUE(std::isfinite(integrator.state()[0]));
  EXPECT_EQ(integrator.advance_to(2.0), IntegrationStatus::kNonFiniteState);
}

TEST_P(IntegratorEachMethod, NonFiniteInitialStateIsANonFiniteState) {
  Oscillator system;
  const double y0[2] = {kNaN, 0.0};
  Integrator integrator(system, options_for(GetParam(), 2, 1e-8, 1e-10), 0.0, y0);
  EXPECT_EQ(integrator.advance_to(1.0), IntegrationStatus::kNonFiniteState);
  EXPECT_NE(integrator.failure_message().find("state[0]"), std::string::npos) << integrator.failure_message();
}

TEST_P(IntegratorEachMethod, TooManyStepsIsTooMuchWorkAndMayContinue) {
  Oscillator system;
  const double y0[2] = {1.0, 0.0};
  IntegratorOptions options = options_for(GetParam(), 2, 1e-10, 1e-12, 1e-3);
  options.max_steps_per_advance = 10;
  Integrator integrator(system, options, 0.0, y0);
  EXPECT_EQ(integrator.advance_to(10.0), IntegrationStatus::kTooMuchWork);
  EXPECT_NE(integrator.failure_message().find("too_much_work"), std::string::npos) << integrator.failure_message();
  const double first = integrator.time_s();
  EXPECT_GT(first, 0.0);
  EXPECT_LT(first, 10.0);
  EXPECT_EQ(integrator.advance_to(10.0), IntegrationStatus::kTooMuchWork);  // not sticky: continues
  EXPECT_GT(integrator.time_s(), first);
  EXPECT_LT(oscillator_error(integrator, 1.0, integrator.time_s()), 1e-6);
}

// After a jump in the state the integration restarts from the new state.
TEST_P(IntegratorEachMethod, ResetStateRestartsFromTheNewState) {
  Oscillator system;
  const double y0[2] = {1.0, 0.0};
  Integrator integrator(system, options_for(GetParam(), 2, 1e-10, 1e-12), 0.0, y0);
  advance_in_intervals(integrator, 0.0, 1.0, 0.01);
  const IntegratorStatistics before = integrator.statistics();
  const double jumped[2] = {0.0, 2.0};  // x = 2 sin(t - 1), v = 2 cos(t - 1)
  integrator.reset_state(1.0, jumped);
  EXPECT_EQ(integrator.time_s(), 1.0);
  EXPECT_EQ(integrator.state()[1], 2.0);
  const IntegratorStatistics at_reset = integrator.statistics();
  EXPECT_EQ(at_reset.steps, before.steps);
  EXPECT_EQ(at_reset.jacobian_evaluations, before.jacobian_evaluations);
  advance_in_intervals(integrator, 1.0, 3.0, 0.01);
  EXPECT_NEAR(integrator.state()[0], 2.0 * std::sin(2.0), 2e-6);
  EXPECT_NEAR(integrator.state()[1], 2.0 * std::cos(2.0), 2e-6);
  const IntegratorStatistics after = integrator.statistics();
  EXPECT_GT(after.steps, before.steps);  // cumulative across the reset
  EXPECT_GT(after.rhs_evaluations, before.rhs_evaluations);
  EXPECT_GE(after.jacobian_evaluations, before.jacobian_evaluations);
  // A reset may also go back in time.
  integrator.reset_state(0.0, y0);
  advance_in_intervals(integrator, 0.0, 1.0, 0.01);
  EXPECT_LT(oscillator_error(integrator, 1.0, 1.0), 2e-6);
}

// reset_state() is a restart: what follows is bit-identical to a fresh Integrator at that point.
TEST_P(IntegratorEachMethod, ResetStateIsEquivalentToAFreshIntegrator) {
  LinearChain system;
  std::vector<double> y0(28, 0.1);
  std::vector<double> jumped(28, -0.05);
  const IntegratorOptions options = options_for(GetParam(), 28, 1e-7, 1e-9, 2e-3);
  Integrator reset(system, options, 0.0, y0.data());
  advance_in_intervals(reset, 0.0, 1.0, 0.01);
  reset.reset_state(1.0, jumped.data());
  Integrator fresh(system, options, 1.0, jumped.data());
  advance_in_intervals(reset, 1.0, 2.0, 0.01);
  advance_in_intervals(fresh, 1.0, 2.0, 0.01);
  EXPECT_EQ(std::memcmp(reset.state(), fresh.state(), 28 * sizeof(double)), 0);
  EXPECT_GT(reset.statistics().steps, fresh.statistics().steps);  // cumulative
}

// advance_to and reset_state must not touch the heap, not even in the first call (SUNDIALS' lazy
// allocations happen in the constructor's warm-up), nor on failure paths.
TEST_P(IntegratorEachMethod, AdvanceDoesNotAllocate) {
#if defined(AUTOGYRO_INTEGRATOR_TEST_COUNTS_ALLOCATIONS)
  LinearChain system;
  std::vector<double> y0(28, 0.1);
  Integrator integrator(system, options_for(GetParam(), 28, 1e-7, 1e-9, 2e-3), 0.0, y0.data());
  const long before = allocation_count;
  for (int k = 1; k <= 200; ++k) ASSERT_EQ(integrator.advance_to(0.01 * k), IntegrationStatus::kOk);
  integrator.reset_state(2.0, y0.data());
  for (int k = 201; k <= 300; ++k) ASSERT_EQ(integrator.advance_to(0.01 * k), IntegrationStatus::kOk);
  const IntegratorStatistics statistics = integrator.statistics();
  EXPECT_EQ(allocation_count - before, 0);
  EXPECT_GT(statistics.steps, 0);
  // Failure paths do not allocate either.
  const long before_failure = allocation_count;
  EXPECT_EQ(integrator.advance_to(1.0), IntegrationStatus::kSolverFailure);
  Oscillator inner;
  Faulty faulty(inner, Faulty::Mode::kNaN, 0.5);
  const double start[2] = {1.0, 0.0};
  Integrator failing(faulty, options_for(GetParam(), 2, 1e-8, 1e-10), 0.0, start);
  const long before_nan = allocation_count;
  EXPECT_EQ(failing.advance_to(1.0), IntegrationStatus::kNonFiniteState);
  EXPECT_EQ(allocation_count - before_nan, 0);
  EXPECT_EQ(before_nan - before_failure > 0, true);  // constructing does allocate (sanity check)
#else
  GTEST_SKIP() << "allocation counting needs glibc without sanitizers";
#endif
}

INSTANTIATE_TEST_SUITE_P(Integrator, IntegratorEachMethod, ::testing::Values(kDormandPrince, kVerner, kRk4, kBdf),
                         [](const ::testing::TestParamInfo<MethodCase>& info) { return std::string(info.param.name); });

// ---- Recoverable right-hand-side failures --------------------------------------------------------

// CVODE retries a step whose right-hand side failed recoverably (> 0) with a smaller step.
TEST(IntegratorRecoverable, BdfRecoversFromOneRecoverableFailure) {
  Oscillator inner;
  Faulty system(inner, Faulty::Mode::kRecoverableOnce, 0.5);
  const double y0[2] = {1.0, 0.0};
  Integrator integrator(system, options_for(kBdf, 2, 1e-8, 1e-10), 0.0, y0);
  advance_in_intervals(integrator, 0.0, 2.0, 0.01);
  EXPECT_EQ(system.recoverable_failures(), 1);
  EXPECT_LT(oscillator_error(integrator, 1.0, 2.0), 1e-5);
}

// SUNDIALS 6.4.1 ERKStep does not retry: a recoverable failure ends the advance.
TEST(IntegratorRecoverable, ErkStepTreatsARecoverableFailureAsAFailure) {
  Oscillator inner;
  Faulty system(inner, Faulty::Mode::kRecoverableOnce, 0.5);
  const double y0[2] = {1.0, 0.0};
  Integrator integrator(system, options_for(kDormandPrince, 2, 1e-8, 1e-10), 0.0, y0);
  EXPECT_EQ(integrator.advance_to(1.0), IntegrationStatus::kRightHandSideFailed);
  EXPECT_NE(integrator.failure_message().find("recoverable"), std::string::npos) << integrator.failure_message();
}

// A right-hand side that keeps failing recoverably ends in a failure, never a hang.
TEST(IntegratorRecoverable, PersistentRecoverableFailureEnds) {
  for (const MethodCase& method : {kDormandPrince, kRk4, kBdf}) {
    Oscillator inner;
    Faulty system(inner, Faulty::Mode::kRecoverableAlways, 0.5);
    const double y0[2] = {1.0, 0.0};
    IntegratorOptions options = options_for(method, 2, 1e-8, 1e-10);
    options.max_steps_per_advance = 10000;
    Integrator integrator(system, options, 0.0, y0);
    const IntegrationStatus status = integrator.advance_to(1.0);
    EXPECT_NE(status, IntegrationStatus::kOk) << method.name;
    EXPECT_FALSE(integrator.failure_message().empty()) << method.name;
  }
}

// ---- Stiffness -----------------------------------------------------------------------------------

TEST(IntegratorStiff, BdfTakesFarFewerStepsThanTheExplicitMethod) {
  StiffLinear system;
  const double y0[2] = {2.0, 0.0};
  Integrator bdf(system, options_for(kBdf, 2, 1e-6, 1e-9), 0.0, y0);
  Integrator explicit_rk(system, options_for(kDormandPrince, 2, 1e-6, 1e-9), 0.0, y0);
  advance_in_intervals(bdf, 0.0, 10.0, 0.1);
  advance_in_intervals(explicit_rk, 0.0, 10.0, 0.1);
  const double exact = std::exp(-10.0);
  for (const Integrator* integrator : {&bdf, &explicit_rk}) {
    EXPECT_NEAR(integrator->state()[0], exact, 1e-3 * exact + 1e-8);
    EXPECT_NEAR(integrator->state()[1], exact, 1e-3 * exact + 1e-8);
  }
  const long bdf_steps = bdf.statistics().steps;
  const long explicit_steps = explicit_rk.statistics().steps;
  EXPECT_LT(10 * bdf_steps, explicit_steps) << "bdf " << bdf_steps << " explicit " << explicit_steps;
  EXPECT_GT(explicit_steps, 10000);  // the stability limit |lambda| h < ~3.3 at lambda = -1e4
}

// ---- Unbounded angle with no relative tolerance ---------------------------------------------------

// A rotor-like azimuth growing without bound next to an oscillator: x' = v, v' = -x,
// psi' = 30 + ripple sin(30 t). From (1, 0, 0): psi = 30 t + (ripple / 30) (1 - cos 30 t), about
// 3e5 rad at t = 1e4 s.
class AngleAndOscillator : public OdeSystem {
 public:
  explicit AngleAndOscillator(double ripple) : ripple_(ripple) {}
  int dimension() const override { return 3; }
  int right_hand_side(double time_s, const double* y, double* dy) noexcept override {
    dy[0] = y[1];
    dy[1] = -y[0];
    dy[2] = 30.0 + ripple_ * std::sin(30.0 * time_s);
    return 0;
  }
  double exact_angle(double time_s) const { return 30.0 * time_s + ripple_ / 30.0 * (1.0 - std::cos(30.0 * time_s)); }

 private:
  double ripple_;
};

struct AngleRun {
  double oscillator_error = 0.0;
  double angle_error = 0.0;
  long steps = 0;
};

// ripple < 0: the oscillator alone. Advanced in 1 s intervals to 1e4 s.
AngleRun run_angle(const MethodCase& method, double ripple, bool no_relative_tolerance_on_angle) {
  AngleAndOscillator angle_system(std::max(ripple, 0.0));
  Oscillator oscillator_system;
  const bool with_angle = ripple >= 0.0;
  OdeSystem& system = with_angle ? static_cast<OdeSystem&>(angle_system) : oscillator_system;
  IntegratorOptions options = options_for(method, system.dimension(), 1e-8, 1e-10);
  if (with_angle) {
    options.absolute_tolerances[2] = 1e-8;  // rad
    options.no_relative_tolerance = {false, false, no_relative_tolerance_on_angle};
  }
  const double y0[3] = {1.0, 0.0, 0.0};
  Integrator integrator(system, options, 0.0, y0);
  constexpr int kEnd = 10000;
  for (int k = 1; k <= kEnd; ++k) {
    if (integrator.advance_to(static_cast<double>(k)) != IntegrationStatus::kOk) {
      ADD_FAILURE() << integrator.failure_message();
      return {1e300, 1e300, 0};
    }
  }
  AngleRun run;
  run.oscillator_error = oscillator_error(integrator, 1.0, kEnd);
  if (with_angle) run.angle_error = std::fabs(integrator.state()[2] - angle_system.exact_angle(kEnd));
  run.steps = integrator.statistics().steps;
  return run;
}

// psi = 30 t reaches 3e5 rad; with no_relative_tolerance its weight stays 1/atol. The oscillator
// is as accurate as when integrated alone (up to the sqrt(3/2) of the WRMS norm over 3 states;
// measured ratio 1.24 for DP, 1.17 for BDF) and psi stays exact to ~1e-8 rad.
TEST(IntegratorUnboundedAngle, ConstantRateAngleDoesNotDegradeTheOscillator) {
  for (const MethodCase& method : {kDormandPrince, kBdf}) {
    const AngleRun alone = run_angle(method, -1.0, false);
    const AngleRun with_angle = run_angle(method, 0.0, true);
    EXPECT_LT(with_angle.oscillator_error, 1.5 * alone.oscillator_error) << method.name;
    EXPECT_LT(with_angle.angle_error, 1e-6) << method.name;
  }
}

// With a rate ripple only psi's own error estimate sees, a relative tolerance on psi lets its error
// grow with |psi| (rtol * 3e5 rad = 3e-3 rad per step allowed): measured 1.1e-4 rad against
// 1.7e-7 rad with no_relative_tolerance, whose oscillator error is also no worse than alone.
TEST(IntegratorUnboundedAngle, NoRelativeToleranceControlsTheAngleError) {
  const AngleRun alone = run_angle(kDormandPrince, -1.0, false);
  const AngleRun absolute = run_angle(kDormandPrince, 0.5, true);
  const AngleRun relative = run_angle(kDormandPrince, 0.5, false);
  EXPECT_LT(absolute.angle_error, 2e-6);
  EXPECT_GT(relative.angle_error, 50.0 * absolute.angle_error);
  EXPECT_LT(absolute.oscillator_error, 1.5 * alone.oscillator_error);
  EXPECT_GT(absolute.steps, relative.steps);  // the angle's error now drives the step
}

// ---- Parallel runs -------------------------------------------------------------------------------

std::vector<double> run_chain(const MethodCase& method, int seed) {
  LinearChain system;
  std::vector<double> y0(28);
  for (int i = 0; i < 28; ++i) y0[static_cast<std::size_t>(i)] = 0.01 * ((i * 7 + seed * 13) % 11) - 0.05;
  Integrator integrator(system, options_for(method, 28, 1e-7, 1e-9, 2e-3), 0.0, y0.data());
  for (int k = 1; k <= 300; ++k) {
    if (integrator.advance_to(0.01 * k) != IntegrationStatus::kOk) return {};
  }
  std::vector<double> result(integrator.state(), integrator.state() + 28);
  const IntegratorStatistics statistics = integrator.statistics();
  result.push_back(static_cast<double>(statistics.steps));
  result.push_back(static_cast<double>(statistics.rhs_evaluations));
  return result;
}

TEST(IntegratorParallel, ThreadsGiveTheSameBitsAsSerialRuns) {
  const std::vector<MethodCase> methods = {kDormandPrince, kVerner, kRk4, kBdf};
  constexpr int kSeeds = 3;
  std::vector<std::vector<double>> serial;
  for (const MethodCase& method : methods) {
    for (int seed = 0; seed < kSeeds; ++seed) serial.push_back(run_chain(method, seed));
  }
  std::vector<std::vector<double>> parallel(serial.size());
  std::vector<std::thread> threads;
  for (std::size_t job = 0; job < serial.size(); ++job) {
    threads.emplace_back([&, job] {
      parallel[job] = run_chain(methods[job / kSeeds], static_cast<int>(job % kSeeds));
    });
  }
  for (std::thread& thread : threads) thread.join();
  for (std::size_t job = 0; job < serial.size(); ++job) {
    ASSERT_FALSE(serial[job].empty());
    ASSERT_EQ(serial[job].size(), parallel[job].size());
    EXPECT_EQ(std::memcmp(serial[job].data(), parallel[job].data(), serial[job].size() * sizeof(double)), 0)
        << methods[job / kSeeds].name << " seed " << job % kSeeds;
  }
}

}  // namespace
}  // namespace autogyro::core
