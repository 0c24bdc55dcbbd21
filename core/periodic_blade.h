// One revolution of the followed blade's flap motion (rotor 1, blade 1 of core/autogyro_model.h)
// at a constant rotor speed in a steady airflow: the periodic blade problem both equilibrium
// solvers solve, the full model's trim (core/trim.cc, by Newton on the one-revolution map of the
// flap state and the inflow) and the reduced model's load table (core/rotor_load_table.cc, by Newton on
// the one-revolution map). Written once so that the two cannot drift apart.
//
// The blade's flap equation theta'' = (Q_theta - bias) / I_theta (AutogyroModel::blade_flap_terms
// of the full model, every other coordinate held: frame at rest at pitch beta, the
// shaft turning at Omega) is integrated by classical RK4 in `azimuth_steps` equal azimuth steps.
// The loads of the step starts are summed (the rectangle rule on a periodic function: spectrally
// accurate means once the orbit is periodic).
//
// Thread safety: pure (reads the model only).
#pragma once

#include "core/autogyro_model.h"

namespace autogyro::core {

struct BladeAirflow {
  double frame_pitch_rad = 0.0;     // beta: the frame's pitch (the shaft tilt)
  double rotor_speed_rad_s = 0.0;   // Omega, > 0
  double inflow_m_s = 0.0;          // induced velocity along -z_F handed to the blade model
  Vector3 wind_m_s = Vector3::Zero();  // the air's velocity
  double air_density_kg_m3 = 0.0;
};

// Sums over the steps of one revolution, for one blade (divide by the steps for the mean).
struct BladeRevolutionSums {
  double thrust_n = 0.0;
  double h_force_n = 0.0;
  double shaft_torque_nm = 0.0;
  double pitch_moment_nm = 0.0;  // the blade's generalized force on beta
  double flap_rad = 0.0;         // theta
  double flap_cos_rad = 0.0;     // theta cos(psi)
  double flap_sin_rad = 0.0;     // theta sin(psi)
};

// Integrates one revolution from psi = 0 and the flap state (flap_rad, flap_rate_rad_s), which it
// advances to the state at psi = 2 pi. `sums` (optional) receives the step-start sums; the
// optional tables (azimuth_steps entries each) the state at each step start.
void revolve_blade(const AutogyroModel& model, const BladeAirflow& air, int azimuth_steps, double& flap_rad,
                   double& flap_rate_rad_s, BladeRevolutionSums* sums = nullptr, double* flap_table = nullptr,
                   double* flap_rate_table = nullptr);

}  // namespace autogyro::core
