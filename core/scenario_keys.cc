#include "core/scenario_keys.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "core/parameters.h"
#include "core/units.h"

namespace autogyro::core {
namespace {

using units::kDegree;
using S = ClosedLoopScenario;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMaxDuration = kMaximumScenarioDurationS;
constexpr std::int64_t kInt64Max = std::numeric_limits<std::int64_t>::max();

// Which schedule array an entry indexes.
enum class Array { kNone, kLevelSpeed, kLevelStart };

// One scenario key. kNumber: `real` is the field (SI; radians for degree keys), the range in user
// units. kInteger: integer_lower..integer_upper, set/get through functions (the fields have
// several integer types). kFlag: `flag`. kChoice: `choices` (null-terminated) and `choose`.
// `after` runs after a successful set (for the derived fields).
struct Entry {
  const char* name;
  const char* description;
  ScenarioKeyKind kind;
  double lower = 0, upper = 0;
  bool lower_open = false;
  bool degrees = false;
  Array array = Array::kNone;
  double& (*real)(S&) = nullptr;
  std::int64_t integer_lower = 0, integer_upper = 0;
  void (*set_integer)(S&, std::int64_t) = nullptr;
  std::int64_t (*get_integer)(const S&) = nullptr;
  bool& (*flag)(S&) = nullptr;
  const char* const* choices = nullptr;
  void (*choose)(S&, std::size_t) = nullptr;
  void (*after)(S&) = nullptr;
};

Entry number(const char* name, const char* description, double lower, double upper, bool lower_open, double& (*field)(S&),
             void (*after)(S&) = nullptr) {
  Entry entry{name, description, ScenarioKeyKind::kNumber};
  entry.lower = lower;
  entry.upper = upper;
  entry.lower_open = lower_open;
  entry.real = field;
  entry.after = after;
  return entry;
}

Entry degrees(const char* name, const char* description, double lower, double upper, bool lower_open, double& (*field)(S&)) {
  Entry entry = number(name, description, lower, upper, lower_open, field);
  entry.degrees = true;
  return entry;
}

Entry level_array(const char* name, const char* description, double upper, Array array) {
  Entry entry{name, description, ScenarioKeyKind::kNumber};
  entry.upper = upper;
  entry.array = array;
  return entry;
}

Entry integer(const char* name, const char* description, std::int64_t lower, std::int64_t upper,
              void (*set)(S&, std::int64_t), std::int64_t (*get)(const S&)) {
  Entry entry{name, description, ScenarioKeyKind::kInteger};
  entry.integer_lower = lower;
  entry.integer_upper = upper;
  entry.lower = static_cast<double>(lower);
  entry.upper = static_cast<double>(upper);
  entry.set_integer = set;
  entry.get_integer = get;
  return entry;
}

Entry flag(const char* name, const char* description, bool& (*field)(S&)) {
  Entry entry{name, description, ScenarioKeyKind::kFlag};
  entry.flag = field;
  return entry;
}

Entry choice(const char* name, const char* description, const char* const* choices, void (*choose)(S&, std::size_t)) {
  Entry entry{name, description, ScenarioKeyKind::kChoice};
  entry.choices = choices;
  entry.choose = choose;
  return entry;
}

constexpr const char* kFidelities[] = {"full", "reduced", nullptr};
constexpr const char* kRampShapes[] = {"cosine", "linear", nullptr};
constexpr const char* kTurbulenceModels[] = {"none", "kaimal", "von_karman", "dryden", nullptr};
constexpr const char* kTurbulenceClasses[] = {"A", "B", "C", nullptr};
constexpr const char* kAmplitudes[] = {"deterministic", "random", nullptr};
constexpr const char* kShearProfiles[] = {"none", "power", "log", nullptr};
constexpr const char* kMapTethers[] = {"flown", "without_air_load", nullptr};
constexpr const char* kModes[] = {"adaptive", "hold", "pid_altitude", "map_schedule", "slope_seeking", "extremum_seeking", nullptr};
constexpr const char* kBrakingLaws[] = {"seed", "command_sign", nullptr};
constexpr const char* kEstimatorMethods[] = {"closed_form", "iterate", nullptr};
constexpr const char* kInitialEstimates[] = {"fit", "given", nullptr};
constexpr const char* kFeedforwards[] = {"map", "none", nullptr};
constexpr const char* kIntegratorMethods[] = {"rk4", "adaptive", "bdf", nullptr};

// The table, in the order of examples/seed-paper.toml. Ranges as the TOML reader has always
// applied them.
const std::vector<Entry>& entries() {
  static const std::vector<Entry> table = {
      number("duration_s", "flight duration (also the turbulence record length)", 0, kMaxDuration, true,
             [](S& s) -> double& { return s.duration_s; },
             [](S& s) { s.wind.turbulence.record_duration_s = s.duration_s; }),
      choice("fidelity", "full model, or the rotor-averaged reduced-order model", kFidelities,
             [](S& s, std::size_t k) { s.fidelity = k == 0 ? ModelFidelity::kFull : ModelFidelity::kReduced; }),
      // [wind]
      level_array("wind.speeds_m_s[k]", "mean wind speed of level k at the reference height", 60, Array::kLevelSpeed),
      level_array("wind.change_times_s[k]", "time of the change to level k + 1 (the middle of its ramp)", kMaxDuration,
                  Array::kLevelStart),
      number("wind.ramp_s", "duration of each level change", 0, 10000, false,
             [](S& s) -> double& { return s.wind.schedule.ramp_duration_s; }),
      choice("wind.ramp_shape", "shape of each level change", kRampShapes,
             [](S& s, std::size_t k) { s.wind.schedule.ramp_shape = k == 1 ? RampShape::kLinear : RampShape::kCosine; }),
      // [wind.turbulence]
      choice("wind.turbulence.model", "turbulence spectrum", kTurbulenceModels,
             [](S& s, std::size_t k) {
               const TurbulenceModel models[] = {TurbulenceModel::kNone, TurbulenceModel::kIecKaimal,
                                                 TurbulenceModel::kIecVonKarman, TurbulenceModel::kDryden};
               s.wind.turbulence.model = models[k];
             }),
      choice("wind.turbulence.class", "IEC turbulence category (or give intensity)", kTurbulenceClasses,
             [](S& s, std::size_t k) {
               const IecTurbulenceClass classes[] = {IecTurbulenceClass::kA, IecTurbulenceClass::kB, IecTurbulenceClass::kC};
               s.wind.turbulence.iec_class = classes[k];
             }),
      number("wind.turbulence.intensity", "turbulence intensity sigma_1 / V (selects it instead of a class)", 0, 1, true,
             [](S& s) -> double& { return s.wind.turbulence.turbulence_intensity; },
             [](S& s) { s.wind.turbulence.iec_class = IecTurbulenceClass::kSpecifiedIntensity; }),
      integer("wind.turbulence.dryden_severity", "Dryden exceedance table row", 1, 7,
              [](S& s, std::int64_t v) { s.wind.turbulence.dryden_severity_index = static_cast<int>(v); },
              [](const S& s) -> std::int64_t { return s.wind.turbulence.dryden_severity_index; }),
      number("wind.turbulence.dryden_sigma_m_s", "Dryden sigma_u = sigma_w given (0: from the table)", 0, 30, false,
             [](S& s) -> double& { return s.wind.turbulence.dryden_sigma_m_s; }),
      number("wind.turbulence.height_m", "height the turbulence is evaluated at", 1, 20000, false,
             [](S& s) -> double& { return s.wind.turbulence.height_m; }),
      flag("wind.turbulence.longitudinal", "longitudinal component u'", [](S& s) -> bool& { return s.wind.turbulence.longitudinal; }),
      flag("wind.turbulence.vertical", "vertical component w'", [](S& s) -> bool& { return s.wind.turbulence.vertical; }),
      integer("wind.turbulence.seed", "seed of the turbulence series", 0, kInt64Max,
              [](S& s, std::int64_t v) { s.wind.turbulence.seed = static_cast<std::uint64_t>(v); },
              [](const S& s) -> std::int64_t { return static_cast<std::int64_t>(s.wind.turbulence.seed); }),
      number("wind.turbulence.cutoff_hz", "highest frequency of the series at the slowest level", 0, 5, true,
             [](S& s) -> double& { return s.wind.turbulence.cutoff_frequency_hz; }),
      number("wind.turbulence.grid_step_s", "time step of the precomputed series", 0, 1, true,
             [](S& s) -> double& { return s.wind.turbulence.grid_time_step_s; }),
      choice("wind.turbulence.amplitudes", "spectral amplitudes", kAmplitudes,
             [](S& s, std::size_t k) {
               s.wind.turbulence.amplitudes = k == 1 ? SpectralAmplitudes::kRandomGaussian : SpectralAmplitudes::kDeterministic;
             }),
      // [wind.shear]
      choice("wind.shear.profile", "vertical wind shear profile", kShearProfiles,
             [](S& s, std::size_t k) {
               const ShearProfile profiles[] = {ShearProfile::kNone, ShearProfile::kPowerLaw, ShearProfile::kLogLaw};
               s.wind.shear.profile = profiles[k];
             }),
      number("wind.shear.exponent", "power-law exponent alpha", 0, 1, false,
             [](S& s) -> double& { return s.wind.shear.power_law_exponent; }),
      number("wind.shear.roughness_m", "log-law roughness length z0", 0, 10, true,
             [](S& s) -> double& { return s.wind.shear.roughness_length_m; }),
      number("wind.shear.reference_height_m", "height the schedule's speeds refer to", 0, 20000, true,
             [](S& s) -> double& { return s.wind.shear.reference_height_m; }),
      // [controller]
      choice("controller.mode", "pitch supervisor law", kModes,
             [](S& s, std::size_t k) {
               const SupervisorMode modes[] = {SupervisorMode::kAdaptive,    SupervisorMode::kHold,
                                               SupervisorMode::kPidAltitude, SupervisorMode::kMapSchedule,
                                               SupervisorMode::kSlopeSeeking, SupervisorMode::kExtremumSeeking};
               s.supervisor.mode = modes[k];
             }),
      number("controller.pi_period_s", "period of the PI braking loop", 0.001, 1, false, [](S& s) -> double& { return s.pi_period_s; }),
      number("controller.estimator_period_s", "period of the estimator or tracking update", 0, 100, true,
             [](S& s) -> double& { return s.supervisor.estimator_period_s; }),
      degrees("controller.hold_pitch_deg", "pitch reference held until hold_until_s", 0.5, 40, false,
              [](S& s) -> double& { return s.supervisor.hold_pitch_rad; }),
      number("controller.hold_until_s", "end of the hold phase", 0, kMaxDuration, false,
             [](S& s) -> double& { return s.supervisor.hold_until_s; }),
      degrees("controller.min_pitch_reference_deg", "lower end of the safe pitch reference range", 0.5, 40, false,
              [](S& s) -> double& { return s.supervisor.min_reference_rad; }),
      degrees("controller.max_pitch_reference_deg", "upper end of the safe pitch reference range", 0.5, 40, false,
              [](S& s) -> double& { return s.supervisor.max_reference_rad; }),
      // [controller.pi]
      choice("controller.pi.law", "braking law", kBrakingLaws,
             [](S& s, std::size_t k) { s.braking.law = k == 0 ? BrakingLaw::kSeed : BrakingLaw::kCommandSign; }),
      number("controller.pi.kp2", "PI proportional gain", -1e6, 1e6, false, [](S& s) -> double& { return s.braking.proportional_nm_per_rad; }),
      number("controller.pi.ki2", "PI integral gain", -1e6, 1e6, false, [](S& s) -> double& { return s.braking.integral_nm_per_rad_s; }),
      number("controller.pi.torque_min_n_m", "lower brake torque bound", -1000, 0, false,
             [](S& s) -> double& { return s.braking.torque_min_nm; }),
      number("controller.pi.torque_max_n_m", "upper brake torque bound", -1000, 0, false,
             [](S& s) -> double& { return s.braking.torque_max_nm; }),
      // [controller.adaptive]
      number("controller.adaptive.k1", "estimator gain k1", -10, 10, false, [](S& s) -> double& { return s.supervisor.adaptive.k1; }),
      number("controller.adaptive.k2", "estimator gain k2", -10, 10, false, [](S& s) -> double& { return s.supervisor.adaptive.k2; }),
      number("controller.adaptive.k3", "estimator gain k3", -10, 10, false, [](S& s) -> double& { return s.supervisor.adaptive.k3; }),
      number("controller.adaptive.e_amax", "bound on the a estimate's error", 0, 1e9, false,
             [](S& s) -> double& { return s.supervisor.adaptive.e_amax; }),
      number("controller.adaptive.e_bmax", "bound on the b estimate's error", 0, 1e9, false,
             [](S& s) -> double& { return s.supervisor.adaptive.e_bmax; }),
      choice("controller.adaptive.method", "estimator update", kEstimatorMethods,
             [](S& s, std::size_t k) {
               s.supervisor.adaptive.method = k == 1 ? EstimatorMethod::kIterate : EstimatorMethod::kClosedForm;
             }),
      number("controller.adaptive.inner_step_s", "inner Euler step of the iterate method", 0, 1e6, true,
             [](S& s) -> double& { return s.supervisor.adaptive.inner_step_s; }),
      integer("controller.adaptive.max_inner_iterations", "iteration bound of the iterate method", 1, 100000000,
              [](S& s, std::int64_t v) { s.supervisor.adaptive.max_inner_iterations = static_cast<long>(v); },
              [](const S& s) -> std::int64_t { return s.supervisor.adaptive.max_inner_iterations; }),
      degrees("controller.adaptive.min_pitch_deg", "smallest |pitch| the estimator divides by", 0, 10, true,
              [](S& s) -> double& { return s.supervisor.adaptive.min_abs_pitch_rad; }),
      choice("controller.adaptive.initial", "initial estimate: fitted, or given by a_hat, b_hat, c_hat", kInitialEstimates,
             [](S& s, std::size_t k) { s.fit_initial_estimate = k == 0; }),
      number("controller.adaptive.a_hat", "given initial estimate a [m/rad^2]", 0, 1e12, true,
             [](S& s) -> double& { return s.supervisor.initial_estimate.a; }),
      number("controller.adaptive.b_hat", "given initial estimate b [m/rad]", -1e12, 1e12, false,
             [](S& s) -> double& { return s.supervisor.initial_estimate.b; }),
      number("controller.adaptive.c_hat", "given initial estimate c [m]", -1e12, 1e12, false,
             [](S& s) -> double& { return s.supervisor.initial_estimate.c; }),
      // [controller.tracking]
      number("controller.tracking.wind_time_constant_s", "time constant of the mean-wind filter", 0.1, 3600, false,
             [](S& s) -> double& { return s.supervisor.tracking.wind_time_constant_s; }),
      degrees("controller.tracking.max_reference_rate_deg_s", "rate limit of the pitch reference", 0, 1, true,
              [](S& s) -> double& { return s.supervisor.tracking.max_reference_rate_rad_s; }),
      number("controller.tracking.mu_margin", "advance-ratio margin above mu_min", 0, 0.1, false,
             [](S& s) -> double& { return s.supervisor.tracking.mu_margin; }),
      number("controller.tracking.tension_margin_n", "tension margin below the limit", 0, 1e5, false,
             [](S& s) -> double& { return s.supervisor.tracking.tension_margin_n; }),
      number("controller.tracking.authority_margin", "brake authority margin", 0, 0.99, false,
             [](S& s) -> double& { return s.supervisor.tracking.authority_margin; }),
      number("controller.tracking.authority_time_constant_s", "time constant of the authority filter", 0.1, 3600, false,
             [](S& s) -> double& { return s.supervisor.tracking.authority_time_constant_s; }),
      degrees("controller.tracking.map_bias_deg", "bias added to the map's pitch", -10, 10, false,
              [](S& s) -> double& { return s.supervisor.tracking.map_bias_rad; }),
      choice("controller.tracking.map_tether",
             "the tether the tracking map is built with: the flown one, or the same without its air load (a map error)",
             kMapTethers, [](S& s, std::size_t k) { s.supervisor.tracking.map_without_tether_air_load = k == 1; }),
      degrees("controller.tracking.dither_amplitude_deg", "extremum seeking dither amplitude", 0, 3, false,
              [](S& s) -> double& { return s.supervisor.tracking.dither_amplitude_rad; }),
      number("controller.tracking.dither_period_s", "extremum seeking dither period", 5, 3600, false,
             [](S& s) -> double& { return s.supervisor.tracking.dither_period_s; }),
      number("controller.tracking.gain", "seeking gain [deg^2 per m/s]", 0, 10, true,
             [](S& s) -> double& { return s.supervisor.tracking.gain_deg2_per_m_s; }),
      number("controller.tracking.warmup_s", "time before seeking starts", 0, 1e5, false,
             [](S& s) -> double& { return s.supervisor.tracking.warmup_s; }),
      choice("controller.tracking.feedforward", "seeking feedforward", kFeedforwards,
             [](S& s, std::size_t k) {
               s.supervisor.tracking.feedforward = k == 1 ? SeekingFeedforward::kNone : SeekingFeedforward::kMap;
             }),
      degrees("controller.tracking.max_correction_deg", "bound on the seeking correction", 0, 10, true,
              [](S& s) -> double& { return s.supervisor.tracking.max_correction_rad; }),
      degrees("controller.tracking.max_correction_rate_deg_s", "rate limit of the seeking correction", 0, 1, true,
              [](S& s) -> double& { return s.supervisor.tracking.max_correction_rate_rad_s; }),
      number("controller.tracking.wind_gate_m_s", "wind change that pauses seeking", 0, 10, true,
             [](S& s) -> double& { return s.supervisor.tracking.wind_gate_m_s; }),
      number("controller.tracking.window_s", "slope seeking fit window", 10, 1e5, false,
             [](S& s) -> double& { return s.supervisor.tracking.window_s; }),
      number("controller.tracking.response_time_s", "slope seeking response time", 0, 600, false,
             [](S& s) -> double& { return s.supervisor.tracking.response_time_s; }),
      degrees("controller.tracking.max_step_deg", "largest seeking step", 0, 10, true,
              [](S& s) -> double& { return s.supervisor.tracking.max_step_rad; }),
      degrees("controller.tracking.phase_deg", "demodulation phase of extremum seeking", -90, 90, false,
              [](S& s) -> double& { return s.supervisor.tracking.phase_rad; }),
      // [controller.pid]
      number("controller.pid.kp_rad_per_m", "altitude PID proportional gain", -1, 1, false,
             [](S& s) -> double& { return s.supervisor.pid.proportional_rad_per_m; }),
      number("controller.pid.ki_rad_per_m_s", "altitude PID integral gain", -1, 1, false,
             [](S& s) -> double& { return s.supervisor.pid.integral_rad_per_m_s; }),
      number("controller.pid.kd_rad_s_per_m", "altitude PID derivative gain", -100, 100, false,
             [](S& s) -> double& { return s.supervisor.pid.derivative_rad_s_per_m; }),
      number("controller.pid.desired_altitude_m", "altitude PID set point", 0, 1e5, true,
             [](S& s) -> double& { return s.supervisor.pid.desired_altitude_m; }),
      // [integrator]
      choice("integrator.method", "integration method", kIntegratorMethods,
             [](S& s, std::size_t k) {
               const IntegratorMethod methods[] = {IntegratorMethod::kFixedStepRk4, IntegratorMethod::kAdaptiveRungeKutta,
                                                   IntegratorMethod::kBdf};
               s.integrator.method = methods[k];
             }),
      number("integrator.step_s", "fixed step of rk4", 0, 1, true, [](S& s) -> double& { return s.integrator.fixed_step_s; }),
      number("integrator.relative_tolerance", "relative tolerance of adaptive and bdf", 0, 0.1, true,
             [](S& s) -> double& { return s.integrator.relative_tolerance; }),
      number("integrator.max_step_s", "largest step of adaptive and bdf (0: no limit)", 0, 100, false,
             [](S& s) -> double& { return s.integrator.max_step_s; }),
      flag("integrator.verner", "Verner 6(5) instead of Dormand-Prince 5(4)", [](S& s) -> bool& { return s.integrator.use_verner; }),
      integer("integrator.max_steps_per_advance", "step bound between two stop times", 1, 1000000000,
              [](S& s, std::int64_t v) { s.integrator.max_steps_per_advance = static_cast<long>(v); },
              [](const S& s) -> std::int64_t { return s.integrator.max_steps_per_advance; }),
      // [record]
      number("record.period_s", "period of the recorded samples (0: none)", 0, 3600, false,
             [](S& s) -> double& { return s.record_period_s; }),
      // [metrics]
      number("metrics.tension_limit_n", "tether tension limit", 0, 1e7, true, [](S& s) -> double& { return s.metrics.tension_limit_n; }),
      number("metrics.mu_min", "lowest valid advance ratio", 0, 1, false, [](S& s) -> double& { return s.metrics.advance_ratio_min; }),
      number("metrics.mu_max", "highest valid advance ratio", 0, 2, true, [](S& s) -> double& { return s.metrics.advance_ratio_max; }),
      number("metrics.mu_excursion_limit_s", "longest advance-ratio excursion before a run fails", 0, kInf, false,
             [](S& s) -> double& { return s.metrics.advance_ratio_excursion_limit_s; }),
      number("metrics.settle_fraction", "last part of each level the averages use", 0, 1, true,
             [](S& s) -> double& { return s.metrics.settle_fraction; }),
      degrees("metrics.pitch_lost_error_deg", "pitch error that counts as control lost", 0, 90, true,
              [](S& s) -> double& { return s.metrics.pitch_lost_error_rad; }),
      number("metrics.pitch_lost_time_s", "time beyond that error before a run fails", 0, kMaxDuration, true,
             [](S& s) -> double& { return s.metrics.pitch_lost_time_s; }),
  };
  return table;
}

// As the TOML reader writes numbers in messages.
std::string number_text(double value) {
  std::ostringstream out;
  out.precision(12);
  out << value;
  return out.str();
}

// Appended piece by piece: GCC 12 at -O3 warns (-Wrestrict, a false positive) on
// "literal" + std::string(...), and CI builds with -Werror.
std::string choices_text(const char* const* choices) {
  std::string list = "one of ";
  for (const char* const* choice = choices; *choice != nullptr; ++choice) {
    if (choice != choices) list += ", ";
    list += '"';
    list += *choice;
    list += '"';
  }
  return list;
}

std::string allowed_text(const Entry& entry) {
  switch (entry.kind) {
    case ScenarioKeyKind::kNumber:
      return std::string("a number in ") + (entry.lower_open ? "(" : "[") + number_text(entry.lower) + ", " +
             (std::isinf(entry.upper) ? std::string("inf)") : number_text(entry.upper) + "]");
    case ScenarioKeyKind::kInteger:
      return "a whole number in [" + std::to_string(entry.integer_lower) + ", " + std::to_string(entry.integer_upper) + "]";
    case ScenarioKeyKind::kFlag: return "true or false";
    case ScenarioKeyKind::kChoice: return choices_text(entry.choices);
  }
  return "";
}

[[noreturn]] void refuse(const std::string& key, const std::string& value, const std::string& allowed) {
  throw ScenarioKeyError(ScenarioKeyError::Reason::kNotAllowed, key, value, allowed,
                         key + " = " + value + " is not allowed: expected " + allowed);
}

[[noreturn]] void bad_key(ScenarioKeyError::Reason reason, const std::string& key, const std::string& why) {
  throw ScenarioKeyError(reason, key, "", "", why);
}

bool is_model_key(const std::string& key) { return key.rfind("model.", 0) == 0; }

// The entry of a key and its index (-1 without one). @throws ScenarioKeyError.
struct Found {
  const Entry* entry;
  long index;
};
// The dotted path of a key without its index, which goes to `index` (-1 without one).
// @throws ScenarioKeyError (kBadKey) for an empty key, an empty path element or a malformed index.
std::string parse_key(const std::string& key, long& index) {
  if (key.empty()) bad_key(ScenarioKeyError::Reason::kBadKey, key, "empty key");
  std::string path = key;
  index = -1;
  const auto bracket = path.find('[');
  if (bracket != std::string::npos) {
    if (path.back() != ']') bad_key(ScenarioKeyError::Reason::kBadKey, key, "malformed index in '" + key + "'");
    const std::string digits = path.substr(bracket + 1, path.size() - bracket - 2);
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 9) {
      bad_key(ScenarioKeyError::Reason::kBadKey, key, "malformed index '[" + digits + "]'");
    }
    index = std::stol(digits);
    path = path.substr(0, bracket);
  }
  std::size_t start = 0;
  for (;;) {
    const std::size_t dot = path.find('.', start);
    const std::size_t end = dot == std::string::npos ? path.size() : dot;
    if (end == start) bad_key(ScenarioKeyError::Reason::kBadKey, key, "empty path element in '" + key + "'");
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return path;
}

// The parameter name of a model.* key. @throws ScenarioKeyError for a malformed or indexed key.
std::string_view parameter_name(const std::string& key) {
  long index = -1;
  parse_key(key, index);
  if (index >= 0) bad_key(ScenarioKeyError::Reason::kBadKey, key, "'" + key + "': model parameters are not arrays");
  return std::string_view(key).substr(6);
}

Found find(const std::string& given) {
  const std::string key = renamed_scenario_key(given).value_or(given);
  long index = -1;
  const std::string path = parse_key(key, index);
  if (is_model_key(key)) {
    bad_key(ScenarioKeyError::Reason::kBadKey, key, "'" + key + "' is a model parameter (see parameter_catalogue())");
  }
  for (const Entry& entry : entries()) {
    const std::string_view name(entry.name);
    if (entry.array == Array::kNone) {
      if (name == path) {
        if (index >= 0) bad_key(ScenarioKeyError::Reason::kBadKey, key, "'" + path + "' is not an array");
        return {&entry, index};
      }
    } else if (name.substr(0, name.size() - 3) == path) {
      if (index < 0) bad_key(ScenarioKeyError::Reason::kBadKey, key, "'" + path + "' needs an index, e.g. " + path + "[0]");
      return {&entry, index};
    }
  }
  const std::optional<std::string> near = nearest_scenario_key(key);
  bad_key(ScenarioKeyError::Reason::kUnknownKey, key,
          "unknown scenario key '" + key + "'" + (near ? "; did you mean '" + *near + "'?" : std::string()));
}

// Optimal string alignment distance: Levenshtein with swaps of adjacent characters.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[a.size()][b.size()];
}

bool in_range(const Entry& entry, double value) {
  return ScenarioKeyRange{entry.lower, entry.upper, entry.lower_open}.contains(value);
}

// The level field an array key addresses. @throws ScenarioKeyError past the schedule's levels.
double& level_field(S& scenario, const std::string& key, const Entry& entry, long index) {
  std::vector<WindLevel>& levels = scenario.wind.schedule.levels;
  const std::size_t count = entry.array == Array::kLevelSpeed ? levels.size() : (levels.empty() ? 0 : levels.size() - 1);
  if (static_cast<std::size_t>(index) >= count) {
    const std::string leaf = entry.array == Array::kLevelSpeed ? "speeds_m_s" : "change_times_s";
    bad_key(ScenarioKeyError::Reason::kBadKey, key,
            "index " + std::to_string(index) + " is beyond the " + std::to_string(count) + " elements of '" + leaf + "'");
  }
  return entry.array == Array::kLevelSpeed ? levels[static_cast<std::size_t>(index)].speed_m_s
                                           : levels[static_cast<std::size_t>(index) + 1].start_s;
}

double& number_field(S& scenario, const std::string& key, const Found& found) {
  return found.entry->array == Array::kNone ? found.entry->real(scenario) : level_field(scenario, key, *found.entry, found.index);
}

// A whole number a double holds exactly as an int64, or refuses.
std::int64_t whole(const std::string& key, const Entry& entry, double value) {
  if (!std::isfinite(value) || value != std::floor(value) || std::abs(value) >= 9007199254740992.0) {
    refuse(key, number_text(value), allowed_text(entry));
  }
  return static_cast<std::int64_t>(value);
}

}  // namespace

