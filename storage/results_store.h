// The results store: jobs, their runs, each run's metrics, time series and solver statistics, in
// one SQLite file (engineering-notes A3, docs/architecture.md); the file's equilibrium cache is
// storage/equilibrium_cache.h.
//
// A job is a spec (TOML text) expanded into N runs. Each run is a pure function of (spec, run
// index, seed). Workers claim runs by lease, compute them, and hand the results to the store,
// which writes a run's results and its final status in one transaction. A worker killed with
// SIGKILL leaves its claimed runs 'running'; once their lease expires the next claim puts them
// back to 'pending' and another worker takes them. Nothing committed is lost or written twice.
//
// Run life cycle (run.status):
//
//   pending --claim--> running --store_results--> done | failed
//      ^                  |
//      +--lease expired---+   (or failed once max_attempts claims have expired, see StoreOptions)
//      +--release_runs----+
//   pending --cancel_job--> cancelled --resume_job--> pending;   failed --resume_job--> pending
//
// A job is 'active' until no run is pending or running; then it becomes 'done' by itself (except a
// campaign, which has no runs: set_campaign_done() finishes it).
// cancel_job makes it 'cancelled' (runs already running may still deliver; they are kept).
//
// Schema v1 (PRAGMA user_version 1, PRAGMA application_id kApplicationId), STRICT tables:
//   job(id, kind, name, spec_text, spec_hash, job_seed, run_count, status, created_at, provenance_json)
//   run(job_id, run_index, seed, parameters_json, status, failure_reason, attempts, lease_owner,
//       lease_expires_at, started_at, finished_at, wall_time_s, solver_json)
//   metric(job_id, run_index, name, value)                 value NULL <=> the result was not finite
//   series(job_id, run_index, channel, unit, t0, dt, sample_count, dtype 'f64le', data BLOB)
//   equilibrium_cache(parameters_hash, wind_speed_m_s, pitch_at_max_rad, max_altitude_m, payload_json)
//       (storage/equilibrium_cache.h: the true maxima a batch's workers share)
// Schema v2 adds the evaluations of tuning campaigns (a campaign is a job of kind 'campaign' with
// no runs; see jobs/tune_campaign.h):
//   campaign_evaluation(job_id, evaluation_index, stage, point_key, gains_json, seed_set, seed_count,
//       objective, feasible, status, failure_count, message, wall_time_s, created_at)
//       UNIQUE (job_id, stage, point_key): a point is evaluated once per stage (its seed set)
//   campaign_constraint(job_id, evaluation_index, position, name, value, limit_value)
//   campaign_run(job_id, evaluation_index, seed_index, seed, status, failure_reason, metrics_json,
//       wall_time_s): the per-seed results of an evaluation
// Schema v3 adds regression baselines and the history of regression runs (storage/regression_store.h).
// A v1 or v2 file is migrated in place when a ResultsStore opens it.
// Provenance is the JSON object job.provenance_json (written once at submission, read whole by
// reports; SQL reaches single keys with ->>), not a key/value table.
// The full DDL, with its constraints and indexes, is kSchemaV1 in results_store.cc.
//
// Units: times are seconds of the store's clock (default: wall clock, seconds since the UNIX
// epoch); t0 and dt of a series are seconds of simulated time.
//
// Errors: every failure of the database (locked past the busy timeout, read-only, corrupt, newer
// schema, not an autogyro file, disk full) throws StorageError whose what() names the file and
// the operation. Every operation is one BEGIN IMMEDIATE transaction: when it throws, nothing of it
// was written. Caller mistakes (run_count not matching the seeds, lease_seconds <= 0, ...) throw
// std::invalid_argument, also before anything is written.
//
// Concurrency: SQLite allows one writer at a time per file; transactions are short and others wait
// up to the busy timeout. The intended deployment is ONE ResultsStore per process, used by one
// thread at a time (the batch runner gives it to its writer thread); several processes on one
// machine may each have one (they coordinate through the leases). Never on NFS or Lustre.
// With several writing processes SQLite 3.40.1 has the rare "WAL-reset" race (fixed in 3.51.3)
// between a checkpoint and another connection's commit; ResultsStore therefore turns automatic
// checkpoints off and checkpoints in FULL mode, which holds the write lock (see results_store.cc
// for the residual risk). Prefer one writing process per file. Readers (ResultsReader) open the
// file read-only and never checkpoint.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "storage/database.h"

