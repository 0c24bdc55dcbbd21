#include "core/simulation.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <span>
#include <stdexcept>

namespace autogyro::core {

const char* to_string(RunStatus status) {
  switch (status) {
    case RunStatus::kCompleted: return "completed";
    case RunStatus::kStopped: return "stopped";
    case RunStatus::kGroundStrike: return "ground_strike";
    case RunStatus::kSolverFailure: return "solver_failure";
    case RunStatus::kNonFiniteState: return "non_finite_state";
  }
  return "unknown";
}

IntegratorOptions default_integrator_options(IntegratorMethod method) {
  IntegratorOptions options;
  options.method = method;
  options.relative_tolerance = 1e-6;
  options.absolute_tolerances.assign(kStateCount, 0.0);
  options.no_relative_tolerance.assign(kStateCount, false);
  double* atol = options.absolute_tolerances.data();
  atol[kHorizontalPosition] = atol[kAltitude] = 1e-4;
  atol[kPitch] = 1e-7;
  atol[kCoordinateCount + kHorizontalPosition] = atol[kCoordinateCount + kAltitude] = 1e-5;
  atol[kCoordinateCount + kPitch] = 1e-6;
  for (int rotor = 0; rotor < kRotorCount; ++rotor) {
    atol[azimuth_index(rotor)] = 1e-6;
    options.no_relative_tolerance[azimuth_index(rotor)] = true;
    atol[kCoordinateCount + azimuth_index(rotor)] = 1e-5;
    for (int blade = 0; blade < kBladesPerRotor; ++blade) {
      atol[flap_index(rotor, blade)] = 1e-7;
      atol[kCoordinateCount + flap_index(rotor, blade)] = 1e-5;
    }
    atol[inflow_state_index(rotor)] = 1e-6;
  }
  return options;
}

namespace {

void check_options(const SimulationOptions& options) {
  auto refuse = [](const char* field, double value, const char* allowed) {
    throw std::invalid_argument(std::string(field) + " = " + std::to_string(value) + " is not allowed: expected " +
                                allowed);
  };
  if (!(options.duration_s > 0) || !std::isfinite(options.duration_s)) refuse("duration_s", options.duration_s, "a finite time > 0");
  if (!(options.controller_period_s > 0) || options.controller_period_s > options.duration_s) {
    refuse("controller_period_s", options.controller_period_s, "a period > 0 and not longer than the duration");
  }
  if (!(options.record_period_s >= 0)) refuse("record_period_s", options.record_period_s, "a period >= 0");
  validate(options.braking);
}

TimeSample make_sample(double time_s, const double* state, double pitch_reference, const PlantOutputs& outputs,
                       double radius, const WindField& wind) {
  TimeSample sample{};
  const double not_estimated = std::numeric_limits<double>::quiet_NaN();
  sample.a_hat = sample.b_hat = sample.c_hat = not_estimated;
  sample.pitch_at_max_rad = sample.estimator_error_m = not_estimated;
  sample.mean_wind_m_s = wind.mean_speed_m_s(time_s);
  sample.time_s = time_s;
  sample.x_m = state[kHorizontalPosition];
  sample.z_m = state[kAltitude];
  sample.pitch_rad = state[kPitch];
  sample.pitch_reference_rad = pitch_reference;
  for (int rotor = 0; rotor < kRotorCount; ++rotor) {
    const double speed = state[kCoordinateCount + azimuth_index(rotor)];
    sample.rotor_speed_rad_s[rotor] = speed;
    sample.advance_ratio[rotor] = outputs.wind_m_s.x() * std::cos(state[kPitch]) / (speed * radius);
    sample.thrust_n[rotor] = outputs.aerodynamics.rotor[rotor].thrust_n;
    sample.inflow_m_s[rotor] = state[inflow_state_index(rotor)];
    sample.brake_torque_nm[rotor] = outputs.brake_torque_nm[rotor];
    sample.regenerated_power_w[rotor] = outputs.regenerated_power_w[rotor];
  }
  sample.tension_n = outputs.tether.tension_at_vehicle_n;
  sample.wind_m_s = outputs.wind_m_s.x();
  return sample;
}

// The plant's evolving states as the ODE the integrator advances (ClosedLoopPlant::evolving_states):
// the right-hand side scatters them into the full 28-state layout, whose other states keep their
// initial values, and gathers their derivatives. All buffers are allocated here, none per call.
class EvolvingStates final : public OdeSystem {
 public:
  EvolvingStates(ClosedLoopPlant& plant, std::span<const int> indices, const PlantState& initial_state)
      : plant_(plant), indices_(indices), trial_(initial_state), current_(initial_state) {}

