#include "core/scenario_keys.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "core/units.h"

namespace autogyro::core {
namespace {

using units::kDegree;

// The what() of the ScenarioKeyError that setting `key` to `value` throws ("" when none).
std::string refusal(const std::string& key, double value, ScenarioKeyError::Reason expected = ScenarioKeyError::Reason::kNotAllowed) {
  ClosedLoopScenario scenario;
  try {
    set_scenario_value(scenario, key, value);
  } catch (const ScenarioKeyError& error) {
    EXPECT_EQ(error.reason(), expected) << error.what();
    return error.what();
  }
  return "";
}

TEST(ScenarioKeys, OutOfRangeValuesAreRefusedNamingKeyValueAndRange) {
  EXPECT_EQ(refusal("controller.hold_pitch_deg", 50), "controller.hold_pitch_deg = 50 is not allowed: expected a number in [0.5, 40]");
  EXPECT_EQ(refusal("controller.hold_pitch_deg", 0.4), "controller.hold_pitch_deg = 0.4 is not allowed: expected a number in [0.5, 40]");
  EXPECT_EQ(refusal("wind.turbulence.intensity", 0), "wind.turbulence.intensity = 0 is not allowed: expected a number in (0, 1]");
  EXPECT_EQ(refusal("controller.adaptive.k1", 10.5), "controller.adaptive.k1 = 10.5 is not allowed: expected a number in [-10, 10]");
  EXPECT_EQ(refusal("metrics.mu_excursion_limit_s", -1),
            "metrics.mu_excursion_limit_s = -1 is not allowed: expected a number in [0, inf)");
  EXPECT_EQ(refusal("wind.speeds_m_s[1]", 61), "wind.speeds_m_s[1] = 61 is not allowed: expected a number in [0, 60]");
  EXPECT_EQ(refusal("wind.turbulence.dryden_severity", 2.5),
            "wind.turbulence.dryden_severity = 2.5 is not allowed: expected a whole number in [1, 7]");
  EXPECT_EQ(refusal("wind.turbulence.dryden_severity", 8),
            "wind.turbulence.dryden_severity = 8 is not allowed: expected a whole number in [1, 7]");
  EXPECT_NE(refusal("controller.pi_period_s", std::numeric_limits<double>::quiet_NaN()).find("[0.001, 1]"), std::string::npos);
  EXPECT_NE(refusal("controller.mode", 1).find("one of \"adaptive\", \"hold\""), std::string::npos);

  ClosedLoopScenario scenario;
  const ClosedLoopScenario before = scenario;
  EXPECT_THROW(set_scenario_choice(scenario, "controller.mode", "fuzzy"), ScenarioKeyError);
  EXPECT_THROW(set_scenario_flag(scenario, "controller.mode", true), ScenarioKeyError);
  EXPECT_THROW(set_scenario_integer(scenario, "wind.turbulence.seed", -1), ScenarioKeyError);
  EXPECT_THROW(set_scenario_value(scenario, "controller.hold_pitch_deg", 41), ScenarioKeyError);
  EXPECT_EQ(scenario.supervisor.mode, before.supervisor.mode);
  EXPECT_EQ(scenario.supervisor.hold_pitch_rad, before.supervisor.hold_pitch_rad);
  EXPECT_EQ(scenario.wind.turbulence.seed, before.wind.turbulence.seed);
}

TEST(ScenarioKeys, UnknownAndMalformedKeysAreNamed) {
  EXPECT_NE(refusal("controller.adaptive.k9", 1, ScenarioKeyError::Reason::kUnknownKey).find("'controller.adaptive.k9'"),
            std::string::npos);
  EXPECT_NE(refusal("controller..k1", 1, ScenarioKeyError::Reason::kBadKey).find("empty path element"), std::string::npos);
  EXPECT_NE(refusal("model..chord_m", 1, ScenarioKeyError::Reason::kBadKey).find("empty path element"), std::string::npos);
  EXPECT_NE(refusal("wind.speeds_m_s[x]", 1, ScenarioKeyError::Reason::kBadKey).find("malformed index"), std::string::npos);
  EXPECT_NE(refusal("wind.speeds_m_s", 1, ScenarioKeyError::Reason::kBadKey).find("needs an index"), std::string::npos);
  EXPECT_NE(refusal("wind.speeds_m_s[3]", 1, ScenarioKeyError::Reason::kBadKey).find("beyond the 3 elements of 'speeds_m_s'"),
            std::string::npos);
  EXPECT_NE(refusal("wind.change_times_s[2]", 1, ScenarioKeyError::Reason::kBadKey).find("beyond the 2 elements"),
            std::string::npos);
  ClosedLoopScenario scenario;
  try {
    set_scenario_value(scenario, "model.wingspan_m", 3);
    ADD_FAILURE() << "accepted model.wingspan_m";
  } catch (const ParameterError& error) {
    EXPECT_NE(std::string(error.what()).find("unknown parameter 'wingspan_m'"), std::string::npos);
  }
}

TEST(ScenarioKeys, ValuesLandInTheirFieldsWithDegreesConvertedAtTheEdge) {
  ClosedLoopScenario scenario;
  set_scenario_value(scenario, "controller.hold_pitch_deg", 10);
  EXPECT_EQ(scenario.supervisor.hold_pitch_rad, 10 * kDegree);
  EXPECT_DOUBLE_EQ(get_scenario_value(scenario, "controller.hold_pitch_deg"), 10);
  set_scenario_value(scenario, "controller.adaptive.k1", -0.25);
  EXPECT_EQ(scenario.supervisor.adaptive.k1, -0.25);
  set_scenario_value(scenario, "wind.speeds_m_s[1]", 9.5);
  set_scenario_value(scenario, "wind.change_times_s[0]", 1234);
  EXPECT_EQ(scenario.wind.schedule.levels[1].speed_m_s, 9.5);
  EXPECT_EQ(scenario.wind.schedule.levels[1].start_s, 1234);
  set_scenario_value(scenario, "model.chord_m", 0.3048);
  set_scenario_value(scenario, "model.blade_pitch_deg", 3);
  EXPECT_EQ(scenario.parameters.chord, 0.3048);
  EXPECT_EQ(scenario.parameters.blade_pitch, 3 * kDegree);
  EXPECT_EQ(get_scenario_value(scenario, "model.chord_m"), 0.3048);
  set_scenario_value(scenario, "wind.turbulence.seed", 42);
  EXPECT_EQ(scenario.wind.turbulence.seed, 42u);
  set_scenario_integer(scenario, "wind.turbulence.seed", std::numeric_limits<std::int64_t>::max());
  EXPECT_EQ(scenario.wind.turbulence.seed, static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()));
  set_scenario_flag(scenario, "integrator.verner", true);
  EXPECT_TRUE(scenario.integrator.use_verner);
  set_scenario_choice(scenario, "controller.mode", "slope_seeking");
  EXPECT_EQ(scenario.supervisor.mode, SupervisorMode::kSlopeSeeking);
  set_scenario_choice(scenario, "integrator.method", "bdf");
  EXPECT_EQ(scenario.integrator.method, IntegratorMethod::kBdf);
  set_scenario_choice(scenario, "model.inflow_model", "pitt_peters");
  EXPECT_EQ(scenario.parameters.inflow, InflowModel::kDynamicPittPeters);
}

TEST(ScenarioKeys, DerivedFieldsFollowTheirKey) {
  ClosedLoopScenario scenario;
  set_scenario_value(scenario, "duration_s", 600);
  EXPECT_EQ(scenario.duration_s, 600);
  EXPECT_EQ(scenario.wind.turbulence.record_duration_s, 600);
  set_scenario_value(scenario, "wind.turbulence.intensity", 0.1);
  EXPECT_EQ(scenario.wind.turbulence.iec_class, IecTurbulenceClass::kSpecifiedIntensity);
  EXPECT_EQ(scenario.wind.turbulence.turbulence_intensity, 0.1);
}

// Every numeric key of the catalogue accepts its closed ends and refuses its open ones and the
// values just outside, and reads back what it was given.
TEST(ScenarioKeys, EveryNumericKeyHonoursItsRangeEnds) {
  const ClosedLoopScenario defaults;
  std::set<std::string> names;
  for (const ScenarioKeyInfo& info : scenario_key_catalogue()) {
    EXPECT_TRUE(names.insert(info.name).second) << "twice: " << info.name;
    EXPECT_FALSE(info.description.empty()) << info.name;
    EXPECT_FALSE(info.allowed.empty()) << info.name;
    EXPECT_EQ(info.degrees, info.name.find("_deg") != std::string::npos) << info.name;
    if (info.kind != ScenarioKeyKind::kNumber && info.kind != ScenarioKeyKind::kInteger) continue;
    std::string key = info.name;
    if (const auto bracket = key.find("[k]"); bracket != std::string::npos) key.replace(bracket, 3, "[0]");
    const ScenarioKeyRange range = info.range;
    ClosedLoopScenario scenario;
    if (range.lower_open) {
      EXPECT_THROW(set_scenario_value(scenario, key, range.lower), ScenarioKeyError) << key;
    } else {
      set_scenario_value(scenario, key, range.lower);
      EXPECT_DOUBLE_EQ(get_scenario_value(scenario, key), range.lower) << key;
      EXPECT_THROW(set_scenario_value(scenario, key, std::nextafter(range.lower, -1e300)), ScenarioKeyError) << key;
    }
    if (std::isinf(range.upper)) {
      EXPECT_THROW(set_scenario_value(scenario, key, range.upper), ScenarioKeyError) << key;
    } else if (info.kind == ScenarioKeyKind::kNumber) {
      set_scenario_value(scenario, key, range.upper);
      EXPECT_DOUBLE_EQ(get_scenario_value(scenario, key), range.upper) << key;
      EXPECT_THROW(set_scenario_value(scenario, key, std::nextafter(range.upper, 1e300)), ScenarioKeyError) << key;
    }
    // Every default is in range, but a_hat: 0 until given (the initial estimate is fitted).
    if (key != "controller.adaptive.a_hat") {
      EXPECT_NO_THROW(check_scenario_value(key, get_scenario_value(defaults, key))) << key << ": default out of range";
    }
  }
  EXPECT_GE(names.size(), 80u);
}

TEST(ScenarioKeys, CheckScenarioRefusesCrossFieldConflicts) {
  const ClosedLoopScenario defaults;
  EXPECT_NO_THROW(check_scenario(defaults));
  ClosedLoopScenario mu = defaults;
  set_scenario_value(mu, "metrics.mu_min", 0.6);
  set_scenario_value(mu, "metrics.mu_max", 0.5);
  EXPECT_THROW(check_scenario(mu), std::invalid_argument);
  ClosedLoopScenario pitch = defaults;
  set_scenario_value(pitch, "controller.min_pitch_reference_deg", 20);
  EXPECT_THROW(check_scenario(pitch), std::invalid_argument);
  ClosedLoopScenario gains = defaults;
  set_scenario_choice(gains, "controller.mode", "hold");
  set_scenario_value(gains, "controller.adaptive.k1", 0);
  set_scenario_value(gains, "controller.adaptive.k2", 0);
  set_scenario_value(gains, "controller.adaptive.k3", -1);
  EXPECT_THROW(check_scenario(gains), std::invalid_argument);  // the adaptive gains in any mode
}

TEST(ScenarioKeys, RoundTripUserUnitsIsTheReadersDegreeRoundTrip) {
  ClosedLoopScenario scenario;
  const double before = scenario.metrics.pitch_lost_error_rad;
  round_trip_user_units(scenario, "metrics.pitch_lost_error_deg");
  EXPECT_EQ(scenario.metrics.pitch_lost_error_rad, before / kDegree * kDegree);
  const double period = scenario.pi_period_s;
  round_trip_user_units(scenario, "controller.pi_period_s");
  EXPECT_EQ(scenario.pi_period_s, period);
}

}  // namespace
}  // namespace autogyro::core