namespace autogyro::storage {

// The schema version this program writes and reads, and the tag in PRAGMA application_id ("AGYR").
inline constexpr std::int64_t kSchemaVersion = 3;
inline constexpr std::int32_t kApplicationId = 0x41475952;

enum class JobKind { kSimulation, kBatch, kCampaign, kRegression };
enum class JobStatus { kActive, kCancelled, kDone };
enum class RunStatus { kPending, kRunning, kDone, kFailed, kCancelled };

// The text stored in the database: "simulation", "active", "pending", ...
std::string_view to_string(JobKind kind);
std::string_view to_string(JobStatus status);
std::string_view to_string(RunStatus status);
// @throws StorageError for text this program does not know (a corrupt or newer file).
JobKind parse_job_kind(std::string_view text);
JobStatus parse_job_status(std::string_view text);
RunStatus parse_run_status(std::string_view text);

// Seconds on a monotone-enough clock shared by every process using one file (leases written by
// one process are compared with the clock of another).
using Clock = std::function<double()>;
// Wall clock: seconds since the UNIX epoch.
double wall_clock_seconds();

// A job. create_job() reads kind, name, spec_text, spec_hash, job_seed and provenance_json; the
// store assigns id, run_count, status ('active') and created_at, which the readers fill in.
// Seeds are 64-bit unsigned; SQLite stores the signed integer with the same bits.
struct JobRecord {
  std::int64_t id = 0;
  JobKind kind = JobKind::kBatch;
  std::string name;
  std::string spec_text;        // the spec as submitted (TOML)
  std::string spec_hash;        // hash of the canonical spec; the same spec may be submitted twice
  std::uint64_t job_seed = 0;
  std::int64_t run_count = 0;
  JobStatus status = JobStatus::kActive;
  double created_at = 0.0;      // store clock [s]
  std::string provenance_json;  // a JSON object (versions, commit, host); "" stores NULL
};

// The seed and sampled parameters of one run; run i of create_job() gets element i.
struct RunSeed {
  std::uint64_t seed = 0;
  std::string parameters_json;  // JSON object of the sampled parameters; "" stores NULL
};

// One run handed to a worker. Keep attempt: store_results() accepts a result only from the claim
// that still holds the lease.
struct ClaimedRun {
  std::int64_t job_id = 0;
  std::int64_t run_index = 0;
  std::uint64_t seed = 0;
  std::string parameters_json;
  std::string worker_id;
  std::int64_t attempt = 0;       // 1 for the first claim of the run, 2 after one requeue, ...
  double lease_expires_at = 0.0;  // store clock [s]
};

struct Metric {
  std::string name;  // non-empty, unique within a run; carries its unit ("max_tension_n")
  double value = 0.0;  // NaN and +-inf are stored as NULL and read back as std::nullopt
};

// A decimated time series: samples[k] at t0_s + k * dt_s. Stored as a little-endian float64 BLOB
// of 8 * samples.size() bytes with no header; NaN samples round-trip bit for bit.
struct SeriesRecord {
  std::string channel;  // non-empty, unique within a run ("altitude")
  std::string unit;     // "m", "N", "rad/s"; may be empty for dimensionless channels
  double t0_s = 0.0;
  double dt_s = 0.0;    // finite and > 0
  std::vector<double> samples;
};

// The outcome of one claimed run.
struct RunResultRecord {
  std::int64_t job_id = 0;
  std::int64_t run_index = 0;
  std::string worker_id;      // the worker that claimed the run
  std::int64_t attempt = 0;   // ClaimedRun::attempt; 0 accepts any claim held by worker_id
  bool failed = false;        // false: status 'done'; true: status 'failed'
  std::string failure_reason; // required when failed ("" is stored as "unspecified failure")
  std::vector<Metric> metrics;        // may be non-empty for a failed run (partial results)
  std::vector<SeriesRecord> series;
  std::string solver_json;    // solver statistics and timings as a JSON object; "" stores NULL
  double wall_time_s = 0.0;   // compute time measured by the worker [s]
};

// A result record addressed to the claim: job_id, run_index, worker_id and attempt filled in.
RunResultRecord result_for(const ClaimedRun& claim);

// What store_results() did with each record, in the order given.
enum class ResultOutcome {
  kStored,           // written; the run is now 'done' or 'failed'
  kLeaseLost,        // not written: the run is pending again or claimed by another worker/attempt
  kAlreadyFinished,  // not written: the run is 'done' or 'failed' already (first result won)
  kCancelled,        // not written: the run was cancelled
  kUnknownRun,       // not written: no such job or run index
};
std::string_view to_string(ResultOutcome outcome);

// ---- Tuning campaigns (schema v2) ----------------------------------------------------------------

// One constraint's statistic at an evaluated point (feasible when value <= limit).
struct CampaignConstraintValue {
  std::string name;   // e.g. "tension_max_n p95" or "failure_rate"
  double value = 0.0; // non-finite values are stored as NULL and read back as NaN
  double limit = 0.0;
};

// One seed's flight of an evaluation.
struct CampaignRunRecord {
  std::int64_t seed_index = 0;   // position in the evaluation's seed set
  std::uint64_t seed = 0;        // the run seed (the wind seed derives from it)
  bool failed = false;
  std::string failure_reason;    // "" when not failed
  std::string metrics_json;      // JSON object name -> number (null: not finite); "" stores NULL
  double wall_time_s = 0.0;
};

// One evaluated point of a campaign: the gains, which seeds, the statistics and the runs.
// store_evaluation() assigns evaluation_index and created_at.
struct CampaignEvaluationRecord {
  std::int64_t job_id = 0;
  std::int64_t evaluation_index = 0;
  std::int64_t stage = 0;          // the seed set's stage (the campaign defines its numbering)
  std::string point_key;           // exact text key of the gains (matched exactly on lookup)
  std::string gains_json;          // JSON object variable -> value
  std::string seed_set;            // e.g. "training[0:8]"
  std::int64_t seed_count = 0;
  double objective = 0.0;          // as the optimiser saw it (failure values included)
  bool feasible = true;
  std::string status;              // "ok" | "failures" | "invalid"
  std::int64_t failure_count = 0;
  std::string message;             // why runs failed or the point is invalid ("" stores NULL)
  double wall_time_s = 0.0;
  double created_at = 0.0;         // store clock [s]
  std::vector<CampaignConstraintValue> constraints;
  std::vector<CampaignRunRecord> runs;  // by seed_index (filled when asked for)
};

struct StoreOptions {
  Clock clock = wall_clock_seconds;  // every process on one file must use the same clock
  int busy_timeout_ms = Database::kDefaultBusyTimeoutMs;  // wait for another writer's lock [ms]
  // When a lease expires on the run's max_attempts-th claim the run becomes 'failed' (a run that
  // kills its worker every time must not kill them all); 0 requeues forever.
  int max_attempts = 3;
  // Optional: whether the worker named by a lease owner is certainly gone (the worker sets it to
  // "a process of this host that no longer exists"). A claim first expires such owners' leases,
  // so their runs are requeued at once (attempts counted as for an expired lease), not after it.
  std::function<bool(const std::string& lease_owner)> owner_is_gone = nullptr;
};

// The single read-write connection of a process to a results file.
//
// Thread safety: not thread-safe; one thread at a time (it may be handed between threads).
// Not copyable; movable.
class ResultsStore {
 public:
  // Opens or creates the results file and migrates it to kSchemaVersion.
  // Before SQLite writes anything it refuses, with StorageError and the file left unchanged:
  //   - a file that is not an SQLite database, or an SQLite database that is not an autogyro
  //     results file (another application_id, or tables without our tag);
  //   - a file of a newer schema version;
  //   - a read-only file or directory: the permission bits are checked as well as access(2),
  //     so a file chmod'ed 0444 (or a directory 0555) is refused even for root, who could write
  //     it; SQLite needs the directory writable for the -wal and -shm files;
  //   - a lock held by another connection beyond the busy timeout (when migration must write).
  // ":memory:" opens a private in-memory store (tests).
  explicit ResultsStore(const std::string& path, StoreOptions options = {});
  ~ResultsStore();
  ResultsStore(ResultsStore&&) noexcept;
  ResultsStore& operator=(ResultsStore&&) noexcept;
  ResultsStore(const ResultsStore&) = delete;
  ResultsStore& operator=(const ResultsStore&) = delete;

