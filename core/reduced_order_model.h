// The reduced-order (rotor-averaged) model of the tethered dual-rotor autogyro, for fast tuning
// campaigns: the airframe in the X-Z plane (x_c, z_c, beta) as one rigid body with the full
// model's inertia of frame, hubs and blades about C, the two rotor speeds Omega_1, Omega_2, and the
// first-order dynamic inflow of each rotor (as the full model's default). Flapping is quasi-static:
// each rotor's mean thrust, H-force, shaft torque and hub pitching moment come from the periodic
// blade-element solution (core/rotor_load_table.h) at the rotor's instantaneous advance and inflow
// ratios, computed from the local wind relative to its hub (frame translation and pitch rate
// included), the disc angle and the induced velocity.
//
// Per rotor i (s_1 = -1 upwind, s_2 = +1), hub at r_Ai = r_C + s_i (l/2) x_F + d z_F:
//   w = V_wind(t, z_c) - r_Ai',  w_n = w . z_F,  w_p = w . x_F,
//   mu = |w_p| / (Omega R),  lambda = (w_n - v_i) / (Omega R),
//   T = rho pi R^2 (Omega R)^2 C_T,  H = sgn(w_p) ... C_H,  Q = ... R C_Q,  M = sgn(w_p) ... R C_M;
//   the force T z_F + H x_F acts at the hub, M about +Y;
//   I_r Omega_i' = Q + u_i  (u_i the brake torque, as the full model's psi_i equation);
//   tau v_i' = T / (2 rho pi R^2 V') - v_i,  V' = sqrt(w_p^2 + (w_n - v_i)^2),  tau = (M_a/2) R / V'.
// Airframe: A q'' + B = Q with q = (x_c, z_c, beta), A and the first moment M h_G taken from the
// full model's mass matrix with the blades unflapped, B the centripetal and gravity terms of that
// rigid body; the blades' coning a0 (from the table) raises their centre by (L_b/2) sin a0 along
// z_F, which adds its gravity moment g sin(beta) 4 m_b (L_b/2) sin a0 per rotor. Tether (elastic
// catenary at C) and wind field are the full model's. Dropped against the full model: the blade
// flap and lag dynamics (fast transients above ~1 rad/s), the 1/rev part of the blade weight in
// the flap response (rotor_load_table.h), the rotor's own pitch-rate damping of the flapping, and the 4/rev loads.
//
// State layout: the full model's 28 states, so simulation, controllers, estimator and recording
// run unchanged: q = (x_c, z_c, beta, psi_1, theta_1..4, psi_2, theta_5..8), q', v_1, v_2. The flap
// states are not used and stay constant (their derivatives are 0); psi_i' = Omega_i.
//
// Thread safety: a ReducedOrderModel is immutable and may be shared by threads (the load table is
// shared read-only). A ReducedOrderPlant holds per-run state (tether warm start, inputs): one per
// simulation.
#pragma once

#include <memory>

#include "core/altitude_maximum.h"
#include "core/plant.h"
#include "core/rotor_load_table.h"
#include "core/trim.h"

namespace autogyro::core {

class ReducedOrderModel {
 public:
  // Builds its own load table for these parameters (seconds; a flight takes a shared one from
  // core::ModelCache::rotor_load_table through the other constructor).
  // @throws ParameterError if the parameters are invalid.
  explicit ReducedOrderModel(const AutogyroParameters& parameters);
  // With a given table (built for the same parameters).
  ReducedOrderModel(const AutogyroParameters& parameters, std::shared_ptr<const RotorLoadTable> table);

  const AutogyroParameters& parameters() const { return parameters_; }
  const RotorLoadTable& table() const { return *table_; }

  double total_mass() const { return total_mass_; }
  double first_moment_kg_m() const { return first_moment_; }  // M h_G along z_F, unflapped blades
  double pitch_inertia_kg_m2() const { return pitch_inertia_; }
  double rotor_polar_inertia() const { return rotor_polar_inertia_; }
  double apparent_mass_factor() const { return apparent_mass_; }
  // Reciprocals the right-hand side multiplies by: 1 / I_r, 1 / M and 1 / (I - (M h)^2 / M).
  double per_rotor_polar_inertia() const { return per_rotor_polar_inertia_; }
  double per_total_mass() const { return per_total_mass_; }
  double per_central_pitch_inertia() const { return per_central_pitch_inertia_; }
  double air_density(double altitude_m) const;

