#include "jobs/scenario_file.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <sstream>

#include "core/units.h"

namespace autogyro::jobs {
namespace {

using autogyro::core::units::kDegree;
constexpr double kInf = std::numeric_limits<double>::infinity();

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

void read_model(TableReader& root, core::ClosedLoopScenario& scenario) {
  auto model = root.table("model");
  if (!model) return;
  for (const std::string& key : model->keys()) {
    const toml::node* node = model->node(key);
    std::string text;
    if (const auto* string = node->as_string()) text = string->get();
    else if (node->is_number()) {
      std::ostringstream out;
      out.precision(17);
      if (const auto* integral = node->as_integer()) out << integral->get();
      else out << node->as_floating_point()->get();
      text = out.str();
    } else {
      model->refuse(key, describe(*node), "a number or a name (see `autogyro equilibrium --help` and docs)");
    }
    try {
      core::set_parameter(scenario.parameters, key, text);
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
  const std::vector<double> speeds = table->reals("speeds_m_s", 0.0, 60.0);
  if (table->has("speeds_m_s") && speeds.empty()) {
    table->refuse("speeds_m_s", "[]", "at least one mean wind speed (omit the key for the default 8, 10, 12 m/s)");
  }
  const std::vector<double> changes = table->reals("change_times_s", 0.0, kMaximumDurationS);
  if (!speeds.empty()) {
    if (changes.size() + 1 != speeds.size()) {
      table->refuse("change_times_s", std::to_string(changes.size()) + " values",
                    "one time fewer than speeds_m_s (" + std::to_string(speeds.size()) + " speeds)");
    }
    for (std::size_t k = 1; k < changes.size(); ++k) {
      if (!(changes[k] > changes[k - 1])) table->refuse("change_times_s", std::to_string(changes[k]), "increasing times");
    }
    wind.schedule.levels.clear();
    for (std::size_t k = 0; k < speeds.size(); ++k) wind.schedule.levels.push_back({k == 0 ? 0.0 : changes[k - 1], speeds[k]});
  } else if (!changes.empty()) {
    table->refuse("change_times_s", "given", "speeds_m_s as well");
  }
  wind.schedule.ramp_duration_s = table->real("ramp_s", wind.schedule.ramp_duration_s, 0.0, 10000.0);
  wind.schedule.ramp_shape =
      table->choice("ramp_shape", "cosine", {"cosine", "linear"}) == "linear" ? core::RampShape::kLinear : core::RampShape::kCosine;

  core::TurbulenceSpecification& turbulence = wind.turbulence;
  turbulence.record_duration_s = scenario.duration_s;
  if (auto t = table->table("turbulence")) {
    const std::string model = t->choice("model", "kaimal", {"none", "kaimal", "von_karman", "dryden"});
    turbulence.model = model == "none"         ? core::TurbulenceModel::kNone
                       : model == "kaimal"     ? core::TurbulenceModel::kIecKaimal
                       : model == "von_karman" ? core::TurbulenceModel::kIecVonKarman
                                               : core::TurbulenceModel::kDryden;
    const std::string turbulence_class = t->choice("class", "B", {"A", "B", "C"});
    turbulence.iec_class = turbulence_class == "A" ? core::IecTurbulenceClass::kA
                           : turbulence_class == "B" ? core::IecTurbulenceClass::kB
                                                     : core::IecTurbulenceClass::kC;
    if (auto intensity = t->optional_real("intensity", 0.0, 1.0, true)) {
      if (t->has("class")) t->refuse("intensity", std::to_string(*intensity), "either class or intensity, not both");
      turbulence.iec_class = core::IecTurbulenceClass::kSpecifiedIntensity;
      turbulence.turbulence_intensity = *intensity;
    }
    turbulence.dryden_severity_index = static_cast<int>(t->integer("dryden_severity", turbulence.dryden_severity_index, 1, 7));
    turbulence.dryden_sigma_m_s = t->real("dryden_sigma_m_s", 0.0, 0.0, 30.0);
    turbulence.height_m = t->real("height_m", turbulence.height_m, 1.0, 20000.0);
    turbulence.longitudinal = t->boolean("longitudinal", turbulence.longitudinal);
    turbulence.vertical = t->boolean("vertical", turbulence.vertical);
    turbulence.seed = static_cast<std::uint64_t>(t->integer("seed", 1, 0, std::numeric_limits<std::int64_t>::max()));
    turbulence.cutoff_frequency_hz = t->real("cutoff_hz", turbulence.cutoff_frequency_hz, 0.0, 5.0, true);
    turbulence.grid_time_step_s = t->real("grid_step_s", turbulence.grid_time_step_s, 0.0, 1.0, true);
    turbulence.amplitudes = t->choice("amplitudes", "deterministic", {"deterministic", "random"}) == "random"
                                ? core::SpectralAmplitudes::kRandomGaussian
                                : core::SpectralAmplitudes::kDeterministic;
    t->finish();
  }
  if (auto shear = table->table("shear")) {
    const std::string profile = shear->choice("profile", "none", {"none", "power", "log"});
    wind.shear.profile = profile == "none" ? core::ShearProfile::kNone
                         : profile == "power" ? core::ShearProfile::kPowerLaw
                                              : core::ShearProfile::kLogLaw;
    wind.shear.power_law_exponent = shear->real("exponent", wind.shear.power_law_exponent, 0.0, 1.0);
    wind.shear.roughness_length_m = shear->real("roughness_m", wind.shear.roughness_length_m, 0.0, 10.0, true);
    wind.shear.reference_height_m = shear->real("reference_height_m", wind.shear.reference_height_m, 0.0, 20000.0, true);
    shear->finish();
  }
  table->finish();
  checked(root, "wind", [&] { wind.validate(); });
}

void read_controller(TableReader& root, core::ClosedLoopScenario& scenario) {
  auto table = root.table("controller");
  if (!table) return;
  core::SupervisorOptions& supervisor = scenario.supervisor;
  const std::string mode = table->choice(
      "mode", "adaptive", {"adaptive", "hold", "pid_altitude", "map_schedule", "slope_seeking", "extremum_seeking"});
  supervisor.mode = mode == "adaptive"           ? core::SupervisorMode::kAdaptive
                    : mode == "hold"             ? core::SupervisorMode::kHold
                    : mode == "pid_altitude"     ? core::SupervisorMode::kPidAltitude
                    : mode == "map_schedule"     ? core::SupervisorMode::kMapSchedule
                    : mode == "slope_seeking"    ? core::SupervisorMode::kSlopeSeeking
                                                 : core::SupervisorMode::kExtremumSeeking;
  scenario.pi_period_s = table->real("pi_period_s", scenario.pi_period_s, 0.001, 1.0);
  supervisor.estimator_period_s = table->real("estimator_period_s", supervisor.estimator_period_s, 0.0, 100.0, true);
  supervisor.hold_pitch_rad = table->real("hold_pitch_deg", supervisor.hold_pitch_rad / kDegree, 0.5, 40.0) * kDegree;
  supervisor.hold_until_s = table->real("hold_until_s", supervisor.hold_until_s, 0.0, kMaximumDurationS);
  supervisor.min_reference_rad = table->real("min_pitch_reference_deg", supervisor.min_reference_rad / kDegree, 0.5, 40.0) * kDegree;
  supervisor.max_reference_rad = table->real("max_pitch_reference_deg", supervisor.max_reference_rad / kDegree, 0.5, 40.0) * kDegree;
  if (!(supervisor.min_reference_rad < supervisor.max_reference_rad)) {
    table->refuse("max_pitch_reference_deg", std::to_string(supervisor.max_reference_rad / kDegree),
                  "a value above min_pitch_reference_deg = " + std::to_string(supervisor.min_reference_rad / kDegree));
  }
  if (auto pi = table->table("pi")) {
    core::BrakingGains& braking = scenario.braking;
    braking.law = pi->choice("law", "seed", {"seed", "command_sign"}) == "seed" ? core::BrakingLaw::kSeed
                                                                               : core::BrakingLaw::kCommandSign;
    braking.proportional_nm_per_rad = pi->real("kp2", braking.proportional_nm_per_rad, -1e6, 1e6);
    braking.integral_nm_per_rad_s = pi->real("ki2", braking.integral_nm_per_rad_s, -1e6, 1e6);
    braking.torque_min_nm = pi->real("torque_min_nm", braking.torque_min_nm, -1000.0, 0.0);
    braking.torque_max_nm = pi->real("torque_max_nm", braking.torque_max_nm, -1000.0, 0.0);
    pi->finish();
    checked(root, "controller.pi", [&] { core::validate(braking); });
  }
  if (auto adaptive = table->table("adaptive")) {
    core::AdaptiveGains& gains = supervisor.adaptive;
    gains.k1 = adaptive->real("k1", gains.k1, -10.0, 10.0);
    gains.k2 = adaptive->real("k2", gains.k2, -10.0, 10.0);
    gains.k3 = adaptive->real("k3", gains.k3, -10.0, 10.0);
    gains.e_amax = adaptive->real("e_amax", gains.e_amax, 0.0, 1e9);
    gains.e_bmax = adaptive->real("e_bmax", gains.e_bmax, 0.0, 1e9);
    gains.method = adaptive->choice("method", "closed_form", {"closed_form", "iterate"}) == "iterate"
                       ? core::EstimatorMethod::kIterate
                       : core::EstimatorMethod::kClosedForm;
    gains.inner_step_s = adaptive->real("inner_step_s", gains.inner_step_s, 0.0, 1e6, true);
    gains.max_inner_iterations = adaptive->integer("max_inner_iterations", gains.max_inner_iterations, 1, 100000000);
    gains.min_abs_pitch_rad = adaptive->real("min_pitch_deg", gains.min_abs_pitch_rad / kDegree, 0.0, 10.0, true) * kDegree;
    const std::string initial = adaptive->choice("initial", "fit", {"fit", "given"});
    scenario.fit_initial_estimate = initial == "fit";
    const auto a = adaptive->optional_real("a_hat", 0.0, 1e12, true);
    const auto b = adaptive->optional_real("b_hat", -1e12, 1e12);
    const auto c = adaptive->optional_real("c_hat", -1e12, 1e12);
    if (initial == "given") {
      if (!a || !b || !c) adaptive->refuse("initial", "\"given\"", "a_hat, b_hat and c_hat (beta in rad) with initial = \"given\"");
      supervisor.initial_estimate = {*a, *b, *c};
    } else if (a || b || c) {
      adaptive->refuse(a ? "a_hat" : (b ? "b_hat" : "c_hat"), "given", "initial = \"given\" to set the initial estimates");
    }
    adaptive->finish();
    checked(root, "controller.adaptive", [&] { core::validate(gains); });
  }
  if (auto tracking = table->table("tracking")) {
    core::TrackingOptions& t = supervisor.tracking;
    t.wind_time_constant_s = tracking->real("wind_time_constant_s", t.wind_time_constant_s, 0.1, 3600.0);
    t.max_reference_rate_rad_s =
        tracking->real("max_reference_rate_deg_s", t.max_reference_rate_rad_s / kDegree, 0.0, 1.0, true) * kDegree;
    t.mu_margin = tracking->real("mu_margin", t.mu_margin, 0.0, 0.1);
    t.tension_margin_n = tracking->real("tension_margin_n", t.tension_margin_n, 0.0, 1e5);
    t.authority_margin = tracking->real("authority_margin", t.authority_margin, 0.0, 0.99);
    t.authority_time_constant_s = tracking->real("authority_time_constant_s", t.authority_time_constant_s, 0.1, 3600.0);
    t.map_bias_rad = tracking->real("map_bias_deg", t.map_bias_rad / kDegree, -10.0, 10.0) * kDegree;
    t.dither_amplitude_rad = tracking->real("dither_amplitude_deg", t.dither_amplitude_rad / kDegree, 0.0, 3.0) * kDegree;
    t.dither_period_s = tracking->real("dither_period_s", t.dither_period_s, 5.0, 3600.0);
    t.gain_deg2_per_m_s = tracking->real("gain", t.gain_deg2_per_m_s, 0.0, 10.0, true);
    t.warmup_s = tracking->real("warmup_s", t.warmup_s, 0.0, 1e5);
    t.feedforward = tracking->choice("feedforward", "map", {"map", "none"}) == "none" ? core::SeekingFeedforward::kNone
                                                                                    : core::SeekingFeedforward::kMap;
    t.max_correction_rad = tracking->real("max_correction_deg", t.max_correction_rad / kDegree, 0.0, 10.0, true) * kDegree;
    t.max_correction_rate_rad_s =
        tracking->real("max_correction_rate_deg_s", t.max_correction_rate_rad_s / kDegree, 0.0, 1.0, true) * kDegree;
    t.wind_gate_m_s = tracking->real("wind_gate_m_s", t.wind_gate_m_s, 0.0, 10.0, true);
    t.window_s = tracking->real("window_s", t.window_s, 10.0, 1e5);
    t.response_time_s = tracking->real("response_time_s", t.response_time_s, 0.0, 600.0);
    t.max_step_rad = tracking->real("max_step_deg", t.max_step_rad / kDegree, 0.0, 10.0, true) * kDegree;
    t.phase_rad = tracking->real("phase_deg", t.phase_rad / kDegree, -90.0, 90.0) * kDegree;
    tracking->finish();
  }
  if (core::is_tracking_mode(supervisor.mode)) {
    checked(root, "controller.tracking", [&] { core::validate(supervisor.tracking, core::tracking_law(supervisor.mode)); });
  }
  if (auto pid = table->table("pid")) {
    core::PidAltitudeGains& gains = supervisor.pid;
    gains.proportional_rad_per_m = pid->real("kp_rad_per_m", gains.proportional_rad_per_m, -1.0, 1.0);
    gains.integral_rad_per_m_s = pid->real("ki_rad_per_m_s", gains.integral_rad_per_m_s, -1.0, 1.0);
    gains.derivative_rad_s_per_m = pid->real("kd_rad_s_per_m", gains.derivative_rad_s_per_m, -100.0, 100.0);
    gains.desired_altitude_m = pid->real("desired_altitude_m", gains.desired_altitude_m, 0.0, 1e5, true);
    pid->finish();
  }
  table->finish();
}

void read_integrator(TableReader& root, core::ClosedLoopScenario& scenario) {
  auto table = root.table("integrator");
  if (!table) return;
  const std::string method = table->choice("method", "rk4", {"rk4", "adaptive", "bdf"});
  const core::IntegratorMethod chosen = method == "rk4"        ? core::IntegratorMethod::kFixedStepRk4
                                        : method == "adaptive" ? core::IntegratorMethod::kAdaptiveRungeKutta
                                                               : core::IntegratorMethod::kBdf;
  core::IntegratorOptions options = core::default_integrator_options(chosen);
  options.fixed_step_s = table->real("step_s", 0.01, 0.0, 1.0, true);
  options.relative_tolerance = table->real("relative_tolerance", options.relative_tolerance, 0.0, 0.1, true);
  options.max_step_s = table->real("max_step_s", 0.0, 0.0, 100.0);
  options.use_verner = table->boolean("verner", false);
  options.max_steps_per_advance = table->integer("max_steps_per_advance", options.max_steps_per_advance, 1, 1000000000);
  table->finish();
  scenario.integrator = options;
}

}  // namespace

core::ClosedLoopScenario read_scenario(TableReader& root) {
  core::ClosedLoopScenario scenario;
  if (auto name = root.optional_text("name")) scenario.name = *name;
  scenario.duration_s = root.real("duration_s", scenario.duration_s, 0.0, kMaximumDurationS, true);
  scenario.fidelity = core::parse_model_fidelity(root.choice("fidelity", "full", {"full", "reduced"}));
  read_model(root, scenario);
  read_wind(root, scenario);
  read_controller(root, scenario);
  read_integrator(root, scenario);
  if (auto record = root.table("record")) {
    scenario.record_period_s = record->real("period_s", scenario.record_period_s, 0.0, 3600.0);
    record->finish();
  }
  if (auto metrics = root.table("metrics")) {
    core::MetricsOptions& m = scenario.metrics;
    m.tension_limit_n = metrics->real("tension_limit_n", m.tension_limit_n, 0.0, 1e7, true);
    m.advance_ratio_min = metrics->real("mu_min", m.advance_ratio_min, 0.0, 1.0);
    m.advance_ratio_max = metrics->real("mu_max", m.advance_ratio_max, 0.0, 2.0, true);
    m.advance_ratio_excursion_limit_s = metrics->real("mu_excursion_limit_s", m.advance_ratio_excursion_limit_s, 0.0, kInf);
    m.settle_fraction = metrics->real("settle_fraction", m.settle_fraction, 0.0, 1.0, true);
    m.pitch_lost_error_rad = metrics->real("pitch_lost_error_deg", m.pitch_lost_error_rad / kDegree, 0.0, 90.0, true) * kDegree;
    m.pitch_lost_time_s = metrics->real("pitch_lost_time_s", m.pitch_lost_time_s, 0.0, kMaximumDurationS, true);
    if (!(m.advance_ratio_min < m.advance_ratio_max)) {
      metrics->refuse("mu_max", std::to_string(m.advance_ratio_max), "a value above mu_min");
    }
    metrics->finish();
  }
  if (scenario.wind.turbulence.record_duration_s < scenario.duration_s) scenario.wind.turbulence.record_duration_s = scenario.duration_s;
  checked(root, "scenario", [&] { core::validate(scenario); });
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

core::ClosedLoopScenario load_scenario_file(const std::string& path) {
  const toml::table table = parse_toml_file(path);
  TableReader reader(table, "", path);
  core::ClosedLoopScenario scenario = read_scenario(reader);
  reader.finish();
  return scenario;
}

namespace {

// Splits "wind.speeds_m_s[1]" into {"wind", "speeds_m_s"} and index 1 (-1 without an index).
std::vector<std::string> split_key(const std::string& key, long& index) {
  index = -1;
  std::string path = key;
  const auto bracket = path.find('[');
  if (bracket != std::string::npos) {
    if (path.back() != ']') throw SpecError("malformed index");
    const std::string digits = path.substr(bracket + 1, path.size() - bracket - 2);
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9) {
      throw SpecError("malformed index '[" + digits + "]'");
    }
    index = std::stol(digits);
    path = path.substr(0, bracket);
  }
  std::vector<std::string> parts;
  std::stringstream stream(path);
  for (std::string part; std::getline(stream, part, '.');) {
    if (part.empty()) throw SpecError("empty path element");
    parts.push_back(part);
  }
  if (parts.empty()) throw SpecError("empty key");
  return parts;
}

}  // namespace

namespace {

// The table that holds the leaf of `parts` (every element but the last), created as needed.
toml::table& parent_table(toml::table& scenario, const std::vector<std::string>& parts) {
  toml::table* table = &scenario;
  for (std::size_t k = 0; k + 1 < parts.size(); ++k) {
    toml::node* next = table->get(parts[k]);
    if (next == nullptr) {
      table->insert_or_assign(parts[k], toml::table{});
      next = table->get(parts[k]);
    }
    if (!next->is_table()) throw SpecError("'" + parts[k] + "' is not a table");
    table = next->as_table();
  }
  return *table;
}

// The array `leaf` of `table` when element `index` of it exists. @throws SpecError otherwise.
toml::array& indexed_array(toml::table& table, const std::string& leaf, long index) {
  toml::array* array = table.get(leaf) != nullptr ? table.get(leaf)->as_array() : nullptr;
  if (array == nullptr) throw SpecError("the scenario has no array '" + leaf + "' to index");
  if (static_cast<std::size_t>(index) >= array->size()) {
    throw SpecError("index " + std::to_string(index) + " is beyond the " + std::to_string(array->size()) +
                    " elements of '" + leaf + "'");
  }
  return *array;
}

}  // namespace

void assign_scenario_value(toml::table& scenario, const std::string& key, double value) {
  long index = -1;
  const std::vector<std::string> parts = split_key(key, index);
  toml::table* table = &parent_table(scenario, parts);
  const std::string& leaf = parts.back();
  const bool integral = value == std::floor(value) && std::abs(value) < 9e15;
  if (index >= 0) {
    toml::array* array = &indexed_array(*table, leaf, index);
    array->replace(array->begin() + index, value);
    return;
  }
  const toml::node* existing = table->get(leaf);
  if (existing != nullptr && existing->is_integer() && integral) {
    table->insert_or_assign(leaf, static_cast<std::int64_t>(value));
  } else {
    table->insert_or_assign(leaf, value);
  }
}

void assign_scenario_value(toml::table& scenario, const std::string& key, const std::string& value) {
  long index = -1;
  const std::vector<std::string> parts = split_key(key, index);
  toml::table& table = parent_table(scenario, parts);
  const std::string& leaf = parts.back();
  if (index >= 0) {
    toml::array& array = indexed_array(table, leaf, index);
    array.replace(array.begin() + index, value);
    return;
  }
  table.insert_or_assign(leaf, value);
}

core::ClosedLoopScenario read_scenario_table(const toml::table& table, const std::string& source) {
  TableReader reader(table, "scenario", source);
  core::ClosedLoopScenario scenario = read_scenario(reader);
  reader.finish();
  return scenario;
}

toml::table embedded_scenario_table(TableReader& root) {
  const toml::node* scenario = root.node("scenario");
  if (scenario == nullptr) return {};
  if (!scenario->is_table()) root.refuse("scenario", describe(*scenario), "a table [scenario]");
  return *scenario->as_table();
}

}  // namespace autogyro::jobs
