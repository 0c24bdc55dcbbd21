// The registry of outputs, the twin of core/scenario_keys.h for inputs: every run metric a flight
// produces (core/run_metrics.cc, core/closed_loop.cc), every series channel a worker stores
// (batch/run_execution.cc) and every solver statistic, each with its unit, a short label, a
// one-line description, the direction that is better and whether it belongs to a level. The store,
// `export`, the pages, the campaign specs, docs/results-schema.md and the service's API read it;
// tests check that a flight produces exactly the registry's metrics and channels.
//
// Level metrics are listed once by their suffix and are named "level_<K>_<suffix>" for level K
// (1-based) in a run.
//
// Thread safety: immutable after first use; every function is thread-safe.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace autogyro::core {

enum class Better {
  kLower,   // a deficit, a tension, a failure count
  kHigher,  // an altitude, harvested energy
  kNeither  // a wind, a pitch, a count of solver steps
};
const char* to_string(Better better);  // "lower", "higher", "neither"

enum class OutputKind {
  kRunMetric,    // one value per run
  kLevelMetric,  // one value per level of a run: level_<K>_<name>
  kSeries,       // a stored time series channel
  kSolver,       // a solver statistic of a run (also stored as a run metric where it is one)
};
const char* to_string(OutputKind kind);  // "run", "level", "series", "solver"

struct OutputInfo {
  std::string name;         // for a level metric, the suffix after level_<K>_
  OutputKind kind = OutputKind::kRunMetric;
  std::string unit;         // SI (degrees for *_deg), "1" for a ratio or a count
  std::string label;        // a short label for axes and tables
  std::string description;  // one line
  Better better = Better::kNeither;
  bool flag = false;        // 0 or 1 (a failure flag)
  bool every_flight = true; // false: only some flights have it (reduced_model_table_excursions)
};

// Every run and level metric, in the order the pages show them.
const std::vector<OutputInfo>& metric_catalogue();
// Every stored series channel, in the order a worker stores them.
const std::vector<OutputInfo>& series_catalogue();
// The solver statistics of a run (the "solver" JSON of a stored run).
const std::vector<OutputInfo>& solver_catalogue();

// The entry of a run metric by its stored name ("tension_max_n", "level_2_z_max_m"), or nullopt.
// `level` is set to K for a level metric.
std::optional<OutputInfo> find_metric(std::string_view name, int* level = nullptr);
// The entry of a series channel by name, or nullopt.
std::optional<OutputInfo> find_series(std::string_view name);

// A metric's unit from the registry ("" for a name not in it).
std::string metric_unit(std::string_view name);

}  // namespace autogyro::core
