// Per-step overhead of the integrators (core/integrator.h) on a cheap 28-state linear system,
// advanced in 0.01 s controller intervals as the simulator does. The right-hand side costs a few
// tens of ns, so time_per_step is almost entirely SUNDIALS and wrapper overhead; compare with
// BM_IntegratorChainRhs (one bare right-hand side call).
//
// Counters: steps/advance and rhs/advance are averages per 0.01 s interval; time_per_step and
// time_per_rhs are wall time divided by the step and right-hand-side counts.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "core/integrator.h"

namespace {

using autogyro::core::IntegrationStatus;
using autogyro::core::Integrator;
using autogyro::core::IntegratorMethod;
using autogyro::core::IntegratorOptions;
using autogyro::core::OdeSystem;

// 14 lightly damped, weakly coupled oscillators (1 to 10.1 rad/s), the first one forced.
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

IntegratorOptions bench_options(IntegratorMethod method, bool verner) {
  IntegratorOptions options;
  options.method = method;
  options.use_verner = verner;
  options.relative_tolerance = 1e-6;
  options.absolute_tolerances.assign(28, 1e-8);
  options.fixed_step_s = 2e-3;
  return options;
}

std::vector<double> initial_state() {
  std::vector<double> y0(28);
  for (int i = 0; i < 28; ++i) y0[static_cast<std::size_t>(i)] = 0.01 * (i % 5) - 0.02;
  return y0;
}

void BM_IntegratorAdvance(benchmark::State& state, IntegratorMethod method, bool verner) {
  LinearChain system;
  const std::vector<double> y0 = initial_state();
  Integrator integrator(system, bench_options(method, verner), 0.0, y0.data());
  long interval = 1;
  if (integrator.advance_to(0.01) != IntegrationStatus::kOk) {  // first step: solver setup, h0
    state.SkipWithError(integrator.failure_message().c_str());
    return;
  }
  const auto start = integrator.statistics();
  for (auto _ : state) {
    ++interval;
    if (integrator.advance_to(0.01 * static_cast<double>(interval)) != IntegrationStatus::kOk) {
      state.SkipWithError(integrator.failure_message().c_str());
      break;
    }
    benchmark::DoNotOptimize(integrator.state());
  }
  const auto end = integrator.statistics();
  const double steps = static_cast<double>(end.steps - start.steps);
  const double rhs = static_cast<double>(end.rhs_evaluations - start.rhs_evaluations);
  using benchmark::Counter;
  state.counters["steps/advance"] = Counter(steps, Counter::kAvgIterations);
  state.counters["rhs/advance"] = Counter(rhs, Counter::kAvgIterations);
  state.counters["time_per_step"] = Counter(steps, Counter::kIsRate | Counter::kInvert);
  state.counters["time_per_rhs"] = Counter(rhs, Counter::kIsRate | Counter::kInvert);
}
BENCHMARK_CAPTURE(BM_IntegratorAdvance, dormand_prince, IntegratorMethod::kAdaptiveRungeKutta, false);
BENCHMARK_CAPTURE(BM_IntegratorAdvance, verner, IntegratorMethod::kAdaptiveRungeKutta, true);
BENCHMARK_CAPTURE(BM_IntegratorAdvance, rk4_h2ms, IntegratorMethod::kFixedStepRk4, false);
BENCHMARK_CAPTURE(BM_IntegratorAdvance, bdf, IntegratorMethod::kBdf, false);

// The cost of a bare right-hand side call of the same system, to subtract from time_per_rhs.
void BM_IntegratorChainRhs(benchmark::State& state) {
  LinearChain system;
  std::vector<double> y = initial_state();
  std::vector<double> dy(28);
  double t = 0.0;
  for (auto _ : state) {
    system.right_hand_side(t, y.data(), dy.data());
    benchmark::DoNotOptimize(dy.data());
    benchmark::ClobberMemory();
    t += 1e-3;
  }
}
BENCHMARK(BM_IntegratorChainRhs);

// Creating and destroying one Integrator (SUNContext, vectors, solver memory; CVODE also the dense
// matrix and linear solver): the per-simulation setup cost.
void BM_IntegratorConstruct(benchmark::State& state, IntegratorMethod method, bool verner) {
  LinearChain system;
  const std::vector<double> y0 = initial_state();
  const IntegratorOptions options = bench_options(method, verner);
  for (auto _ : state) {
    Integrator integrator(system, options, 0.0, y0.data());
    benchmark::DoNotOptimize(integrator.state());
  }
}
BENCHMARK_CAPTURE(BM_IntegratorConstruct, dormand_prince, IntegratorMethod::kAdaptiveRungeKutta, false);
BENCHMARK_CAPTURE(BM_IntegratorConstruct, rk4, IntegratorMethod::kFixedStepRk4, false);
BENCHMARK_CAPTURE(BM_IntegratorConstruct, bdf, IntegratorMethod::kBdf, false);

}  // namespace
