// Scenario files (TOML): the closed loop of core/closed_loop.h as a person writes it, in degrees
// where angles are concerned. Every key is optional with the seed's defaults; unknown keys and
// out-of-range values are refused with the key path, the value and what is allowed. Job specs
// embed the same format as their [scenario] table. examples/seed-paper.toml shows every key.
#pragma once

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

// Parses TOML text; `source` names it in messages. @throws SpecError.
toml::table parse_toml(const std::string& text, const std::string& source);
toml::table parse_toml_file(const std::string& path);

}  // namespace autogyro::jobs
