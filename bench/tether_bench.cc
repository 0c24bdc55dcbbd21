// The tether solve inside the right-hand side: a warm-started Newton after the small move of one
// integrator stage (the per-RHS cost), a cold solve from the Peyrot-Goulois guess, and the forward
// map used by the trim. Positions: the nominal flight point (700, 600) m, a low, partly grounded
// one (900, 150) m and a taut one (1000, 300) m, all on the default 1000 m, 0.01 kg/m, EA = 4e5 N
// tether. Counters: Newton steps per solve.
#include <benchmark/benchmark.h>

#include "core/parameters.h"
#include "core/tether.h"

namespace {

using autogyro::core::AutogyroParameters;
using autogyro::core::TetherSolution;
using autogyro::core::TetherSolver;

void BM_TetherSolveWarmAfterSmallMove(benchmark::State& state) {
  const double x = static_cast<double>(state.range(0));
  const double z = static_cast<double>(state.range(1));
  TetherSolver solver(autogyro::core::tether_properties(AutogyroParameters{}));
  solver.solve(x, z);
  // A vehicle at ~3 m/s sampled every 1 ms: moves of a few millimetres, back and forth.
  double iterations = 0.0;
  double converged = 0.0;
  int k = 0;
  for (auto _ : state) {
    const double phase = (k++ & 1) ? 1.0 : -1.0;
    const TetherSolution s = solver.solve(x + 0.003 * phase, z + 0.002 * phase);
    benchmark::DoNotOptimize(s);
    iterations += s.iterations;
    converged += s.converged ? 1.0 : 0.0;
  }
  state.counters["newton_steps"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
  state.counters["converged"] = benchmark::Counter(converged, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_TetherSolveWarmAfterSmallMove)->Args({700, 600})->Args({900, 150})->Args({1000, 300});

void BM_TetherSolveCold(benchmark::State& state) {
  const double x = static_cast<double>(state.range(0));
  const double z = static_cast<double>(state.range(1));
  TetherSolver solver(autogyro::core::tether_properties(AutogyroParameters{}));
  double iterations = 0.0;
  double converged = 0.0;
  for (auto _ : state) {
    solver.reset();
    const TetherSolution s = solver.solve(x, z);
    benchmark::DoNotOptimize(s);
    iterations += s.iterations;
    converged += s.converged ? 1.0 : 0.0;
  }
  state.counters["newton_steps"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
  state.counters["converged"] = benchmark::Counter(converged, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_TetherSolveCold)->Args({700, 600})->Args({900, 150})->Args({1000, 300});

void BM_TetherCatenarySpan(benchmark::State& state) {
  const auto tether = autogyro::core::tether_properties(AutogyroParameters{});
  double vertical_force = 0.5 * tether.weight_per_length_n_m * tether.unstretched_length_m;
  for (auto _ : state) {
    benchmark::DoNotOptimize(vertical_force);
    benchmark::DoNotOptimize(autogyro::core::catenary_span(tether, 250.0, vertical_force));
    vertical_force += 1e-9;  // a new argument each time, so the call is not hoisted
  }
}
BENCHMARK(BM_TetherCatenarySpan);

}  // namespace
