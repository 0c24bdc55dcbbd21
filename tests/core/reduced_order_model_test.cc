// The reduced-order model's own consistency, on a coarse load table (about 1 s to build; the
// default table and the comparisons with the full model are in reduced_order_model_long_test.cc):
// the table holds the periodic blade-element solution at its nodes and is C^1 between them; the
// reduced trim is an equilibrium of the reduced right-hand side; braking signs; mu(beta) falls with
// beta and hardly depends on the wind; the time-marched model settles on its own trim.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <span>

#include "core/altitude_maximum.h"
#include "core/reduced_order_model.h"
#include "core/simulation.h"

namespace autogyro::core {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// mu 0.04-0.40 every 0.03, lambda -0.02-0.05 every 0.01: covers beta 6-18 deg.
const ReducedOrderModel& reduced() {
  static const ReducedOrderModel model = [] {
    RotorLoadGrid grid;
    for (int k = 0; k <= 12; ++k) grid.advance_ratio.push_back(0.04 + 0.03 * k);
    for (int k = -2; k <= 5; ++k) grid.inflow_ratio.push_back(0.01 * k);
    const AutogyroParameters parameters;
    return ReducedOrderModel(parameters, std::make_shared<RotorLoadTable>(parameters, grid));
  }();
  return model;
}

double relative(double a, double b) { return std::abs(a - b) / std::abs(b); }

TEST(RotorLoadTable, NodesHoldThePeriodicSolution) {
  const RotorLoadTable& table = reduced().table();
  const AutogyroParameters parameters;
  const double mu_node = table.grid().advance_ratio[3], lambda_node = table.grid().inflow_ratio[3];
  for (double weight : {0.0, 0.015, 0.03}) {
    const RotorCoefficients node = table.at(mu_node, lambda_node, weight);
    const RotorCoefficients direct = RotorLoadTable::solve_point(parameters, mu_node, lambda_node, weight);
    EXPECT_NEAR(node.thrust, direct.thrust, 1e-9 * std::abs(direct.thrust)) << weight;
    EXPECT_NEAR(node.torque, direct.torque, 1e-12) << weight;
    EXPECT_NEAR(node.pitch_moment, direct.pitch_moment, 1e-12) << weight;
    EXPECT_NEAR(node.coning_rad, direct.coning_rad, 1e-9) << weight;
  }
  // The blade weight lowers the coning: by about G S_beta R / I_beta per unit G (the static sag).
  EXPECT_LT(table.at(mu_node, lambda_node, 0.01).coning_rad, table.at(mu_node, lambda_node, 0.0).coning_rad - 0.01);
}

TEST(RotorLoadTable, InterpolationIsContinuouslyDifferentiableAcrossNodes) {
  const RotorLoadTable& table = reduced().table();
  const double lambda = 0.013;
  for (int k = 2; k < 11; k += 2) {
    const double node = table.grid().advance_ratio[k];
    const double h = 1e-6;
    const double left = (table.at(node - h, lambda).thrust - table.at(node - 2 * h, lambda).thrust) / h;
    const double right = (table.at(node + 2 * h, lambda).thrust - table.at(node + h, lambda).thrust) / h;
    EXPECT_NEAR(left, right, 1e-3 * std::abs(left) + 1e-9) << "node mu = " << node;
  }
}

TEST(RotorLoadTable, RefusesABadGrid) {
  RotorLoadGrid grid = default_rotor_load_grid();
  grid.inflow_ratio = {0.0, 0.01, 0.005, 0.02};
  try {
    RotorLoadTable table(AutogyroParameters{}, grid);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("inflow_ratio"), std::string::npos) << error.what();
  }
}

TEST(ReducedOrderModel, AutorotationAdvanceRatioFallsWithPitchAndIsTheSameAtEveryWind) {
  double previous = 1e9;
  for (double pitch_deg : {6.0, 10.0, 14.0, 18.0}) {
    const TrimPoint at8 = solve_reduced_trim(reduced(), 8.0, pitch_deg * kDeg);
    const TrimPoint at12 = solve_reduced_trim(reduced(), 12.0, pitch_deg * kDeg);
    ASSERT_TRUE(at8.feasible && at12.feasible);
    EXPECT_LT(at8.advance_ratio, previous);
    previous = at8.advance_ratio;
    // Only the blade weight against the centrifugal force, g / (Omega^2 R) ~ 5e-3, differs (model.md 3.4).
    EXPECT_NEAR(at8.advance_ratio, at12.advance_ratio, 3e-3 * at8.advance_ratio) << pitch_deg;
  }
}

