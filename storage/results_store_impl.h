// The state behind ResultsStore (its pimpl): the read-write connection, the prepared statements,
// transactions with the checkpoint policy, and the run queue's claim. Internal to storage/ (shared
// by storage/results_store.cc and storage/campaign_store.cc): not a public interface.
//
// Thread safety: as ResultsStore, one thread at a time.
#pragma once

#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "storage/database.h"
#include "storage/file_checks.h"
#include "storage/results_store.h"
#include "storage/schema.h"
#include "storage/series_codec.h"
#include "storage/store_rows.h"

namespace autogyro::storage {

namespace detail {

// Checkpoint policy (the WAL-reset bug of SQLite 3.7.0-3.51.2, engineering-notes A3: a checkpoint
// that runs right after a complete one, while another connection commits and restarts the WAL,
// can record a wrong backfill count and corrupt the file). Automatic checkpoints are PASSIVE and
// take no write lock, so with several writing processes they can overlap commits. Every
// ResultsStore connection therefore turns them off (its WAL hook replaces them) and, after a commit
// that leaves at least kCheckpointFrames frames in the WAL, runs a FULL checkpoint, which holds the
// write lock while it copies: no commit can run during it. Residual risk: if the write lock stays
// busy past the busy timeout SQLite downgrades that attempt to PASSIVE. With one writing process
// per file (the intended deployment) there is no other writer and no risk. If a checkpoint cannot
// finish (a reader on an old snapshot) the next attempt waits for another kCheckpointFrames frames,
// so a long report query does not stall every commit.
constexpr int kCheckpointFrames = 1000;

inline int record_wal_frames(void* context, sqlite3* /*connection*/, const char* /*schema*/, int frames) {
  *static_cast<int*>(context) = frames;
  return SQLITE_OK;
}

}  // namespace detail

using namespace detail;

struct ResultsStore::Impl {
  Impl(const std::string& path, StoreOptions store_options)
      : options(checked(std::move(store_options))),
        database(prechecked(path, options), OpenMode::kReadWrite, options.busy_timeout_ms),
        schema_ready(prepare_schema()) {}

  static StoreOptions checked(StoreOptions options) {
    if (!options.clock) throw std::invalid_argument("StoreOptions::clock must be set");
    if (options.max_attempts < 0) throw std::invalid_argument("StoreOptions::max_attempts must be >= 0");
    return options;
  }

  // The checks that must pass before SQLite may open the file for writing; returns path.
  static const std::string& prechecked(const std::string& path, const StoreOptions& options) {
    if (!is_memory_path(path)) {
      check_writable(path);
      if (check_header(path)) check_no_foreign_schema(path, options.busy_timeout_ms);
    }
    return path;
  }

  // Runs before the statements below are prepared (member order): they need the tables.
  bool prepare_schema() {
    const std::string& path = database.path();
    if (sqlite3_db_readonly(database.handle(), "main") == 1) {
      throw StorageError("database '" + path + "' could only be opened read-only; cannot write results");
    }
    // Automatic checkpoints off (this hook replaces them); see kCheckpointFrames.
    sqlite3_wal_hook(database.handle(), record_wal_frames, &wal_frames);
    try {
      database.migrate(results_schema_migrations());
    } catch (const StorageError& error) {
      throw StorageError(std::string("opening the results store: ") + error.what());
    }
    const auto application_id = std::stoll(database.pragma_text("application_id"));
    if (application_id != kApplicationId) {
      throw StorageError("database '" + path + "' is not an autogyro results file (application_id " +
                         std::to_string(application_id) + ")");
    }
    return true;
  }

  double now() const { return options.clock(); }

  // Runs body() inside BEGIN IMMEDIATE ... COMMIT; on any exception everything is rolled back and
  // a StorageError gets the operation's name in front.
  template <typename Body>
  auto transaction(const char* operation, Body&& body) -> decltype(body()) {
    using Result = decltype(body());
    try {
      ImmediateTransaction transaction(database);
      if constexpr (std::is_void_v<Result>) {
        body();
        transaction.commit();
        maybe_checkpoint();
      } else {
        Result result = body();
        transaction.commit();
        maybe_checkpoint();
        return result;
      }
    } catch (const StorageError& error) {
      throw StorageError(std::string(operation) + ": " + error.what(), error.sqlite_code());
    }
  }

