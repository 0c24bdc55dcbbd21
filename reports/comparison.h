// Paired comparisons in job reports: a job spec with a `distribution = "each"` entry
// (jobs/job_spec.h) flies every design point once per value (per controller mode, say). The runs
// of one design point share their seed and every other sampled value, so they are found in the
// database alone, without the spec: group the runs by seed; a parameter whose value differs inside
// a group is a compared ("each") key, and each distinct combination of the compared keys' values
// is one column of the comparison.
//
// find_comparison() recovers that design from the runs' parameters JSON; comparison_metrics()
// picks the metrics the "Side by side" section of the job report shows (reports/html_report.h);
// paired_differences() gives the per-design-point differences against a baseline column.
//
// Thread safety: pure functions.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "storage/results_store.h"

namespace autogyro::reports {

struct ComparisonDesign {
  std::vector<std::string> keys;    // the compared parameters, sorted (e.g. {"controller.mode"})
  std::vector<std::string> labels;  // one per column, in the order of first appearance by run index:
                                    // "adaptive" for one key, "controller.mode = adaptive; ..." for several
  std::map<std::int64_t, std::size_t> column_of_run;         // run index -> column
  std::map<std::int64_t, std::int64_t> design_point_of_run;  // run index -> design point (0, 1, ... by first run)
  std::int64_t design_points = 0;

  bool empty() const { return labels.size() < 2; }
};

// The paired design of a job's runs; empty() when no parameter differs among runs of one seed
// (a job without "each", or runs without parameters). Runs whose parameters JSON is not an object
// are left out of every column.
ComparisonDesign find_comparison(const std::vector<storage::RunRecord>& runs);

// The metrics of the side-by-side tables that are among `stored` (sorted names), in this order:
// per wind level K = 1, 2, ...: level_K_altitude_deficit_mean_m, level_K_constrained_deficit_mean_m,
// level_K_pitch_error_mean_deg, level_K_time_above_tension_limit_s,
// level_K_settled_time_above_tension_limit_s; then settled_deficit_mean_m,
// settled_constrained_deficit_mean_m, time_above_tension_limit_s, settled_time_above_tension_limit_s,
// tension_p99_n, tension_max_n, mu_min.
std::vector<std::string> comparison_metrics(const std::vector<std::string>& stored);

// For every design point with a value in both `column` and `baseline` (value_of_run: run index ->
// value, the runs without a usable value left out): value(column) - value(baseline), by ascending
// design point.
std::vector<double> paired_differences(const ComparisonDesign& design, std::size_t column, std::size_t baseline,
                                       const std::map<std::int64_t, double>& value_of_run);

}  // namespace autogyro::reports
