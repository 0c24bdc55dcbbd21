// ResultsReader: the read-only connection reports and status commands read through.
#include <algorithm>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "storage/results_store.h"
#include "storage/series_codec.h"
#include "storage/series_names.h"
#include "storage/store_rows.h"

namespace autogyro::storage {

using namespace detail;

// ---- ResultsReader -----------------------------------------------------------------------------------

namespace {
void check_reader_file(Database& database) {
  database.execute("PRAGMA query_only = 1");
  const std::string& path = database.path();
  const auto application_id = std::stoll(database.pragma_text("application_id"));
  const auto version = database.user_version();
  if (application_id != kApplicationId) {
    throw StorageError("database '" + path + "' is not an autogyro results file (application_id " +
                       std::to_string(application_id) + ")");
  }
  if (version != kSchemaVersion) {
    throw StorageError("database '" + path + "' has schema version " + std::to_string(version) +
                       "; this program reads version " + std::to_string(kSchemaVersion) +
                       (version > kSchemaVersion ? "; use a newer autogyro"
                                                 : "; open it once for writing to migrate it"));
  }
}

constexpr const char* kSummarySelect = R"sql(
    SELECT job.id, job.kind, job.name, '', job.spec_hash, job.job_seed, job.run_count, job.status,
           job.created_at, '',
           (SELECT count(*) FROM run WHERE run.job_id = job.id AND run.status = 'pending'),
           (SELECT count(*) FROM run WHERE run.job_id = job.id AND run.status = 'running'),
           (SELECT count(*) FROM run WHERE run.job_id = job.id AND run.status = 'done'),
           (SELECT count(*) FROM run WHERE run.job_id = job.id AND run.status = 'failed'),
           (SELECT count(*) FROM run WHERE run.job_id = job.id AND run.status = 'cancelled')
    FROM job)sql";

JobSummary read_summary(const Statement& row) {
  JobSummary summary;
  summary.job = read_job(row);
  summary.pending = row.column_int(10);
  summary.running = row.column_int(11);
  summary.done = row.column_int(12);
  summary.failed = row.column_int(13);
  summary.cancelled = row.column_int(14);
  return summary;
}
}  // namespace

ResultsReader::ResultsReader(const std::string& path, int busy_timeout_ms)
    : database_(path, OpenMode::kReadOnly, busy_timeout_ms) {
  check_reader_file(database_);
}

Database& ResultsReader::database() { return database_; }

std::vector<CampaignEvaluationRecord> ResultsReader::campaign_evaluations(std::int64_t job_id, bool with_runs) {
  return read_evaluations(database_, job_id, with_runs);
}

std::vector<JobSummary> ResultsReader::job_summaries() {
  Statement select(database_, std::string(kSummarySelect) + " ORDER BY job.id");
  std::vector<JobSummary> summaries;
  while (select.step()) summaries.push_back(read_summary(select));
  return summaries;
}

std::optional<JobSummary> ResultsReader::job_summary(std::int64_t job_id) {
  Statement select(database_, std::string(kSummarySelect) + " WHERE job.id = ?1");
  select.bind(1, job_id);
  if (!select.step()) return std::nullopt;
  return read_summary(select);
}

std::optional<JobRecord> ResultsReader::job(std::int64_t job_id) {
  Statement select(database_, std::string("SELECT ") + kJobColumns + " FROM job WHERE id = ?1");
  select.bind(1, job_id);
  if (!select.step()) return std::nullopt;
  return read_job(select);
}

namespace {

constexpr const char* kRunColumns =
    "SELECT job_id, run_index, seed, parameters_json, status, failure_reason, attempts, lease_owner, "
    "lease_expires_at, started_at, finished_at, wall_time_s, solver_json FROM run ";

std::vector<RunRecord> read_runs(Statement& select) {
  std::vector<RunRecord> runs;
  while (select.step()) {
    RunRecord run;
    run.job_id = select.column_int(0);
    run.run_index = select.column_int(1);
    run.seed = to_unsigned(select.column_int(2));
    run.parameters_json = select.column_text(3);
    run.status = parse_run_status(select.column_text(4));
    run.failure_reason = select.column_text(5);
    run.attempts = select.column_int(6);
    run.lease_owner = select.column_text(7);
    run.lease_expires_at = column_optional_double(select, 8);
    run.started_at = column_optional_double(select, 9);
    run.finished_at = column_optional_double(select, 10);
    run.wall_time_s = column_optional_double(select, 11);
    run.solver_json = select.column_text(12);
    runs.push_back(std::move(run));
  }
  return runs;
}

}  // namespace