  // Mean loads of one rotor at rotor speed Omega [rad/s] > 0 for hub-relative air (w_p along x_F,
  // w_n along z_F) and induced velocity v_i, at density rho. Fills thrust, H, torque, mu, lambda,
  // v_qs and dv_i/dt; returns the hub pitching moment [N m] and, in *coefficients, the table values
  // (the flap harmonics a1, b1 only with_flap_harmonics, else 0).
  // gravity_along_shaft_m_s2 = g cos(beta) sets the blade-weight parameter.
  double rotor_loads(double rotor_speed_rad_s, double in_plane_m_s, double normal_m_s, double inflow_m_s,
                     double air_density_kg_m3, double gravity_along_shaft_m_s2, RotorLoads& loads,
                     RotorCoefficients* coefficients = nullptr, bool with_flap_harmonics = true) const noexcept;

 private:
  AutogyroParameters parameters_;
  std::shared_ptr<const RotorLoadTable> table_;
  double total_mass_ = 0, first_moment_ = 0, pitch_inertia_ = 0, rotor_polar_inertia_ = 0, apparent_mass_ = 0;
  double disc_area_ = 0;
  double per_inflow_time_scale_ = 0;  // 1 / ((M_a / 2) R)
  double per_rotor_polar_inertia_ = 0, per_total_mass_ = 0, per_central_pitch_inertia_ = 0;
};

class ReducedOrderPlant final : public ClosedLoopPlant {
 public:
  // `configuration.aerodynamics` must be true (the reduced model is its aerodynamics); tether and
  // lock_frame are honoured as in AutogyroPlant.
  ReducedOrderPlant(const ReducedOrderModel& model, const WindField& wind, PlantConfiguration configuration = {});

  int dimension() const override { return kStateCount; }
  // 0, or 1 (tether not converged), or -1 (a rotor speed below 1 rad/s: outside the model). Never
  // throws, no allocation.
  int right_hand_side(double time_s, const double* state, double* derivative) noexcept override;
  void set_brake_torques(double rotor_1_nm, double rotor_2_nm) override { brake_torque_nm_ = {rotor_1_nm, rotor_2_nm}; }
  void evaluate(double time_s, const double* state, double* derivative, PlantOutputs& outputs) noexcept override;
  PlantFailure last_failure() const override { return last_failure_; }
  double rotor_radius() const override { return model_.parameters().rotor_radius; }
  // x_c, z_c, beta, psi_1, psi_2, their rates and v_1, v_2: the flap states and their rates are
  // constant (derivative 0).
  std::span<const int> evolving_states() const override;

  // Right-hand sides whose (mu, lambda) fell outside the load table (clamped to its edge).
  long table_excursions() const { return table_excursions_; }

 private:
  const ReducedOrderModel& model_;
  const WindField& wind_;
  PlantConfiguration configuration_;
  std::optional<TetherStatics> tether_;
  std::array<double, kRotorCount> brake_torque_nm_{};
  PlantOutputs scratch_;
  PlantFailure last_failure_ = PlantFailure::kNone;
  long table_excursions_ = 0;
};

// The reduced model's quasi-static equilibrium, as solve_trim() does it for the full model (frame
// at rest at beta, both rotors in the same air, <Q> = -u, Glauert inflow, elastic catenary), from
// the load table. The flap tables of the TrimPoint are left at 0; a0, a1, b1 come from the table.
TrimPoint solve_reduced_trim(const ReducedOrderModel& model, double wind_speed_m_s, double pitch_rad,
                             const TrimOptions& options = {});

// The reduced model's initial state at an equilibrium: x, z, beta, Omega, v_i; the rest 0.
std::array<double, kStateCount> reduced_initial_state(const TrimPoint& trim);

// The reduced model's altitude maximum: find_altitude_maximum over its own equilibria. Pure.
AltitudeMaximum find_reduced_altitude_maximum(const ReducedOrderModel& model, double wind_speed_m_s);

}  // namespace autogyro::core