// At the trim, at rest in the trim's wind, the reduced plant's rotor torques, inflow rates and
// frame accelerations (other than the pitch moment the brakes balance) vanish.
TEST(ReducedOrderModel, AGuessCarriedFromAnInfeasibleNeighbourDoesNotLoseTheEquilibrium) {
  // A second rotor (chord 0.3048 m, blade pitch 3 deg): at 8 m/s the sweep of the maximum search
  // starts at 2 deg, where the rotor cannot lift the vehicle (mu ~ 0.35), and carried that mu as
  // the guess of the next pitch angles, where it bracketed a spurious root (mu = 1.23 at 4 deg) or
  // none, so no true maximum was found and every deficit metric was NaN.
  AutogyroParameters parameters;
  parameters.chord = 0.3048;
  parameters.blade_pitch = 3.0 * kDeg;
  const ReducedOrderModel model(parameters);
  const TrimPoint fresh = solve_reduced_trim(model, 8.0, 4.0 * kDeg);
  ASSERT_TRUE(fresh.feasible) << fresh.reason;
  TrimOptions guessed;
  guessed.advance_ratio_guess = 0.358678;
  const TrimPoint carried = solve_reduced_trim(model, 8.0, 4.0 * kDeg, guessed);
  ASSERT_TRUE(carried.feasible) << carried.reason;
  EXPECT_EQ(carried.advance_ratio, fresh.advance_ratio);
  EXPECT_EQ(carried.z_m, fresh.z_m);
  // The true maxima agree with the full model's (beta|zmax 9.53 / 6.76 / 5.21 deg, issue 11).
  const double full[] = {9.53, 6.76, 5.21};
  const double winds[] = {8.0, 10.0, 12.0};
  for (int k = 0; k < 3; ++k) {
    const AltitudeMaximum top = find_reduced_altitude_maximum(model, winds[k]);
    ASSERT_TRUE(top.found) << winds[k] << " m/s";
    EXPECT_NEAR(top.pitch_rad / kDeg, full[k], 0.25) << winds[k] << " m/s";
  }
}

TEST(ReducedOrderModel, TheTrimIsAnEquilibriumOfTheRightHandSide) {
  const TrimPoint trim = solve_reduced_trim(reduced(), 10.0, 10 * kDeg);
  ASSERT_TRUE(trim.feasible);
  const ConstantWind wind(10.0);
  ReducedOrderPlant plant(reduced(), wind);
  std::array<double, kStateCount> state = reduced_initial_state(trim);
  std::array<double, kStateCount> derivative{};
  PlantOutputs outputs;
  plant.evaluate(0.0, state.data(), derivative.data(), outputs);
  ASSERT_EQ(plant.last_failure(), PlantFailure::kNone);
  EXPECT_NEAR(outputs.aerodynamics.rotor[0].thrust_n, trim.thrust_n, 1e-6 * trim.thrust_n);
  EXPECT_NEAR(derivative[kCoordinateCount + azimuth_index(0)], 0.0, 1e-6);
  EXPECT_NEAR(derivative[inflow_state_index(1)], 0.0, 1e-6);
  // x, z: the catenary at the trim's position carries the rotors' forces less the weight.
  const CoordinateVector& aero = outputs.aerodynamics.generalized_force;
  EXPECT_NEAR(aero(kHorizontalPosition), outputs.tether.horizontal_force_n, 1e-3);
  EXPECT_NEAR(aero(kAltitude) - reduced().total_mass() * 9.81, outputs.tether.vertical_force_n, 1e-3);
  EXPECT_NEAR(outputs.tether.tension_at_vehicle_n, trim.tension_n, 1e-6 * trim.tension_n);
  // The unbraked vehicle pitches nose-up (beta'' > 0): rotor 1 must be braked to hold beta (seed).
  EXPECT_GT(derivative[kCoordinateCount + kPitch], 0.0);
}

