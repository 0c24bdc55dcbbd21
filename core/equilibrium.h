// The time-marched equilibrium: the independent check of the quasi-static trim (model.md 3.3).
// Starting from the trim at (wind, beta), the full model flies in constant wind with the PI law
// holding beta, until revolution-averaged states settle; the settled window's means are returned.
// The seed's integral gain is slow (time constants of minutes), so a short probe flight first
// measures the steady brake torque and the main flight starts with the PI integral preset to it.
//
// Thread safety: a pure function; calls may run concurrently.
#pragma once

#include <string>

#include "core/simulation.h"
#include "core/trim.h"

namespace autogyro::core {

struct TimeMarchOptions {
  double window_s = 25.0;             // averaging window (about 100 revolutions)
  double probe_s = 60.0;              // first flight, to learn the steady brake torque
  double min_duration_s = 150.0;
  double max_duration_s = 900.0;
  double altitude_tolerance_m = 0.05;  // between consecutive window means
  double rotor_speed_tolerance = 2e-4;  // relative, between consecutive window means
  SimulationOptions simulation;        // duration and stop_when are set here
};

struct TimeMarchedEquilibrium {
  bool settled = false;
  std::string reason;        // why not settled, or the run's failure
  TrimPoint trim;            // the starting point
  double x_m = 0, z_m = 0;
  double pitch_rad = 0;
  double advance_ratio = 0;  // mean of both rotors, seed definition
  double rotor_speed_rad_s = 0;
  double tension_n = 0;
  double brake_torque_nm[2] = {0, 0};
  double simulated_s = 0;
  double wall_s = 0;
};

TimeMarchedEquilibrium time_march_equilibrium(const AutogyroModel& model, double wind_speed_m_s, double pitch_rad,
                                              const TimeMarchOptions& options = {});

}  // namespace autogyro::core
