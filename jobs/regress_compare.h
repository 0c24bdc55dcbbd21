// The comparison of `autogyro regress`: what a case's runs produced (a snapshot), how it compares
// with the baseline's snapshot (a verdict), and baselines as committed JSON files.
//
// Verdict rules (docs/regression.md):
//   FAIL  the case could not run; the baseline lacks the case (or could not run it, or has it as
//         another kind); a run failed where the baseline's run of the same index did not; a
//         quantity of the baseline is missing from the current results.
//   DIFF  otherwise, when a result quantity is outside its tolerance (for a statistical batch:
//         the Welch interval of the difference of means excludes 0 AND the difference is larger
//         than the tolerance), the failure rate changed (Newcombe's interval of the difference of
//         two proportions, built from Wilson intervals, excludes 0), or a cost (integrator steps,
//         RHS evaluations, compute time) increased by more than its tolerance.
//   PASS  otherwise.
// A deterministic quantity (n = 1) passes when |cur - base| <= abs + rel |base|; two NaNs are equal.
//
// Units: wall times in seconds; quantities in the units their names carry.
// Thread safety: pure functions.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "jobs/regress_suite.h"
#include "storage/regression_store.h"

namespace autogyro::jobs {

inline constexpr const char* kFailsAsBaseline = "fails as baseline";

// One run as the comparison sees it.
struct RunOutcome {
  std::int64_t run_index = 0;
  bool failed = false;
  std::string failure_reason;
  std::vector<std::pair<std::string, double>> metrics;
  double steps = 0;
  double rhs_evaluations = 0;
  double wall_time_s = 0;
};

// The snapshot of a case's runs. `statistical`: quantities are means over the runs (n, sd);
// otherwise the case must have exactly one run and its metrics are the quantities (n = 1).
// The digest is the SHA-256 of every run's index, status and metrics in hexadecimal floating
// point, so it is equal exactly when the runs are bitwise identical.
// @throws std::invalid_argument for a deterministic case with other than one run.
storage::CaseSnapshot snapshot_runs(const std::string& name, CaseKind kind, std::int64_t job_id,
                                    std::vector<RunOutcome> runs, bool statistical);

// Compares a case with the baseline's (nullptr: the baseline lacks it). `confidence` is the level
// of the Welch and Newcombe intervals. The verdict's baseline and current snapshots are filled.
// A PASS whose runs failed (each failed run failed in the baseline too, or it would not pass) has
// a message starting with kFailsAsBaseline, e.g. "fails as baseline (1 of 1 run(s) failed now and
// in the baseline (run 0): ground strike at 12 s)".
storage::CaseVerdict compare_case(const SuiteCase& suite_case, const storage::CaseSnapshot* baseline,
                                  const storage::CaseSnapshot& current, double confidence);

// Welch's interval for mean_b - mean_a at `confidence` (two-sided). Needs n >= 2 on both sides;
// with both standard deviations 0 the interval is the point difference.
struct DifferenceInterval {
  double lower = 0, upper = 0;
};
DifferenceInterval welch_interval(double mean_a, double sd_a, std::int64_t n_a, double mean_b, double sd_b,
                                  std::int64_t n_b, double confidence);
// Newcombe's hybrid score interval for p_b - p_a from Wilson intervals (failures of trials).
DifferenceInterval proportion_difference_interval(std::int64_t failures_a, std::int64_t trials_a,
                                                  std::int64_t failures_b, std::int64_t trials_b, double confidence);

// ---- Baseline files ---------------------------------------------------------------------------
// <baseline_dir>/<NAME>.json: {"format": "autogyro-baseline", "version": 1, "name", "suite",
// "suite_hash", "created_at", "provenance": {...}, "cases": [{"name", "kind", "ran", "message",
// "run_count", "failed_count", "failed_runs", "steps", "rhs_evaluations", "wall_time_s",
// "digest", "quantities": {name: {"value", "sd", "n"}}}]}. Keys sorted, two-space indent, numbers
// in the shortest form that reads back to the same double (NaN as null); job ids are not written
// (they belong to one database).
std::string baseline_to_json(const storage::BaselineRecord& baseline);
// @throws SpecError naming `source` and the offending key.
storage::BaselineRecord baseline_from_json(const std::string& text, const std::string& source);
// The file of baseline `name` in `directory`.
std::string baseline_file_path(const std::string& directory, const std::string& name);
// Writes through a temporary file renamed into place. @throws std::runtime_error naming the path.
void write_baseline_file(const std::string& path, const storage::BaselineRecord& baseline);

}  // namespace autogyro::jobs
