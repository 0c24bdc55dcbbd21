#include "core/closed_loop.h"

#include <algorithm>
#include <functional>
#include <optional>
#include <cmath>
#include <map>
#include <stdexcept>

#include "core/reduced_order_model.h"
#include "core/tether_drag.h"
#include "core/units.h"

namespace autogyro::core {

void validate(const ClosedLoopScenario& scenario) {
  auto refuse = [](const char* field, double value, const std::string& allowed) {
    throw std::invalid_argument(std::string(field) + " = " + std::to_string(value) + " is not allowed: expected " + allowed);
  };
  validate(scenario.parameters);
  scenario.wind.validate();
  if (!(scenario.duration_s > 0) || !std::isfinite(scenario.duration_s)) refuse("duration_s", scenario.duration_s, "a finite time > 0");
  // A period shorter than 1 ms would make a flight's work unbounded (1e-9 s: 1e13 samples).
  if (!(scenario.pi_period_s >= 1e-3) || scenario.pi_period_s > 1.0) refuse("pi_period_s", scenario.pi_period_s, "a period in [0.001, 1] s");
  if (scenario.integrator.method == IntegratorMethod::kFixedStepRk4 && scenario.pi_period_s < scenario.integrator.fixed_step_s) {
    refuse("pi_period_s", scenario.pi_period_s,
           "a period >= the integrator step " + std::to_string(scenario.integrator.fixed_step_s) + " s");
  }
  if (!(scenario.record_period_s >= scenario.pi_period_s) && scenario.record_period_s != 0) {
    refuse("record.period_s", scenario.record_period_s, "0 (none) or a period >= pi_period_s");
  }
  validate(scenario.braking);
  if (!scenario.fit_initial_estimate || scenario.supervisor.mode != SupervisorMode::kAdaptive) {
    validate(scenario.supervisor, scenario.pi_period_s);
  } else {
    SupervisorOptions check = scenario.supervisor;
    check.initial_estimate = {1, 1, 1};
    validate(check, scenario.pi_period_s);
  }
  const std::string integrator_error = scenario.integrator.validate(kStateCount);
  if (!integrator_error.empty()) throw std::invalid_argument(integrator_error);
}

std::vector<LevelWindow> level_windows(const MeanWindSchedule& schedule, double duration_s) {
  std::vector<LevelWindow> windows;
  const double half_ramp = 0.5 * schedule.ramp_duration_s;
  for (std::size_t k = 0; k < schedule.levels.size(); ++k) {
    const double start = k == 0 ? 0.0 : schedule.levels[k].start_s + half_ramp;
    const double end = k + 1 < schedule.levels.size() ? schedule.levels[k + 1].start_s - half_ramp : duration_s;
    if (start >= duration_s) break;
    windows.push_back({start, std::min(end, duration_s), schedule.levels[k].speed_m_s});
  }
  return windows;
}

TrackingMapGrid tracking_map_grid(const MeanWindSchedule& schedule) {
  double lowest = 1e9, highest = 0;
  for (const WindLevel& level : schedule.levels) {
    lowest = std::min(lowest, level.speed_m_s);
    highest = std::max(highest, level.speed_m_s);
  }
  TrackingMapGrid grid;
  grid.lowest_wind_m_s = std::max(4.0, 2.0 * std::floor(lowest / 2.0) - 2.0);
  grid.highest_wind_m_s = std::max(grid.lowest_wind_m_s + 4.0, 2.0 * std::ceil(highest / 2.0) + 2.0);
  grid.wind_step_m_s = 2.0;
  grid.pitch_step_rad = 0.017453292519943295;  // 1 deg, parabola-refined
  return grid;
}

namespace {

// The parabola with its vertex at the true maximum `top` through the equilibrium at the hold pitch
// (when the hold pitch is within 1 deg of the maximum: through the mean of the equilibria at
// beta_max +- 2 deg). @throws std::runtime_error if an equilibrium is infeasible.
QuadraticEstimate fit_quadratic(const AltitudeMaximum& top, const std::function<TrimPoint(double)>& trim_at,
                                double wind_speed_m_s, double hold_pitch_rad) {
  if (!top.found) throw std::runtime_error("no feasible equilibrium at " + std::to_string(wind_speed_m_s) + " m/s to fit");
  auto altitude_at = [&](double pitch) {
    const TrimPoint point = trim_at(pitch);
    if (!point.feasible) {
      throw std::runtime_error("equilibrium at " + std::to_string(wind_speed_m_s) + " m/s, beta " +
                               std::to_string(units::degrees_from_radians(pitch)) + " deg is infeasible: " + point.reason);
    }
    return point.z_m;
  };
  const double distance = std::abs(top.pitch_rad - hold_pitch_rad);
  double width = distance, drop = 0;
  if (distance < 0.017453292519943295) {
    width = 0.03490658503988659;
    drop = top.altitude_m - 0.5 * (altitude_at(top.pitch_rad - width) + altitude_at(top.pitch_rad + width));
  } else {
    drop = top.altitude_m - altitude_at(hold_pitch_rad);
  }
  QuadraticEstimate estimate;
  estimate.a = std::max(drop, 1e-3) / (width * width);
  estimate.b = 2 * estimate.a * top.pitch_rad;
  estimate.c = top.altitude_m - estimate.a * top.pitch_rad * top.pitch_rad;
  return estimate;
}

}  // namespace

const char* to_string(ModelFidelity fidelity) { return fidelity == ModelFidelity::kReduced ? "reduced" : "full"; }

ModelFidelity parse_model_fidelity(const std::string& text) {
  if (text == "full") return ModelFidelity::kFull;
  if (text == "reduced") return ModelFidelity::kReduced;
  throw std::invalid_argument("fidelity = \"" + text + "\" is not allowed: expected one of: full, reduced");
}

ClosedLoopRun run_closed_loop(const ClosedLoopScenario& scenario, const std::function<void(double)>& progress) {
  ModelCache cache;
  return run_closed_loop(scenario, cache, progress);
}

ClosedLoopRun run_closed_loop(const ClosedLoopScenario& scenario, ModelCache& cache,
                              const std::function<void(double)>& progress) {
  validate(scenario);
  const AutogyroModel model(scenario.parameters);
  const bool reduced = scenario.fidelity == ModelFidelity::kReduced;
  std::optional<ReducedOrderModel> reduced_model;
  if (reduced) reduced_model.emplace(scenario.parameters, cache.rotor_load_table(scenario.parameters));
  // The flown model's equilibria and true maxima.
  // Full-model trims continue from the nearest pitch solved at the same wind (core/trim.h), within
  // one set of continuations.
  using Continuations = std::map<double, TrimContinuation>;
  // A trim of `full` (or of `reduced_of` for the reduced fidelity) continued within `continuations`.
  auto trim_of = [&](const AutogyroModel& full, const ReducedOrderModel* reduced_of, Continuations& continuations,
                     double wind_m_s, double pitch, double advance_ratio_guess) {
    if (reduced) {
      TrimOptions trim_options;
      trim_options.advance_ratio_guess = advance_ratio_guess;
      return solve_reduced_trim(*reduced_of, wind_m_s, pitch, trim_options);
    }
    auto found = continuations.find(wind_m_s);
    if (found == continuations.end()) found = continuations.try_emplace(wind_m_s, full, wind_m_s).first;
    return found->second.solve(pitch, false, advance_ratio_guess);
  };
  auto continued_trim = [&](Continuations& continuations, double wind_m_s, double pitch, double advance_ratio_guess) {
    return trim_of(model, reduced ? &*reduced_model : nullptr, continuations, wind_m_s, pitch, advance_ratio_guess);
  };
  Continuations continuations;
  auto trim_at = [&](double wind_m_s, double pitch, double advance_ratio_guess = 0.0) {
    return continued_trim(continuations, wind_m_s, pitch, advance_ratio_guess);
  };
  auto maximum_at = [&](double wind_m_s) {
    return reduced ? cache.altitude_maximum(*reduced_model, wind_m_s) : cache.altitude_maximum(model, wind_m_s);
  };
  ClosedLoopRun run;
  const double first_wind = scenario.wind.schedule.mean_speed(0.0);

  // Start on the trimmed equilibrium at the first mean wind and the hold pitch.
  const double start_pitch = scenario.supervisor.hold_pitch_rad;
  // With shear the mean wind at the flight altitude differs from the schedule's: trim twice.
  run.start = trim_at(first_wind, start_pitch);
  if (run.start.feasible && scenario.wind.shear.profile != ShearProfile::kNone) {
    run.start = trim_at(first_wind * scenario.wind.shear.factor(run.start.z_m), start_pitch);
  }
  if (!run.start.feasible) {
    throw std::runtime_error("cannot start: no equilibrium at " + std::to_string(first_wind) + " m/s and the hold pitch: " +
                             run.start.reason);
  }
  SupervisorOptions supervisor_options = scenario.supervisor;
  if (scenario.fit_initial_estimate && supervisor_options.mode == SupervisorMode::kAdaptive) {
    supervisor_options.initial_estimate = fit_quadratic(
        maximum_at(first_wind), [&](double pitch) { return trim_at(first_wind, pitch); }, first_wind, start_pitch);
  }
  run.initial_estimate = supervisor_options.initial_estimate;
  const TrackingConstraints constraints{scenario.metrics.advance_ratio_min, scenario.metrics.tension_limit_n};
  PitchSupervisor supervisor(supervisor_options, scenario.pi_period_s);
  std::optional<TrackingSupervisor> tracker;
  if (is_tracking_mode(supervisor_options.mode)) {
    // The map's model: the flown one, or the same without the tether's air load (a map error).
    const AutogyroParameters map_parameters = supervisor_options.tracking.map_without_tether_air_load
                                                  ? without_air_load(scenario.parameters)
                                                  : scenario.parameters;
    const bool map_is_flown_model = parameters_fingerprint(map_parameters) == parameters_fingerprint(scenario.parameters);
    std::optional<AutogyroModel> other_map_model;
    std::optional<ReducedOrderModel> other_map_reduced_model;
    if (!map_is_flown_model) {
      other_map_model.emplace(map_parameters);
      if (reduced) other_map_reduced_model.emplace(map_parameters, cache.rotor_load_table(map_parameters));
    }
    const std::string key = std::string(to_string(scenario.fidelity)) + "|" + parameters_fingerprint(map_parameters);
    // The map is shared through the cache: its trims continue only from each other (never from
    // this flight's own), so the map is the same whichever flight builds it.
    Continuations map_continuations;
    const EquilibriumAt map_trim_at = [&](double wind_m_s, double pitch, double advance_ratio_guess) {
      if (map_is_flown_model) return continued_trim(map_continuations, wind_m_s, pitch, advance_ratio_guess);
      return trim_of(*other_map_model, reduced ? &*other_map_reduced_model : nullptr, map_continuations, wind_m_s, pitch,
                     advance_ratio_guess);
    };
    run.tracking_map = cache.tracking_map(key, map_trim_at, tracking_map_grid(scenario.wind.schedule), constraints);
    TrackingContext context;
    context.map = run.tracking_map;
    context.rotor_radius_m = scenario.parameters.rotor_radius;
    context.torque_min_nm = scenario.braking.torque_min_nm;
    context.hold_pitch_rad = supervisor_options.hold_pitch_rad;
    context.hold_until_s = supervisor_options.hold_until_s;
    context.min_reference_rad = supervisor_options.min_reference_rad;
    context.max_reference_rad = supervisor_options.max_reference_rad;
    context.update_period_s = supervisor_options.estimator_period_s;
    tracker.emplace(tracking_law(supervisor_options.mode), supervisor_options.tracking, context, scenario.pi_period_s);
  }
  const TurbulentWind wind(scenario.wind);

  SimulationOptions options;
  options.duration_s = scenario.duration_s;
  options.controller_period_s = scenario.pi_period_s;
  options.record_period_s = scenario.record_period_s;
  options.integrator = scenario.integrator;
  options.braking = scenario.braking;
  options.pitch_reference = tracker ? static_cast<PitchReferenceSource*>(&*tracker) : &supervisor;
  options.progress = progress;
  if (reduced) {
    ReducedOrderPlant plant(*reduced_model, wind);
    run.simulation = simulate(plant, wind, reduced_initial_state(run.start), options);
    run.simulation_table_excursions = plant.table_excursions();
  } else {
    run.simulation = simulate(model, wind, initial_state_from_trim(run.start), options);
  }
  run.estimator_updates = supervisor.estimator_updates();
  run.estimator_non_concave = supervisor.non_concave_samples();

  // True maxima at each level's mean wind (cached per parameters and wind), linear in between.
  run.levels = level_windows(scenario.wind.schedule, scenario.duration_s);
  for (const WindLevel& level : scenario.wind.schedule.levels) {
    AltitudeMaximum top = maximum_at(level.speed_m_s);
    run.level_maxima.push_back(top);
    // A maximum within the constraints is its own constrained maximum (no trim); else the
    // boundary is searched below it.
    const bool top_meets = top.found && within_constraints(top.advance_ratio, top.tension_n, constraints);
    run.level_constrained_maxima.push_back(
        top.found && !top_meets
            ? altitude_maximum_at(find_constrained_maximum([&](double pitch) { return trim_at(level.speed_m_s, pitch); },
                                                           top.pitch_rad, 0.0349065850398866, constraints),
                                  level.speed_m_s)
            : top);
  }
  run.maxima.reserve(run.simulation.samples.size());
  for (const TimeSample& sample : run.simulation.samples) {
    const double wind_now = sample.mean_wind_m_s;
    const std::vector<AltitudeMaximum>& tops = run.level_maxima;
    std::size_t k = 0;
    while (k + 1 < tops.size() && !(std::min(tops[k].wind_speed_m_s, tops[k + 1].wind_speed_m_s) <= wind_now &&
                                     wind_now <= std::max(tops[k].wind_speed_m_s, tops[k + 1].wind_speed_m_s))) {
      ++k;
    }
    if (k + 1 >= tops.size() || tops[k].wind_speed_m_s == tops[k + 1].wind_speed_m_s) {
      // Outside every bracket (or one level): the nearest level.
      std::size_t nearest = 0;
      for (std::size_t j = 1; j < tops.size(); ++j)
        if (std::abs(tops[j].wind_speed_m_s - wind_now) < std::abs(tops[nearest].wind_speed_m_s - wind_now)) nearest = j;
      run.maxima.push_back(tops[nearest]);
      continue;
    }
    const double w = (wind_now - tops[k].wind_speed_m_s) / (tops[k + 1].wind_speed_m_s - tops[k].wind_speed_m_s);
    AltitudeMaximum mixed = tops[k];
    mixed.wind_speed_m_s = wind_now;
    mixed.found = tops[k].found && tops[k + 1].found;
    mixed.pitch_rad += w * (tops[k + 1].pitch_rad - tops[k].pitch_rad);
    mixed.altitude_m += w * (tops[k + 1].altitude_m - tops[k].altitude_m);
    mixed.drift_m += w * (tops[k + 1].drift_m - tops[k].drift_m);
    mixed.tension_n += w * (tops[k + 1].tension_n - tops[k].tension_n);
    mixed.advance_ratio += w * (tops[k + 1].advance_ratio - tops[k].advance_ratio);
    run.maxima.push_back(mixed);
  }
  MetricsOptions metrics_options = scenario.metrics;
  metrics_options.loop_closed_s = scenario.supervisor.hold_until_s;
  metrics_options.brake_limit_nm = scenario.braking.torque_min_nm;
  run.metrics = compute_run_metrics_with_maxima(run.simulation, run.levels, run.maxima, metrics_options);
  add_constrained_metrics(run.simulation, run.levels, run.level_maxima, run.level_constrained_maxima, metrics_options,
                          run.metrics);
  run.metrics.values["estimator_non_concave_samples"] = static_cast<double>(run.estimator_non_concave);
  run.metrics.values["solver_rhs_evaluations"] = static_cast<double>(run.simulation.statistics.rhs_evaluations);
  run.metrics.values["solver_steps"] = static_cast<double>(run.simulation.statistics.steps);
  if (reduced) run.metrics.values["reduced_model_table_excursions"] = static_cast<double>(run.simulation_table_excursions);
  return run;
}

}  // namespace autogyro::core
