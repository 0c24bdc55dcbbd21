// The tether's air load where the model uses it (core/tether_drag.h TetherStatics, the trim's
// hang_from_tether, the maxima): off by default and then the seed's catenary bit for bit; on, the
// plant's tether (inverse map) agrees with the trim's (forward map), the drag lowers the maximum
// and moves it to a higher pitch, and a vanishing coefficient gives back the catenary.
#include <gtest/gtest.h>

#include <cmath>

#include "core/altitude_maximum.h"
#include "core/closed_loop.h"
#include "core/model_cache.h"
#include "core/parameters.h"
#include "core/tether.h"
#include "core/tether_drag.h"
#include "core/trim.h"
#include "core/turbulent_wind.h"
#include "core/units.h"

namespace autogyro::core {
namespace {

using units::kDegree;

AutogyroParameters with_drag(double normal, double tangential = 0.0) {
  AutogyroParameters p;
  p.tether_drag_coefficient = normal;
  p.tether_tangential_drag_coefficient = tangential;
  return p;
}

TEST(TetherAirLoad, OffByDefaultAndThenTheCatenaryBitForBit) {
  const AutogyroParameters seed;
  EXPECT_FALSE(has_air_load(seed));
  TetherStatics statics(seed, nullptr);
  EXPECT_FALSE(statics.has_air_load());
  TetherSolver catenary(tether_properties(seed));
  for (const auto& [x, z] : {std::pair{320.0, 949.0}, std::pair{-150.0, 900.0}, std::pair{800.0, 400.0}}) {
    const TetherSolution a = statics.solve(x, z, 10.0);
    const TetherSolution b = catenary.solve(std::max(std::abs(x), 1e-4), z);
    EXPECT_EQ(a.horizontal_force_n, b.horizontal_force_n);
    EXPECT_EQ(a.vertical_force_n, b.vertical_force_n);
    EXPECT_EQ(a.tension_at_anchor_n, b.tension_at_anchor_n);
  }
}

TEST(TetherAirLoad, ThePlantsTetherPullsWithTheForcesTheTrimHungItFrom) {
  for (double normal : {0.8, 1.2}) {
    const AutogyroParameters p = with_drag(normal, 0.01);
    const AutogyroModel model(p);
    for (double wind : {8.0, 12.0}) {
      const TrimPoint trim = solve_trim(model, wind, 14.0 * kDegree);
      ASSERT_TRUE(trim.feasible) << trim.reason;
      TetherStatics statics(p, nullptr);  // the trim's wind is uniform: no shear
      const TetherSolution pull = statics.solve(trim.x_m, trim.z_m, wind);
      ASSERT_TRUE(pull.converged);
      EXPECT_NEAR(pull.horizontal_force_n, trim.tether_horizontal_force_n, 1e-6 * trim.tension_n) << normal << " " << wind;
      EXPECT_NEAR(pull.vertical_force_n, trim.tether_vertical_force_n, 1e-6 * trim.tension_n) << normal << " " << wind;
      EXPECT_NEAR(pull.tension_at_anchor_n, trim.anchor_tension_n, 1e-6 * trim.tension_n) << normal << " " << wind;
    }
  }
}

TEST(TetherAirLoad, DragLowersTheMaximumAndMovesItToAHigherPitch) {
  const AltitudeMaximum seed = find_altitude_maximum(AutogyroModel(AutogyroParameters{}), 10.0);
  const AltitudeMaximum light = find_altitude_maximum(AutogyroModel(with_drag(0.8)), 10.0);
  const AltitudeMaximum heavy = find_altitude_maximum(AutogyroModel(with_drag(1.2)), 10.0);
  ASSERT_TRUE(seed.found && light.found && heavy.found);
  EXPECT_LT(light.altitude_m, seed.altitude_m - 10.0);
  EXPECT_LT(heavy.altitude_m, light.altitude_m);
  EXPECT_GT(light.pitch_rad, seed.pitch_rad + 1.0 * kDegree);
  EXPECT_GT(heavy.pitch_rad, light.pitch_rad);
  // The tether bows downwind: more drift at the same pitch.
  const TrimPoint dry = solve_trim(AutogyroModel(AutogyroParameters{}), 10.0, 12.0 * kDegree);
  const TrimPoint wet = solve_trim(AutogyroModel(with_drag(1.2)), 10.0, 12.0 * kDegree);
  EXPECT_GT(wet.x_m, dry.x_m + 50.0);
  EXPECT_LT(wet.z_m, dry.z_m - 20.0);
  // Same rotor, same end forces: the air load changes only where the tether puts the vehicle.
  EXPECT_EQ(wet.thrust_n, dry.thrust_n);
  EXPECT_EQ(wet.tension_n, dry.tension_n);
}

TEST(TetherAirLoad, AVanishingCoefficientGivesBackTheCatenary) {
  const AutogyroModel dry{AutogyroParameters{}};
  const AutogyroModel faint{with_drag(1e-9)};
  const TrimPoint a = solve_trim(dry, 10.0, 10.0 * kDegree);
  const TrimPoint b = solve_trim(faint, 10.0, 10.0 * kDegree);
  const double length = dry.parameters().tether_length;
  EXPECT_NEAR(b.x_m, a.x_m, 1e-6 * length);
  EXPECT_NEAR(b.z_m, a.z_m, 1e-6 * length);
  EXPECT_NEAR(b.anchor_tension_n, a.anchor_tension_n, 1e-6 * a.tension_n);
}

TEST(TetherAirLoad, ThePlantsTetherSeesTheShearOfTheWind) {
  const AutogyroParameters p = with_drag(1.2);
  WindShear shear;
  shear.profile = ShearProfile::kPowerLaw;
  TetherStatics uniform(p, nullptr), sheared(p, &shear);
  // Below the reference height the sheared wind is weaker: less drag, less horizontal pull for
  // the same position.
  const TetherSolution a = uniform.solve(450.0, 880.0, 10.0);
  const TetherSolution b = sheared.solve(450.0, 880.0, 10.0);
  ASSERT_TRUE(a.converged && b.converged);
  EXPECT_NE(a.horizontal_force_n, b.horizontal_force_n);
  EXPECT_LT(b.tension_at_anchor_n, a.tension_at_anchor_n);
}

// The map error of issue 16: a map built without the air load holds the catenary's altitudes, and
// at 12 m/s its constrained maximum lies at a lower pitch than the flown tether's (table 3 of
// docs/tether.md); the flown tether's map is the default.
TEST(TetherAirLoad, AMapBuiltWithoutTheAirLoadIsTheCatenarysMap) {
  ClosedLoopScenario scenario;
  scenario.parameters.tether_drag_coefficient = 1.2;
  scenario.fidelity = ModelFidelity::kReduced;
  scenario.duration_s = 1.0;
  scenario.supervisor.mode = SupervisorMode::kMapSchedule;
  scenario.wind = constant_wind_specification(12.0);
  ModelCache cache;
  const ClosedLoopRun flown = run_closed_loop(scenario, cache);
  scenario.supervisor.tracking.map_without_tether_air_load = true;
  const ClosedLoopRun dry = run_closed_loop(scenario, cache);
  ASSERT_TRUE(flown.tracking_map && dry.tracking_map);
  EXPECT_GT(flown.tracking_map->constrained_pitch(12.0), dry.tracking_map->constrained_pitch(12.0) + 2.0 * kDegree);
  // The truth the flights are judged against is the flown tether's either way.
  EXPECT_EQ(flown.level_maxima.front().altitude_m, dry.level_maxima.front().altitude_m);
  // ... and the dry map is the catenary's own.
  ClosedLoopScenario catenary = scenario;
  catenary.parameters.tether_drag_coefficient = 0.0;
  catenary.supervisor.tracking.map_without_tether_air_load = false;
  const ClosedLoopRun seed = run_closed_loop(catenary, cache);
  EXPECT_EQ(seed.tracking_map.get(), dry.tracking_map.get());
}

}  // namespace
}  // namespace autogyro::core
