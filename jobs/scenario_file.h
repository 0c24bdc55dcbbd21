// Scenario files (TOML): the closed loop of core/closed_loop.h as a person writes it, in degrees
// where angles are concerned. Every key is optional with the seed's defaults; unknown keys and
// out-of-range values are refused with the key path, the value and what is allowed. Job specs
// embed the same format as their [scenario] table. examples/seed-paper.toml shows every key.
#pragma once

#include <cstddef>
#include <string>

#include "core/closed_loop.h"
#include "jobs/toml_reader.h"

namespace autogyro::jobs {

// Limits that protect a service from runaway specs.
constexpr double kMaximumDurationS = 200000.0;

// Reads a scenario from a table (the root of a scenario file or a job's [scenario]).
// @throws SpecError
core::ClosedLoopScenario read_scenario(TableReader& reader);

// Reads a scenario file. @throws SpecError (also for a file that is missing or not TOML).
core::ClosedLoopScenario load_scenario_file(const std::string& path);

// Reads a scenario table held apart from its file (a job's or campaign's [scenario], after values
// were written into it); every key is checked as in a scenario file. @throws SpecError.
core::ClosedLoopScenario read_scenario_table(const toml::table& table, const std::string& source);

// The optional [scenario] table of a job or campaign spec's root (empty when absent).
// @throws SpecError when `scenario` is not a table.
toml::table embedded_scenario_table(TableReader& root);

// Writes `value` at a dotted scenario key, e.g. "controller.k1" or "wind.speeds_m_s[1]", creating
// tables as needed; an existing integer node stays an integer when the value is whole. The value
// is not checked here: read_scenario_table() checks it as a hand-written one.
// @throws SpecError for a malformed key, a path through a non-table, or an index past an array.
void assign_scenario_value(toml::table& scenario, const std::string& key, double value);
// The same for a string (e.g. "controller.mode" = "hold"), written as a TOML string.
void assign_scenario_value(toml::table& scenario, const std::string& key, const std::string& value);

// Limits on every TOML input, checked before toml++ parses it (a deeply nested key overflows its
// recursive parser's stack): at most kMaxTomlBytes bytes, at most kMaxTomlDepth dotted parts in a
// key or table header and at most kMaxTomlDepth nested brackets or braces.
inline constexpr std::size_t kMaxTomlBytes = 4u << 20;
inline constexpr std::size_t kMaxTomlDepth = 64;

// Parses TOML text; `source` names it in messages. @throws SpecError, also for input beyond the
// limits above.
toml::table parse_toml(const std::string& text, const std::string& source);
// @throws SpecError for a missing file, a directory, a file beyond kMaxTomlBytes, or bad TOML.
toml::table parse_toml_file(const std::string& path);
// The checks of parse_toml_file() on the file alone (exists, not a directory, size), for readers
// that read the file themselves. @throws SpecError naming the path.
void check_toml_file(const std::string& path);

}  // namespace autogyro::jobs
