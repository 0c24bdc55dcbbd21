#include "storage/results_store.h"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "storage/results_store_impl.h"

namespace autogyro::storage {

// ---- Names -----------------------------------------------------------------------------------------

std::string_view to_string(JobKind kind) {
  switch (kind) {
    case JobKind::kSimulation: return "simulation";
    case JobKind::kBatch: return "batch";
    case JobKind::kCampaign: return "campaign";
    case JobKind::kRegression: return "regression";
  }
  return "?";
}
std::string_view to_string(JobStatus status) {
  switch (status) {
    case JobStatus::kActive: return "active";
    case JobStatus::kCancelled: return "cancelled";
    case JobStatus::kDone: return "done";
  }
  return "?";
}
std::string_view to_string(RunStatus status) {
  switch (status) {
    case RunStatus::kPending: return "pending";
    case RunStatus::kRunning: return "running";
    case RunStatus::kDone: return "done";
    case RunStatus::kFailed: return "failed";
    case RunStatus::kCancelled: return "cancelled";
  }
  return "?";
}
std::string_view to_string(ResultOutcome outcome) {
  switch (outcome) {
    case ResultOutcome::kStored: return "stored";
    case ResultOutcome::kLeaseLost: return "lease lost";
    case ResultOutcome::kAlreadyFinished: return "already finished";
    case ResultOutcome::kCancelled: return "cancelled";
    case ResultOutcome::kUnknownRun: return "unknown run";
  }
  return "?";
}

namespace {
template <typename Enum, std::size_t N>
Enum parse_enum(std::string_view text, const Enum (&values)[N], const char* what) {
  for (Enum value : values) {
    if (to_string(value) == text) return value;
  }
  throw StorageError("unknown " + std::string(what) + " '" + std::string(text) + "' in the database");
}
}  // namespace

JobKind parse_job_kind(std::string_view text) {
  static constexpr JobKind kAll[] = {JobKind::kSimulation, JobKind::kBatch, JobKind::kCampaign, JobKind::kRegression};
  return parse_enum(text, kAll, "job kind");
}
JobStatus parse_job_status(std::string_view text) {
  static constexpr JobStatus kAll[] = {JobStatus::kActive, JobStatus::kCancelled, JobStatus::kDone};
  return parse_enum(text, kAll, "job status");
}
RunStatus parse_run_status(std::string_view text) {
  static constexpr RunStatus kAll[] = {RunStatus::kPending, RunStatus::kRunning, RunStatus::kDone,
                                       RunStatus::kFailed, RunStatus::kCancelled};
  return parse_enum(text, kAll, "run status");
}

double wall_clock_seconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

RunResultRecord result_for(const ClaimedRun& claim) {
  RunResultRecord record;
  record.job_id = claim.job_id;
  record.run_index = claim.run_index;
  record.worker_id = claim.worker_id;
  record.attempt = claim.attempt;
  return record;
}

// ---- ResultsStore: jobs, the run queue, results ------------------------------

ResultsStore::ResultsStore(const std::string& path, StoreOptions options)
    : impl_(std::make_unique<Impl>(path, std::move(options))) {}
ResultsStore::~ResultsStore() = default;
ResultsStore::ResultsStore(ResultsStore&&) noexcept = default;
ResultsStore& ResultsStore::operator=(ResultsStore&&) noexcept = default;

const std::string& ResultsStore::path() const { return impl_->database.path(); }
Database& ResultsStore::database() { return impl_->database; }

std::int64_t ResultsStore::create_job(const JobRecord& job, std::int64_t run_count,
                                      const std::vector<RunSeed>& seeds_and_parameters) {
  if (run_count < 1 || static_cast<std::size_t>(run_count) != seeds_and_parameters.size()) {
    throw std::invalid_argument("create_job: run_count " + std::to_string(run_count) + " must be >= 1 and equal " +
                                "the number of seeds, " + std::to_string(seeds_and_parameters.size()));
  }
  Impl& s = *impl_;
  return s.transaction("creating a job", [&] {
    Use insert(s.insert_job);
    insert->bind(1, to_string(job.kind)).bind(2, std::string_view(job.name));
    insert->bind(3, std::string_view(job.spec_text)).bind(4, std::string_view(job.spec_hash));
    insert->bind(5, to_signed(job.job_seed)).bind(6, run_count).bind(7, s.now());
    bind_text_or_null(*insert, 8, job.provenance_json);
    insert->step();
    const std::int64_t job_id = insert->column_int(0);
    for (std::int64_t index = 0; index < run_count; ++index) {
      const RunSeed& run = seeds_and_parameters[static_cast<std::size_t>(index)];
      Use row(s.insert_run);
      row->bind(1, job_id).bind(2, index).bind(3, to_signed(run.seed));
      bind_text_or_null(*row, 4, run.parameters_json);
      row->step();
    }
    return job_id;
  });
}

std::optional<JobRecord> ResultsStore::job(std::int64_t job_id) {
  Use use(impl_->select_job);
  use->bind(1, job_id);
  if (!use->step()) return std::nullopt;
  return read_job(*use);
}

std::optional<ClaimedRun> ResultsStore::claim_next_run(const std::string& worker_id, double lease_seconds,
                                                       std::optional<std::int64_t> job_id) {
  auto claimed = impl_->claim(worker_id, lease_seconds, 1, job_id);
  if (claimed.empty()) return std::nullopt;
  return std::move(claimed.front());
}

std::vector<ClaimedRun> ResultsStore::claim_runs(const std::string& worker_id, double lease_seconds,
                                                 std::int64_t max_count, std::optional<std::int64_t> job_id) {
  return impl_->claim(worker_id, lease_seconds, max_count, job_id);
}

std::int64_t ResultsStore::heartbeat(const std::string& worker_id, double lease_seconds) {
  check_lease(worker_id, lease_seconds);
  Impl& s = *impl_;
  return s.transaction("extending leases", [&] {
    Use use(s.extend_leases);
    use->bind(1, std::string_view(worker_id)).bind(2, s.now() + lease_seconds).step();
    return s.database.changes();
  });
}

std::vector<ResultOutcome> ResultsStore::store_results(const std::vector<RunResultRecord>& results) {
  Impl& s = *impl_;
  if (results.empty()) return {};
  return s.transaction("storing results", [&] {
    const double now_s = s.now();
    std::vector<ResultOutcome> outcomes;
    outcomes.reserve(results.size());
    bool any_stored = false;
    for (const RunResultRecord& result : results) {
      try {
        outcomes.push_back(s.store_one(result, now_s));
      } catch (const StorageError& error) {
        throw StorageError("job " + std::to_string(result.job_id) + " run " + std::to_string(result.run_index) +
                               ": " + error.what(),
                           error.sqlite_code());
      }
      any_stored = any_stored || outcomes.back() == ResultOutcome::kStored;
    }
    if (any_stored) Use(s.finish_jobs_statement)->run();
    return outcomes;
  });
}

std::int64_t ResultsStore::release_runs(const std::string& worker_id) {
  Impl& s = *impl_;
  return s.transaction("releasing runs", [&] {
    Use use(s.release);
    use->bind(1, std::string_view(worker_id)).step();
    return s.database.changes();
  });
}

std::int64_t ResultsStore::cancel_job(std::int64_t job_id) {
  Impl& s = *impl_;
  return s.transaction("cancelling a job", [&] {
    s.require_job(job_id);
    std::int64_t cancelled = 0;
    {
      Use use(s.cancel_runs);
      use->bind(1, job_id).step();
      cancelled = s.database.changes();
    }
    Use(s.cancel_job)->bind(1, job_id).step();
    return cancelled;
  });
}

std::int64_t ResultsStore::resume_job(std::int64_t job_id) {
  Impl& s = *impl_;
  return s.transaction("resuming a job", [&] {
    s.require_job(job_id);
    Use(s.delete_failed_metrics)->bind(1, job_id).step();
    Use(s.delete_failed_series)->bind(1, job_id).step();
    std::int64_t resumed = 0;
    {
      Use use(s.resume_runs);
      use->bind(1, job_id).step();
      resumed = s.database.changes();
    }
    Use(s.activate_job)->bind(1, job_id).step();
    Use(s.finish_jobs_statement)->run();
    return resumed;
  });
}

}  // namespace autogyro::storage
