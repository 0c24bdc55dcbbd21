// The quasi-static trim against closed-form rotor theory and the seed's stated trends.
#include "core/trim.h"

#include <gtest/gtest.h>

#include "core/periodic_blade.h"

#include <cmath>
#include <numbers>

namespace autogyro::core {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

std::vector<double> pitch_grid(double first_deg, double last_deg, double step_deg) {
  std::vector<double> grid;
  for (double beta = first_deg; beta <= last_deg + 1e-9; beta += step_deg) grid.push_back(beta * kDegree);
  return grid;
}

TEST(Trim, AdvanceRatioIsIndependentOfWindAndFallsWithPitch) {
  // Without weight the rotor problem is scale-free in the wind speed: mu(beta) must agree to the
  // solver's tolerance. With weight only blade weight against centrifugal force differs, of order
  // g / (Omega^2 R) (1e-2 at 8 m/s and 6 deg, model.md 3.4), so the agreement is within a fraction of it.
  AutogyroParameters weightless;
  weightless.gravity = 0.0;
  const AutogyroModel scale_free{weightless};
  const AutogyroModel model{AutogyroParameters{}};
  for (double beta_deg : {6.0, 10.0, 14.0}) {
    const double mu8 = solve_trim(model, 8, beta_deg * kDegree).advance_ratio;
    const double mu8_scale_free = solve_trim(scale_free, 8, beta_deg * kDegree).advance_ratio;
    for (double wind : {10.0, 12.0}) {
      EXPECT_NEAR(solve_trim(scale_free, wind, beta_deg * kDegree).advance_ratio / mu8_scale_free, 1.0, 1e-6)
          << "beta " << beta_deg << " wind " << wind;
      const TrimPoint trim = solve_trim(model, wind, beta_deg * kDegree);
      const double weight_effect = model.parameters().gravity /
                                   (std::pow(trim.rotor_speed_rad_s * 8 / wind, 2) * model.parameters().rotor_radius);
      EXPECT_NEAR(trim.advance_ratio / mu8, 1.0, 0.2 * weight_effect) << "beta " << beta_deg << " wind " << wind;
    }
  }
  const auto sweep = solve_trim_sweep(model, 10, pitch_grid(4, 20, 1));
  for (std::size_t k = 1; k < sweep.size(); ++k) EXPECT_LT(sweep[k].advance_ratio, sweep[k - 1].advance_ratio);
  // The default chord is calibrated so that mu ~ 0.1 at beta ~ 13 deg (seed section 2.2).
  EXPECT_NEAR(solve_trim(model, 10, 13 * kDegree).advance_ratio, 0.10, 0.01);
}

TEST(Trim, AltitudeHasOneMaximumThatMovesToLowerPitchAsTheWindRises) {
  const AutogyroModel model{AutogyroParameters{}};
  double previous_best_pitch = 1e9;
  std::vector<double> tension_at_10deg;
  for (double wind : {8.0, 10.0, 12.0}) {
    const auto sweep = solve_trim_sweep(model, wind, pitch_grid(3, 20, 0.5));
    std::vector<const TrimPoint*> feasible;
    for (const TrimPoint& point : sweep)
      if (point.feasible) feasible.push_back(&point);
    ASSERT_GT(feasible.size(), 10u) << wind;
    // Unimodal: rises to the maximum, then falls; no second local maximum.
    int direction_changes = 0;
    for (std::size_t k = 2; k < feasible.size(); ++k) {
      const bool rising_before = feasible[k - 1]->z_m > feasible[k - 2]->z_m;
      const bool rising_now = feasible[k]->z_m > feasible[k - 1]->z_m;
      if (rising_before != rising_now) ++direction_changes;
    }
    EXPECT_EQ(direction_changes, 1) << "wind " << wind;
    const TrimPoint* best = feasible.front();
    for (const TrimPoint* point : feasible)
      if (point->z_m > best->z_m) best = point;
    EXPECT_LT(best->pitch_rad, previous_best_pitch) << "wind " << wind;
    previous_best_pitch = best->pitch_rad;
    // Tension rises with pitch beyond the maximum (the tether tautens) and drift is smallest near it.
    for (std::size_t k = 1; k < feasible.size(); ++k) EXPECT_GT(feasible[k]->tension_n, feasible[k - 1]->tension_n);
    for (const TrimPoint& point : sweep)
      if (std::abs(point.pitch_rad - 10 * kDegree) < 1e-9) tension_at_10deg.push_back(point.tension_n);
  }
  ASSERT_EQ(tension_at_10deg.size(), 3u);
  EXPECT_LT(tension_at_10deg[0], tension_at_10deg[1]);
  EXPECT_LT(tension_at_10deg[1], tension_at_10deg[2]);
}

TEST(Trim, AgreesWithFirstHarmonicRotorTheory) {
  // model.md 3.2: closed-form C_T, a0, a1, b1 (no twist, e -> 0, small mu, no tip loss, no
  // weight) against the numerical periodic blade-element solution; within 8 %.
  AutogyroParameters parameters;
  parameters.chord = 0.3048;
  parameters.blade_pitch = 3 * kDegree;
  parameters.hub_radius = 0.003;
  parameters.gravity = 0.0;
  const AutogyroModel model{parameters};
  const TrimPoint trim = solve_trim(model, 10, 8.5 * kDegree);
  ASSERT_GT(trim.rotor_speed_rad_s, 0);
  const double mu = trim.advance_ratio, lambda = trim.inflow_ratio, theta = parameters.blade_pitch;
  const double a = parameters.lift_slope, gamma = model.lock_number();
  const double solidity = 4 * parameters.chord / (std::numbers::pi * parameters.rotor_radius);
  const double tip_speed = trim.rotor_speed_rad_s * parameters.rotor_radius;
  const double thrust_coefficient =
      trim.thrust_n / (parameters.air_density * std::numbers::pi * std::pow(parameters.rotor_radius, 2) * tip_speed * tip_speed);
  const double ct_closed = solidity * (a / 2) * ((theta / 3) * (1 + 1.5 * mu * mu) + lambda / 2);
  const double a0_closed = gamma * ((theta / 8) * (1 + mu * mu) + lambda / 6);
  const double a1_closed = 2 * mu * (4 * theta / 3 + lambda) / (1 - mu * mu / 2);
  const double b1_closed = (4.0 / 3.0) * mu * a0_closed / (1 + mu * mu / 2);
  EXPECT_NEAR(thrust_coefficient / ct_closed, 1.0, 0.08);
  EXPECT_NEAR(trim.coning_rad / a0_closed, 1.0, 0.08);
  EXPECT_NEAR(trim.longitudinal_flap_rad / a1_closed, 1.0, 0.08);
  EXPECT_NEAR(trim.lateral_flap_rad / b1_closed, 1.0, 0.08);
  // Glauert: best rotor lift coefficient (disc area, freestream) at most 0.5-0.6.
  const double lift = trim.thrust_n * std::cos(trim.pitch_rad) - trim.h_force_n * std::sin(trim.pitch_rad);
  EXPECT_LT(lift / (0.5 * parameters.air_density * 100 * std::numbers::pi * std::pow(parameters.rotor_radius, 2)), 0.6);
}

TEST(Trim, InfeasiblePointsSayWhy) {
  const AutogyroModel model{AutogyroParameters{}};
  const TrimPoint low = solve_trim(model, 8, 2 * kDegree);
  EXPECT_FALSE(low.feasible);
  EXPECT_NE(low.reason.find("weight"), std::string::npos) << low.reason;
  EXPECT_FALSE(solve_trim(model, 0, 10 * kDegree).feasible);
}

TEST(Trim, PeriodicSolutionIsPeriodicAndBalanced) {
  const AutogyroModel model{AutogyroParameters{}};
  const TrimPoint trim = solve_trim(model, 10, 10 * kDegree);
  ASSERT_TRUE(trim.feasible);
  EXPECT_LT(std::abs(trim.torque_residual_nm), 1e-6);
  // Vertical balance: tether pull + weight = rotor lift.
  const double weight = model.total_mass() * model.parameters().gravity;
  const double lift = 2 * (trim.thrust_n * std::cos(trim.pitch_rad) - trim.h_force_n * std::sin(trim.pitch_rad));
  EXPECT_NEAR(lift, weight + trim.tether_vertical_force_n, 1e-9 * lift);
  EXPECT_GT(trim.z_m, 0);
  EXPECT_LT(std::hypot(trim.x_m, trim.z_m), model.parameters().tether_length * 1.01);
}

// The Newton periodic solve (core/trim.cc) checked by plain marching: from a cold flap state, with
// the trim's rotor speed and inflow held, revolutions of the same blade converge to the trim's
// orbit; its mean torque balances and its mean thrust gives back the trim's Glauert inflow.
void expect_orbit_is_the_marched_one(const AutogyroModel& model, const TrimPoint& trim, double brake_nm) {
  ASSERT_TRUE(trim.feasible);
  const AutogyroParameters& p = model.parameters();
  const BladeAirflow air{trim.pitch_rad, trim.rotor_speed_rad_s, trim.inflow_m_s, Vector3(trim.wind_speed_m_s, 0, 0),
                         model.air_density(0.5 * p.tether_length)};
  double flap = 0.0, rate = 0.0;
  for (int revolution = 0; revolution < 300; ++revolution) revolve_blade(model, air, kTrimAzimuthSteps, flap, rate);
  BladeRevolutionSums sums;
  std::array<double, kTrimAzimuthSteps> flap_table{}, rate_table{};
  revolve_blade(model, air, kTrimAzimuthSteps, flap, rate, &sums, flap_table.data(), rate_table.data());
  for (int k = 0; k < kTrimAzimuthSteps; k += 15) {
    EXPECT_NEAR(flap_table[k], trim.flap_rad[k], 1e-9) << k;
    EXPECT_NEAR(rate_table[k], trim.flap_rate_rad_s[k], 1e-8 * trim.rotor_speed_rad_s) << k;
  }
  const double torque = kBladesPerRotor * sums.shaft_torque_nm / kTrimAzimuthSteps;
  const double thrust = kBladesPerRotor * sums.thrust_n / kTrimAzimuthSteps;
  EXPECT_NEAR(torque + brake_nm, 0.0, 1e-6);
  EXPECT_NEAR(thrust, trim.thrust_n, 1e-8 * thrust);
  const double normal = trim.wind_speed_m_s * std::sin(trim.pitch_rad);
  const double in_plane = trim.wind_speed_m_s * std::cos(trim.pitch_rad);
  const double glauert = thrust / (2.0 * air.air_density_kg_m3 * std::numbers::pi * p.rotor_radius * p.rotor_radius *
                                   std::hypot(in_plane, normal - trim.inflow_m_s));
  EXPECT_NEAR(glauert, trim.inflow_m_s, 1e-8);
}

TEST(Trim, NewtonPeriodicSolutionIsTheMarchedOrbit) {
  const AutogyroModel model{AutogyroParameters{}};
  expect_orbit_is_the_marched_one(model, solve_trim(model, 10, 10 * kDegree), 0.0);
  expect_orbit_is_the_marched_one(model, solve_trim(model, 8, 16 * kDegree), 0.0);
  TrimOptions braked;
  braked.brake_torque_nm = -2.0;
  expect_orbit_is_the_marched_one(model, solve_trim(model, 12, 6 * kDegree, braked), -2.0);
}

// A warm start (the sweep's continuation) and a cold search find the same root.
TEST(Trim, WarmAndColdStartsAgree) {
  const AutogyroModel model{AutogyroParameters{}};
  const TrimPoint cold = solve_trim(model, 10, 12 * kDegree);
  TrimOptions warm_options;
  warm_options.advance_ratio_guess = 1.3 * cold.advance_ratio;
  const TrimPoint warm = solve_trim(model, 10, 12 * kDegree, warm_options);
  ASSERT_TRUE(cold.feasible && warm.feasible);
  EXPECT_NEAR(warm.advance_ratio, cold.advance_ratio, 1e-8 * cold.advance_ratio);
  EXPECT_NEAR(warm.z_m, cold.z_m, 1e-7 * cold.z_m);
  EXPECT_LT(warm.blade_revolutions, 200) << "the periodic solves should take a few revolutions each";
}

// The default tolerances against a torque tolerance 1e5 times tighter (1e-12 N m), over the
// CI suite's equilibrium map: the trim's numbers are converged far below the 1e-6 the speed work
// promised (model.md 3.3), also where the tether is nearly slack and z is most sensitive (8 m/s, 6 deg).
TEST(Trim, DefaultTolerancesAreConvergedWellBelowOnePartInAMillion) {
  const AutogyroModel model{AutogyroParameters{}};
  std::vector<double> pitches;
  for (int degrees = 4; degrees <= 16; degrees += 2) pitches.push_back(degrees * kDegree);
  TrimOptions tight;
  tight.torque_tolerance_nm = 1e-12;
  for (double wind : {8.0, 10.0, 12.0}) {
    const std::vector<TrimPoint> normal = solve_trim_sweep(model, wind, pitches);
    const std::vector<TrimPoint> reference = solve_trim_sweep(model, wind, pitches, tight);
    for (std::size_t k = 0; k < pitches.size(); ++k) {
      ASSERT_EQ(normal[k].feasible, reference[k].feasible);
      EXPECT_NEAR(normal[k].advance_ratio, reference[k].advance_ratio, 1e-9 * reference[k].advance_ratio);
      if (!reference[k].feasible) continue;
      EXPECT_NEAR(normal[k].z_m, reference[k].z_m, 1e-7 * std::max(reference[k].z_m, 1.0)) << wind << " " << k;
      EXPECT_NEAR(normal[k].x_m, reference[k].x_m, 1e-7 * reference[k].x_m) << wind << " " << k;
      EXPECT_NEAR(normal[k].tension_n, reference[k].tension_n, 1e-7 * reference[k].tension_n) << wind << " " << k;
    }
  }
}

}  // namespace
}  // namespace autogyro::core
