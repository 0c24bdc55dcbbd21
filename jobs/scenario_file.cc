#include "jobs/scenario_file.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "core/scenario_keys.h"
#include "core/units.h"

namespace autogyro::jobs {
namespace {

using autogyro::core::units::kDegree;

// A component validator's message, prefixed with where it came from.
template <typename Check>
void checked(const TableReader& reader, const std::string& table, Check check) {
  try {
    check();
  } catch (const SpecError&) {
    throw;
  } catch (const std::invalid_argument& error) {
    throw SpecError(reader.source() + ": [" + table + "] " + error.what());
  }
}

// Sets the scenario key `prefix + leaf` from the node `leaf` of `table` when present: the
// registry (core/scenario_keys.h) holds its range and member; this reader only maps the TOML
// node's type. A *_deg key absent from a table that is read keeps its default as the reader has
// always produced it (degrees and back, round_trip_user_units).
void map_key(TableReader& table, const std::string& prefix, const std::string& leaf, core::ClosedLoopScenario& scenario,
             const std::string& registry_key = "") {
  const std::string key = registry_key.empty() ? prefix + leaf : registry_key;
  const core::ScenarioKeyInfo& info = core::scenario_key_info(key);
  const toml::node* node = table.node(leaf);
  if (node == nullptr) {
    core::round_trip_user_units(scenario, key);
    return;
  }
  try {
    switch (info.kind) {
      case core::ScenarioKeyKind::kNumber:
        if (const auto* floating = node->as_floating_point()) core::set_scenario_value(scenario, key, floating->get());
        else if (const auto* integral = node->as_integer()) core::set_scenario_value(scenario, key, static_cast<double>(integral->get()));
        else table.refuse(leaf, describe(*node), info.allowed + ", not " + type_name(*node));
        return;
      case core::ScenarioKeyKind::kInteger:
        if (const auto* integral = node->as_integer()) core::set_scenario_integer(scenario, key, integral->get());
        else table.refuse(leaf, describe(*node), info.allowed + ", not " + type_name(*node));
        return;
      case core::ScenarioKeyKind::kFlag:
        if (const auto* flag = node->as_boolean()) core::set_scenario_flag(scenario, key, flag->get());
        else table.refuse(leaf, describe(*node), info.allowed + ", not " + type_name(*node));
        return;
      case core::ScenarioKeyKind::kChoice:
        if (const auto* text = node->as_string()) core::set_scenario_choice(scenario, key, text->get());
        else table.refuse(leaf, describe(*node), info.allowed + ", not " + type_name(*node));
        return;
    }
  } catch (const core::ScenarioKeyError& error) {
    table.refuse(leaf, describe(*node), error.allowed());
  }
}

// map_key() for each leaf in order.
void map_keys(TableReader& table, const std::string& prefix, std::initializer_list<const char*> leaves,
              core::ClosedLoopScenario& scenario) {
  for (const char* leaf : leaves) map_key(table, prefix, leaf, scenario);
}

// map_key() for a key renamed in issue 14 (core::renamed_scenario_key()): the current spelling
// `leaf`, or the deprecated `old_leaf` with a one-line warning (same member, same value, so old
// files give identical results); both at once is refused.
void map_renamed_key(TableReader& table, const std::string& prefix, const std::string& old_leaf, const std::string& leaf,
                     core::ClosedLoopScenario& scenario) {
  if (!table.has(old_leaf)) {
    map_key(table, prefix, leaf, scenario);
    return;
  }
  const toml::node* old_node = table.node(old_leaf);
  table.node(leaf);  // the current spelling is what "allowed here" lists
  if (table.has(leaf)) {
    table.refuse(old_leaf, describe(*old_node), "either " + leaf + " or its deprecated spelling " + old_leaf + ", not both");
  }
  table.warn(old_leaf, table.key_path(old_leaf) + " is deprecated (\"_nm\" reads as nanometres); write " + table.key_path(leaf) +
                           " (the same value in N m)");
  map_key(table, prefix, old_leaf, scenario, prefix + leaf);
}

// "key[k]", appended piece by piece: GCC 12 at -O3 warns (-Wrestrict, a false positive) on
// "literal" + std::string(...), and CI builds with -Werror.
std::string indexed(const std::string& key, std::size_t k) {
  std::string text = key;
  text += '[';
  text += std::to_string(k);
  text += ']';
  return text;
}

// The numbers of the array `leaf` (empty when absent), each checked against the registry's range
// of `key`[k].
std::vector<double> level_values(TableReader& table, const std::string& leaf, const std::string& key) {
  std::vector<double> values;
  const toml::node* found = table.node(leaf);
  if (found == nullptr) return values;
  const auto* array = found->as_array();
  if (array == nullptr) table.refuse(leaf, describe(*found), "an array of numbers, not " + type_name(*found));
  for (std::size_t k = 0; k < array->size(); ++k) {
    const toml::node& item = *array->get(k);
    double value = 0;
    if (const auto* floating = item.as_floating_point()) value = floating->get();
    else if (const auto* integral = item.as_integer()) value = static_cast<double>(integral->get());
    else table.refuse(indexed(leaf, k), describe(item), "a number");
    try {
      core::check_scenario_value(indexed(key, k), value);
    } catch (const core::ScenarioKeyError& error) {
      table.refuse(indexed(leaf, k), describe(item), error.allowed());
    }
    values.push_back(value);
  }
  return values;
}

void read_model(TableReader& root, core::ClosedLoopScenario& scenario) {
  auto model = root.table("model");
  if (!model) return;
  for (const std::string& key : model->keys()) {
    const toml::node* node = model->node(key);
    try {
      if (const auto* string = node->as_string()) core::set_parameter(scenario.parameters, key, string->get());
      else if (const auto* integral = node->as_integer()) core::set_parameter(scenario.parameters, key, static_cast<double>(integral->get()));
      else if (const auto* floating = node->as_floating_point()) core::set_parameter(scenario.parameters, key, floating->get());
      else model->refuse(key, describe(*node), "a number or a name (see `autogyro equilibrium --help` and docs)");
    } catch (const core::ParameterError& error) {
      throw SpecError(root.source() + ": [model] " + error.what());
    }
  }
  checked(root, "model", [&] { core::validate(scenario.parameters); });
}

void read_wind(TableReader& root, core::ClosedLoopScenario& scenario) {
  core::WindSpecification& wind = scenario.wind;
  auto table = root.table("wind");
  if (!table) {
    wind.turbulence.record_duration_s = scenario.duration_s;
    return;
  }
  // The schedule: speeds_m_s[k] and change_times_s[k] (the start of level k + 1); the counts are
  // checked here, the values by the registry.
  const std::vector<double> speeds = level_values(*table, "speeds_m_s", "wind.speeds_m_s");
  if (table->has("speeds_m_s") && speeds.empty()) {
    table->refuse("speeds_m_s", "[]", "at least one mean wind speed (omit the key for the default 8, 10, 12 m/s)");
  }
  const std::vector<double> changes = level_values(*table, "change_times_s", "wind.change_times_s");
  if (!speeds.empty()) {
    if (changes.size() + 1 != speeds.size()) {
      table->refuse("change_times_s", std::to_string(changes.size()) + " values",
                    "one time fewer than speeds_m_s (" + std::to_string(speeds.size()) + " speeds)");
    }
    for (std::size_t k = 1; k < changes.size(); ++k) {
      if (!(changes[k] > changes[k - 1])) table->refuse("change_times_s", std::to_string(changes[k]), "increasing times");
    }
    wind.schedule.levels.assign(speeds.size(), core::WindLevel{});
    for (std::size_t k = 0; k < speeds.size(); ++k) {
      core::set_scenario_value(scenario, indexed("wind.speeds_m_s", k), speeds[k]);
      if (k > 0) core::set_scenario_value(scenario, indexed("wind.change_times_s", k - 1), changes[k - 1]);
    }
  } else if (!changes.empty()) {
    table->refuse("change_times_s", "given", "speeds_m_s as well");
  }
  map_keys(*table, "wind.", {"ramp_s", "ramp_shape"}, scenario);

  core::TurbulenceSpecification& turbulence = wind.turbulence;
  turbulence.record_duration_s = scenario.duration_s;
  if (auto t = table->table("turbulence")) {
    map_keys(*t, "wind.turbulence.", {"model", "class", "intensity"}, scenario);
    if (t->has("intensity") && t->has("class")) {
      t->refuse("intensity", std::to_string(turbulence.turbulence_intensity), "either class or intensity, not both");
    }
    map_keys(*t, "wind.turbulence.",
             {"dryden_severity", "dryden_sigma_m_s", "height_m", "longitudinal", "vertical", "seed", "cutoff_hz", "grid_step_s",
              "amplitudes"},
             scenario);
    t->finish();
  }
  if (auto shear = table->table("shear")) {
    map_keys(*shear, "wind.shear.", {"profile", "exponent", "roughness_m", "reference_height_m"}, scenario);
    shear->finish();
  }
  table->finish();
  checked(root, "wind", [&] { wind.validate(); });
}

void read_controller(TableReader& root, core::ClosedLoopScenario& scenario) {
  auto table = root.table("controller");
  if (!table) return;
  core::SupervisorOptions& supervisor = scenario.supervisor;
  map_keys(*table, "controller.",
           {"mode", "pi_period_s", "estimator_period_s", "hold_pitch_deg", "hold_until_s", "min_pitch_reference_deg",
            "max_pitch_reference_deg"},
           scenario);
  if (!(supervisor.min_reference_rad < supervisor.max_reference_rad)) {
    table->refuse("max_pitch_reference_deg", std::to_string(supervisor.max_reference_rad / kDegree),
                  "a value above min_pitch_reference_deg = " + std::to_string(supervisor.min_reference_rad / kDegree));
  }
  if (auto pi = table->table("pi")) {
    map_keys(*pi, "controller.pi.", {"law", "kp2", "ki2"}, scenario);
    map_renamed_key(*pi, "controller.pi.", "torque_min_nm", "torque_min_n_m", scenario);
    map_renamed_key(*pi, "controller.pi.", "torque_max_nm", "torque_max_n_m", scenario);
    pi->finish();
    checked(root, "controller.pi", [&] { core::validate(scenario.braking); });
  }
  if (auto adaptive = table->table("adaptive")) {
    map_keys(*adaptive, "controller.adaptive.",
             {"k1", "k2", "k3", "e_amax", "e_bmax", "method", "inner_step_s", "max_inner_iterations", "min_pitch_deg", "initial",
              "a_hat", "b_hat", "c_hat"},
             scenario);
    // The initial estimate is given whole or not at all.
    const bool a = adaptive->has("a_hat"), b = adaptive->has("b_hat"), c = adaptive->has("c_hat");
    if (!scenario.fit_initial_estimate) {
      if (!a || !b || !c) adaptive->refuse("initial", "\"given\"", "a_hat, b_hat and c_hat (beta in rad) with initial = \"given\"");
    } else if (a || b || c) {
      adaptive->refuse(a ? "a_hat" : (b ? "b_hat" : "c_hat"), "given", "initial = \"given\" to set the initial estimates");
    }
    adaptive->finish();
    checked(root, "controller.adaptive", [&] { core::validate(supervisor.adaptive); });
  }
  if (auto tracking = table->table("tracking")) {
    map_keys(*tracking, "controller.tracking.",
             {"wind_time_constant_s", "max_reference_rate_deg_s", "mu_margin", "tension_margin_n", "authority_margin",
              "authority_time_constant_s", "map_bias_deg", "map_tether", "dither_amplitude_deg", "dither_period_s", "gain", "warmup_s",
              "feedforward", "max_correction_deg", "max_correction_rate_deg_s", "wind_gate_m_s", "window_s", "response_time_s",
              "max_step_deg", "phase_deg"},
             scenario);
    tracking->finish();
  }
  if (core::is_tracking_mode(supervisor.mode)) {
    checked(root, "controller.tracking", [&] { core::validate(supervisor.tracking, core::tracking_law(supervisor.mode)); });
  }
  if (auto pid = table->table("pid")) {
    map_keys(*pid, "controller.pid.", {"kp_rad_per_m", "ki_rad_per_m_s", "kd_rad_s_per_m", "desired_altitude_m"}, scenario);
    pid->finish();
  }
  table->finish();
}

void read_integrator(TableReader& root, core::ClosedLoopScenario& scenario) {
  auto table = root.table("integrator");
  if (!table) return;
  map_keys(*table, "integrator.", {"method", "step_s", "relative_tolerance", "max_step_s", "verner", "max_steps_per_advance"},
           scenario);
  table->finish();
}

}  // namespace

core::ClosedLoopScenario read_scenario(TableReader& root) {
  core::ClosedLoopScenario scenario;
  if (auto name = root.optional_text("name")) scenario.name = *name;
  map_keys(root, "", {"duration_s", "fidelity"}, scenario);
  read_model(root, scenario);
  read_wind(root, scenario);
  read_controller(root, scenario);
  read_integrator(root, scenario);
  if (auto record = root.table("record")) {
    map_key(*record, "record.", "period_s", scenario);
    record->finish();
  }
  if (auto metrics = root.table("metrics")) {
    const core::MetricsOptions& m = scenario.metrics;
    map_keys(*metrics, "metrics.",
             {"tension_limit_n", "mu_min", "mu_max", "mu_excursion_limit_s", "settle_fraction", "pitch_lost_error_deg",
              "pitch_lost_time_s"},
             scenario);
    if (!(m.advance_ratio_min < m.advance_ratio_max)) {
      metrics->refuse("mu_max", std::to_string(m.advance_ratio_max), "a value above mu_min");
    }
    metrics->finish();
  }
  if (scenario.wind.turbulence.record_duration_s < scenario.duration_s) scenario.wind.turbulence.record_duration_s = scenario.duration_s;
  checked(root, "scenario", [&] { core::check_scenario(scenario); });
  return scenario;
}

namespace {

// The line (1-based) of text[offset].
std::size_t line_of(const std::string& text, std::size_t offset) {
  std::size_t line = 1;
  for (std::size_t k = 0; k < offset && k < text.size(); ++k) line += text[k] == '\n';
  return line;
}

// Refuses, before toml++ sees it, input whose parse would recurse deeply enough to overflow the
// stack (toml++ nests a table per dotted key part and recurses per bracket): more than
// kMaxTomlDepth dots in one key or table header, or brackets/braces nested deeper than
// kMaxTomlDepth. Strings and comments are skipped; a key "run" is reset by any character that
// cannot continue a key (=, comma, brackets, newline, ...), so 1.5 in a value counts one dot.
void check_toml_nesting(const std::string& text, const std::string& source) {
  std::size_t depth = 0, dots = 0;
  const std::size_t n = text.size();
  auto refuse = [&](std::size_t at, const std::string& what) {
    throw SpecError(source + ":" + std::to_string(line_of(text, at)) + ": " + what);
  };
  for (std::size_t k = 0; k < n; ++k) {
    const char c = text[k];
    if (c == '#') {  // comment to the end of the line
      while (k < n && text[k] != '\n') ++k;
      dots = 0;
      continue;
    }
    if (c == '"' || c == '\'') {
      const bool multi = text.compare(k, 3, std::string(3, c)) == 0;
      const bool escapes = c == '"';
      k += multi ? 3 : 1;
      for (;; ++k) {
        if (k >= n) return;  // unterminated: toml++ reports it (no recursion inside a string)
        if (escapes && text[k] == '\\') {
          ++k;
          continue;
        }
        if (!multi && text[k] == '\n') break;  // toml++ reports the unterminated string
        if (text[k] == c && (!multi || text.compare(k, 3, std::string(3, c)) == 0)) {
          if (multi) {
            k += 2;
            while (k + 1 < n && text[k + 1] == c) ++k;  // up to two quotes may end the content
          }
          break;
        }
      }
      continue;  // a quoted key part keeps the run going
    }
    if (c == '.') {
      if (++dots >= kMaxTomlDepth) {
        refuse(k, "a key or table name with more than " + std::to_string(kMaxTomlDepth) +
                      " dotted parts; at most " + std::to_string(kMaxTomlDepth) + " are allowed");
      }
      continue;
    }
    const bool key_character = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                               c == '_' || c == '-' || c == ' ' || c == '\t';
    if (key_character) continue;
    dots = 0;
    if (c == '[' || c == '{') {
      if (++depth > kMaxTomlDepth) {
        refuse(k, "arrays, inline tables or table headers nested more than " + std::to_string(kMaxTomlDepth) +
                      " deep; at most " + std::to_string(kMaxTomlDepth) + " levels are allowed");
      }
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    }
  }
}

}  // namespace

toml::table parse_toml(const std::string& text, const std::string& source) {
  if (text.size() > kMaxTomlBytes) {
    throw SpecError(source + ": " + std::to_string(text.size()) + " bytes; a TOML file may have at most " +
                    std::to_string(kMaxTomlBytes) + " bytes (4 MiB)");
  }
  check_toml_nesting(text, source);
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& error) {
    std::ostringstream message;
    message << source << ":" << error.source().begin.line << ":" << error.source().begin.column << ": "
            << error.description();
    throw SpecError(message.str());
  }
}