  // Creates the job (status 'active') and its run_count runs, all 'pending', atomically.
  // Run i gets seeds_and_parameters[i]. Returns the new job id.
  // @throws std::invalid_argument unless run_count >= 1 and run_count == seeds_and_parameters.size().
  std::int64_t create_job(const JobRecord& job, std::int64_t run_count,
                          const std::vector<RunSeed>& seeds_and_parameters);

  // The job as stored (for a worker that needs the spec of a claimed run), or nullopt.
  std::optional<JobRecord> job(std::int64_t job_id);

  // In one transaction: first requeues every expired lease ('running' with lease_expires_at < now
  // -> 'pending'; -> 'failed' at max_attempts; -> 'cancelled' if the job was cancelled), then
  // claims the first pending run of an active job in (job_id, run_index) order, restricted to
  // job_id if given: status 'running', lease_owner = worker_id, lease until now + lease_seconds,
  // attempts + 1. Atomic across processes (UPDATE ... RETURNING inside BEGIN IMMEDIATE).
  // Returns nullopt when nothing is pending.
  // @throws std::invalid_argument unless lease_seconds is finite and > 0 and worker_id non-empty.
  std::optional<ClaimedRun> claim_next_run(const std::string& worker_id, double lease_seconds,
                                           std::optional<std::int64_t> job_id = std::nullopt);

