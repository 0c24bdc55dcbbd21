#include "core/equilibrium.h"

#include <cmath>
#include <vector>

namespace autogyro::core {
namespace {

struct WindowMeans {
  double x = 0, z = 0, pitch = 0, mu = 0, speed = 0, tension = 0, brake[2] = {0, 0};
  int count = 0;
  void add(const TimeSample& s) {
    x += s.x_m; z += s.z_m; pitch += s.pitch_rad;
    mu += 0.5 * (s.advance_ratio[0] + s.advance_ratio[1]);
    speed += 0.5 * (s.rotor_speed_rad_s[0] + s.rotor_speed_rad_s[1]);
    tension += s.tension_n;
    brake[0] += s.brake_torque_nm[0]; brake[1] += s.brake_torque_nm[1];
    ++count;
  }
  WindowMeans mean() const {
    WindowMeans m = *this;
    const double n = count > 0 ? count : 1;
    m.x /= n; m.z /= n; m.pitch /= n; m.mu /= n; m.speed /= n; m.tension /= n; m.brake[0] /= n; m.brake[1] /= n;
    return m;
  }
};

}  // namespace

TimeMarchedEquilibrium time_march_equilibrium(const AutogyroModel& model, double wind_speed_m_s, double pitch_rad,
                                              const TimeMarchOptions& options) {
  TimeMarchedEquilibrium equilibrium;
  equilibrium.trim = solve_trim(model, wind_speed_m_s, pitch_rad);
  if (!equilibrium.trim.feasible) {
    equilibrium.reason = "trim infeasible: " + equilibrium.trim.reason;
    return equilibrium;
  }
  const ConstantWind wind(wind_speed_m_s);
  SimulationOptions simulation = options.simulation;
  simulation.duration_s = options.max_duration_s;
  if (simulation.record_period_s <= 0) simulation.record_period_s = 0.05;
  ConstantPitchReference hold(pitch_rad);
  simulation.pitch_reference = &hold;

  // Probe: learn the steady brake torque from the last third of a short flight.
  if (options.probe_s > 0 && simulation.braking_enabled) {
    SimulationOptions probe = simulation;
    probe.duration_s = options.probe_s;
    probe.record_period_s = 0.1;
    const SimulationResult probe_run = simulate(model, wind, initial_state_from_trim(equilibrium.trim), probe);
    if (probe_run.status == RunStatus::kCompleted && probe.braking.integral_nm_per_rad_s != 0.0) {
      WindowMeans tail;
      for (const TimeSample& sample : probe_run.samples)
        if (sample.time_s >= options.probe_s * 2.0 / 3.0) tail.add(sample);
      const WindowMeans mean = tail.mean();
      const double steady_torque = mean.brake[0] < 0 ? mean.brake[0] : -mean.brake[1];
      simulation.initial_brake_integral_rad_s = steady_torque / probe.braking.integral_nm_per_rad_s;
      equilibrium.simulated_s += probe_run.end_time_s;
      equilibrium.wall_s += probe_run.wall_time_s;
    }
  }

  std::vector<WindowMeans> windows(1);
  double window_end = options.window_s;
  simulation.stop_when = [&](const TimeSample& sample) {
    if (sample.time_s < window_end) {
      windows.back().add(sample);
      return false;
    }
    windows.push_back({});
    windows.back().add(sample);
    window_end += options.window_s;
    const std::size_t n = windows.size();  // the last one has just started
    if (sample.time_s < options.min_duration_s || n < 4) return false;
    const WindowMeans a = windows[n - 4].mean(), b = windows[n - 3].mean(), c = windows[n - 2].mean();
    return std::abs(c.z - b.z) < options.altitude_tolerance_m && std::abs(b.z - a.z) < options.altitude_tolerance_m &&
           std::abs(c.speed - b.speed) < options.rotor_speed_tolerance * c.speed &&
           std::abs(b.speed - a.speed) < options.rotor_speed_tolerance * c.speed;
  };
  const SimulationResult run = simulate(model, wind, initial_state_from_trim(equilibrium.trim), simulation);
  equilibrium.simulated_s += run.end_time_s;
  equilibrium.wall_s += run.wall_time_s;
  if (run.status != RunStatus::kStopped) {
    equilibrium.reason = run.status == RunStatus::kCompleted ? "did not settle within max_duration_s" : run.reason;
  } else {
    equilibrium.settled = true;
  }
  if (windows.size() >= 2) {
    const WindowMeans m = windows[windows.size() - 2].mean();
    equilibrium.x_m = m.x;
    equilibrium.z_m = m.z;
    equilibrium.pitch_rad = m.pitch;
    equilibrium.advance_ratio = m.mu;
    equilibrium.rotor_speed_rad_s = m.speed;
    equilibrium.tension_n = m.tension;
    equilibrium.brake_torque_nm[0] = m.brake[0];
    equilibrium.brake_torque_nm[1] = m.brake[1];
  }
  return equilibrium;
}

}  // namespace autogyro::core
