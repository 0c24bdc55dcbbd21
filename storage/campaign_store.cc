// ResultsStore's tuning-campaign tables (schema v2): campaign jobs, evaluations with their
// constraints and flights, and their lookup for resume.
#include <set>
#include <string>
#include <vector>

#include "storage/results_store.h"
#include "storage/results_store_impl.h"

namespace autogyro::storage {

// ---- Tuning campaigns ------------------------------------------------------------------------------

std::int64_t ResultsStore::create_campaign(const JobRecord& job) {
  Impl& s = *impl_;
  return s.transaction("creating a campaign", [&] {
    Use insert(s.insert_job);
    insert->bind(1, to_string(JobKind::kCampaign)).bind(2, std::string_view(job.name));
    insert->bind(3, std::string_view(job.spec_text)).bind(4, std::string_view(job.spec_hash));
    insert->bind(5, to_signed(job.job_seed)).bind(6, std::int64_t{0}).bind(7, s.now());
    bind_text_or_null(*insert, 8, job.provenance_json);
    insert->step();
    return insert->column_int(0);
  });
}

std::optional<std::int64_t> ResultsStore::find_job_by_hash(JobKind kind, const std::string& spec_hash) {
  Statement select(impl_->database, "SELECT max(id) FROM job WHERE kind = ?1 AND spec_hash = ?2");
  select.bind(1, to_string(kind)).bind(2, std::string_view(spec_hash));
  if (!select.step() || select.column_is_null(0)) return std::nullopt;
  return select.column_int(0);
}

std::int64_t ResultsStore::store_evaluation(const CampaignEvaluationRecord& record) {
  if (record.point_key.empty()) throw std::invalid_argument("store_evaluation: empty point key");
  if (record.status != "ok" && record.status != "failures" && record.status != "invalid") {
    throw std::invalid_argument("store_evaluation: status '" + record.status + "' is not ok, failures or invalid");
  }
  std::set<std::string_view> names;
  for (const CampaignConstraintValue& constraint : record.constraints) {
    if (constraint.name.empty() || !names.insert(constraint.name).second) {
      throw std::invalid_argument("store_evaluation: constraint names must be non-empty and distinct ('" +
                                  constraint.name + "')");
    }
  }
  Impl& s = *impl_;
  return s.transaction("storing a campaign evaluation", [&]() -> std::int64_t {
    s.require_job(record.job_id);
    {
      Statement existing(s.database,
                         "SELECT evaluation_index FROM campaign_evaluation WHERE job_id = ?1 AND stage = ?2 AND point_key = ?3");
      existing.bind(1, record.job_id).bind(2, record.stage).bind(3, std::string_view(record.point_key));
      if (existing.step()) return existing.column_int(0);
    }
    Statement next(s.database, "SELECT coalesce(max(evaluation_index) + 1, 0) FROM campaign_evaluation WHERE job_id = ?1");
    next.bind(1, record.job_id);
    next.step();
    const std::int64_t index = next.column_int(0);
    Statement insert(s.database, std::string("INSERT INTO campaign_evaluation(") + kEvaluationColumns +
                                     ") VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14)");
    insert.bind(1, record.job_id).bind(2, index).bind(3, record.stage).bind(4, std::string_view(record.point_key));
    insert.bind(5, std::string_view(record.gains_json)).bind(6, std::string_view(record.seed_set));
    insert.bind(7, record.seed_count);
    bind_finite_or_null(insert, 8, record.objective);
    insert.bind(9, std::int64_t{record.feasible ? 1 : 0}).bind(10, std::string_view(record.status));
    insert.bind(11, record.failure_count);
    bind_text_or_null(insert, 12, record.message);
    bind_finite_or_null(insert, 13, record.wall_time_s);
    insert.bind(14, s.now());
    insert.run();
    for (std::size_t position = 0; position < record.constraints.size(); ++position) {
      const CampaignConstraintValue& constraint = record.constraints[position];
      Statement row(s.database,
                    "INSERT INTO campaign_constraint(job_id, evaluation_index, position, name, value, limit_value) "
                    "VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
      row.bind(1, record.job_id).bind(2, index).bind(3, static_cast<std::int64_t>(position));
      row.bind(4, std::string_view(constraint.name));
      bind_finite_or_null(row, 5, constraint.value);
      row.bind(6, constraint.limit);
      row.run();
    }
    for (const CampaignRunRecord& run : record.runs) {
      Statement row(s.database, std::string("INSERT INTO campaign_run(job_id, evaluation_index, ") + kCampaignRunColumns +
                                    ") VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)");
      row.bind(1, record.job_id).bind(2, index).bind(3, run.seed_index).bind(4, to_signed(run.seed));
      row.bind(5, std::string_view(run.failed ? "failed" : "done"));
      if (run.failed) {
        row.bind(6, std::string_view(run.failure_reason.empty() ? "unspecified failure" : run.failure_reason));
      } else {
        row.bind_null(6);
      }
      bind_text_or_null(row, 7, run.metrics_json);
      bind_finite_or_null(row, 8, run.wall_time_s);
      row.run();
    }
    return index;
  });
}

std::optional<CampaignEvaluationRecord> ResultsStore::find_evaluation(std::int64_t job_id, std::int64_t stage,
                                                                      const std::string& point_key) {
  Database& database = impl_->database;
  Statement select(database, std::string("SELECT ") + kEvaluationColumns +
                                 " FROM campaign_evaluation WHERE job_id = ?1 AND stage = ?2 AND point_key = ?3");
  select.bind(1, job_id).bind(2, stage).bind(3, std::string_view(point_key));
  if (!select.step()) return std::nullopt;
  CampaignEvaluationRecord record = read_evaluation_row(select);
  complete_evaluation(database, record, true);
  return record;
}

std::optional<CampaignRunRecord> ResultsStore::find_campaign_run(std::int64_t job_id, const std::string& point_key,
                                                                 std::uint64_t seed) {
  Statement select(impl_->database, R"sql(
      SELECT r.seed_index, r.seed, r.status, r.failure_reason, r.metrics_json, r.wall_time_s
      FROM campaign_run AS r JOIN campaign_evaluation AS e
        ON e.job_id = r.job_id AND e.evaluation_index = r.evaluation_index
      WHERE r.job_id = ?1 AND r.seed = ?2 AND e.point_key = ?3
      ORDER BY r.evaluation_index LIMIT 1)sql");
  select.bind(1, job_id).bind(2, to_signed(seed)).bind(3, std::string_view(point_key));
  if (!select.step()) return std::nullopt;
  return read_campaign_run_row(select);
}

std::vector<CampaignEvaluationRecord> ResultsStore::evaluations(std::int64_t job_id, bool with_runs) {
  return read_evaluations(impl_->database, job_id, with_runs);
}

void ResultsStore::set_campaign_done(std::int64_t job_id, bool done) {
  Impl& s = *impl_;
  s.transaction("finishing a campaign", [&] {
    s.require_job(job_id);
    Statement update(s.database, "UPDATE job SET status = ?2 WHERE id = ?1");
    update.bind(1, job_id).bind(2, std::string_view(done ? "done" : "active"));
    update.run();
  });
}

}  // namespace autogyro::storage