  // As claim_next_run() for up to max_count runs (>= 1), in (job_id, run_index) order.
  std::vector<ClaimedRun> claim_runs(const std::string& worker_id, double lease_seconds,
                                     std::int64_t max_count,
                                     std::optional<std::int64_t> job_id = std::nullopt);

  // Extends to now + lease_seconds the lease of every run worker_id holds ('running'), including
  // leases that have expired but were not yet requeued. Returns how many runs it extended; fewer
  // than the worker holds means some were requeued: their results will be refused (kLeaseLost).
  std::int64_t heartbeat(const std::string& worker_id, double lease_seconds);

  // Writes, in one transaction, each record whose run is 'running' and leased by
  // record.worker_id (and, unless record.attempt is 0, by that attempt): its metrics, series,
  // solver_json and wall time, status 'done' or 'failed' (with the reason), finished_at = now.
  // Records of runs not so leased are skipped and reported; nothing of them is written. As a run
  // leaves 'running' when its result is written, at most one result per run is ever stored: the
  // first accepted one. A stale worker's late result is refused once another worker holds the
  // run; while the stale lease is merely expired (nobody requeued it) the result is still accepted.
  // Jobs with no pending or running run left become 'done'.
  // Returns one outcome per record, in order.
  // @throws std::invalid_argument for a malformed record (empty or duplicate metric name or
  //   channel, dt_s not finite and > 0), StorageError on a database failure; in both cases the
  //   whole batch is rolled back: no record of it is written.
  std::vector<ResultOutcome> store_results(const std::vector<RunResultRecord>& results);

  // Returns worker_id's running runs to 'pending' ('cancelled' for a cancelled job) and undoes
  // their claim (attempts - 1): for a clean shutdown (Ctrl-C). Returns how many runs it released.
  std::int64_t release_runs(const std::string& worker_id);

  // Pending runs -> 'cancelled', job -> 'cancelled' (unless already 'done'). Running runs go on
  // and their results are kept. Returns the number of runs cancelled.
  // @throws StorageError if there is no such job.
  std::int64_t cancel_job(std::int64_t job_id);

  // Cancelled and failed runs -> 'pending' (the failed runs' failure reason, metrics, series and
  // solver stats are deleted; attempts are kept), job -> 'active' (then 'done' at once if nothing
  // is left to run). Returns the number of runs requeued.
  // @throws StorageError if there is no such job.
  std::int64_t resume_job(std::int64_t job_id);

