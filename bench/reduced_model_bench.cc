// Cost of the reduced-order model (core/reduced_order_model.h) against the full model: one
// right-hand side, one load-table lookup, the table build, and simulated seconds per CPU second of
// the same PI-hold flight (10 m/s, beta = 10 deg, from each model's trim) for both models. Its
// accuracy against the full model is checked in tests/core/reduced_order_model_long_test.cc.
#include <benchmark/benchmark.h>

#include <numbers>

#include "core/reduced_order_model.h"
#include "core/simulation.h"
#include "pi_hold_flight.h"

namespace {

using namespace autogyro::core;

const AutogyroModel& full_model() {
  static const AutogyroModel model{AutogyroParameters{}};
  return model;
}

const ReducedOrderModel& reduced_model() {
  static const ReducedOrderModel model{AutogyroParameters{}};
  return model;
}

const TrimPoint& reduced_trim() {
  static const TrimPoint trim = solve_reduced_trim(reduced_model(), 10.0, 10.0 * std::numbers::pi / 180.0);
  return trim;
}

const TrimPoint& full_trim() {
  static const TrimPoint trim = solve_trim(full_model(), 10.0, 10.0 * std::numbers::pi / 180.0);
  return trim;
}

void BM_ReducedRightHandSide(benchmark::State& state) {
  const ConstantWind wind(10.0);
  ReducedOrderPlant plant(reduced_model(), wind);
  std::array<double, kStateCount> y = reduced_initial_state(reduced_trim());
  std::array<double, kStateCount> derivative{};
  double time = 0;
  for (auto _ : state) {
    time += 1e-3;
    y[kAltitude] += 1e-6;  // move a little, as a step does (keeps the tether warm start honest)
    benchmark::DoNotOptimize(plant.right_hand_side(time, y.data(), derivative.data()));
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_ReducedRightHandSide);

// Argument: 1 with the flap harmonics a1, b1 (trims), 0 without (the right-hand side).
void BM_RotorLoadTableLookup(benchmark::State& state) {
  const RotorLoadTable& table = reduced_model().table();
  const bool with_flap_harmonics = state.range(0) == 1;
  double mu = 0.117;
  for (auto _ : state) {
    mu += 1e-9;
    benchmark::DoNotOptimize(table.at(mu, 0.01, 0.005, with_flap_harmonics));
  }
}
BENCHMARK(BM_RotorLoadTableLookup)->Arg(1)->Arg(0);

void BM_RotorLoadTableBuild(benchmark::State& state) {
  for (auto _ : state) {
    const RotorLoadTable table(AutogyroParameters{});
    benchmark::DoNotOptimize(&table);
  }
}
BENCHMARK(BM_RotorLoadTableBuild)->Iterations(1)->Unit(benchmark::kSecond)->MeasureProcessCPUTime();

// Argument: 0 full model, 1 reduced model; RK4 at 10 ms (one step per PI sample).
void BM_ClosedLoopSimulatedSecondsPerCpuSecond(benchmark::State& state) {
  const bool reduced = state.range(0) == 1;
  autogyro::bench::fly_pi_hold(state, full_model(), reduced ? &reduced_model() : nullptr,
                               reduced ? reduced_trim() : full_trim());
}
BENCHMARK(BM_ClosedLoopSimulatedSecondsPerCpuSecond)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime();

}  // namespace