std::vector<RunRecord> ResultsReader::runs(std::int64_t job_id) {
  Statement select(database_, std::string(kRunColumns) + "WHERE job_id = ?1 ORDER BY run_index");
  select.bind(1, job_id);
  return read_runs(select);
}

std::vector<RunRecord> ResultsReader::runs_page(std::int64_t job_id, std::int64_t first_index, std::int64_t limit) {
  Statement select(database_, std::string(kRunColumns) + "WHERE job_id = ?1 AND run_index >= ?2 ORDER BY run_index LIMIT ?3");
  select.bind(1, job_id).bind(2, first_index).bind(3, limit);
  return read_runs(select);
}

std::vector<RunRecord> ResultsReader::runs_finished_after(std::int64_t job_id, double after_s, std::int64_t after_index,
                                                          std::int64_t limit) {
  Statement select(database_, std::string(kRunColumns) +
                                  "WHERE job_id = ?1 AND finished_at IS NOT NULL AND (finished_at > ?2 OR (finished_at = ?2 "
                                  "AND run_index > ?3)) AND status IN ('done', 'failed') ORDER BY finished_at, run_index LIMIT ?4");
  select.bind(1, job_id).bind(2, after_s).bind(3, after_index).bind(4, limit);
  return read_runs(select);
}

MetricTable ResultsReader::metrics_of_runs(std::int64_t job_id, std::int64_t first_index, std::int64_t last_index) {
  Statement select(database_, "SELECT run_index, name, value FROM metric WHERE job_id = ?1 AND run_index BETWEEN ?2 AND ?3");
  select.bind(1, job_id).bind(2, first_index).bind(3, last_index);
  MetricTable table;
  while (select.step()) table[select.column_int(0)][select.column_text(1)] = column_optional_double(select, 2);
  return table;
}

MetricTable ResultsReader::metrics(std::int64_t job_id) {
  return metrics_of_runs(job_id, 0, std::numeric_limits<std::int64_t>::max());
}

std::vector<LeaseRecord> ResultsReader::leases(std::optional<std::int64_t> job_id) {
  Statement select(database_, std::string("SELECT job_id, run_index, lease_owner, lease_expires_at, started_at, attempts "
                                          "FROM run WHERE status = 'running'") +
                                  (job_id ? " AND job_id = ?1" : "") + " ORDER BY job_id, run_index");
  if (job_id) select.bind(1, *job_id);
  std::vector<LeaseRecord> leases;
  while (select.step()) {
    LeaseRecord lease;
    lease.job_id = select.column_int(0);
    lease.run_index = select.column_int(1);
    lease.lease_owner = select.column_text(2);
    lease.lease_expires_at = select.column_double(3);
    lease.started_at = column_optional_double(select, 4);
    lease.attempts = select.column_int(5);
    leases.push_back(std::move(lease));
  }
  return leases;
}

JobTiming ResultsReader::job_timing(std::int64_t job_id) {
  // simulated_s is read only from solver_json objects (json_valid guards a corrupt text).
  Statement select(database_, R"sql(
      SELECT min(started_at),
             min(CASE WHEN status IN ('done', 'failed') THEN finished_at END),
             max(CASE WHEN status IN ('done', 'failed') THEN finished_at END),
             count(CASE WHEN status IN ('done', 'failed') AND finished_at IS NOT NULL THEN 1 END),
             total(CASE WHEN status IN ('done', 'failed') THEN wall_time_s END),
             total(CASE WHEN status IN ('done', 'failed') AND json_valid(solver_json)
                        THEN json_extract(solver_json, '$.simulated_s') END),
             count(CASE WHEN status IN ('done', 'failed') AND json_valid(solver_json)
                        THEN json_extract(solver_json, '$.simulated_s') END)
      FROM run WHERE job_id = ?1)sql");
  select.bind(1, job_id);
  JobTiming timing;
  if (!select.step()) return timing;
  timing.first_started_at = column_optional_double(select, 0);
  timing.first_finished_at = column_optional_double(select, 1);
  timing.last_finished_at = column_optional_double(select, 2);
  timing.finished = select.column_int(3);
  timing.run_wall_time_s = select.column_double(4);
  timing.simulated_s = select.column_double(5);
  timing.simulated_runs = select.column_int(6);
  return timing;
}

std::vector<std::pair<std::string, std::int64_t>> ResultsReader::failure_reasons(std::int64_t job_id) {
  Statement select(database_,
                   "SELECT coalesce(failure_reason, ''), count(*) AS n FROM run WHERE job_id = ?1 AND status = 'failed' "
                   "GROUP BY 1 ORDER BY n DESC, 1");
  select.bind(1, job_id);
  std::vector<std::pair<std::string, std::int64_t>> reasons;
  while (select.step()) reasons.emplace_back(select.column_text(0), select.column_int(1));
  return reasons;
}

