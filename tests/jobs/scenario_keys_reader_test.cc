// The TOML reader against the scenario-key registry (core/scenario_keys.h): every key the reader
// reads is a registry key, the reader's messages are the registry's, and a value set as a double
// on a parsed scenario gives the bits of the same value written into the TOML and read again (the
// way sampled and tuned values were applied before the registry).
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "core/scenario_keys.h"
#include "jobs/scenario_file.h"

namespace autogyro::jobs {
namespace {

core::ClosedLoopScenario parse(const toml::table& table) {
  TableReader reader(table, "", "test.toml");
  core::ClosedLoopScenario scenario = read_scenario(reader);
  reader.finish();
  return scenario;
}

std::string error_of(const std::string& text) {
  try {
    parse(parse_toml(text, "test.toml"));
  } catch (const SpecError& error) {
    return error.what();
  }
  return "";
}

// Every field a scenario key or model parameter sets, raw (SI, radians), by name.
std::vector<std::pair<std::string, double>> fields(const core::ClosedLoopScenario& s) {
  std::vector<std::pair<std::string, double>> out = {
      {"duration_s", s.duration_s},
      {"fidelity", static_cast<double>(s.fidelity)},
      {"record_duration_s", s.wind.turbulence.record_duration_s},
      {"ramp", s.wind.schedule.ramp_duration_s},
      {"ramp_shape", static_cast<double>(s.wind.schedule.ramp_shape)},
      {"turbulence.model", static_cast<double>(s.wind.turbulence.model)},
      {"turbulence.class", static_cast<double>(s.wind.turbulence.iec_class)},
      {"turbulence.intensity", s.wind.turbulence.turbulence_intensity},
      {"turbulence.severity", static_cast<double>(s.wind.turbulence.dryden_severity_index)},
      {"turbulence.sigma", s.wind.turbulence.dryden_sigma_m_s},
      {"turbulence.height", s.wind.turbulence.height_m},
      {"turbulence.longitudinal", static_cast<double>(s.wind.turbulence.longitudinal)},
      {"turbulence.vertical", static_cast<double>(s.wind.turbulence.vertical)},
      {"turbulence.seed", static_cast<double>(s.wind.turbulence.seed)},
      {"turbulence.cutoff", s.wind.turbulence.cutoff_frequency_hz},
      {"turbulence.grid", s.wind.turbulence.grid_time_step_s},
      {"turbulence.amplitudes", static_cast<double>(s.wind.turbulence.amplitudes)},
      {"shear.profile", static_cast<double>(s.wind.shear.profile)},
      {"shear.exponent", s.wind.shear.power_law_exponent},
      {"shear.roughness", s.wind.shear.roughness_length_m},
      {"shear.reference", s.wind.shear.reference_height_m},
      {"mode", static_cast<double>(s.supervisor.mode)},
      {"pi_period", s.pi_period_s},
      {"estimator_period", s.supervisor.estimator_period_s},
      {"hold_pitch", s.supervisor.hold_pitch_rad},
      {"hold_until", s.supervisor.hold_until_s},
      {"min_reference", s.supervisor.min_reference_rad},
      {"max_reference", s.supervisor.max_reference_rad},
      {"law", static_cast<double>(s.braking.law)},
      {"kp2", s.braking.proportional_nm_per_rad},
      {"ki2", s.braking.integral_nm_per_rad_s},
      {"torque_min", s.braking.torque_min_nm},
      {"torque_max", s.braking.torque_max_nm},
      {"k1", s.supervisor.adaptive.k1},
      {"k2", s.supervisor.adaptive.k2},
      {"k3", s.supervisor.adaptive.k3},
      {"e_amax", s.supervisor.adaptive.e_amax},
      {"e_bmax", s.supervisor.adaptive.e_bmax},
      {"method", static_cast<double>(s.supervisor.adaptive.method)},
      {"inner_step", s.supervisor.adaptive.inner_step_s},
      {"max_inner", static_cast<double>(s.supervisor.adaptive.max_inner_iterations)},
      {"min_abs_pitch", s.supervisor.adaptive.min_abs_pitch_rad},
      {"fit", static_cast<double>(s.fit_initial_estimate)},
      {"a_hat", s.supervisor.initial_estimate.a},
      {"b_hat", s.supervisor.initial_estimate.b},
      {"c_hat", s.supervisor.initial_estimate.c},
      {"pid.kp", s.supervisor.pid.proportional_rad_per_m},
      {"pid.ki", s.supervisor.pid.integral_rad_per_m_s},
      {"pid.kd", s.supervisor.pid.derivative_rad_s_per_m},
      {"pid.z", s.supervisor.pid.desired_altitude_m},
      {"integrator.method", static_cast<double>(s.integrator.method)},
      {"integrator.step", s.integrator.fixed_step_s},
      {"integrator.rtol", s.integrator.relative_tolerance},
      {"integrator.max_step", s.integrator.max_step_s},
      {"integrator.verner", static_cast<double>(s.integrator.use_verner)},
      {"integrator.max_steps", static_cast<double>(s.integrator.max_steps_per_advance)},
      {"record.period", s.record_period_s},
      {"metrics.tension", s.metrics.tension_limit_n},
      {"metrics.mu_min", s.metrics.advance_ratio_min},
      {"metrics.mu_max", s.metrics.advance_ratio_max},
      {"metrics.excursion", s.metrics.advance_ratio_excursion_limit_s},
      {"metrics.settle", s.metrics.settle_fraction},
      {"metrics.pitch_lost_error", s.metrics.pitch_lost_error_rad},
      {"metrics.pitch_lost_time", s.metrics.pitch_lost_time_s},
      {"model.chord", s.parameters.chord},
      {"model.blade_pitch", s.parameters.blade_pitch},
      {"model.stall_angle", s.parameters.stall_angle},
      {"model.tether_length", s.parameters.tether_length},
      {"model.tether_mass", s.parameters.tether_mass_per_length},
      {"model.tether_stiffness", s.parameters.tether_axial_stiffness},
  };
  const core::TrackingOptions& t = s.supervisor.tracking;
  for (const double value : {t.wind_time_constant_s, t.max_reference_rate_rad_s, t.mu_margin, t.tension_margin_n,
                             t.authority_margin, t.authority_time_constant_s, t.map_bias_rad, t.dither_amplitude_rad,
                             t.dither_period_s, t.gain_deg2_per_m_s, t.warmup_s, static_cast<double>(t.feedforward),
                             t.max_correction_rad, t.max_correction_rate_rad_s, t.wind_gate_m_s, t.window_s, t.response_time_s,
                             t.max_step_rad, t.phase_rad}) {
    out.emplace_back("tracking." + std::to_string(out.size()), value);
  }
  for (std::size_t k = 0; k < s.wind.schedule.levels.size(); ++k) {
    out.emplace_back("level" + std::to_string(k) + ".start", s.wind.schedule.levels[k].start_s);
    out.emplace_back("level" + std::to_string(k) + ".speed", s.wind.schedule.levels[k].speed_m_s);
  }
  return out;
}

void expect_same_bits(const core::ClosedLoopScenario& expected, const core::ClosedLoopScenario& actual, const std::string& what) {
  const auto a = fields(expected), b = fields(actual);
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k].second, b[k].second) << what << ": " << a[k].first;
}

