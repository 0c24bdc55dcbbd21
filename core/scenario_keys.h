// The typed registry of scenario keys: every value a person sets in a scenario (a scenario file, a
// job's [scenario], a sampled [[vary]] value, a campaign's decision variable) by its dotted key as
// written in TOML, e.g. "controller.hold_pitch_deg", "controller.adaptive.k1",
// "wind.speeds_m_s[1]", "wind.turbulence.intensity", "integrator.verner", "controller.mode".
// "model.<name>" keys are the parameters of core/parameters.h and are set through it.
//
// One table (scenario_keys.cc) holds, for each key, its user name with the unit suffix, a one-line
// description, the allowed range or set and the member it sets; ranges, messages and the readers'
// knowledge of which keys exist all come from it. Degrees appear only at this edge: *_deg keys
// take degrees and store radians (value * units::kDegree).
//
// Contract: set_scenario_*() check the value against the key's range (a number must be finite;
// each end open or closed as listed in scenario_key_catalogue()) and set one field (a few keys
// set a derived field too: duration_s also sets the turbulence record length, and
// wind.turbulence.intensity selects the "specified intensity" class). They do not run cross-checks
// between keys (min below max, increasing level times, ...): call check_scenario() once after the
// last set. Array keys ("wind.speeds_m_s[k]", "wind.change_times_s[k]", the time of level k + 1)
// address existing levels of the mean-wind schedule; they do not add levels.
//
// Errors: ScenarioKeyError, whose what() reads "<key> = <value> is not allowed: expected
// <allowed>" (the wording of the TOML reader) for a value out of range, or names an unknown or
// malformed key. model.* keys throw core::ParameterError as set_parameter() does.
//
// Thread safety: the registry is immutable; every function is thread-safe on distinct scenarios.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "core/closed_loop.h"

namespace autogyro::core {

// The longest scenario a service accepts [s] (the upper end of duration_s).
inline constexpr double kMaximumScenarioDurationS = 200000.0;

// How a key's value is written.
enum class ScenarioKeyKind {
  kNumber,   // a real (integers accepted); *_deg keys in degrees
  kInteger,  // a whole number
  kFlag,     // true or false
  kChoice,   // one of a set of names
};

class ScenarioKeyError : public std::invalid_argument {
 public:
  enum class Reason {
    kNotAllowed,  // a known key with a value outside its range or set
    kUnknownKey,  // no such key
    kBadKey,      // a malformed key, or an index past the schedule's levels
  };
  ScenarioKeyError(Reason reason, std::string key, std::string value, std::string allowed, const std::string& what);
  Reason reason() const { return reason_; }
  const std::string& key() const { return key_; }          // as given
  const std::string& value() const { return value_; }      // as a person writes it ("3", "\"hold\"")
  const std::string& allowed() const { return allowed_; }  // e.g. "a number in [0.5, 40]"

 private:
  Reason reason_;
  std::string key_, value_, allowed_;
};

// A numeric key's range in its user unit (degrees for *_deg). The upper end is closed unless it is
// infinite.
struct ScenarioKeyRange {
  double lower = 0.0;
  double upper = 0.0;
  bool lower_open = false;
  // Whether a finite value lies in the range (the check of set_scenario_value()).
  bool contains(double value) const {
    return std::isfinite(value) && (lower_open ? value > lower : value >= lower) && value <= upper;
  }
};

struct ScenarioKeyInfo {
  std::string name;         // dotted, with unit suffix; arrays as "wind.speeds_m_s[k]"
  std::string description;  // one line
  ScenarioKeyKind kind = ScenarioKeyKind::kNumber;
  std::string allowed;      // e.g. "a number in (0, 1]", "a whole number in [1, 7]", "one of \"A\", \"B\""
  ScenarioKeyRange range;   // kNumber and kInteger
  bool degrees = false;     // kNumber: the user value is in degrees
};

// Every key except model.* (see parameter_catalogue()), in the order of examples/seed-paper.toml.
const std::vector<ScenarioKeyInfo>& scenario_key_catalogue();

// The entry of a key ("wind.speeds_m_s[3]" finds "wind.speeds_m_s[k]").
// @throws ScenarioKeyError (kUnknownKey, kBadKey) for a model.* key or one not in the catalogue.
const ScenarioKeyInfo& scenario_key_info(const std::string& key);

// Setters by kind; set_scenario_value() also sets integer keys from a whole number.
// @throws ScenarioKeyError (or ParameterError for model.*) as described above.
void set_scenario_value(ClosedLoopScenario& scenario, const std::string& key, double value);
void set_scenario_integer(ClosedLoopScenario& scenario, const std::string& key, std::int64_t value);
void set_scenario_flag(ClosedLoopScenario& scenario, const std::string& key, bool value);
void set_scenario_choice(ClosedLoopScenario& scenario, const std::string& key, const std::string& value);

// The range check of set_scenario_value() alone, without setting anything.
// @throws ScenarioKeyError as set_scenario_value().
void check_scenario_value(const std::string& key, double value);

// The value of a numeric key in its user unit (degrees for *_deg). @throws ScenarioKeyError.
double get_scenario_value(const ClosedLoopScenario& scenario, const std::string& key);

// Sets a *_deg key to its value written in degrees and read back (radians / kDegree * kDegree),
// unchecked; other keys are unchanged. The TOML reader applies it to the degree keys absent from a
// table it reads, as it always has, so that a scenario's bits do not depend on which defaults were
// written out. @throws ScenarioKeyError for an unknown key.
void round_trip_user_units(ClosedLoopScenario& scenario, const std::string& key);

// The current spelling of a deprecated scenario key ("controller.pi.torque_min_nm" ->
// "controller.pi.torque_min_n_m": "_nm" read as nanometres; issue 14), or nullopt for any other
// key. The setters and scenario_key_info() accept a deprecated key as its current one; the TOML
// readers accept it too and warn once per use.
std::optional<std::string> renamed_scenario_key(const std::string& key);

// For "did you mean": the candidate nearest to `name` by edit distance (insertions, deletions,
// substitutions and swaps of adjacent characters, each 1), if it is near enough to be a likely
// typo: at most max(1, length / 3) edits (and fewer than the length of either). Ties go to the
// first candidate listed. nullopt when nothing is near or `name` is itself a candidate.
std::optional<std::string> nearest_name(const std::string& name, const std::vector<std::string>& candidates);

// nearest_name() over every scenario key (array keys as "wind.speeds_m_s") and model.* parameter.
std::optional<std::string> nearest_scenario_key(const std::string& key);

// Every check that holds between keys after they are set: validate(scenario), the adaptive gains
// in any controller mode, and metrics.mu_min < metrics.mu_max.
// @throws std::invalid_argument naming the field.
void check_scenario(const ClosedLoopScenario& scenario);

}  // namespace autogyro::core