  void maybe_checkpoint() {
    if (wal_frames < next_checkpoint_frames) return;
    int log_frames = 0;
    int checkpointed_frames = 0;
    const int code = sqlite3_wal_checkpoint_v2(database.handle(), nullptr, SQLITE_CHECKPOINT_FULL,
                                               &log_frames, &checkpointed_frames);
    // The commit is done; a checkpoint that could not finish is retried later, not reported.
    next_checkpoint_frames = (code == SQLITE_OK && log_frames == checkpointed_frames)
                                 ? kCheckpointFrames
                                 : wal_frames + kCheckpointFrames;
  }

  // Expired leases -> 'pending' ('cancelled' for a cancelled job, 'failed' at max_attempts).
  void requeue_expired(double now_s) {
    Use use(requeue);
    use->bind(1, now_s).bind(2, static_cast<std::int64_t>(options.max_attempts)).run();
    if (database.changes() > 0) Use(finish_jobs_statement)->run();
  }

  // The leases of owners known to be gone (StoreOptions::owner_is_gone) expire now.
  void expire_gone_owners(double now_s) {
    std::vector<std::string> gone;
    {
      Use use(running_owners);
      while (use->step()) {
        std::string owner = use->column_text(0);
        if (options.owner_is_gone(owner)) gone.push_back(std::move(owner));
      }
    }
    for (const std::string& owner : gone) {
      Use use(expire_owner);
      use->bind(1, std::string_view(owner)).bind(2, now_s - 1.0).run();
    }
  }

  std::vector<ClaimedRun> claim(const std::string& worker_id, double lease_seconds, std::int64_t max_count,
                                std::optional<std::int64_t> job_id) {
    check_lease(worker_id, lease_seconds);
    if (max_count < 1) throw std::invalid_argument("claim_runs: max_count must be >= 1");
    return transaction("claiming runs", [&] {
      const double now_s = now();
      if (options.owner_is_gone) expire_gone_owners(now_s);
      requeue_expired(now_s);
      Use use(job_id ? claim_in_job : claim_any);
      use->bind(1, std::string_view(worker_id)).bind(2, now_s + lease_seconds).bind(3, now_s).bind(4, max_count);
      if (job_id) use->bind(5, *job_id);
      std::vector<ClaimedRun> claimed;
      while (use->step()) {
        ClaimedRun run;
        run.job_id = use->column_int(0);
        run.run_index = use->column_int(1);
        run.seed = to_unsigned(use->column_int(2));
        run.parameters_json = use->column_text(3);
        run.attempt = use->column_int(4);
        run.lease_expires_at = use->column_double(5);
        run.worker_id = worker_id;
        claimed.push_back(std::move(run));
      }
      // RETURNING gives no order guarantee.
      std::sort(claimed.begin(), claimed.end(), [](const ClaimedRun& a, const ClaimedRun& b) {
        return std::pair(a.job_id, a.run_index) < std::pair(b.job_id, b.run_index);
      });
      return claimed;
    });
  }

  ResultOutcome store_one(const RunResultRecord& result, double now_s) {
    {
      Use use(finish_run);
      use->bind(1, std::string_view(result.failed ? "failed" : "done"));
      if (result.failed) {
        use->bind(2, std::string_view(result.failure_reason.empty() ? "unspecified failure" : result.failure_reason));
      } else {
        use->bind_null(2);
      }
      use->bind(3, now_s);
      bind_finite_or_null(*use, 4, result.wall_time_s);
      bind_text_or_null(*use, 5, result.solver_json);
      use->bind(6, result.job_id).bind(7, result.run_index).bind(8, std::string_view(result.worker_id));
      use->bind(9, result.attempt);
      use->step();
    }
    if (database.changes() == 0) return why_not_stored(result);

    const std::string what = run_name(database.path(), result.job_id, result.run_index);
    std::set<std::string_view> names;
    for (const Metric& metric : result.metrics) {
      if (metric.name.empty()) throw std::invalid_argument(what + ": empty metric name");
      if (!names.insert(metric.name).second) {
        throw std::invalid_argument(what + ": metric '" + metric.name + "' given twice");
      }
      Use use(insert_metric);
      use->bind(1, result.job_id).bind(2, result.run_index).bind(3, std::string_view(metric.name));
      bind_finite_or_null(*use, 4, metric.value);
      use->step();
    }
    names.clear();
    for (const SeriesRecord& series : result.series) {
      if (series.channel.empty()) throw std::invalid_argument(what + ": empty series channel name");
      if (!names.insert(series.channel).second) {
        throw std::invalid_argument(what + ": series channel '" + series.channel + "' given twice");
      }
      if (!std::isfinite(series.dt_s) || series.dt_s <= 0.0 || !std::isfinite(series.t0_s)) {
        throw std::invalid_argument(what + ": series '" + series.channel + "' needs finite t0 and dt > 0, got t0 " +
                                    std::to_string(series.t0_s) + " s, dt " + std::to_string(series.dt_s) + " s");
      }
      const std::vector<unsigned char> blob = encode_f64le(series.samples);
      Use use(insert_series);
      use->bind(1, result.job_id).bind(2, result.run_index).bind(3, std::string_view(series.channel));
      use->bind(4, std::string_view(series.unit)).bind(5, series.t0_s).bind(6, series.dt_s);
      use->bind(7, static_cast<std::int64_t>(series.samples.size())).bind_blob(8, blob.data(), blob.size());
      use->step();
    }
    return ResultOutcome::kStored;
  }

