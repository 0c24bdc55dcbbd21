#include "core/periodic_blade.h"

#include <cmath>
#include <numbers>

namespace autogyro::core {
namespace {

constexpr int kRotor = 0;  // the followed blade: all blades are alike on the periodic orbit
constexpr int kBlade = 0;

// theta'' of the followed blade at azimuth psi; the blade's loads and pitch force out.
// `angles` holds (cos, sin) of the frame pitch and of psi (AutogyroModel::FrameAngles).
double flap_acceleration(const AutogyroModel& model, const BladeAirflow& air, double psi,
                         const AutogyroModel::FrameAngles& angles, double theta, double theta_dot,
                         double& pitch_force, RotorLoads& loads) {
  double q[kCoordinateCount] = {};
  double q_dot[kCoordinateCount] = {};
  q[kPitch] = air.frame_pitch_rad;
  q[azimuth_index(kRotor)] = psi;
  q[flap_index(kRotor, kBlade)] = theta;
  q_dot[azimuth_index(kRotor)] = air.rotor_speed_rad_s;
  q_dot[flap_index(kRotor, kBlade)] = theta_dot;
  const AutogyroModel::BladeFlapTerms terms =
      model.blade_flap_terms(kRotor, kBlade, q, q_dot, air.inflow_m_s, air.wind_m_s, air.air_density_kg_m3, &angles);
  pitch_force = terms.pitch_force_nm;
  loads = terms.loads;
  return (terms.flap_force_nm - terms.flap_bias_nm) / model.flap_inertia();
}

}  // namespace

void revolve_blade(const AutogyroModel& model, const BladeAirflow& air, int azimuth_steps, double& flap_rad,
                   double& flap_rate_rad_s, BladeRevolutionSums* sums, double* flap_table, double* flap_rate_table) {
  const double step_psi = 2.0 * std::numbers::pi / azimuth_steps;
  const double h = step_psi / air.rotor_speed_rad_s;
  double theta = flap_rad, rate = flap_rate_rad_s;
  double pitch_force = 0.0, ignored_force = 0.0;
  RotorLoads loads, ignored;
  // The trigonometry of the frame's pitch once per revolution, of each azimuth once per step.
  const double cos_pitch = std::cos(air.frame_pitch_rad), sin_pitch = std::sin(air.frame_pitch_rad);
  auto angles_at = [&](double psi) {
    return AutogyroModel::FrameAngles{cos_pitch, sin_pitch, std::cos(psi), std::sin(psi)};
  };
  for (int step = 0; step < azimuth_steps; ++step) {
    const double psi = step * step_psi;
    if (flap_table != nullptr) flap_table[step] = theta;
    if (flap_rate_table != nullptr) flap_rate_table[step] = rate;
    const AutogyroModel::FrameAngles start = angles_at(psi);
    const double k1 = flap_acceleration(model, air, psi, start, theta, rate, pitch_force, loads);
    if (sums != nullptr) {
      sums->thrust_n += loads.thrust_n;
      sums->h_force_n += loads.h_force_n;
      sums->shaft_torque_nm += loads.shaft_torque_nm;
      sums->pitch_moment_nm += pitch_force;
      sums->flap_rad += theta;
      sums->flap_cos_rad += theta * start.cos_azimuth;
      sums->flap_sin_rad += theta * start.sin_azimuth;
    }
    const double middle_psi = psi + 0.5 * step_psi;
    const AutogyroModel::FrameAngles middle = angles_at(middle_psi);
    const double theta2 = theta + 0.5 * h * rate, rate2 = rate + 0.5 * h * k1;
    const double k2 = flap_acceleration(model, air, middle_psi, middle, theta2, rate2, ignored_force, ignored);
    const double theta3 = theta + 0.5 * h * rate2, rate3 = rate + 0.5 * h * k2;
    const double k3 = flap_acceleration(model, air, middle_psi, middle, theta3, rate3, ignored_force, ignored);
    const double end_psi = psi + step_psi;
    const double theta4 = theta + h * rate3, rate4 = rate + h * k3;
    const double k4 = flap_acceleration(model, air, end_psi, angles_at(end_psi), theta4, rate4, ignored_force, ignored);
    theta += h / 6.0 * (rate + 2 * rate2 + 2 * rate3 + rate4);
    rate += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  flap_rad = theta;
  flap_rate_rad_s = rate;
}

}  // namespace autogyro::core
