#include "core/plant.h"

#include <cmath>

namespace autogyro::core {

const char* to_string(PlantFailure failure) {
  switch (failure) {
    case PlantFailure::kNone: return "none";
    case PlantFailure::kTetherNotConverged: return "tether catenary did not converge";
    case PlantFailure::kMassMatrixNotPositiveDefinite: return "mass matrix not positive definite";
    case PlantFailure::kRotorStopped: return "rotor speed below 1 rad/s (outside the reduced-order model)";
  }
  return "unknown";
}

AutogyroPlant::AutogyroPlant(const AutogyroModel& model, const WindField& wind, PlantConfiguration configuration)
    : model_(model),
      wind_(wind),
      configuration_(configuration) {
  if (configuration_.tether) tether_.emplace(model.parameters(), wind.mean_wind_shear());
}

void AutogyroPlant::set_brake_torques(double rotor_1_nm, double rotor_2_nm) {
  brake_torque_nm_ = {rotor_1_nm, rotor_2_nm};
}

int AutogyroPlant::right_hand_side(double time_s, const double* state, double* derivative) noexcept {
  evaluate(time_s, state, derivative, scratch_);
  switch (last_failure_) {
    case PlantFailure::kNone: return 0;
    case PlantFailure::kTetherNotConverged: return 1;
    default: return -1;
  }
}

void AutogyroPlant::evaluate(double time_s, const double* state, double* derivative, PlantOutputs& outputs) noexcept {
  last_failure_ = PlantFailure::kNone;
  const double* q = state;
  const double* q_dot = state + kCoordinateCount;
  const double* inflow = state + kMechanicalStateCount;

  CoordinateVector generalized_force = CoordinateVector::Zero();
  outputs.wind_m_s = wind_.velocity_m_s(time_s, q[kAltitude]);
  outputs.air_density_kg_m3 = model_.air_density(q[kAltitude]);
  if (configuration_.aerodynamics) {
    const AutogyroModel::AirAtVehicle air{inflow, outputs.wind_m_s, outputs.air_density_kg_m3};
    model_.dynamics(q, q_dot, air, mass_, bias_, outputs.aerodynamics);
    generalized_force += outputs.aerodynamics.generalized_force;
  } else {
    model_.mass_matrix_and_bias(q, q_dot, mass_, bias_);
    outputs.aerodynamics = AerodynamicLoads{};
  }
  if (configuration_.tether) {
    const double horizontal = q[kHorizontalPosition];
    outputs.tether = tether_->solve(horizontal, q[kAltitude], wind_.mean_speed_m_s(time_s));
    if (!outputs.tether.converged) last_failure_ = PlantFailure::kTetherNotConverged;
    generalized_force(kHorizontalPosition) -= std::copysign(outputs.tether.horizontal_force_n, horizontal);
    generalized_force(kAltitude) -= outputs.tether.vertical_force_n;
  } else {
    outputs.tether = TetherSolution{};
  }
  for (int rotor = 0; rotor < kRotorCount; ++rotor) {
    outputs.brake_torque_nm[rotor] = brake_torque_nm_[rotor];
    generalized_force(azimuth_index(rotor)) += brake_torque_nm_[rotor];
    outputs.regenerated_power_w[rotor] = -brake_torque_nm_[rotor] * q_dot[azimuth_index(rotor)];
  }

  CoordinateVector right = generalized_force - bias_;
  if (configuration_.lock_frame) {
    for (int locked : {kHorizontalPosition, kAltitude, kPitch}) {
      mass_.row(locked).setZero();
      mass_.col(locked).setZero();
      mass_(locked, locked) = 1.0;
      right(locked) = 0.0;
    }
  }
  CoordinateVector acceleration;
  if (!solve_mass_system(mass_, right, acceleration)) {
    last_failure_ = PlantFailure::kMassMatrixNotPositiveDefinite;
    return;
  }
  for (int k = 0; k < kCoordinateCount; ++k) {
    derivative[k] = q_dot[k];
    derivative[kCoordinateCount + k] = acceleration(k);
  }
  for (int rotor = 0; rotor < kRotorCount; ++rotor) {
    derivative[inflow_state_index(rotor)] =
        configuration_.aerodynamics ? outputs.aerodynamics.rotor[rotor].inflow_rate_m_s2 : 0.0;
  }
}

}  // namespace autogyro::core
