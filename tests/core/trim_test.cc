// The quasi-static trim against closed-form rotor theory and the seed's stated trends.
#include "core/trim.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace autogyro::core
