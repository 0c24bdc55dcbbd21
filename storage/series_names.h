// The names of stored series channels across versions: one table of the legacy spellings a
// database written by an older autogyro may hold, and the current name each reads as.
//
// Issue 14 settled on one spelling per unit in names: "_m_s" for m/s (not "_mps") and "_n_m" for
// N m (not "_nm", which reads as nanometres). Files written before hold "u_1_nm", "u_2_nm",
// "wind_mps" and "mean_wind_mps"; ResultsReader reads them under their current names, so replay
// of an old run and the reports find them (docs/results-schema.md).
//
// Thread safety: pure functions over a constant table.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace autogyro::storage {

// (legacy name, current name), in the order the channels are written.
const std::vector<std::pair<std::string, std::string>>& legacy_series_names();

// The current name of a stored channel name: its rename if it is a legacy name, else itself.
std::string current_series_name(std::string_view stored);

// The legacy spelling of a current channel name, or nullopt if it never had one.
std::optional<std::string> legacy_series_name(std::string_view current);

}  // namespace autogyro::storage