  int dimension() const override { return static_cast<int>(indices_.size()); }
  int right_hand_side(double time_s, const double* state, double* derivative) noexcept override {
    for (std::size_t i = 0; i < indices_.size(); ++i) trial_[indices_[i]] = state[i];
    const int code = plant_.right_hand_side(time_s, trial_.data(), full_derivative_.data());
    for (std::size_t i = 0; i < indices_.size(); ++i) derivative[i] = full_derivative_[indices_[i]];
    return code;
  }

  // The full state for the integrator's evolving states; valid until the next call.
  const double* expand(const double* state) noexcept {
    for (std::size_t i = 0; i < indices_.size(); ++i) current_[indices_[i]] = state[i];
    return current_.data();
  }

 private:
  ClosedLoopPlant& plant_;
  std::span<const int> indices_;
  PlantState trial_;
  PlantState current_;
  PlantState full_derivative_{};
};

// The values at `indices`, in their order (the integrator's initial state and per-state options
// for the evolving states); an empty vector stays empty.
template <typename T>
std::vector<T> select(const std::vector<T>& values, std::span<const int> indices) {
  if (values.empty()) return values;
  std::vector<T> out;
  out.reserve(indices.size());
  for (const int index : indices) out.push_back(values[static_cast<std::size_t>(index)]);
  return out;
}

}  // namespace

SimulationResult simulate(const AutogyroModel& model, const WindField& wind, const PlantState& initial_state,
                          const SimulationOptions& options) {
  check_options(options);
  AutogyroPlant plant(model, wind, options.plant);
  return simulate(plant, wind, initial_state, options);
}

SimulationResult simulate(ClosedLoopPlant& plant, const WindField& wind, const PlantState& initial_state,
                          const SimulationOptions& options) {
  check_options(options);
  const auto wall_start = std::chrono::steady_clock::now();
  SimulationResult result;
  IntegratorOptions integrator_options = options.integrator;
  if (integrator_options.absolute_tolerances.empty()) {
    const IntegratorOptions defaults = default_integrator_options(integrator_options.method);
    integrator_options.absolute_tolerances = defaults.absolute_tolerances;
    integrator_options.no_relative_tolerance = defaults.no_relative_tolerance;
  }

  BrakingController controller(options.braking);
  controller.reset(options.initial_brake_integral_rad_s);
  // The integrator advances the plant's evolving states only; `full_state` gives every state.
  std::optional<EvolvingStates> evolving;
  const std::span<const int> evolving_indices = plant.evolving_states();
  if (!evolving_indices.empty()) {
    evolving.emplace(plant, evolving_indices, initial_state);
    integrator_options.absolute_tolerances = select(integrator_options.absolute_tolerances, evolving_indices);
    integrator_options.no_relative_tolerance = select(integrator_options.no_relative_tolerance, evolving_indices);
  }
  const std::vector<double> whole_initial(initial_state.begin(), initial_state.end());
  const std::vector<double> integrated_initial = evolving ? select(whole_initial, evolving_indices) : whole_initial;
  OdeSystem& system = evolving ? static_cast<OdeSystem&>(*evolving) : plant;
  Integrator integrator(system, integrator_options, 0.0, integrated_initial.data());
  auto full_state = [&]() { return evolving ? evolving->expand(integrator.state()) : integrator.state(); };

  const long sample_count = static_cast<long>(std::ceil(options.duration_s / options.controller_period_s - 1e-9));
  const long record_every =
      options.record_period_s > 0
          ? std::max(1L, static_cast<long>(std::llround(options.record_period_s / options.controller_period_s)))
          : 0;
  if (record_every > 0) result.samples.reserve(static_cast<std::size_t>(sample_count / record_every + 2));

  const double initial_pitch = initial_state[kPitch];
  PlantOutputs outputs;
  std::array<double, kStateCount> derivative{};
  auto record = [&](double time_s, const double* state, double reference) {
    plant.evaluate(time_s, state, derivative.data(), outputs);
    result.samples.push_back(make_sample(time_s, state, reference, outputs, plant.rotor_radius(), wind));
    if (options.pitch_reference != nullptr) options.pitch_reference->annotate(result.samples.back());
    return options.stop_when && options.stop_when(result.samples.back());
  };

  double pitch_reference = initial_pitch;
  const long progress_every = std::max(1L, sample_count / 100);
  for (long k = 0; k < sample_count; ++k) {
    const double time_s = k * options.controller_period_s;
    if (options.progress && k % progress_every == 0) options.progress(time_s);
    const double* state = full_state();
    pitch_reference =
        options.pitch_reference != nullptr ? options.pitch_reference->pitch_reference(time_s, state) : initial_pitch;
    BrakeCommand command;
    if (options.braking_enabled) {
      command = controller.update(pitch_reference, state[kPitch], k == 0 ? 0.0 : options.controller_period_s);
    }
    plant.set_brake_torques(command.torque_nm[0], command.torque_nm[1]);
    if (options.pitch_reference != nullptr) options.pitch_reference->observe_brakes(command.torque_nm);
    if (record_every > 0 && k % record_every == 0 && record(time_s, state, pitch_reference)) {
      result.status = RunStatus::kStopped;
      break;
    }
    const double azimuth_before[kRotorCount] = {state[azimuth_index(0)], state[azimuth_index(1)]};
    const double stop_time = std::min((k + 1) * options.controller_period_s, options.duration_s);
    const IntegrationStatus status = integrator.advance_to(stop_time);
    state = full_state();
    if (status != IntegrationStatus::kOk) {
      result.status = status == IntegrationStatus::kNonFiniteState ? RunStatus::kNonFiniteState : RunStatus::kSolverFailure;
      result.reason = std::string(to_string(status)) + " at t = " + std::to_string(integrator.time_s()) + " s: " +
                      integrator.failure_message();
      if (evolving && (result.reason.find("state[") != std::string::npos ||
                       result.reason.find("derivative[") != std::string::npos)) {
        result.reason += " (state indices count the " + std::to_string(evolving_indices.size()) +
                         " integrated states: the plant's evolving states in the 28-state layout's order)";
      }
      if (plant.last_failure() != PlantFailure::kNone) result.reason += std::string(" (") + to_string(plant.last_failure()) + ")";
      break;
    }
    for (int rotor = 0; rotor < kRotorCount; ++rotor) {
      result.harvested_energy_j[rotor] -= command.torque_nm[rotor] * (state[azimuth_index(rotor)] - azimuth_before[rotor]);
    }
    if (state[kAltitude] <= 0.0) {
      result.status = RunStatus::kGroundStrike;
      result.reason = "ground strike at t = " + std::to_string(stop_time) + " s";
      break;
    }
  }
  result.end_time_s = integrator.time_s();
  const double* final_state = full_state();
  for (int k = 0; k < kStateCount; ++k) result.final_state[k] = final_state[k];
  if (result.status == RunStatus::kCompleted && record_every > 0) {
    record(result.end_time_s, final_state, pitch_reference);
  }
  result.statistics = integrator.statistics();
  result.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return result;
}

}  // namespace autogyro::core
