// The seed's closed loop as one typed scenario: model, wind, controllers with their gains and
// initial estimates, timeline, duration, integrator, recording and metric options; and the run:
// trim at the first level, fly, then compute the metrics against the true maxima.
//
// This is the unit every simulation, batch run and tuning evaluation executes: a pure function of
// (scenario, seed). Job and campaign files (jobs/) parse into it.
//
// Thread safety: run_closed_loop() may run concurrently; flights that share a ModelCache share only
// its immutable values (the cache is thread-safe).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/adaptive_estimator.h"
#include "core/altitude_maximum.h"
#include "core/braking_controller.h"
#include "core/integrator.h"
#include "core/model_cache.h"
#include "core/pitch_supervisor.h"
#include "core/run_metrics.h"
#include "core/simulation.h"
#include "core/tracking_map.h"
#include "core/trim.h"
#include "core/turbulent_wind.h"

namespace autogyro::core {

// Which plant a closed loop flies. kReduced: the rotor-averaged reduced-order model
// (core/reduced_order_model.h), started from its own equilibrium, with the initial estimate fitted
// to and the metrics' true maxima taken from its own equilibria, so its altitude deficit and
// e_zmax are measured against what that model can reach (for tuning on it).
enum class ModelFidelity { kFull, kReduced };
const char* to_string(ModelFidelity fidelity);
// "full" or "reduced". @throws std::invalid_argument naming the value and the allowed ones.
ModelFidelity parse_model_fidelity(const std::string& text);

struct ClosedLoopScenario {
  std::string name = "scenario";
  ModelFidelity fidelity = ModelFidelity::kFull;
  double duration_s = 9000.0;
  AutogyroParameters parameters;
  WindSpecification wind;
  SupervisorOptions supervisor;
  // Fit a_hat, b_hat, c_hat to the first level's equilibrium curve (model.md 2.9 [A]): the parabola
  // whose vertex is the true maximum (beta_max, z_max) and which passes through the equilibrium at
  // the hold pitch, so the estimate starts exact where the vehicle flies and where it should go.
  bool fit_initial_estimate = true;
  BrakingGains braking;
  double pi_period_s = 0.01;
  // RK4 at 10 ms: 1.5 mm altitude error over 600 s against a tight reference (accuracy_long_test).
  IntegratorOptions integrator = [] {
    IntegratorOptions options = default_integrator_options(IntegratorMethod::kFixedStepRk4);
    options.fixed_step_s = 0.01;
    return options;
  }();
  double record_period_s = 1.0;
  MetricsOptions metrics;
};

// The wind grid of the tracking map for a schedule: every 2 m/s from 2 m/s below the lowest level
// to 2 m/s above the highest (even speeds), at least 4 m/s.
TrackingMapGrid tracking_map_grid(const MeanWindSchedule& schedule);

// Checks everything that can be checked before flying.
// @throws std::invalid_argument naming the field.
void validate(const ClosedLoopScenario& scenario);

struct ClosedLoopRun {
  SimulationResult simulation;
  RunMetrics metrics;
  TrimPoint start;                      // the trim the flight starts from
  QuadraticEstimate initial_estimate;   // as used (fitted or given)
  std::vector<LevelWindow> levels;
  std::vector<AltitudeMaximum> level_maxima;  // true maximum at each level's mean wind
  std::vector<AltitudeMaximum> level_constrained_maxima;  // with mu >= mu_min, tension <= limit
  std::vector<AltitudeMaximum> maxima;  // at each recorded sample's mean wind (linear between levels)
  std::shared_ptr<const TrackingMap> tracking_map;  // the map a tracking law flew by (else null)
  long estimator_updates = 0;
  long estimator_non_concave = 0;
  long simulation_table_excursions = 0;  // reduced model: RHS calls outside its load table
};

// The level windows of a schedule over [0, duration): each from its ramp's end to the next ramp's start.
std::vector<LevelWindow> level_windows(const MeanWindSchedule& schedule, double duration_s);

// Flies the scenario. The wind seed is scenario.wind.turbulence.seed. A failed flight is a result
// (simulation.status, metrics.failure_reasons), not an exception.
// @throws std::invalid_argument for an invalid scenario; std::runtime_error if the start cannot
//         be trimmed (no feasible equilibrium at the first level and the hold pitch).
// `progress`, when given, is called with the simulated time about every 1 % of the duration.
// `cache` supplies the load table, true maxima and tracking map (core/model_cache.h); without
// one the flight computes them into a cache of its own. The result does not depend on it.
ClosedLoopRun run_closed_loop(const ClosedLoopScenario& scenario, ModelCache& cache,
                              const std::function<void(double)>& progress = {});
ClosedLoopRun run_closed_loop(const ClosedLoopScenario& scenario, const std::function<void(double)>& progress = {});

}  // namespace autogyro::core