// The old way of applying a sampled value, kept here as the reference: write the number at the
// dotted key of the TOML table (tables created as needed, an array element replaced) and read the
// table again.
core::ClosedLoopScenario toml_detour(toml::table table, const std::string& key, double value) {
  std::string path = key;
  long index = -1;
  if (const auto bracket = path.find('['); bracket != std::string::npos) {
    index = std::stol(path.substr(bracket + 1));
    path = path.substr(0, bracket);
  }
  toml::table* parent = &table;
  std::size_t start = 0;
  for (std::size_t dot = path.find('.'); dot != std::string::npos; start = dot + 1, dot = path.find('.', start)) {
    const std::string part = path.substr(start, dot - start);
    if (parent->get(part) == nullptr) parent->insert_or_assign(part, toml::table{});
    parent = parent->get(part)->as_table();
  }
  const std::string leaf = path.substr(start);
  if (index >= 0) {
    toml::array* array = parent->get(leaf) != nullptr ? parent->get(leaf)->as_array() : nullptr;
    if (array == nullptr || static_cast<std::size_t>(index) >= array->size()) throw std::out_of_range("no element " + key);
    array->replace(array->begin() + index, value);
  } else {
    parent->insert_or_assign(leaf, value);
  }
  return parse(table);
}

// The way now: the value set as a double on the parsed base through the registry.
core::ClosedLoopScenario registry_path(const toml::table& table, const std::string& key, double value) {
  core::ClosedLoopScenario scenario = parse(table);
  read_tables_of_keys(scenario, written_tables(table), {key});
  core::set_scenario_value(scenario, key, value);
  core::check_scenario(scenario);
  return scenario;
}

