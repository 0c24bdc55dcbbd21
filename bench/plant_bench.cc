// Cost of the full model: one right-hand side, and simulated seconds per CPU second of a closed
// loop (PI pitch hold at 10 m/s, beta = 10 deg, from trim) for each integrator.
// The accuracy of each setting against a tight-tolerance reference is checked in
// tests/core/accuracy_long_test.cc.
#include <benchmark/benchmark.h>

#include <numbers>

#include "core/simulation.h"
#include "core/trim.h"

namespace {

using namespace autogyro::core;

const AutogyroModel& default_model() {
  static const AutogyroModel model{AutogyroParameters{}};
  return model;
}

const TrimPoint& trim_10_10() {
  static const TrimPoint trim = solve_trim(default_model(), 10.0, 10.0 * std::numbers::pi / 180.0);
  return trim;
}

void BM_PlantRightHandSide(benchmark::State& state) {
  const ConstantWind wind(10.0);
  AutogyroPlant plant(default_model(), wind);
  PlantState y = initial_state_from_trim(trim_10_10());
  PlantState derivative{};
  double time = 0;
  for (auto _ : state) {
    time += 1e-3;
    y[azimuth_index(0)] += 1e-3 * 27.0;  // move a little, as a step does (keeps the tether warm start honest)
    benchmark::DoNotOptimize(plant.right_hand_side(time, y.data(), derivative.data()));
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_PlantRightHandSide);

void BM_MassMatrixAndBias(benchmark::State& state) {
  const PlantState y = initial_state_from_trim(trim_10_10());
  MassMatrix mass;
  CoordinateVector bias;
  for (auto _ : state) {
    default_model().mass_matrix_and_bias(y.data(), y.data() + kCoordinateCount, mass, bias);
    benchmark::DoNotOptimize(mass.data());
  }
}
BENCHMARK(BM_MassMatrixAndBias);

void BM_Aerodynamics(benchmark::State& state) {
  const PlantState y = initial_state_from_trim(trim_10_10());
  AerodynamicLoads loads;
  for (auto _ : state) {
    default_model().aerodynamics(y.data(), y.data() + kCoordinateCount, y.data() + kMechanicalStateCount,
                                 Vector3(10, 0, 0), 1.225, loads);
    benchmark::DoNotOptimize(loads.generalized_force.data());
  }
}
BENCHMARK(BM_Aerodynamics);

// Arguments: method (0 adaptive DP5 rtol 1e-6, 1 RK4), step in microseconds for RK4.
void BM_SimulatedSecondsPerCpuSecond(benchmark::State& state) {
  const ConstantWind wind(10.0);
  SimulationOptions options;
  options.duration_s = 30.0;
  options.record_period_s = 1.0;
  options.integrator = default_integrator_options(state.range(0) == 0 ? IntegratorMethod::kAdaptiveRungeKutta
                                                                       : IntegratorMethod::kFixedStepRk4);
  if (state.range(0) == 1) options.integrator.fixed_step_s = state.range(1) * 1e-6;
  double simulated = 0;
  long rhs = 0;
  for (auto _ : state) {
    const SimulationResult result = simulate(default_model(), wind, initial_state_from_trim(trim_10_10()), options);
    simulated += result.end_time_s;
    rhs += result.statistics.rhs_evaluations;
  }
  state.counters["sim_s_per_cpu_s"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
  state.counters["rhs_per_sim_s"] = static_cast<double>(rhs) / simulated;
}
BENCHMARK(BM_SimulatedSecondsPerCpuSecond)
    ->Args({0, 0})
    ->Args({1, 10000})
    ->Args({1, 5000})
    ->Args({1, 2500})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime();

}  // namespace
