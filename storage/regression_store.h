// Regression baselines and the history of regression runs (`autogyro regress`), schema v3 of
// the results file (storage/results_store.h).
//
// A baseline is self-contained: it holds a snapshot of every compared quantity of every case, so
// it survives later jobs (the jobs its values came from are named by id only for reference).
//
// Schema v3 (added to an existing v2 file in place by ResultsStore's migration):
//   baseline(id, name UNIQUE, suite_name, suite_hash, created_at, provenance_json)
//   baseline_case(baseline_id, case_name, kind, status, message, job_id, run_count, failed_count,
//       failed_runs (JSON array of run indices), steps, rhs_evaluations, wall_time_s, digest)
//   baseline_quantity(baseline_id, case_name, name, value, sd, n)     value NULL: not finite
//   regression(id, baseline_name, suite_name, suite_hash, created_at, provenance_json,
//       baseline_provenance_json, verdict, pass_count, diff_count, fail_count)
//   regression_case(regression_id, case_name, kind, verdict, message, job_id, quantity_count,
//       worst_name, worst_relative)
//   regression_quantity(regression_id, case_name, position, name, category, baseline, current,
//       difference, tolerance, verdict, note)
//
// Units: created_at is seconds since the UNIX epoch; wall times are seconds; the quantities carry
// their unit in their name (as metrics do).
//
// Errors: StorageError (what() names the file and the operation) for any database failure;
// std::invalid_argument for an empty baseline name. Every write is one transaction.
//
// Thread safety: as ResultsStore (one thread at a time).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "storage/results_store.h"

namespace autogyro::storage {

// The DDL of schema version 3 (applied by ResultsStore's migrations).
const char* regression_schema_v3();

// One compared quantity of a case. For a deterministic case n = 1 and sd = 0; for a statistical
// batch `value` is the mean over the n runs with a finite value and `sd` their sample standard
// deviation. Non-finite values are stored as NULL and read back as NaN.
struct QuantitySnapshot {
  std::string name;
  double value = 0.0;
  double sd = 0.0;
  std::int64_t n = 1;
};

// What a case produced: its quantities and its cost.
struct CaseSnapshot {
  std::string name;
  std::string kind;          // "scenario" | "job" | "equilibrium"
  bool ran = true;           // false: the case could not run (message says why)
  std::string message;       // why it could not run, or the runs' failure reasons
  std::int64_t job_id = 0;   // the job in this file holding its runs (0: none)
  std::int64_t run_count = 0;
  std::int64_t failed_count = 0;
  std::vector<std::int64_t> failed_runs;  // indices of the failed runs, ascending
  double steps = 0;            // integrator steps, summed over runs
  double rhs_evaluations = 0;  // right-hand-side evaluations, summed over runs
  double wall_time_s = 0;      // compute time, summed over runs [s]
  std::string digest;        // SHA-256 of every run's metrics at full precision (bitwise identity)
  std::vector<QuantitySnapshot> quantities;  // sorted by name
};

struct BaselineRecord {
  std::int64_t id = 0;
  std::string name;
  std::string suite_name;
  std::string suite_hash;
  double created_at = 0.0;
  std::string provenance_json;  // JSON object
  std::vector<CaseSnapshot> cases;  // in suite order
};

// One compared quantity in a regression run.
struct ComparedQuantity {
  std::string name;
  std::string category;   // "result" | "failure_rate" | "cost"
  double baseline = 0.0;
  double current = 0.0;
  double difference = 0.0;  // current - baseline
  double tolerance = 0.0;   // the allowed |difference| (for cost: the allowed increase)
  std::string verdict;      // "PASS" | "DIFF" | "FAIL"
  std::string note;         // e.g. the Welch interval, or "missing"
};

struct CaseVerdict {
  std::string name;
  std::string kind;
  std::string verdict;      // "PASS" | "DIFF" | "FAIL"
  std::string message;      // why FAIL, or a summary
  std::int64_t job_id = 0;
  std::string worst_name;   // the quantity with the largest relative difference
  double worst_relative = 0.0;
  bool bitwise_identical = false;  // the runs' digest equals the baseline's
  CaseSnapshot baseline;    // filled when read with the cases (not stored again: in baseline_*)
  CaseSnapshot current;     // cost and counts of the current run (not stored; for reports)
  std::vector<ComparedQuantity> quantities;  // in comparison order
};

struct RegressionRecord {
  std::int64_t id = 0;
  std::string baseline_name;
  std::string suite_name;
  std::string suite_hash;
  double created_at = 0.0;
  std::string provenance_json;           // of the current run
  std::string baseline_provenance_json;  // of the baseline
  std::string verdict;                   // "PASS" when every case passed, else "DIFF" or "FAIL"
  std::int64_t pass_count = 0, diff_count = 0, fail_count = 0;
  std::vector<CaseVerdict> cases;
};

// Stores the baseline under its name, replacing an older one of that name (in one transaction).
// Returns the new id and whether one was replaced. created_at is set from the store's clock
// unless already > 0.
struct StoredBaseline {
  std::int64_t id = 0;
  bool replaced = false;
};
StoredBaseline store_baseline(ResultsStore& store, const BaselineRecord& baseline);

// The baseline of that name with its cases and quantities, or nullopt.
std::optional<BaselineRecord> find_baseline(Database& database, const std::string& name);
// Names of the stored baselines, sorted.
std::vector<std::string> baseline_names(Database& database);

// Stores a regression run with its case verdicts and compared quantities; returns its id.
std::int64_t store_regression(ResultsStore& store, const RegressionRecord& regression);
// A stored regression run with cases and quantities (baseline/current snapshots left empty).
std::optional<RegressionRecord> find_regression(Database& database, std::int64_t id);

// Every stored regression run, newest first, without its cases (at most `limit`); none in a file
// without the regression tables.
std::vector<RegressionRecord> list_regressions(Database& database, std::int64_t limit);

}  // namespace autogyro::storage