ScenarioKeyError::ScenarioKeyError(Reason reason, std::string key, std::string value, std::string allowed, const std::string& what)
    : std::invalid_argument(what), reason_(reason), key_(std::move(key)), value_(std::move(value)), allowed_(std::move(allowed)) {}

const std::vector<ScenarioKeyInfo>& scenario_key_catalogue() {
  static const std::vector<ScenarioKeyInfo> catalogue = [] {
    std::vector<ScenarioKeyInfo> list;
    for (const Entry& entry : entries()) {
      list.push_back({entry.name, entry.description, entry.kind, allowed_text(entry),
                      {entry.lower, entry.upper, entry.lower_open}, entry.degrees});
    }
    return list;
  }();
  return catalogue;
}

const ScenarioKeyInfo& scenario_key_info(const std::string& key) {
  const Found found = find(key);
  return scenario_key_catalogue()[static_cast<std::size_t>(found.entry - entries().data())];
}

void check_scenario_value(const std::string& key, double value) {
  const Found found = find(key);
  const Entry& entry = *found.entry;
  switch (entry.kind) {
    case ScenarioKeyKind::kNumber:
      if (!in_range(entry, value)) refuse(key, number_text(value), allowed_text(entry));
      return;
    case ScenarioKeyKind::kInteger: {
      const std::int64_t integral = whole(key, entry, value);
      if (integral < entry.integer_lower || integral > entry.integer_upper) refuse(key, number_text(value), allowed_text(entry));
      return;
    }
    default: refuse(key, number_text(value), allowed_text(entry));
  }
}