std::vector<std::string> ResultsReader::metric_names(std::int64_t job_id) {
  Statement select(database_, "SELECT DISTINCT name FROM metric WHERE job_id = ?1 ORDER BY name");
  select.bind(1, job_id);
  std::vector<std::string> names;
  while (select.step()) names.push_back(select.column_text(0));
  return names;
}

std::vector<std::pair<std::int64_t, std::optional<double>>> ResultsReader::metric_values(std::int64_t job_id,
                                                                                         const std::string& name) {
  Statement select(database_,
                   "SELECT run_index, value FROM metric WHERE job_id = ?1 AND name = ?2 ORDER BY run_index");
  select.bind(1, job_id).bind(2, std::string_view(name));
  std::vector<std::pair<std::int64_t, std::optional<double>>> values;
  while (select.step()) values.emplace_back(select.column_int(0), column_optional_double(select, 1));
  return values;
}

std::vector<std::string> ResultsReader::series_channels(std::int64_t job_id, std::int64_t run_index) {
  Statement select(database_,
                   "SELECT channel FROM series WHERE job_id = ?1 AND run_index = ?2 ORDER BY channel");
  select.bind(1, job_id).bind(2, run_index);
  std::vector<std::string> channels;
  while (select.step()) channels.push_back(current_series_name(select.column_text(0)));
  std::sort(channels.begin(), channels.end());  // a legacy name may sort elsewhere than its rename
  return channels;
}

std::optional<SeriesRecord> ResultsReader::series(std::int64_t job_id, std::int64_t run_index,
                                                  const std::string& channel) {
  Statement select(database_,
                   "SELECT unit, t0, dt, sample_count, dtype, data FROM series "
                   "WHERE job_id = ?1 AND run_index = ?2 AND channel IN (?3, ?4) ORDER BY channel = ?3 DESC LIMIT 1");
  // A file written before the rename of a channel holds it under its legacy name (series_names.h).
  const std::string legacy = legacy_series_name(channel).value_or(channel);
  select.bind(1, job_id).bind(2, run_index).bind(3, std::string_view(channel)).bind(4, std::string_view(legacy));
  if (!select.step()) return std::nullopt;
  const std::string what = run_name(database_.path(), job_id, run_index) + " channel '" + channel + "'";
  if (select.column_text(4) != "f64le") {
    throw StorageError(what + ": unknown series dtype '" + select.column_text(4) + "'");
  }
  SeriesRecord series;
  series.channel = channel;
  series.unit = select.column_text(0);
  series.t0_s = select.column_double(1);
  series.dt_s = select.column_double(2);
  series.samples = decode_f64le(select.column_blob(5), select.column_int(3), what);
  return series;
}

void ResultsReader::for_each_series(std::int64_t job_id, std::optional<std::int64_t> run_index,
                                    const std::function<void(std::int64_t, const SeriesRecord&)>& visit) {
  Statement select(database_,
                   "SELECT run_index, channel, unit, t0, dt, sample_count, dtype, data FROM series "
                   "WHERE job_id = ?1 AND (?2 IS NULL OR run_index = ?2) ORDER BY run_index, channel");
  select.bind(1, job_id);
  if (run_index) select.bind(2, *run_index);
  // Sorted by current name within a run: a legacy name may sort elsewhere than its rename.
  std::vector<SeriesRecord> run_series;
  std::int64_t current_run = -1;
  auto flush = [&] {
    std::sort(run_series.begin(), run_series.end(),
              [](const SeriesRecord& a, const SeriesRecord& b) { return a.channel < b.channel; });
    for (const SeriesRecord& series : run_series) visit(current_run, series);
    run_series.clear();
  };
  while (select.step()) {
    const std::int64_t run = select.column_int(0);
    if (run != current_run) {
      flush();
      current_run = run;
    }
    const std::string stored = select.column_text(1);
    const std::string what = run_name(database_.path(), job_id, run) + " channel '" + stored + "'";
    if (select.column_text(6) != "f64le") {
      throw StorageError(what + ": unknown series dtype '" + select.column_text(6) + "'");
    }
    SeriesRecord series;
    series.channel = current_series_name(stored);
    series.unit = select.column_text(2);
    series.t0_s = select.column_double(3);
    series.dt_s = select.column_double(4);
    series.samples = decode_f64le(select.column_blob(7), select.column_int(5), what);
    run_series.push_back(std::move(series));
  }
  flush();
}

}  // namespace autogyro::storage
