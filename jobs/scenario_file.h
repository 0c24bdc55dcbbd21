// Scenario files (TOML): the closed loop of core/closed_loop.h as a person writes it, in degrees
// where angles are concerned. Every key is optional with the seed's defaults; unknown keys and
// out-of-range values are refused with the key path, the value and what is allowed. The reader
// only maps TOML names and types: each key's range, unit and member are in the registry of
// core/scenario_keys.h (model.* in core/parameters.h). What stays here are the checks on what is
// written rather than on a value: array lengths (change_times_s one shorter than speeds_m_s),
// class or intensity (not both), initial = "given" with all of a_hat, b_hat, c_hat; and, with
// the TOML key in the message, the order checks that core::check_scenario() repeats (increasing
// change times, min below max pitch reference, mu_min below mu_max). Job specs
// embed the same format as their [scenario] table. examples/seed-paper.toml shows every key.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "core/closed_loop.h"
#include "core/scenario_keys.h"
#include "jobs/toml_reader.h"

namespace autogyro::jobs {

// Limits that protect a service from runaway specs (the registry's upper end of duration_s).
constexpr double kMaximumDurationS = core::kMaximumScenarioDurationS;

// Reads a scenario from a table (the root of a scenario file or a job's [scenario]).
// @throws SpecError
core::ClosedLoopScenario read_scenario(TableReader& reader);

// Reads a scenario file. @throws SpecError (also for a file that is missing or not TOML).
core::ClosedLoopScenario load_scenario_file(const std::string& path);

// The kinds of TOML file the commands take, for the hint when one is given to the wrong command.
enum class SpecFileKind { kScenario, kJob, kCampaign, kSuite };
// "FILE: this is a scenario file (one flight); use autogyro simulate FILE ..." when the root
// table's keys say the file is of another kind than `expected` ([job]/[[vary]]/[scenario]: a job
// spec; [campaign]/[[variable]]: a campaign; [suite]/[[case]]: a regression suite; duration_s,
// [wind], [controller], ...: a scenario), nullopt when it is of that kind or nothing tells.
std::optional<std::string> file_kind_hint(const toml::table& root, const std::string& source, SpecFileKind expected);

// Reads a scenario table held apart from its file (a job's or campaign's [scenario]); every key is
// checked as in a scenario file. @throws SpecError.
core::ClosedLoopScenario read_scenario_table(const toml::table& table, const std::string& source);

// The optional [scenario] table of a job or campaign spec's root (empty when absent).
// @throws SpecError when `scenario` is not a table.
toml::table embedded_scenario_table(TableReader& root);

// The dotted paths of the tables a [scenario] table writes, e.g. "controller",
// "controller.tracking" (the root excluded).
std::vector<std::string> written_tables(const toml::table& scenario);

// Values set on a parsed base scenario through core/scenario_keys.h (a sampled value, a campaign
// point) must give the bits the same values would give written into the base's TOML and read. The
// reader treats the defaults of a table it reads (the *_deg keys: degrees and back) unlike those of
// an absent table, so: for each table of `keys` that `written` (the base's written_tables())
// lacks, this does to `scenario` what reading that table does to its defaults. Call it once, with
// every key, before setting the values.
void read_tables_of_keys(core::ClosedLoopScenario& scenario, const std::vector<std::string>& written,
                         const std::vector<std::string>& keys);

// The message of an error from setting or checking scenario keys outside a file (a sampled value,
// a campaign point: core/scenario_keys.h), worded as if the key were written in the [scenario]
// table of `source`: "<source>: scenario.controller.hold_pitch_deg = 50 is not allowed: expected
// a number in [0.5, 40]", "<source>: [model] parameter 'chord_m' = ...".
std::string scenario_error_message(const std::exception& error, const std::string& source);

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