// Every leaf of a TOML table as a dotted scenario key (array elements as key[k]), model.* and
// name left out.
void leaves(const toml::table& table, const std::string& prefix, std::vector<std::pair<std::string, const toml::node*>>& out) {
  for (const auto& [name, node] : table) {
    const std::string key = prefix + std::string(name.str());
    if (key == "model" || key == "name") continue;
    if (const auto* sub = node.as_table()) {
      leaves(*sub, key + ".", out);
    } else if (const auto* array = node.as_array()) {
      for (std::size_t k = 0; k < array->size(); ++k) out.emplace_back(key + "[" + std::to_string(k) + "]", array->get(k));
    } else {
      out.emplace_back(key, &node);
    }
  }
}

TEST(ScenarioKeysReader, EveryKeyOfTheExampleScenariosIsARegistryKeyAndLandsWhereTheRegistrySays) {
  for (const char* file : {"seed-paper.toml", "tracking-slope.toml", "tracking-extremum.toml", "tracking-map-schedule.toml"}) {
    const std::string path = std::string(AUTOGYRO_SOURCE_DIR) + "/examples/" + file;
    const toml::table table = parse_toml_file(path);
    const core::ClosedLoopScenario parsed = load_scenario_file(path);
    std::vector<std::pair<std::string, const toml::node*>> keys;
    leaves(table, "", keys);
    ASSERT_GE(keys.size(), 20u) << file;
    for (const auto& [key, node] : keys) {
      ASSERT_NO_THROW(core::scenario_key_info(key)) << file << ": " << key;
      // Setting the file's own value again through the registry leaves the scenario's bits as read.
      core::ClosedLoopScenario again = parsed;
      if (const auto* floating = node->as_floating_point()) core::set_scenario_value(again, key, floating->get());
      else if (const auto* integral = node->as_integer()) core::set_scenario_integer(again, key, integral->get());
      else if (const auto* flag = node->as_boolean()) core::set_scenario_flag(again, key, flag->get());
      else if (const auto* text = node->as_string()) core::set_scenario_choice(again, key, text->get());
      expect_same_bits(parsed, again, std::string(file) + ": " + key);
    }
  }
}

TEST(ScenarioKeysReader, EveryRegistryKeyIsReadFromItsTable) {
  for (const core::ScenarioKeyInfo& info : core::scenario_key_catalogue()) {
    if (info.name.find("[k]") != std::string::npos) continue;  // the arrays: seed-paper above
    const auto dot = info.name.rfind('.');
    const std::string table = dot == std::string::npos ? "" : info.name.substr(0, dot);
    const std::string leaf = info.name.substr(dot == std::string::npos ? 0 : dot + 1);
    std::string value;
    switch (info.kind) {
      case core::ScenarioKeyKind::kNumber:
      case core::ScenarioKeyKind::kInteger: value = "-1e300"; break;  // below every range
      case core::ScenarioKeyKind::kFlag: value = "\"yes\""; break;
      case core::ScenarioKeyKind::kChoice: value = "\"no-such-choice\""; break;
    }
    const std::string text = (table.empty() ? "" : "[" + table + "]\n") + leaf + " = " + value + "\n";
    const std::string message = error_of(text);
    EXPECT_EQ(message.find("unknown key"), std::string::npos) << info.name << ": " << message;
    EXPECT_NE(message.find(info.name + " = "), std::string::npos) << info.name << ": " << message;
  }
}