  // ---- Tuning campaigns ----
  // Creates a campaign: a job of kind 'campaign' (job.kind is ignored) with no runs, 'active'.
  std::int64_t create_campaign(const JobRecord& job);
  // The newest job of `kind` with this spec hash, or nullopt (how a campaign is resumed).
  std::optional<std::int64_t> find_job_by_hash(JobKind kind, const std::string& spec_hash);
  // Writes the evaluation with its constraints and runs in one transaction and returns its index
  // (the next free one of the campaign). If (job_id, stage, point_key) is stored already nothing
  // is written and the stored index is returned (the first result wins).
  // @throws std::invalid_argument for an empty point key or a status other than ok, failures,
  //   invalid; StorageError if there is no such job.
  std::int64_t store_evaluation(const CampaignEvaluationRecord& record);
  // The evaluation of this point at this stage, with its constraints and runs, or nullopt.
  std::optional<CampaignEvaluationRecord> find_evaluation(std::int64_t job_id, std::int64_t stage,
                                                          const std::string& point_key);
  // A stored run of this point with this seed at any stage (runs are pure functions of point and
  // seed, so a later stage reuses them), or nullopt.
  std::optional<CampaignRunRecord> find_campaign_run(std::int64_t job_id, const std::string& point_key,
                                                     std::uint64_t seed);
  // Every evaluation of the campaign by index, with constraints (and runs if with_runs).
  std::vector<CampaignEvaluationRecord> evaluations(std::int64_t job_id, bool with_runs = false);
  // job -> 'done' (the campaign finished), or 'active' again when done is false.
  // @throws StorageError if there is no such job.
  void set_campaign_done(std::int64_t job_id, bool done = true);

  const std::string& path() const;

  // The connection, for the regression tables (storage/regression_store.h): fixed SQL, prepared
  // statements, one transaction per operation.
  Database& database();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Counts of a job's runs by status.
struct JobSummary {
  JobRecord job;  // spec_text and provenance_json left empty; job(id) gives them
  std::int64_t pending = 0;
  std::int64_t running = 0;
  std::int64_t done = 0;
  std::int64_t failed = 0;
  std::int64_t cancelled = 0;
};

// One run row as stored. Optional columns are nullopt while not set (times of runs not started,
// the lease of runs not running). lease_owner is the worker holding the lease ('running') or the
// worker that produced the result ('done', 'failed'); empty otherwise.
struct RunRecord {
  std::int64_t job_id = 0;
  std::int64_t run_index = 0;
  std::uint64_t seed = 0;
  std::string parameters_json;
  RunStatus status = RunStatus::kPending;
  std::string failure_reason;
  std::int64_t attempts = 0;
  std::string lease_owner;
  std::optional<double> lease_expires_at;
  std::optional<double> started_at;   // of the last claim
  std::optional<double> finished_at;
  std::optional<double> wall_time_s;
  std::string solver_json;
};

// The lease of a running run (ResultsReader::leases()).
struct LeaseRecord {
  std::int64_t job_id = 0;
  std::int64_t run_index = 0;
  std::string lease_owner;          // the worker id ("host:pid:tag", batch::make_worker_id())
  double lease_expires_at = 0.0;    // store clock [s]
  std::optional<double> started_at; // of this claim
  std::int64_t attempts = 0;        // this claim's attempt
};

// The times and totals of a job's runs as stored (ResultsReader::job_timing()).
struct JobTiming {
  std::optional<double> first_started_at;   // earliest start of a run's (last) claim [store clock s]
  std::optional<double> first_finished_at;  // earliest result stored
  std::optional<double> last_finished_at;   // latest result stored
  std::int64_t finished = 0;                // runs 'done' or 'failed' with a finish time
  double run_wall_time_s = 0.0;             // sum of the finished runs' compute times [s]
  double simulated_s = 0.0;                 // sum of their simulated times (solver_json simulated_s) [s]
  std::int64_t simulated_runs = 0;          // finished runs whose solver_json has simulated_s
};

// run_index -> metric name -> value (nullopt: stored NULL, i.e. not finite). Runs without metrics
// are absent. Metrics of failed runs (partial results) are included; runs() tells their status.
using MetricTable = std::map<std::int64_t, std::map<std::string, std::optional<double>>>;

// A read-only connection for status, export and reports.
//
// The file is opened with SQLite's read-only flag and PRAGMA query_only, so nothing can be
// written through it (not even by database()). Every query is one statement, i.e. a short read
// transaction: a reader does not hold back the writer's checkpoints between calls.
//
// Thread safety: not thread-safe; one thread at a time. Give each thread its own reader.
class ResultsReader {
 public:
  // @throws StorageError if the file does not exist, is not an autogyro results file, has a
  //   schema other than kSchemaVersion (an older one is migrated by opening a ResultsStore once),
  //   or is corrupt.
  explicit ResultsReader(const std::string& path,
                         int busy_timeout_ms = Database::kDefaultBusyTimeoutMs);