void set_scenario_value(ClosedLoopScenario& scenario, const std::string& key, double value) {
  if (is_model_key(key)) {
    set_parameter(scenario.parameters, parameter_name(key), value);
    return;
  }
  const Found found = find(key);
  const Entry& entry = *found.entry;
  if (entry.kind == ScenarioKeyKind::kInteger) {
    set_scenario_integer(scenario, key, whole(key, entry, value));
    return;
  }
  if (entry.kind != ScenarioKeyKind::kNumber || !in_range(entry, value)) refuse(key, number_text(value), allowed_text(entry));
  number_field(scenario, key, found) = entry.degrees ? value * kDegree : value;
  if (entry.after != nullptr) entry.after(scenario);
}

void set_scenario_integer(ClosedLoopScenario& scenario, const std::string& key, std::int64_t value) {
  if (is_model_key(key)) {
    set_scenario_value(scenario, key, static_cast<double>(value));
    return;
  }
  const Found found = find(key);
  const Entry& entry = *found.entry;
  if (entry.kind == ScenarioKeyKind::kNumber) {
    set_scenario_value(scenario, key, static_cast<double>(value));
    return;
  }
  if (entry.kind != ScenarioKeyKind::kInteger || value < entry.integer_lower || value > entry.integer_upper) {
    refuse(key, std::to_string(value), allowed_text(entry));
  }
  entry.set_integer(scenario, value);
  if (entry.after != nullptr) entry.after(scenario);
}