// The braking sign (model.md 3.4 item 6): u1 < 0 lowers Omega_1 and beta; u2 < 0 raises beta.
TEST(ReducedOrderModel, BrakingTheUpwindRotorLowersThePitch) {
  const TrimPoint trim = solve_reduced_trim(reduced(), 10.0, 10 * kDeg);
  const ConstantWind wind(10.0);
  ReducedOrderPlant plant(reduced(), wind);
  std::array<double, kStateCount> state = reduced_initial_state(trim);
  std::array<double, kStateCount> free{}, braked_1{}, braked_2{};
  plant.right_hand_side(0.0, state.data(), free.data());
  plant.set_brake_torques(-1.0, 0.0);
  plant.right_hand_side(0.0, state.data(), braked_1.data());
  plant.set_brake_torques(0.0, -1.0);
  plant.right_hand_side(0.0, state.data(), braked_2.data());
  const int omega_1 = kCoordinateCount + azimuth_index(0);
  EXPECT_NEAR(braked_1[omega_1] - free[omega_1], -1.0 / reduced().rotor_polar_inertia(), 1e-12);
  // Braking changes only the rotor speed at this instant; the pitch follows through the thrust.
  // Fly 20 s with each brake and compare beta.
  auto pitch_after = [&](double u1, double u2) {
    ReducedOrderPlant flying(reduced(), wind);
    flying.set_brake_torques(u1, u2);
    IntegratorOptions options = default_integrator_options(IntegratorMethod::kFixedStepRk4);
    options.fixed_step_s = 0.02;
    Integrator integrator(flying, options, 0.0, state.data());
    EXPECT_EQ(integrator.advance_to(5.0), IntegrationStatus::kOk);
    return integrator.state()[kPitch];
  };
  const double unbraked = pitch_after(0, 0);
  EXPECT_LT(pitch_after(-1, 0), unbraked);
  EXPECT_GT(pitch_after(0, -1), unbraked);
}

// The reduced model flown with the PI hold settles on its own quasi-static equilibrium.
TEST(ReducedOrderModel, TimeMarchedEquilibriumMatchesItsTrim) {
  const TrimPoint trim = solve_reduced_trim(reduced(), 10.0, 12 * kDeg);
  ASSERT_TRUE(trim.feasible);
  const ConstantWind wind(10.0);
  ReducedOrderPlant plant(reduced(), wind);
  SimulationOptions options;
  options.duration_s = 400;
  options.record_period_s = 0;
  options.integrator = default_integrator_options(IntegratorMethod::kFixedStepRk4);
  options.integrator.fixed_step_s = 0.01;
  // Start 3 % off in speed and 5 m off in position.
  std::array<double, kStateCount> start = reduced_initial_state(trim);
  start[kAltitude] -= 5;
  start[kCoordinateCount + azimuth_index(0)] *= 1.03;
  const SimulationResult result = simulate(plant, wind, start, options);
  ASSERT_EQ(result.status, RunStatus::kCompleted) << result.reason;
  const double* end = result.final_state.data();
  // The seed-literal PI law has a dead band just below beta_r (model.md 2.9): beta settles above it.
  EXPECT_NEAR(end[kPitch], 12 * kDeg, 0.15 * kDeg);
  EXPECT_LT(relative(end[kAltitude], trim.z_m), 5e-3) << end[kAltitude] << " vs " << trim.z_m;
  EXPECT_LT(relative(end[kHorizontalPosition], trim.x_m), 5e-3) << end[kHorizontalPosition] << " vs " << trim.x_m;
  // The unbraked rotor turns as in the free trim, the braked upwind rotor a little slower.
  EXPECT_LT(relative(end[kCoordinateCount + azimuth_index(1)], trim.rotor_speed_rad_s), 0.01);
  EXPECT_LT(end[kCoordinateCount + azimuth_index(0)], end[kCoordinateCount + azimuth_index(1)]);
}

