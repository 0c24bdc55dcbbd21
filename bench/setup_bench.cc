// Cost of a flight's set-up (issue 15): what runs before the first integration step.
//   BM_OneTrimPoint            one quasi-static trim of the full model (10 m/s, beta = 10 deg), cold
//   BM_TrimPointFromNeighbour  the same started from the solution at 9.5 deg (a sweep's step)
//   BM_AltitudeMaximumOneWind  the true maximum at 10 m/s (find_altitude_maximum)
//   BM_EquilibriumMapFig3      the seed's Fig. 3 map: 3 winds x 37 pitches (2-20 deg every 0.5),
//                              one continued sweep per wind, on one thread
//   BM_SeedFlightSetUp         examples/seed-paper.toml flown for 1 s with an empty cache: the
//                              start trim, the initial-estimate fit, the three levels' true and
//                              constrained maxima (what `simulate` pays before the first step)
//   BM_TetherVariantSetUp      the same for flights that change only the tether (the main job's
//                              tether mass and stiffness), each on a cache that has flown the
//                              seed's tether: what the 2nd..Nth runs of such a batch pay
// CPU time is the figure to read (bench/README.md); the flight one is also reported in wall time.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "core/altitude_maximum.h"
#include "core/closed_loop.h"
#include "core/model_cache.h"
#include "core/trim.h"
#include "core/units.h"
#include "jobs/scenario_file.h"

namespace {

using namespace autogyro::core;

using autogyro::core::units::kDegree;

const AutogyroModel& default_model() {
  static const AutogyroModel model{AutogyroParameters{}};
  return model;
}

void BM_OneTrimPoint(benchmark::State& state) {
  for (auto _ : state) {
    const TrimPoint point = solve_trim(default_model(), 10.0, 10.0 * kDegree);
    benchmark::DoNotOptimize(point.z_m);
    state.counters["torque_evaluations"] = point.torque_evaluations;
    state.counters["blade_revolutions"] = static_cast<double>(point.blade_revolutions);
  }
}
BENCHMARK(BM_OneTrimPoint)->Unit(benchmark::kMillisecond);

void BM_TrimPointFromNeighbour(benchmark::State& state) {
  const AutogyroModel& model = default_model();
  const TrimPoint neighbour = solve_trim(model, 10.0, 9.5 * kDegree);
  TrimOptions options;
  options.start = &neighbour;  // as TrimContinuation does: its mu, flap state and inflow
  for (auto _ : state) {
    const TrimPoint point = solve_trim(model, 10.0, 10.0 * kDegree, options);
    benchmark::DoNotOptimize(point.z_m);
    state.counters["torque_evaluations"] = point.torque_evaluations;
    state.counters["blade_revolutions"] = static_cast<double>(point.blade_revolutions);
  }
}
BENCHMARK(BM_TrimPointFromNeighbour)->Unit(benchmark::kMillisecond);

void BM_AltitudeMaximumOneWind(benchmark::State& state) {
  for (auto _ : state) {
    const AltitudeMaximum top = find_altitude_maximum(default_model(), 10.0);
    benchmark::DoNotOptimize(top.altitude_m);
  }
}
BENCHMARK(BM_AltitudeMaximumOneWind)->Unit(benchmark::kMillisecond);

void BM_EquilibriumMapFig3(benchmark::State& state) {
  std::vector<double> pitches;
  for (int k = 0; k <= 36; ++k) pitches.push_back((2.0 + 0.5 * k) * kDegree);
  for (auto _ : state) {
    for (double wind : {8.0, 10.0, 12.0}) {
      const std::vector<TrimPoint> sweep = solve_trim_sweep(default_model(), wind, pitches);
      benchmark::DoNotOptimize(sweep.back().z_m);
    }
  }
}
BENCHMARK(BM_EquilibriumMapFig3)->Unit(benchmark::kMillisecond);

void BM_SeedFlightSetUp(benchmark::State& state) {
  ClosedLoopScenario scenario = autogyro::jobs::load_scenario_file(AUTOGYRO_SOURCE_DIR "/examples/seed-paper.toml");
  scenario.duration_s = 1.0;
  for (auto _ : state) {
    ModelCache cache;  // empty: every flight's first run pays this
    const ClosedLoopRun run = run_closed_loop(scenario, cache);
    benchmark::DoNotOptimize(run.level_maxima.back().altitude_m);
  }
}
BENCHMARK(BM_SeedFlightSetUp)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

void BM_TetherVariantSetUp(benchmark::State& state) {
  ClosedLoopScenario scenario = autogyro::jobs::load_scenario_file(AUTOGYRO_SOURCE_DIR "/examples/seed-paper.toml");
  scenario.duration_s = 1.0;
  ModelCache cache;
  run_closed_loop(scenario, cache);  // the seed's tether first
  // Tether variations as the main job draws them (mass and stiffness within +-10 %), a new one
  // each iteration so that no flight finds its own maxima in the cache.
  int variant = 0;
  for (auto _ : state) {
    ++variant;
    ClosedLoopScenario varied = scenario;
    varied.parameters.tether_mass_per_length *= 1.0 + 0.1 * std::sin(1.7 * variant);
    varied.parameters.tether_axial_stiffness *= 1.0 + 0.1 * std::cos(2.3 * variant);
    const ClosedLoopRun run = run_closed_loop(varied, cache);
    benchmark::DoNotOptimize(run.level_maxima.back().altitude_m);
  }
  state.counters["rotor_curves"] = static_cast<double>(cache.statistics().rotor_curves);
}
BENCHMARK(BM_TetherVariantSetUp)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->UseRealTime();

}  // namespace
