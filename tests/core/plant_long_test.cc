// Time-domain physics of the full model (model.md 3.4): energy conservation, flap frequency in
// vacuum, autorotation, braking signs, and time-marched equilibria against the trim.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/equilibrium.h"
#include "core/plant.h"
#include "core/simulation.h"
#include "core/trim.h"

namespace autogyro::core {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

IntegratorOptions tight_options() {
  IntegratorOptions options = default_integrator_options(IntegratorMethod::kAdaptiveRungeKutta);
  options.relative_tolerance = 1e-11;
  for (double& atol : options.absolute_tolerances) atol *= 1e-5;
  options.use_verner = true;
  return options;
}

double total_energy(const AutogyroModel& model, const double* state) {
  return model.kinetic_energy(state, state + kCoordinateCount) + model.potential_energy(state);
}

PlantState spinning_state() {
  PlantState state{};
  state[kPitch] = 0.15;
  state[kAltitude] = 0.0;
  double* rate = state.data() + kCoordinateCount;
  rate[kHorizontalPosition] = 0.8;
  rate[kAltitude] = -0.3;
  rate[kPitch] = 0.05;
  for (int rotor = 0; rotor < kRotorCount; ++rotor) {
    rate[azimuth_index(rotor)] = 25.0 + 2 * rotor;
    for (int blade = 0; blade < kBladesPerRotor; ++blade) {
      state[flap_index(rotor, blade)] = 0.03 + 0.01 * blade;
      rate[flap_index(rotor, blade)] = 0.2 * (blade - 1.5);
    }
  }
  return state;
}

void expect_energy_conserved(const AutogyroParameters& parameters, PlantConfiguration configuration) {
  const AutogyroModel model{parameters};
  const ConstantWind still(0.0);
  configuration.aerodynamics = false;
  configuration.tether = false;
  AutogyroPlant plant(model, still, configuration);
  PlantState start = spinning_state();
  if (configuration.lock_frame) {
    // A held frame must not move, or the constraint does work.
    for (int k : {kHorizontalPosition, kAltitude, kPitch}) start[kCoordinateCount + k] = 0.0;
  }
  Integrator integrator(plant, tight_options(), 0.0, start.data());
  const double initial = total_energy(model, start.data());
  const double kinetic = model.kinetic_energy(start.data(), start.data() + kCoordinateCount);
  double worst = 0;
  for (int second = 1; second <= 100; ++second) {
    ASSERT_EQ(integrator.advance_to(second), IntegrationStatus::kOk) << integrator.failure_message();
    worst = std::max(worst, std::abs(total_energy(model, integrator.state()) - initial));
  }
  EXPECT_LT(worst / kinetic, 1e-8) << "energy drift " << worst << " J of " << kinetic << " J kinetic";
}

TEST(PlantPhysics, EnergyIsConservedWithoutAerodynamicsTetherOrBrakes) {
  AutogyroParameters weightless;
  weightless.gravity = 0.0;
  expect_energy_conserved(weightless, {});
}

TEST(PlantPhysics, EnergyIsConservedUnderGravityWithTheFrameHeld) {
  PlantConfiguration held;
  held.lock_frame = true;
  expect_energy_conserved(AutogyroParameters{}, held);
}

TEST(PlantPhysics, FlapFrequencyInVacuumMatchesHingeOffsetTheory) {
  AutogyroParameters parameters;
  parameters.gravity = 0.0;
  const AutogyroModel model{parameters};
  const ConstantWind still(0.0);
  PlantConfiguration configuration;
  configuration.aerodynamics = false;
  configuration.tether = false;
  configuration.lock_frame = true;
  AutogyroPlant plant(model, still, configuration);
  PlantState state{};
  const double omega = 25.0;
  for (int rotor = 0; rotor < kRotorCount; ++rotor) {
    state[kCoordinateCount + azimuth_index(rotor)] = omega;
    for (int blade = 0; blade < kBladesPerRotor; ++blade) state[flap_index(rotor, blade)] = 0.01;
  }
  Integrator integrator(plant, tight_options(), 0.0, state.data());
  // Upward zero crossings of theta_1 over 20 s give the frequency.
  double previous = state[flap_index(0, 0)], first_crossing = -1, last_crossing = -1;
  int crossings = 0;
  const double dt = 1e-3;
  for (int k = 1; k <= 20000; ++k) {
    ASSERT_EQ(integrator.advance_to(k * dt), IntegrationStatus::kOk);
    const double theta = integrator.state()[flap_index(0, 0)];
    if (previous < 0 && theta >= 0) {
      const double crossing = (k - 1) * dt + dt * (-previous) / (theta - previous);
      if (first_crossing < 0) first_crossing = crossing;
      last_crossing = crossing;
      ++crossings;
    }
    previous = theta;
  }
  ASSERT_GT(crossings, 10);
  const double frequency = 2 * std::numbers::pi * (crossings - 1) / (last_crossing - first_crossing);
  const double e = parameters.hub_radius / parameters.rotor_radius;
  const double nu = std::sqrt(1 + 1.5 * e / (1 - e));
  EXPECT_NEAR(frequency / omega, nu, 2e-4) << "flap frequency " << frequency << " rad/s";
}

TEST(PlantPhysics, FreeRotorAutorotatesToTheTrimSpeedFromAboveAndBelow) {
  const AutogyroModel model{AutogyroParameters{}};
  const double wind = 10, pitch = 10 * kDegree;
  const TrimPoint trim = solve_trim(model, wind, pitch);
  ASSERT_TRUE(trim.feasible);
  const ConstantWind steady(wind);
  for (double factor : {1.3, 0.7}) {
    PlantConfiguration held;
    held.lock_frame = true;
    held.tether = false;
    AutogyroPlant plant(model, steady, held);
    PlantState state = initial_state_from_trim(trim);
    state[kCoordinateCount + azimuth_index(0)] *= factor;
    state[kCoordinateCount + azimuth_index(1)] *= factor;
    Integrator integrator(plant, default_integrator_options(), 0.0, state.data());
    ASSERT_EQ(integrator.advance_to(150.0), IntegrationStatus::kOk) << integrator.failure_message();
    // Average over the last 10 s (tens of revolutions).
    double speed = 0;
    for (int k = 1; k <= 100; ++k) {
      ASSERT_EQ(integrator.advance_to(150.0 + 0.1 * k), IntegrationStatus::kOk);
      speed += integrator.state()[kCoordinateCount + azimuth_index(0)] / 100;
    }
    const double mu = wind * std::cos(pitch) / (speed * model.parameters().rotor_radius);
    EXPECT_NEAR(mu / trim.advance_ratio, 1.0, 2e-3) << "start at " << factor << " x trim speed";
  }
}

TEST(PlantPhysics, BrakingSignsFollowTheSeed) {
  // u1 < 0 lowers rotor 1's speed and the pitch; u2 < 0 raises the pitch (model.md 3.4 item 6).
  const AutogyroModel model{AutogyroParameters{}};
  const double wind = 10;
  const TrimPoint trim = solve_trim(model, wind, 10 * kDegree);
  const ConstantWind steady(wind);
  auto fly = [&](double u1, double u2) {
    AutogyroPlant plant(model, steady);
    const PlantState start = initial_state_from_trim(trim);
    plant.set_brake_torques(u1, u2);
    Integrator integrator(plant, default_integrator_options(), 0.0, start.data());
    EXPECT_EQ(integrator.advance_to(3.0), IntegrationStatus::kOk);
    PlantState end{};
    std::copy(integrator.state(), integrator.state() + kStateCount, end.begin());
    return end;
  };
  const PlantState free = fly(0, 0), braked_1 = fly(-1, 0), braked_2 = fly(0, -1);
  const int speed_1 = kCoordinateCount + azimuth_index(0), speed_2 = kCoordinateCount + azimuth_index(1);
  EXPECT_LT(braked_1[speed_1], free[speed_1]);
  EXPECT_LT(braked_1[kPitch], free[kPitch]);
  EXPECT_LT(braked_2[speed_2], free[speed_2]);
  EXPECT_GT(braked_2[kPitch], free[kPitch]);
}

TEST(PlantPhysics, TimeMarchedEquilibriaAgreeWithTheTrim) {
  // model.md 3.3 / issue: within 2 % in altitude and 3 % in mu over beta = 6-16 deg at 10 m/s.
  const AutogyroModel model{AutogyroParameters{}};
  for (double beta_deg : {6.0, 8.0, 10.0, 12.0, 14.0, 16.0}) {
    TimeMarchOptions options;
    options.simulation.integrator = default_integrator_options(IntegratorMethod::kFixedStepRk4);
    options.simulation.integrator.fixed_step_s = 0.01;
    const TimeMarchedEquilibrium marched = time_march_equilibrium(model, 10, beta_deg * kDegree, options);
    ASSERT_TRUE(marched.settled) << "beta " << beta_deg << ": " << marched.reason;
    EXPECT_NEAR(marched.pitch_rad / kDegree, beta_deg, 0.05);
    EXPECT_NEAR(marched.z_m / marched.trim.z_m, 1.0, 0.02) << "beta " << beta_deg;
    EXPECT_NEAR(marched.advance_ratio / marched.trim.advance_ratio, 1.0, 0.03) << "beta " << beta_deg;
    // Holding beta needs steady braking of the upwind rotor (seed: rotor 1 braked continuously).
    EXPECT_LT(marched.brake_torque_nm[0], -0.05) << "beta " << beta_deg;
    EXPECT_GT(marched.brake_torque_nm[0], -1.0) << "beta " << beta_deg;
  }
}

}  // namespace
}  // namespace autogyro::core
