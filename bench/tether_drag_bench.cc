// The tether with air load (core/tether_drag.h) inside the right-hand side: a warm solve after the
// small move of one integrator stage (the per-RHS cost), without drag (delegated to TetherSolver:
// compare BM_TetherSolveWarmAfterSmallMove) and with C_n = 1.2, d = 4 mm in a 10 m/s power-law
// (0.2) sheared wind; a cold solve; and the forward map used by the trim. Positions: the vehicle
// where the zero-drag catenary with H = 300 N, V = 600 N puts it (480, 879) m, and a partly
// grounded one (H = 100 N, V = 60 N with drag: (974, 147) m); the default 1000 m, 0.01 kg/m,
// EA = 4e5 N tether. Counters: Newton steps and tether integrations per solve.
#include <benchmark/benchmark.h>

#include "core/parameters.h"
#include "core/tether.h"
#include "core/tether_drag.h"

#include <memory>

#include "core/reduced_order_model.h"
#include "core/simulation.h"
#include "core/trim.h"
#include "pi_hold_flight.h"

namespace {

using autogyro::core::AutogyroParameters;
using autogyro::core::DragTetherSolution;
using autogyro::core::DragTetherSolver;
using autogyro::core::TetherAirLoad;

constexpr double kWindSpeed = 10.0;

TetherAirLoad air_load(double normal_drag_coefficient) {
  TetherAirLoad air;
  air.normal_drag_coefficient = normal_drag_coefficient;
  air.shear.profile = autogyro::core::ShearProfile::kPowerLaw;
  air.shear.power_law_exponent = 0.2;
  air.shear.reference_height_m = 1000.0;
  return air;
}

// range(0): C_n x 10; range(1): 0 = the flight point, 1 = partly grounded.
void BM_DragTetherSolveWarmAfterSmallMove(benchmark::State& state) {
  const auto tether = autogyro::core::tether_properties(AutogyroParameters{});
  const TetherAirLoad air = air_load(0.1 * static_cast<double>(state.range(0)));
  const autogyro::core::DragTetherSpan point =
      state.range(1) == 0 ? autogyro::core::drag_tether_span(tether, TetherAirLoad{}, 0.0, 300.0, 600.0)
                          : autogyro::core::drag_tether_span(tether, air_load(1.2), kWindSpeed, 100.0, 60.0);
  DragTetherSolver solver(tether, air);
  solver.solve(point.horizontal_m, point.vertical_m, kWindSpeed);
  double iterations = 0.0;
  double integrations = 0.0;
  double converged = 0.0;
  int k = 0;
  for (auto _ : state) {
    const double phase = (k++ & 1) ? 1.0 : -1.0;
    const DragTetherSolution s = solver.solve(point.horizontal_m + 0.003 * phase, point.vertical_m + 0.002 * phase, kWindSpeed);
    benchmark::DoNotOptimize(s);
    iterations += s.iterations;
    integrations += s.integrations;
    converged += s.converged ? 1.0 : 0.0;
  }
  state.counters["newton_steps"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
  state.counters["integrations"] = benchmark::Counter(integrations, benchmark::Counter::kAvgIterations);
  state.counters["converged"] = benchmark::Counter(converged, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_DragTetherSolveWarmAfterSmallMove)->Args({0, 0})->Args({12, 0})->Args({12, 1});

void BM_DragTetherSolveCold(benchmark::State& state) {
  const auto tether = autogyro::core::tether_properties(AutogyroParameters{});
  const autogyro::core::TetherSpan point = autogyro::core::catenary_span(tether, 300.0, 600.0);
  DragTetherSolver solver(tether, air_load(1.2));
  double integrations = 0.0;
  double converged = 0.0;
  for (auto _ : state) {
    solver.reset();
    const DragTetherSolution s = solver.solve(point.horizontal_m, point.vertical_m, kWindSpeed);
    benchmark::DoNotOptimize(s);
    integrations += s.integrations;
    converged += s.converged ? 1.0 : 0.0;
  }
  state.counters["integrations"] = benchmark::Counter(integrations, benchmark::Counter::kAvgIterations);
  state.counters["converged"] = benchmark::Counter(converged, benchmark::Counter::kAvgIterations);
}
BENCHMARK(BM_DragTetherSolveCold);

void BM_DragTetherForwardMap(benchmark::State& state) {
  const auto tether = autogyro::core::tether_properties(AutogyroParameters{});
  const TetherAirLoad air = air_load(1.2);
  double vertical_force = 600.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(vertical_force);
    benchmark::DoNotOptimize(autogyro::core::drag_tether_span(tether, air, kWindSpeed, 300.0, vertical_force));
    vertical_force += 1e-9;  // a new argument each time
  }
}
BENCHMARK(BM_DragTetherForwardMap);

}  // namespace

// The closed loop with the tether's air load on and off (issue 16's cost row): the PI-hold flight
// of BM_ClosedLoopSimulatedSecondsPerCpuSecond (pi_hold_flight.h) at 10 m/s and beta = 14 deg
// (an equilibrium with and without drag), from each tether's own trim, in uniform wind.
// Arguments: fidelity (0 full, 1 reduced), 10 C_n (0 or 12).
namespace {

using namespace autogyro::core;

void BM_ClosedLoopWithTetherDrag(benchmark::State& state) {
  const bool reduced = state.range(0) == 1;
  AutogyroParameters parameters;
  parameters.tether_drag_coefficient = 0.1 * static_cast<double>(state.range(1));
  static const auto table = std::make_shared<const RotorLoadTable>(AutogyroParameters{});
  const AutogyroModel full(parameters);
  const ReducedOrderModel reduced_model(parameters, table);
  const double pitch = 14.0 * 3.141592653589793 / 180.0;
  const TrimPoint trim = reduced ? solve_reduced_trim(reduced_model, 10.0, pitch) : solve_trim(full, 10.0, pitch);
  autogyro::bench::fly_pi_hold(state, full, reduced ? &reduced_model : nullptr, trim);
}
BENCHMARK(BM_ClosedLoopWithTetherDrag)
    ->Args({0, 0})
    ->Args({0, 12})
    ->Args({1, 0})
    ->Args({1, 12})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime();

}  // namespace