// simulate() integrates only the plant's evolving states (ClosedLoopPlant::evolving_states). The
// others must have a derivative of exactly 0 everywhere, and a plant that hides the list (so all
// 28 states are integrated) must fly the same flight bit for bit with the fixed-step method.
class AllStates final : public ClosedLoopPlant {
 public:
  explicit AllStates(ReducedOrderPlant& plant) : plant_(plant) {}
  int dimension() const override { return plant_.dimension(); }
  int right_hand_side(double t, const double* y, double* dy) noexcept override { return plant_.right_hand_side(t, y, dy); }
  void set_brake_torques(double u1, double u2) override { plant_.set_brake_torques(u1, u2); }
  void evaluate(double t, const double* y, double* dy, PlantOutputs& outputs) noexcept override {
    plant_.evaluate(t, y, dy, outputs);
  }
  PlantFailure last_failure() const override { return plant_.last_failure(); }
  double rotor_radius() const override { return plant_.rotor_radius(); }

 private:
  ReducedOrderPlant& plant_;
};

TEST(ReducedOrderModel, OnlyTheEvolvingStatesMove) {
  const TrimPoint trim = solve_reduced_trim(reduced(), 10.0, 10 * kDeg);
  ASSERT_TRUE(trim.feasible);
  const ConstantWind wind(10.0);
  ReducedOrderPlant plant(reduced(), wind);
  const std::span<const int> evolving = plant.evolving_states();
  ASSERT_EQ(evolving.size(), 12u);
  std::array<bool, kStateCount> moves{};
  for (const int index : evolving) moves[index] = true;
  std::array<double, kStateCount> state = reduced_initial_state(trim);
  // Away from the trim, with rates and flap values that the model must ignore.
  state[kCoordinateCount + kHorizontalPosition] = 0.3;
  state[kCoordinateCount + kAltitude] = 0.1;
  state[kCoordinateCount + kPitch] = -0.02;
  state[flap_index(0, 2)] = 0.05;
  state[kCoordinateCount + flap_index(1, 1)] = 0.4;
  plant.set_brake_torques(-0.5, 0.0);
  std::array<double, kStateCount> derivative{};
  ASSERT_EQ(plant.right_hand_side(3.0, state.data(), derivative.data()), 0);
  for (int k = 0; k < kStateCount; ++k) {
    if (!moves[k]) {
      EXPECT_EQ(derivative[k], 0.0) << "state " << k;
    }
  }
  for (const int index : evolving) {
    EXPECT_NE(derivative[index], 0.0) << "state " << index;
  }
}

TEST(ReducedOrderModel, IntegratingTheEvolvingStatesAloneFliesTheSameFlightBitForBit) {
  const TrimPoint trim = solve_reduced_trim(reduced(), 10.0, 12 * kDeg);
  ASSERT_TRUE(trim.feasible);
  const ConstantWind wind(10.0);
  SimulationOptions options;
  options.duration_s = 60;
  options.record_period_s = 1.0;
  options.integrator = default_integrator_options(IntegratorMethod::kFixedStepRk4);
  options.integrator.fixed_step_s = 0.01;
  std::array<double, kStateCount> start = reduced_initial_state(trim);
  start[kAltitude] -= 5;
  start[flap_index(0, 0)] = 0.01;  // a constant state the flight must carry through unchanged
  ReducedOrderPlant compact(reduced(), wind);
  const SimulationResult evolving = simulate(compact, wind, start, options);
  ReducedOrderPlant whole(reduced(), wind);
  AllStates all(whole);
  const SimulationResult full = simulate(all, wind, start, options);
  ASSERT_EQ(evolving.status, RunStatus::kCompleted) << evolving.reason;
  ASSERT_EQ(full.status, RunStatus::kCompleted) << full.reason;
  for (int k = 0; k < kStateCount; ++k) EXPECT_EQ(evolving.final_state[k], full.final_state[k]) << "state " << k;
  EXPECT_EQ(evolving.final_state[flap_index(0, 0)], 0.01);
  ASSERT_EQ(evolving.samples.size(), full.samples.size());
  for (std::size_t i = 0; i < full.samples.size(); ++i) {
    EXPECT_EQ(evolving.samples[i].z_m, full.samples[i].z_m);
    EXPECT_EQ(evolving.samples[i].tension_n, full.samples[i].tension_n);
  }
  EXPECT_EQ(evolving.statistics.steps, full.statistics.steps);
  EXPECT_EQ(evolving.statistics.rhs_evaluations, full.statistics.rhs_evaluations);
  EXPECT_EQ(evolving.harvested_energy_j, full.harvested_energy_j);
}

}  // namespace
}  // namespace autogyro::core
