// Rows in and out of the results file, shared by the store (storage/results_store.cc,
// storage/campaign_store.cc) and the reader (storage/results_reader.cc). Internal to storage/:
// not a public interface.
//
// Thread safety: stateless helpers over the caller's statements and connection.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "storage/database.h"
#include "storage/results_store.h"

namespace autogyro::storage::detail {

inline std::int64_t to_signed(std::uint64_t value) { return std::bit_cast<std::int64_t>(value); }
inline std::uint64_t to_unsigned(std::int64_t value) { return std::bit_cast<std::uint64_t>(value); }

// Binds text, or NULL for an empty string (the optional JSON columns).
inline void bind_text_or_null(Statement& statement, int index, const std::string& text) {
  if (text.empty()) {
    statement.bind_null(index);
  } else {
    statement.bind(index, std::string_view(text));
  }
}
// Binds a finite value, NULL otherwise (SQLite would turn NaN into NULL anyway, but not +-inf).
inline void bind_finite_or_null(Statement& statement, int index, double value) {
  if (std::isfinite(value)) {
    statement.bind(index, value);
  } else {
    statement.bind_null(index);
  }
}
inline std::optional<double> column_optional_double(const Statement& statement, int index) {
  if (statement.column_is_null(index)) return std::nullopt;
  return statement.column_double(index);
}

// Resets a reused statement before and after use, so an exception half-way through stepping
// never leaves it busy (a busy statement refuses new bindings).
class Use {
 public:
  explicit Use(Statement& statement) : statement_(statement) { statement_.reset(); }
  ~Use() { statement_.reset(); }
  Use(const Use&) = delete;
  Use& operator=(const Use&) = delete;
  Statement& operator*() { return statement_; }
  Statement* operator->() { return &statement_; }

 private:
  Statement& statement_;
};

inline void check_lease(const std::string& worker_id, double lease_seconds) {
  if (worker_id.empty()) throw std::invalid_argument("worker_id must not be empty");
  if (!std::isfinite(lease_seconds) || lease_seconds <= 0.0) {
    throw std::invalid_argument("lease_seconds must be finite and > 0, got " + std::to_string(lease_seconds));
  }
}



// The job columns in the order read_job() expects.
constexpr const char* kJobColumns =
    "id, kind, name, spec_text, spec_hash, job_seed, run_count, status, created_at, provenance_json";

inline JobRecord read_job(const Statement& row) {
  JobRecord job;
  job.id = row.column_int(0);
  job.kind = parse_job_kind(row.column_text(1));
  job.name = row.column_text(2);
  job.spec_text = row.column_text(3);
  job.spec_hash = row.column_text(4);
  job.job_seed = to_unsigned(row.column_int(5));
  job.run_count = row.column_int(6);
  job.status = parse_job_status(row.column_text(7));
  job.created_at = row.column_double(8);
  job.provenance_json = row.column_text(9);
  return job;
}

inline std::string run_name(const std::string& path, std::int64_t job_id, std::int64_t run_index) {
  return "database '" + path + "': job " + std::to_string(job_id) + " run " + std::to_string(run_index);
}

// Campaign evaluations (shared by the store and the reader).

constexpr const char* kEvaluationColumns =
    "job_id, evaluation_index, stage, point_key, gains_json, seed_set, seed_count, objective, feasible, status, "
    "failure_count, message, wall_time_s, created_at";

inline CampaignEvaluationRecord read_evaluation_row(const Statement& row) {
  CampaignEvaluationRecord record;
  record.job_id = row.column_int(0);
  record.evaluation_index = row.column_int(1);
  record.stage = row.column_int(2);
  record.point_key = row.column_text(3);
  record.gains_json = row.column_text(4);
  record.seed_set = row.column_text(5);
  record.seed_count = row.column_int(6);
  record.objective = column_optional_double(row, 7).value_or(std::numeric_limits<double>::quiet_NaN());
  record.feasible = row.column_int(8) != 0;
  record.status = row.column_text(9);
  record.failure_count = row.column_int(10);
  record.message = row.column_text(11);
  record.wall_time_s = column_optional_double(row, 12).value_or(0.0);
  record.created_at = row.column_double(13);
  return record;
}

inline CampaignRunRecord read_campaign_run_row(const Statement& row) {
  CampaignRunRecord run;
  run.seed_index = row.column_int(0);
  run.seed = to_unsigned(row.column_int(1));
  run.failed = row.column_text(2) == "failed";
  run.failure_reason = row.column_text(3);
  run.metrics_json = row.column_text(4);
  run.wall_time_s = column_optional_double(row, 5).value_or(0.0);
  return run;
}

constexpr const char* kCampaignRunColumns = "seed_index, seed, status, failure_reason, metrics_json, wall_time_s";

// Fills in the constraints (and runs) of evaluations read without them.
inline void complete_evaluation(Database& database, CampaignEvaluationRecord& record, bool with_runs) {
  Statement constraints(database,
                        "SELECT name, value, limit_value FROM campaign_constraint "
                        "WHERE job_id = ?1 AND evaluation_index = ?2 ORDER BY position");
  constraints.bind(1, record.job_id).bind(2, record.evaluation_index);
  record.constraints.clear();
  while (constraints.step()) {
    record.constraints.push_back({constraints.column_text(0),
                                  column_optional_double(constraints, 1).value_or(std::numeric_limits<double>::quiet_NaN()),
                                  constraints.column_double(2)});
  }
  record.runs.clear();
  if (!with_runs) return;
  Statement runs(database, std::string("SELECT ") + kCampaignRunColumns +
                               " FROM campaign_run WHERE job_id = ?1 AND evaluation_index = ?2 ORDER BY seed_index");
  runs.bind(1, record.job_id).bind(2, record.evaluation_index);
  while (runs.step()) record.runs.push_back(read_campaign_run_row(runs));
}

inline std::vector<CampaignEvaluationRecord> read_evaluations(Database& database, std::int64_t job_id, bool with_runs) {
  Statement select(database, std::string("SELECT ") + kEvaluationColumns +
                                 " FROM campaign_evaluation WHERE job_id = ?1 ORDER BY evaluation_index");
  select.bind(1, job_id);
  std::vector<CampaignEvaluationRecord> records;
  while (select.step()) records.push_back(read_evaluation_row(select));
  for (CampaignEvaluationRecord& record : records) complete_evaluation(database, record, with_runs);
  return records;
}

}  // namespace autogyro::storage::detail
