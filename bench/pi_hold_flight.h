// The flight the closed-loop benchmarks time (reduced_model_bench.cc, tether_drag_bench.cc): a PI
// hold from a trim, RK4 at 10 ms (one step per PI sample), 60 s recorded every second, in a
// constant 10 m/s wind; the rate counter is simulated seconds per CPU second.
#pragma once

#include <benchmark/benchmark.h>

#include "core/reduced_order_model.h"
#include "core/simulation.h"

namespace autogyro::bench {

// Flies the full model, or the reduced one when `reduced` is given, from `trim` once per
// iteration of `state` and sets its counter sim_s_per_cpu_s.
inline void fly_pi_hold(benchmark::State& state, const core::AutogyroModel& full, const core::ReducedOrderModel* reduced,
                        const core::TrimPoint& trim) {
  using namespace autogyro::core;
  const ConstantWind wind(10.0);
  SimulationOptions options;
  options.duration_s = 60.0;
  options.record_period_s = 1.0;
  options.integrator = default_integrator_options(IntegratorMethod::kFixedStepRk4);
  options.integrator.fixed_step_s = 0.01;
  double simulated = 0;
  for (auto _ : state) {
    SimulationResult result;
    if (reduced != nullptr) {
      ReducedOrderPlant plant(*reduced, wind);
      result = simulate(plant, wind, reduced_initial_state(trim), options);
    } else {
      result = simulate(full, wind, initial_state_from_trim(trim), options);
    }
    simulated += result.end_time_s;
  }
  state.counters["sim_s_per_cpu_s"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}

}  // namespace autogyro::bench