void set_scenario_flag(ClosedLoopScenario& scenario, const std::string& key, bool value) {
  const std::string text = value ? "true" : "false";
  if (is_model_key(key)) {
    set_parameter(scenario.parameters, parameter_name(key), text);
    return;
  }
  const Found found = find(key);
  if (found.entry->kind != ScenarioKeyKind::kFlag) refuse(key, text, allowed_text(*found.entry));
  found.entry->flag(scenario) = value;
}

void set_scenario_choice(ClosedLoopScenario& scenario, const std::string& key, const std::string& value) {
  if (is_model_key(key)) {
    set_parameter(scenario.parameters, parameter_name(key), value);
    return;
  }
  const Found found = find(key);
  const Entry& entry = *found.entry;
  if (entry.kind == ScenarioKeyKind::kChoice) {
    for (std::size_t k = 0; entry.choices[k] != nullptr; ++k) {
      if (value == entry.choices[k]) {
        entry.choose(scenario, k);
        return;
      }
    }
  }
  refuse(key, "\"" + value + "\"", allowed_text(entry));
}

double get_scenario_value(const ClosedLoopScenario& scenario, const std::string& key) {
  if (is_model_key(key)) return get_parameter(scenario.parameters, parameter_name(key));
  const Found found = find(key);
  const Entry& entry = *found.entry;
  S& mutable_scenario = const_cast<S&>(scenario);  // the accessors are shared with the setters; nothing is written
  switch (entry.kind) {
    case ScenarioKeyKind::kNumber: {
      const double value = number_field(mutable_scenario, key, found);
      return entry.degrees ? value / kDegree : value;
    }
    case ScenarioKeyKind::kInteger: return static_cast<double>(entry.get_integer(scenario));
    default: bad_key(ScenarioKeyError::Reason::kBadKey, key, "'" + key + "' is not a numeric key");
  }
}