TEST(ScenarioKeysReader, TheReadersRangeMessagesAreTheRegistrys) {
  // The message starts with the value's line and column.
  for (const auto& [text, key, value, where] : std::vector<std::tuple<std::string, std::string, double, std::string>>{
           {"[controller]\nhold_pitch_deg = 50", "controller.hold_pitch_deg", 50, "2:18"},
           {"[wind.turbulence]\nintensity = 0", "wind.turbulence.intensity", 0, "2:13"},
           {"[controller.tracking]\nphase_deg = -91.5", "controller.tracking.phase_deg", -91.5, "2:13"},
           {"duration_s = 1e9", "duration_s", 1e9, "1:14"},
       }) {
    std::string expected;
    try {
      core::check_scenario_value(key, value);
    } catch (const core::ScenarioKeyError& error) {
      expected = "test.toml:" + where + ": " + error.what();
    }
    ASSERT_FALSE(expected.empty()) << key;
    EXPECT_EQ(error_of(text), expected);
  }
  EXPECT_EQ(error_of("[wind]\nspeeds_m_s = [8, 61]\nchange_times_s = [100]"),
            "test.toml:2:18: wind.speeds_m_s[1] = 61 is not allowed: expected a number in [0, 60]");
  EXPECT_EQ(error_of("[wind.turbulence]\ndryden_severity = 2.5"),
            "test.toml:2:19: wind.turbulence.dryden_severity = 2.5 is not allowed: expected a whole number in [1, 7], not a number");
}

// Sampled values and campaign points were applied by writing them into the scenario's TOML and
// reading it again; set as doubles through the registry they give the same bits, also in tables
// the base does not write (whose *_deg defaults the reader round-trips through degrees).
TEST(ScenarioKeysReader, SetValuesGiveTheBitsOfTheOldTomlDetour) {
  const toml::table seed = parse_toml_file(std::string(AUTOGYRO_SOURCE_DIR) + "/examples/seed-paper.toml");
  const toml::table slope = parse_toml_file(std::string(AUTOGYRO_SOURCE_DIR) + "/examples/tracking-slope.toml");
  const toml::table bare = parse_toml("duration_s = 600\n[controller]\nmode = \"slope_seeking\"\n", "bare.toml");
  const std::vector<std::pair<std::string, double>> values = {
      {"model.chord_m", 0.0712345678901234},
      {"model.blade_pitch_deg", 3.7},
      {"model.tether_axial_stiffness_n", 350000},
      {"controller.adaptive.k1", -0.00031},
      {"controller.pi.kp2", 120},
      {"controller.hold_pitch_deg", 7.3},
      {"controller.max_pitch_reference_deg", 15.1},
      {"wind.speeds_m_s[1]", 10.7},
      {"wind.change_times_s[0]", 2500},
      {"wind.turbulence.intensity", 0.0712},
      {"duration_s", 1000},
      {"controller.tracking.mu_margin", 0.02},
      {"controller.tracking.max_correction_deg", 2.5},
      {"controller.tracking.phase_deg", 33.3},
      {"metrics.settle_fraction", 0.4},
      {"metrics.pitch_lost_error_deg", 4.4},
  };
  int compared = 0;
  for (const toml::table* base : {&seed, &slope, &bare}) {
    for (const auto& [key, value] : values) {
      core::ClosedLoopScenario old_way, new_way;
      try {
        old_way = toml_detour(*base, key, value);
      } catch (const std::exception&) {
        continue;  // e.g. an index into an array the base does not write
      }
      ASSERT_NO_THROW(new_way = registry_path(*base, key, value)) << key;
      expect_same_bits(old_way, new_way, key);
      ++compared;
    }
  }
  EXPECT_GE(compared, 40);
}

}  // namespace
}  // namespace autogyro::jobs