  ResultOutcome why_not_stored(const RunResultRecord& result) {
    Use use(run_status);
    use->bind(1, result.job_id).bind(2, result.run_index);
    if (!use->step()) return ResultOutcome::kUnknownRun;
    switch (parse_run_status(use->column_text(0))) {
      case RunStatus::kDone:
      case RunStatus::kFailed: return ResultOutcome::kAlreadyFinished;
      case RunStatus::kCancelled: return ResultOutcome::kCancelled;
      case RunStatus::kPending:
      case RunStatus::kRunning: return ResultOutcome::kLeaseLost;
    }
    return ResultOutcome::kLeaseLost;
  }

  void require_job(std::int64_t job_id) {
    Use use(job_exists);
    use->bind(1, job_id);
    if (!use->step()) throw StorageError("database '" + database.path() + "': no job " + std::to_string(job_id));
  }

  StoreOptions options;
  int wal_frames = 0;  // WAL size after the last commit, from the WAL hook
  int next_checkpoint_frames = kCheckpointFrames;
  Database database;  // declared before the statements: destroyed after them
  bool schema_ready;

  Statement insert_job{database,
                       "INSERT INTO job(kind, name, spec_text, spec_hash, job_seed, run_count, status, created_at, "
                       "provenance_json) VALUES (?1, ?2, ?3, ?4, ?5, ?6, 'active', ?7, ?8) RETURNING id"};
  Statement insert_run{database,
                       "INSERT INTO run(job_id, run_index, seed, parameters_json, status) VALUES (?1, ?2, ?3, ?4, 'pending')"};
  Statement select_job{database, std::string("SELECT ") + kJobColumns + " FROM job WHERE id = ?1"};
  Statement job_exists{database, "SELECT 1 FROM job WHERE id = ?1"};
  Statement requeue{database, R"sql(
      UPDATE run SET
        status = CASE WHEN (SELECT status FROM job WHERE job.id = run.job_id) <> 'active' THEN 'cancelled'
                      WHEN ?2 > 0 AND attempts >= ?2 THEN 'failed'
                      ELSE 'pending' END,
        failure_reason = CASE WHEN (SELECT status FROM job WHERE job.id = run.job_id) = 'active' AND ?2 > 0 AND attempts >= ?2
                              THEN 'the lease of worker ''' || lease_owner || ''' expired on attempt ' || attempts ||
                                   ' of ' || ?2 || ' (worker killed or hung)'
                              ELSE NULL END,
        lease_owner = CASE WHEN (SELECT status FROM job WHERE job.id = run.job_id) = 'active' AND ?2 > 0 AND attempts >= ?2
                           THEN lease_owner ELSE NULL END,
        lease_expires_at = NULL
      WHERE status = 'running' AND lease_expires_at < ?1)sql"};
  // ?1 worker, ?2 lease expiry, ?3 now, ?4 max count, ?5 job id.
  Statement claim_any{database, R"sql(
      UPDATE run SET status = 'running', lease_owner = ?1, lease_expires_at = ?2, started_at = ?3,
                     attempts = attempts + 1
      WHERE rowid IN (SELECT run.rowid FROM run JOIN job ON job.id = run.job_id
                      WHERE run.status = 'pending' AND job.status = 'active'
                      ORDER BY run.job_id, run.run_index LIMIT ?4)
      RETURNING job_id, run_index, seed, parameters_json, attempts, lease_expires_at)sql"};
  Statement claim_in_job{database, R"sql(
      UPDATE run SET status = 'running', lease_owner = ?1, lease_expires_at = ?2, started_at = ?3,
                     attempts = attempts + 1
      WHERE rowid IN (SELECT run.rowid FROM run JOIN job ON job.id = run.job_id
                      WHERE run.status = 'pending' AND job.status = 'active' AND run.job_id = ?5
                      ORDER BY run.run_index LIMIT ?4)
      RETURNING job_id, run_index, seed, parameters_json, attempts, lease_expires_at)sql"};
  Statement running_owners{database,
                           "SELECT DISTINCT lease_owner FROM run WHERE status = 'running' AND lease_owner IS NOT NULL"};
  Statement expire_owner{database, "UPDATE run SET lease_expires_at = ?2 WHERE status = 'running' AND lease_owner = ?1"};
  Statement extend_leases{database,
                          "UPDATE run SET lease_expires_at = ?2 WHERE status = 'running' AND lease_owner = ?1"};
  Statement release{database, R"sql(
      UPDATE run SET
        status = CASE WHEN (SELECT status FROM job WHERE job.id = run.job_id) = 'active' THEN 'pending' ELSE 'cancelled' END,
        lease_owner = NULL, lease_expires_at = NULL, started_at = NULL, attempts = max(attempts - 1, 0)
      WHERE status = 'running' AND lease_owner = ?1)sql"};
  // ?1 status, ?2 reason, ?3 now, ?4 wall time, ?5 solver json, ?6 job, ?7 run, ?8 worker, ?9 attempt.
  Statement finish_run{database, R"sql(
      UPDATE run SET status = ?1, failure_reason = ?2, finished_at = ?3, wall_time_s = ?4, solver_json = ?5,
                     lease_expires_at = NULL
      WHERE job_id = ?6 AND run_index = ?7 AND status = 'running' AND lease_owner = ?8
        AND (?9 = 0 OR attempts = ?9))sql"};
  Statement run_status{database, "SELECT status FROM run WHERE job_id = ?1 AND run_index = ?2"};
  Statement insert_metric{database, "INSERT INTO metric(job_id, run_index, name, value) VALUES (?1, ?2, ?3, ?4)"};
  Statement insert_series{database,
                          "INSERT INTO series(job_id, run_index, channel, unit, t0, dt, sample_count, dtype, data) "
                          "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, 'f64le', ?8)"};
  Statement finish_jobs_statement{database, R"sql(
      UPDATE job SET status = 'done'
      WHERE status = 'active' AND kind <> 'campaign'
        AND NOT EXISTS (SELECT 1 FROM run WHERE run.job_id = job.id AND run.status IN ('pending', 'running')))sql"};
  Statement cancel_runs{database, "UPDATE run SET status = 'cancelled' WHERE job_id = ?1 AND status = 'pending'"};
  Statement cancel_job{database, "UPDATE job SET status = 'cancelled' WHERE id = ?1 AND status = 'active'"};
  Statement delete_failed_metrics{database,
                                  "DELETE FROM metric WHERE job_id = ?1 AND run_index IN "
                                  "(SELECT run_index FROM run WHERE job_id = ?1 AND status = 'failed')"};
  Statement delete_failed_series{database,
                                 "DELETE FROM series WHERE job_id = ?1 AND run_index IN "
                                 "(SELECT run_index FROM run WHERE job_id = ?1 AND status = 'failed')"};
  Statement resume_runs{database, R"sql(
      UPDATE run SET status = 'pending', failure_reason = NULL, lease_owner = NULL, lease_expires_at = NULL,
                     started_at = NULL, finished_at = NULL, wall_time_s = NULL, solver_json = NULL
      WHERE job_id = ?1 AND status IN ('cancelled', 'failed'))sql"};
  Statement activate_job{database, "UPDATE job SET status = 'active' WHERE id = ?1"};
};

}  // namespace autogyro::storage