  std::vector<JobSummary> job_summaries();  // by job id
  std::optional<JobSummary> job_summary(std::int64_t job_id);
  std::optional<JobRecord> job(std::int64_t job_id);
  std::vector<RunRecord> runs(std::int64_t job_id);  // by run index
  // At most `limit` runs from run index `first_index` on, by run index (a page of a large job).
  std::vector<RunRecord> runs_page(std::int64_t job_id, std::int64_t first_index, std::int64_t limit);
  // At most `limit` runs done or failed after the cursor (finished_at, run_index), in that order:
  // what finished since a client last asked.
  std::vector<RunRecord> runs_finished_after(std::int64_t job_id, double after_s, std::int64_t after_index, std::int64_t limit);
  // The metrics of runs first_index..last_index only.
  MetricTable metrics_of_runs(std::int64_t job_id, std::int64_t first_index, std::int64_t last_index);
  MetricTable metrics(std::int64_t job_id);
  std::vector<std::string> metric_names(std::int64_t job_id);  // sorted, distinct
  // One metric over the runs that have it: (run_index, value), by run index.
  std::vector<std::pair<std::int64_t, std::optional<double>>> metric_values(std::int64_t job_id,
                                                                            const std::string& name);
  // The run's channels, sorted, under their current names: a legacy name stored by an older
  // autogyro ("wind_mps") reads as its rename ("wind_m_s"; storage/series_names.h).
  std::vector<std::string> series_channels(std::int64_t job_id, std::int64_t run_index);
  // The series decoded (channel: the current name asked for, also when the file holds the legacy
  // spelling), or nullopt if the run has no such channel.
  // @throws StorageError if the stored dtype is not 'f64le' or the BLOB is not 8 * sample_count bytes.
  std::optional<SeriesRecord> series(std::int64_t job_id, std::int64_t run_index,
                                     const std::string& channel);

  // The leases of the running runs of one job (or of every job), by (job_id, run_index).
  std::vector<LeaseRecord> leases(std::optional<std::int64_t> job_id = std::nullopt);
  // The job's run times and totals (all zero / nullopt for a job with no run started or no job).
  JobTiming job_timing(std::int64_t job_id);
  // The failed runs' reasons with their counts, most frequent first (then by reason).
  std::vector<std::pair<std::string, std::int64_t>> failure_reasons(std::int64_t job_id);
  // Every stored series of the job (of one run if run_index is given), decoded, in (run index,
  // channel) order, handed to `visit` one at a time (a job's series need not fit in memory at
  // once). Channels carry their current names, as series_channels().
  // @throws StorageError as series(); whatever `visit` throws propagates.
  void for_each_series(std::int64_t job_id, std::optional<std::int64_t> run_index,
                       const std::function<void(std::int64_t run_index, const SeriesRecord& series)>& visit);

  // The evaluations of a tuning campaign by index, with constraints (and runs if with_runs).
  std::vector<CampaignEvaluationRecord> campaign_evaluations(std::int64_t job_id, bool with_runs = false);

  // The read-only connection, for reports' own queries (prepared statements, fixed SQL).
  Database& database();

 private:
  Database database_;
};

}  // namespace autogyro::storage
