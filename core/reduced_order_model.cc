#include "core/reduced_order_model.h"

#include <cmath>
#include <numbers>
#include <optional>
#include <utility>

namespace autogyro::core {
namespace {

constexpr double kMinimumRotorSpeed = 1.0;  // rad/s: below it (mu > 10) the table says nothing

}  // namespace

ReducedOrderModel::ReducedOrderModel(const AutogyroParameters& parameters)
    : ReducedOrderModel(parameters, std::make_shared<const RotorLoadTable>(parameters)) {}

ReducedOrderModel::ReducedOrderModel(const AutogyroParameters& parameters, std::shared_ptr<const RotorLoadTable> table)
    : parameters_(parameters), table_(std::move(table)) {
  const AutogyroModel full(parameters_);  // validates
  // The airframe's rigid-body inertia about C from the full model's mass matrix, blades unflapped.
  const double q[kCoordinateCount] = {};
  const double q_dot[kCoordinateCount] = {};
  MassMatrix mass;
  CoordinateVector bias;
  full.mass_matrix_and_bias(q, q_dot, mass, bias);
  total_mass_ = mass(kHorizontalPosition, kHorizontalPosition);
  first_moment_ = mass(kHorizontalPosition, kPitch);  // M h_G cos(0)
  pitch_inertia_ = mass(kPitch, kPitch);
  rotor_polar_inertia_ = full.rotor_polar_inertia();
  apparent_mass_ = full.apparent_mass_factor();
  disc_area_ = std::numbers::pi * parameters_.rotor_radius * parameters_.rotor_radius;
  per_inflow_time_scale_ = 1.0 / (0.5 * apparent_mass_ * parameters_.rotor_radius);
  per_rotor_polar_inertia_ = 1.0 / rotor_polar_inertia_;
  per_total_mass_ = 1.0 / total_mass_;
  // The pitch inertia about the centre of mass, I - (M h)^2 / M: what the frame's rotation sees
  // once its translation is eliminated (ReducedOrderPlant::evaluate).
  per_central_pitch_inertia_ = 1.0 / (pitch_inertia_ - first_moment_ * first_moment_ / total_mass_);
}

double ReducedOrderModel::air_density(double altitude_m) const {
  if (parameters_.atmosphere == AtmosphereModel::kConstant) return parameters_.air_density;
  const double base = std::max(1.0 - 2.25577e-5 * altitude_m, 0.05);
  return parameters_.air_density * std::pow(base, 4.2559);
}

double ReducedOrderModel::rotor_loads(double rotor_speed_rad_s, double in_plane_m_s, double normal_m_s,
                                      double inflow_m_s, double air_density_kg_m3, double gravity_along_shaft_m_s2,
                                      RotorLoads& loads, RotorCoefficients* coefficients,
                                      bool with_flap_harmonics) const noexcept {
  const double radius = parameters_.rotor_radius;
  const double tip_speed = rotor_speed_rad_s * radius;
  const double per_tip_speed = 1.0 / tip_speed;
  const double through_disc = normal_m_s - inflow_m_s;
  loads.advance_ratio = std::abs(in_plane_m_s) * per_tip_speed;
  loads.inflow_ratio = through_disc * per_tip_speed;
  // G = g_n / (Omega^2 R) = g_n R / (Omega R)^2
  const double weight = gravity_along_shaft_m_s2 * radius * per_tip_speed * per_tip_speed;
  const RotorCoefficients c = table_->at(loads.advance_ratio, loads.inflow_ratio, weight, with_flap_harmonics);
  if (coefficients != nullptr) *coefficients = c;
  const double tip_speed_squared = tip_speed * tip_speed;
  const double force_scale = air_density_kg_m3 * disc_area_ * tip_speed_squared;
  const double side = in_plane_m_s >= 0 ? 1.0 : -1.0;
  loads.thrust_n = force_scale * c.thrust;
  loads.h_force_n = side * force_scale * c.h_force;
  loads.shaft_torque_nm = force_scale * radius * c.torque;
  // Glauert momentum inflow with first-order dynamics, exactly as the full model (model.md 2.5):
  // v_qs = T / (2 rho pi R^2 V') = (Omega R)^2 C_T / (2 V'), tau = (M_a / 2) R / V'.
  const double resultant = std::max(std::sqrt(in_plane_m_s * in_plane_m_s + through_disc * through_disc), 0.1);
  const double per_resultant = 1.0 / resultant;
  loads.quasi_steady_inflow_m_s = 0.5 * tip_speed_squared * c.thrust * per_resultant;
  loads.inflow_rate_m_s2 = (loads.quasi_steady_inflow_m_s - inflow_m_s) * resultant * per_inflow_time_scale_;
  return side * force_scale * radius * c.pitch_moment;
}

ReducedOrderPlant::ReducedOrderPlant(const ReducedOrderModel& model, const WindField& wind, PlantConfiguration configuration)
    : model_(model), wind_(wind), configuration_(configuration) {
  if (configuration_.tether) tether_.emplace(model.parameters(), wind.mean_wind_shear());
}

std::span<const int> ReducedOrderPlant::evolving_states() const {
  static constexpr std::array<int, 12> kEvolving = {
      kHorizontalPosition, kAltitude, kPitch, azimuth_index(0), azimuth_index(1),
      kCoordinateCount + kHorizontalPosition, kCoordinateCount + kAltitude, kCoordinateCount + kPitch,
      kCoordinateCount + azimuth_index(0), kCoordinateCount + azimuth_index(1),
      inflow_state_index(0), inflow_state_index(1)};
  return kEvolving;
}

int ReducedOrderPlant::right_hand_side(double time_s, const double* state, double* derivative) noexcept {
  evaluate(time_s, state, derivative, scratch_);
  switch (last_failure_) {
    case PlantFailure::kNone: return 0;
    case PlantFailure::kTetherNotConverged: return 1;
    default: return -1;
  }
}

void ReducedOrderPlant::evaluate(double time_s, const double* state, double* derivative, PlantOutputs& outputs) noexcept {
  last_failure_ = PlantFailure::kNone;
  const AutogyroParameters& p = model_.parameters();
  const double* q = state;
  const double* q_dot = state + kCoordinateCount;
  const double* inflow = state + kMechanicalStateCount;
  const double pitch = q[kPitch], pitch_rate = q_dot[kPitch];
  const double cb = std::cos(pitch), sb = std::sin(pitch);
  const Vector3 x_f(cb, 0, -sb), z_f(sb, 0, cb);
  const Vector3 frame_velocity(q_dot[kHorizontalPosition], 0, q_dot[kAltitude]);

  for (int k = 0; k < kStateCount; ++k) derivative[k] = 0.0;
  outputs.wind_m_s = wind_.velocity_m_s(time_s, q[kAltitude]);
  outputs.air_density_kg_m3 = model_.air_density(q[kAltitude]);
  outputs.aerodynamics.generalized_force.setZero();

  double force_x = 0, force_z = 0, moment = 0;
  double coning_first_moment = 0;  // sum over rotors of N_b m_b (L_b/2) sin a0
  const double half_blade = 0.5 * (p.rotor_radius - p.hub_radius);
  for (int rotor = 0; rotor < kRotorCount; ++rotor) {
    RotorLoads& loads = outputs.aerodynamics.rotor[rotor];
    loads = RotorLoads{};
    const int psi = azimuth_index(rotor);
    const double speed = q_dot[psi];
    outputs.brake_torque_nm[rotor] = brake_torque_nm_[rotor];
    outputs.regenerated_power_w[rotor] = -brake_torque_nm_[rotor] * speed;
    if (!(speed >= kMinimumRotorSpeed)) {
      last_failure_ = PlantFailure::kRotorStopped;
      return;
    }
    const double side = rotor == 0 ? -1.0 : 1.0;
    const Vector3 hub_offset = side * 0.5 * p.hub_separation * x_f + p.mast_height * z_f;
    const Vector3 hub_velocity = frame_velocity + pitch_rate * Vector3(hub_offset.z(), 0, -hub_offset.x());
    const Vector3 air = outputs.wind_m_s - hub_velocity;
    RotorCoefficients coefficients;
    const double hub_moment = model_.rotor_loads(speed, air.dot(x_f), air.dot(z_f), inflow[rotor],
                                                 outputs.air_density_kg_m3, p.gravity * cb, loads, &coefficients,
                                                 /*with_flap_harmonics=*/false);
    if (!model_.table().contains(loads.advance_ratio, loads.inflow_ratio)) ++table_excursions_;
    const Vector3 force = loads.thrust_n * z_f + loads.h_force_n * x_f;
    force_x += force.x();
    force_z += force.z();
    moment += hub_offset.z() * force.x() - hub_offset.x() * force.z() + hub_moment;
    coning_first_moment += kBladesPerRotor * p.blade_mass * half_blade * std::sin(coefficients.coning_rad);
    derivative[psi] = speed;
    derivative[kCoordinateCount + psi] = (loads.shaft_torque_nm + brake_torque_nm_[rotor]) * model_.per_rotor_polar_inertia();
    derivative[inflow_state_index(rotor)] = loads.inflow_rate_m_s2;
    outputs.aerodynamics.generalized_force(psi) = loads.shaft_torque_nm;
  }
  outputs.aerodynamics.generalized_force(kHorizontalPosition) = force_x;
  outputs.aerodynamics.generalized_force(kAltitude) = force_z;
  outputs.aerodynamics.generalized_force(kPitch) = moment;

  if (configuration_.tether) {
    const double horizontal = q[kHorizontalPosition];
    outputs.tether = tether_->solve(horizontal, q[kAltitude], wind_.mean_speed_m_s(time_s));
    if (!outputs.tether.converged) last_failure_ = PlantFailure::kTetherNotConverged;
    force_x -= std::copysign(outputs.tether.horizontal_force_n, horizontal);
    force_z -= outputs.tether.vertical_force_n;
  } else {
    outputs.tether = TetherSolution{};
  }

  // Rigid airframe about C: A = [[M, 0, Mh c], [0, M, -Mh s], [Mh c, -Mh s, I]],
  // B = (-Mh s b'^2, -Mh c b'^2 + M g, -M g h s); the coned blades add g s (first moment) to Q_beta.
  const double g = p.gravity;
  const double mass = model_.total_mass(), mh = model_.first_moment_kg_m();
  for (int k = 0; k < kCoordinateCount; ++k) derivative[k] = q_dot[k];
  for (int k = 0; k < kRotorCount; ++k)
    for (int blade = 0; blade < kBladesPerRotor; ++blade) derivative[flap_index(k, blade)] = 0.0;
  if (configuration_.lock_frame) return;
  const double right_x = force_x + mh * sb * pitch_rate * pitch_rate;
  const double right_z = force_z + mh * cb * pitch_rate * pitch_rate - mass * g;
  const double right_b = moment + g * sb * (mh + coning_first_moment);
  // Eliminating x'' and z'' leaves beta'' (I - Mh^2 / M) = Q_b - Mh (c Q_x - s Q_z) / M (the Schur
  // complement: (Mh c)^2 + (Mh s)^2 = Mh^2), positive as long as the body has a positive inertia
  // about its centre of mass.
  const double per_mass = model_.per_total_mass();
  const double pitch_acceleration =
      (right_b - mh * (cb * right_x - sb * right_z) * per_mass) * model_.per_central_pitch_inertia();
  derivative[kCoordinateCount + kHorizontalPosition] = (right_x - mh * cb * pitch_acceleration) * per_mass;
  derivative[kCoordinateCount + kAltitude] = (right_z + mh * sb * pitch_acceleration) * per_mass;
  derivative[kCoordinateCount + kPitch] = pitch_acceleration;
}

namespace {

TrimPoint solve_reduced_trim_once(const ReducedOrderModel& model, double wind_speed_m_s, double pitch_rad,
                                  const TrimOptions& options) {
  const AutogyroParameters& p = model.parameters();
  TrimPoint point;
  point.wind_speed_m_s = wind_speed_m_s;
  point.pitch_rad = pitch_rad;
  if (!(wind_speed_m_s > 0.0)) {
    point.reason = "no wind";
    return point;
  }
  const double density = model.air_density(0.5 * p.tether_length);  // as solve_trim
  const double in_plane = wind_speed_m_s * std::cos(pitch_rad);
  const double normal = wind_speed_m_s * std::sin(pitch_rad);
  const double gravity_along_shaft = p.gravity * std::cos(pitch_rad);
  double inflow = 0.5;
  RotorLoads loads;
  RotorCoefficients coefficients;
  // Loads at advance ratio mu with the induced velocity converged to Glauert (warm-started).
  auto solve_at = [&](double mu) {
    const double omega = in_plane / (mu * p.rotor_radius);
    for (int iteration = 0; iteration < 500; ++iteration) {
      model.rotor_loads(omega, in_plane, normal, inflow, density, gravity_along_shaft, loads, &coefficients,
                        /*with_flap_harmonics=*/false);
      const double change = loads.quasi_steady_inflow_m_s - inflow;
      inflow += 0.7 * change;
      if (std::abs(change) < 1e-12) break;
    }
    model.rotor_loads(omega, in_plane, normal, inflow, density, gravity_along_shaft, loads, &coefficients);
    ++point.torque_evaluations;
    return loads.shaft_torque_nm + options.brake_torque_nm;
  };
  const std::optional<double> root =
      solve_autorotation(solve_at, options.advance_ratio_guess, options.torque_tolerance_nm);
  if (!root) {
    point.reason = kNoAutorotation;
    return point;
  }
  const double mu = *root;
  const double residual = solve_at(mu);
  const double omega = in_plane / (mu * p.rotor_radius);
  point.advance_ratio = mu;
  point.rotor_speed_rad_s = omega;
  point.inflow_m_s = inflow;
  point.inflow_ratio = (normal - inflow) / (omega * p.rotor_radius);
  point.thrust_n = loads.thrust_n;
  point.h_force_n = loads.h_force_n;
  point.torque_residual_nm = residual;
  point.coning_rad = coefficients.coning_rad;
  point.longitudinal_flap_rad = coefficients.longitudinal_flap_rad;
  point.lateral_flap_rad = coefficients.lateral_flap_rad;

  hang_from_tether(p, model.total_mass(), point);
  return point;
}

}  // namespace

TrimPoint solve_reduced_trim(const ReducedOrderModel& model, double wind_speed_m_s, double pitch_rad,
                             const TrimOptions& options) {
  TrimPoint point = solve_reduced_trim_once(model, wind_speed_m_s, pitch_rad, options);
  if (point.feasible || !(options.advance_ratio_guess > 0.0)) return point;
  // A guess far from the root (one carried over from an infeasible neighbour of a sweep) can
  // bracket a spurious root at large mu, or leave the warm-started inflow on another branch of
  // Glauert's relation. Only a point the guess made infeasible is solved again, from scratch, so
  // every feasible result stays what it was.
  TrimOptions fresh = options;
  fresh.advance_ratio_guess = 0.0;
  TrimPoint retried = solve_reduced_trim_once(model, wind_speed_m_s, pitch_rad, fresh);
  retried.torque_evaluations += point.torque_evaluations;
  return retried.feasible ? retried : point;
}

std::array<double, kStateCount> reduced_initial_state(const TrimPoint& trim) {
  std::array<double, kStateCount> state{};
  state[kHorizontalPosition] = trim.x_m;
  state[kAltitude] = trim.z_m;
  state[kPitch] = trim.pitch_rad;
  for (int rotor = 0; rotor < kRotorCount; ++rotor) {
    state[kCoordinateCount + azimuth_index(rotor)] = trim.rotor_speed_rad_s;
    state[inflow_state_index(rotor)] = trim.inflow_m_s;
  }
  return state;
}

AltitudeMaximum find_reduced_altitude_maximum(const ReducedOrderModel& model, double wind_speed_m_s) {
  return find_altitude_maximum(
      [&](double pitch, double guess) {
        TrimOptions options;
        options.advance_ratio_guess = guess;
        return solve_reduced_trim(model, wind_speed_m_s, pitch, options);
      },
      wind_speed_m_s);
}

}  // namespace autogyro::core