void round_trip_user_units(ClosedLoopScenario& scenario, const std::string& key) {
  const Found found = find(key);
  const Entry& entry = *found.entry;
  if (entry.kind != ScenarioKeyKind::kNumber || !entry.degrees) return;
  double& field = number_field(scenario, key, found);
  field = field / kDegree * kDegree;
}

void check_scenario(const ClosedLoopScenario& scenario) {
  validate(scenario);
  validate(scenario.supervisor.adaptive);
  if (!(scenario.metrics.advance_ratio_min < scenario.metrics.advance_ratio_max)) {
    throw std::invalid_argument("metrics.mu_max = " + number_text(scenario.metrics.advance_ratio_max) +
                                " is not allowed: expected a value above mu_min = " +
                                number_text(scenario.metrics.advance_ratio_min));
  }
}

std::optional<std::string> renamed_scenario_key(const std::string& key) {
  static const std::pair<const char*, const char*> kRenamed[] = {
      {"controller.pi.torque_min_nm", "controller.pi.torque_min_n_m"},
      {"controller.pi.torque_max_nm", "controller.pi.torque_max_n_m"},
  };
  for (const auto& [old_key, new_key] : kRenamed) {
    if (key == old_key) return std::string(new_key);
  }
  return std::nullopt;
}

std::optional<std::string> nearest_name(const std::string& name, const std::vector<std::string>& candidates) {
  std::optional<std::string> best;
  std::size_t best_distance = std::max<std::size_t>(1, name.size() / 3) + 1;
  for (const std::string& candidate : candidates) {
    if (candidate == name) return std::nullopt;
    const std::size_t distance = edit_distance(name, candidate);
    if (distance < best_distance && distance < name.size() && distance < candidate.size()) {
      best = candidate;
      best_distance = distance;
    }
  }
  return best;
}

std::optional<std::string> nearest_scenario_key(const std::string& key) {
  std::vector<std::string> names;
  for (const Entry& entry : entries()) {
    const std::string name(entry.name);
    names.push_back(entry.array == Array::kNone ? name : name.substr(0, name.size() - 3));
  }
  for (const ParameterInfo& parameter : parameter_catalogue()) names.push_back("model." + parameter.name);
  return nearest_name(key.substr(0, key.find('[')), names);
}

}  // namespace autogyro::core