void check_toml_file(const std::string& path) {
  std::error_code error;
  const std::filesystem::file_status status = std::filesystem::status(path, error);
  if (error || !std::filesystem::exists(status)) throw SpecError(path + ": cannot read the file: no such file");
  if (std::filesystem::is_directory(status)) throw SpecError(path + ": is a directory, not a TOML file");
  if (std::filesystem::is_regular_file(status)) {
    const std::uintmax_t bytes = std::filesystem::file_size(path, error);
    if (!error && bytes > kMaxTomlBytes) {
      throw SpecError(path + ": " + std::to_string(bytes) + " bytes; a TOML file may have at most " +
                      std::to_string(kMaxTomlBytes) + " bytes (4 MiB)");
    }
  }
}

toml::table parse_toml_file(const std::string& path) {
  check_toml_file(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SpecError(path + ": cannot read the file");
  // At most one byte past the limit (a FIFO or device has no size to check first).
  std::string text(kMaxTomlBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (in.bad()) throw SpecError(path + ": cannot read the file");
  return parse_toml(text, path);
}

std::optional<std::string> file_kind_hint(const toml::table& root, const std::string& source, SpecFileKind expected) {
  auto has = [&](const char* key) { return root.contains(key); };
  SpecFileKind kind = SpecFileKind::kScenario;
  if (has("campaign") || has("variable") || has("objective")) {
    kind = SpecFileKind::kCampaign;
  } else if (has("suite") || has("case")) {
    kind = SpecFileKind::kSuite;
  } else if (has("job") || has("vary") || (root.get("scenario") != nullptr && root.get("scenario")->is_table())) {
    kind = SpecFileKind::kJob;
  } else if (!(has("duration_s") || has("wind") || has("controller") || has("model") || has("integrator") || has("metrics") ||
               has("fidelity"))) {
    return std::nullopt;  // nothing to tell by: the reader's own message says what is wrong
  }
  if (kind == expected) return std::nullopt;
  switch (kind) {
    case SpecFileKind::kScenario:
      return source + ": this is a scenario file (one flight); use autogyro simulate " + source +
             " --out DIR (a job spec for run and submit has [job] and [scenario] tables)";
    case SpecFileKind::kJob:
      return source + ": this is a job spec (a batch of runs: [job], [scenario], [[vary]]); use autogyro run " + source +
             " (or autogyro submit " + source + ")";
    case SpecFileKind::kCampaign:
      return source + ": this is a tuning campaign spec ([campaign], [[variable]]); use autogyro tune " + source;
    case SpecFileKind::kSuite:
      return source + ": this is a regression suite ([suite], [[case]]); use autogyro regress " + source + " --baseline NAME";
  }
  return std::nullopt;
}

core::ClosedLoopScenario load_scenario_file(const std::string& path) {
  const toml::table table = parse_toml_file(path);
  if (std::optional<std::string> hint = file_kind_hint(table, path, SpecFileKind::kScenario)) throw SpecError(*hint);
  TableReader reader(table, "", path);
  core::ClosedLoopScenario scenario = read_scenario(reader);
  reader.finish();
  return scenario;
}

core::ClosedLoopScenario read_scenario_table(const toml::table& table, const std::string& source) {
  TableReader reader(table, "scenario", source);
  core::ClosedLoopScenario scenario = read_scenario(reader);
  reader.finish();
  return scenario;
}

namespace {

void collect_tables(const toml::table& table, const std::string& prefix, std::vector<std::string>& tables) {
  for (const auto& [key, node] : table) {
    if (const auto* sub = node.as_table()) {
      const std::string path = prefix + std::string(key.str());
      tables.push_back(path);
      collect_tables(*sub, path + ".", tables);
    }
  }
}

}  // namespace

std::vector<std::string> written_tables(const toml::table& scenario) {
  std::vector<std::string> tables;
  collect_tables(scenario, "", tables);
  return tables;
}

void read_tables_of_keys(core::ClosedLoopScenario& scenario, const std::vector<std::string>& written,
                         const std::vector<std::string>& keys) {
  std::vector<std::string> absent;
  auto is_written = [&](const std::string& table) {
    return std::find(written.begin(), written.end(), table) != written.end();
  };
  for (const std::string& key : keys) {
    const std::string path = key.substr(0, key.find('['));
    for (std::size_t dot = path.find('.'); dot != std::string::npos; dot = path.find('.', dot + 1)) {
      const std::string table = path.substr(0, dot);
      if (!is_written(table) && std::find(absent.begin(), absent.end(), table) == absent.end()) absent.push_back(table);
    }
  }
  for (const core::ScenarioKeyInfo& info : core::scenario_key_catalogue()) {
    if (!info.degrees) continue;  // the only defaults a read table changes
    const std::string table = info.name.substr(0, info.name.rfind('.') == std::string::npos ? 0 : info.name.rfind('.'));
    if (std::find(absent.begin(), absent.end(), table) != absent.end()) core::round_trip_user_units(scenario, info.name);
  }
}

std::string scenario_error_message(const std::exception& error, const std::string& source) {
  if (const auto* spec = dynamic_cast<const SpecError*>(&error)) return spec->what();
  if (const auto* key = dynamic_cast<const core::ScenarioKeyError*>(&error)) {
    switch (key->reason()) {
      case core::ScenarioKeyError::Reason::kNotAllowed: return source + ": scenario." + key->what();
      case core::ScenarioKeyError::Reason::kUnknownKey: {
        const std::optional<std::string> near = core::nearest_scenario_key(key->key());
        return source + ": unknown key 'scenario." + key->key() + "'" + (near ? "; did you mean '" + *near + "'?" : std::string()) +
               " (examples/seed-paper.toml shows every key)";
      }
      case core::ScenarioKeyError::Reason::kBadKey: return source + ": scenario key '" + key->key() + "': " + key->what();
    }
  }
  if (dynamic_cast<const core::ParameterError*>(&error) != nullptr) return source + ": [model] " + error.what();
  if (dynamic_cast<const core::WindSpecificationError*>(&error) != nullptr) return source + ": [wind] " + error.what();
  return source + ": [scenario] " + error.what();
}

toml::table embedded_scenario_table(TableReader& root) {
  const toml::node* scenario = root.node("scenario");
  if (scenario == nullptr) return {};
  if (!scenario->is_table()) root.refuse("scenario", describe(*scenario), "a table [scenario]");
  return *scenario->as_table();
}

}  // namespace autogyro::jobs
