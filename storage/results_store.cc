#include "storage/results_store.h"

#include "storage/regression_store.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <stdexcept>
#include <type_traits>

namespace autogyro::storage {
namespace {

// ---- Schema ---------------------------------------------------------------------------------------
// Version 1. Invariants enforced by CHECKs:
//   - a run is 'running' exactly when it has a lease expiry time;
//   - a 'failed' run has a reason; metric and channel names are non-empty;
//   - a series BLOB holds exactly 8 * sample_count bytes;
//   - JSON columns are NULL or valid JSON.
// Metrics and series exist only for 'done' and 'failed' runs (store_results writes them with the
// final status; resume_job deletes them before requeueing a failed run).
constexpr const char* kSchemaV1 = R"sql(
PRAGMA application_id = 1095194962;

CREATE TABLE job (
  id              INTEGER PRIMARY KEY,
  kind            TEXT    NOT NULL CHECK (kind IN ('simulation', 'batch', 'campaign', 'regression')),
  name            TEXT    NOT NULL,
  spec_text       TEXT    NOT NULL,
  spec_hash       TEXT    NOT NULL,
  job_seed        INTEGER NOT NULL,
  run_count       INTEGER NOT NULL CHECK (run_count >= 0),
  status          TEXT    NOT NULL CHECK (status IN ('active', 'cancelled', 'done')),
  created_at      REAL    NOT NULL,
  provenance_json TEXT             CHECK (provenance_json IS NULL OR json_valid(provenance_json))
) STRICT;
CREATE INDEX job_by_spec_hash ON job(spec_hash);

CREATE TABLE run (
  job_id           INTEGER NOT NULL REFERENCES job(id) ON DELETE CASCADE,
  run_index        INTEGER NOT NULL CHECK (run_index >= 0),
  seed             INTEGER NOT NULL,
  parameters_json  TEXT             CHECK (parameters_json IS NULL OR json_valid(parameters_json)),
  status           TEXT    NOT NULL CHECK (status IN ('pending', 'running', 'done', 'failed', 'cancelled')),
  failure_reason   TEXT             CHECK (status <> 'failed' OR failure_reason IS NOT NULL),
  attempts         INTEGER NOT NULL DEFAULT 0 CHECK (attempts >= 0),
  lease_owner      TEXT             CHECK (status <> 'running' OR lease_owner IS NOT NULL),
  lease_expires_at REAL             CHECK ((status = 'running') = (lease_expires_at IS NOT NULL)),
  started_at       REAL,
  finished_at      REAL,
  wall_time_s      REAL,
  solver_json      TEXT             CHECK (solver_json IS NULL OR json_valid(solver_json)),
  PRIMARY KEY (job_id, run_index)
) STRICT;
-- Claiming: the pending runs in (job_id, run_index) order.
CREATE INDEX run_pending ON run(job_id, run_index) WHERE status = 'pending';
-- Requeueing expired leases, heartbeat and release by worker.
CREATE INDEX run_lease ON run(lease_expires_at) WHERE status = 'running';
CREATE INDEX run_owner ON run(lease_owner) WHERE status = 'running';
-- Reporting: counts by job and status; "is the job finished".
CREATE INDEX run_by_status ON run(job_id, status);

CREATE TABLE metric (
  job_id    INTEGER NOT NULL,
  run_index INTEGER NOT NULL,
  name      TEXT    NOT NULL CHECK (length(name) > 0),
  value     REAL,   -- NULL: the result was NaN or infinite
  PRIMARY KEY (job_id, run_index, name),
  FOREIGN KEY (job_id, run_index) REFERENCES run(job_id, run_index) ON DELETE CASCADE
) STRICT, WITHOUT ROWID;
-- Reporting: one metric across the runs of a job; distinct names.
CREATE INDEX metric_by_name ON metric(job_id, name);

CREATE TABLE series (
  job_id       INTEGER NOT NULL,
  run_index    INTEGER NOT NULL,
  channel      TEXT    NOT NULL CHECK (length(channel) > 0),
  unit         TEXT    NOT NULL,
  t0           REAL    NOT NULL,
  dt           REAL    NOT NULL CHECK (dt > 0),
  sample_count INTEGER NOT NULL CHECK (sample_count >= 0),
  dtype        TEXT    NOT NULL CHECK (dtype = 'f64le'),
  data         BLOB    NOT NULL CHECK (length(data) = 8 * sample_count),
  PRIMARY KEY (job_id, run_index, channel),
  FOREIGN KEY (job_id, run_index) REFERENCES run(job_id, run_index) ON DELETE CASCADE
) STRICT;

CREATE TABLE equilibrium_cache (
  parameters_hash  TEXT NOT NULL,
  wind_speed_m_s   REAL NOT NULL,
  pitch_at_max_rad REAL,
  max_altitude_m   REAL,
  payload_json     TEXT CHECK (payload_json IS NULL OR json_valid(payload_json)),
  PRIMARY KEY (parameters_hash, wind_speed_m_s)
) STRICT;
)sql";

// Version 2: the evaluations of tuning campaigns. A campaign is a job of kind 'campaign' with no
// runs. An evaluation is written whole (with its constraints and runs) in one transaction, so a
// campaign killed at any moment has only complete evaluations. (stage, point_key) is unique: the
// campaign looks a point up before simulating it.
constexpr const char* kSchemaV2 = R"sql(
CREATE TABLE campaign_evaluation (
  job_id           INTEGER NOT NULL REFERENCES job(id) ON DELETE CASCADE,
  evaluation_index INTEGER NOT NULL CHECK (evaluation_index >= 0),
  stage            INTEGER NOT NULL CHECK (stage >= 0),
  point_key        TEXT    NOT NULL CHECK (length(point_key) > 0),
  gains_json       TEXT    NOT NULL CHECK (json_valid(gains_json)),
  seed_set         TEXT    NOT NULL,
  seed_count       INTEGER NOT NULL CHECK (seed_count >= 0),
  objective        REAL,   -- NULL: not finite (the campaign never stores one)
  feasible         INTEGER NOT NULL CHECK (feasible IN (0, 1)),
  status           TEXT    NOT NULL CHECK (status IN ('ok', 'failures', 'invalid')),
  failure_count    INTEGER NOT NULL CHECK (failure_count >= 0),
  message          TEXT,
  wall_time_s      REAL,
  created_at       REAL    NOT NULL,
  PRIMARY KEY (job_id, evaluation_index),
  UNIQUE (job_id, stage, point_key)
) STRICT;
-- Reusing a point's runs across stages.
CREATE INDEX campaign_evaluation_by_point ON campaign_evaluation(job_id, point_key);

CREATE TABLE campaign_constraint (
  job_id           INTEGER NOT NULL,
  evaluation_index INTEGER NOT NULL,
  position         INTEGER NOT NULL CHECK (position >= 0),  -- the spec's order
  name             TEXT    NOT NULL CHECK (length(name) > 0),
  value            REAL,   -- NULL: not finite
  limit_value      REAL    NOT NULL,
  PRIMARY KEY (job_id, evaluation_index, position),
  UNIQUE (job_id, evaluation_index, name),
  FOREIGN KEY (job_id, evaluation_index) REFERENCES campaign_evaluation(job_id, evaluation_index) ON DELETE CASCADE
) STRICT, WITHOUT ROWID;

CREATE TABLE campaign_run (
  job_id           INTEGER NOT NULL,
  evaluation_index INTEGER NOT NULL,
  seed_index       INTEGER NOT NULL CHECK (seed_index >= 0),
  seed             INTEGER NOT NULL,
  status           TEXT    NOT NULL CHECK (status IN ('done', 'failed')),
  failure_reason   TEXT             CHECK (status <> 'failed' OR failure_reason IS NOT NULL),
  metrics_json     TEXT             CHECK (metrics_json IS NULL OR json_valid(metrics_json)),
  wall_time_s      REAL,
  PRIMARY KEY (job_id, evaluation_index, seed_index),
  FOREIGN KEY (job_id, evaluation_index) REFERENCES campaign_evaluation(job_id, evaluation_index) ON DELETE CASCADE
) STRICT;
CREATE INDEX campaign_run_by_seed ON campaign_run(job_id, seed);
)sql";

const std::vector<std::string>& migrations() {
  static const std::vector<std::string> list = {kSchemaV1, kSchemaV2, regression_schema_v3()};
  return list;
}
static_assert(kApplicationId == 1095194962, "kSchemaV1 spells the application id in decimal");

// ---- Small helpers --------------------------------------------------------------------------------

std::int64_t to_signed(std::uint64_t value) { return std::bit_cast<std::int64_t>(value); }
std::uint64_t to_unsigned(std::int64_t value) { return std::bit_cast<std::uint64_t>(value); }

// Binds text, or NULL for an empty string (the optional JSON columns).
void bind_text_or_null(Statement& statement, int index, const std::string& text) {
  if (text.empty()) {
    statement.bind_null(index);
  } else {
    statement.bind(index, std::string_view(text));
  }
}
// Binds a finite value, NULL otherwise (SQLite would turn NaN into NULL anyway, but not +-inf).
void bind_finite_or_null(Statement& statement, int index, double value) {
  if (std::isfinite(value)) {
    statement.bind(index, value);
  } else {
    statement.bind_null(index);
  }
}
std::optional<double> column_optional_double(const Statement& statement, int index) {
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

void check_lease(const std::string& worker_id, double lease_seconds) {
  if (worker_id.empty()) throw std::invalid_argument("worker_id must not be empty");
  if (!std::isfinite(lease_seconds) || lease_seconds <= 0.0) {
    throw std::invalid_argument("lease_seconds must be finite and > 0, got " + std::to_string(lease_seconds));
  }
}

std::string octal_mode(mode_t mode) {
  char text[8];
  std::snprintf(text, sizeof text, "%04o", static_cast<unsigned>(mode & 07777));
  return text;
}

bool is_memory_path(const std::string& path) { return path.empty() || path == ":memory:"; }

// Refuses a file or directory the user made read-only. Permission bits are checked explicitly
// because access(2) grants root write access whatever the mode; for other users access(2) also
// covers ownership and read-only mounts.
void check_writable(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path file = fs::absolute(path);
  struct stat info {};
  if (::stat(file.c_str(), &info) == 0) {
    if (!S_ISREG(info.st_mode)) throw StorageError("database '" + path + "' is not a regular file");
    if ((info.st_mode & (S_IWUSR | S_IWGRP | S_IWOTH)) == 0 || ::access(file.c_str(), W_OK) != 0) {
      throw StorageError("database '" + path + "' is read-only (mode " + octal_mode(info.st_mode) +
                         "); cannot open it for writing. Open it with ResultsReader, or make it writable");
    }
  }
  const fs::path directory = file.parent_path();
  if (::stat(directory.c_str(), &info) != 0) {
    throw StorageError("database '" + path + "': directory '" + directory.string() +
                       "' does not exist: " + std::strerror(errno));
  }
  if ((info.st_mode & (S_IWUSR | S_IWGRP | S_IWOTH)) == 0 || ::access(directory.c_str(), W_OK) != 0) {
    throw StorageError("database '" + path + "': directory '" + directory.string() + "' is read-only (mode " +
                       octal_mode(info.st_mode) + "); SQLite must create the -wal and -shm files there");
  }
}

std::uint32_t big_endian_u32(const unsigned char* bytes) {
  return (std::uint32_t{bytes[0]} << 24) | (std::uint32_t{bytes[1]} << 16) | (std::uint32_t{bytes[2]} << 8) |
         std::uint32_t{bytes[3]};
}

// Checks an existing file's 100-byte SQLite header (format magic, user_version at offset 60,
// application_id at 68) before any SQLite connection can modify it (opening read-write would
// switch a foreign database to WAL). An empty or absent file is a new store. Returns true if the
// header is ambiguous (an SQLite file without our tag and version 0: new only if it has no tables).
bool check_header(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;  // absent: SQLite creates it
  unsigned char header[100] = {};
  in.read(reinterpret_cast<char*>(header), sizeof header);
  const auto bytes = in.gcount();
  if (bytes == 0) return false;  // empty file: SQLite treats it as a new database
  if (bytes < static_cast<std::streamsize>(sizeof header) || std::memcmp(header, "SQLite format 3", 16) != 0) {
    throw StorageError("database '" + path + "': file is not a database (no SQLite header); left unchanged");
  }
  const auto version = static_cast<std::int32_t>(big_endian_u32(header + 60));
  const auto application_id = static_cast<std::int32_t>(big_endian_u32(header + 68));
  if (application_id != kApplicationId && application_id != 0) {
    char text[64];
    std::snprintf(text, sizeof text, "application_id 0x%08x, expected 0x%08x",
                  static_cast<unsigned>(application_id), static_cast<unsigned>(kApplicationId));
    throw StorageError("database '" + path + "' is not an autogyro results file (" + text + "); left unchanged");
  }
  if (version > kSchemaVersion) {
    throw StorageError("database '" + path + "' has schema version " + std::to_string(version) +
                       ", newer than this program's " + std::to_string(kSchemaVersion) +
                       "; use a newer autogyro (file left unchanged)");
  }
  return application_id == 0;
}

// For the ambiguous header. The header on disk may be stale: another live connection may have
// created the schema, tag included, in the WAL without checkpointing it yet. So ask SQLite (read
// only, it sees the WAL): our tag, or no tag and no schema at all (a new file), is fine.
void check_no_foreign_schema(const std::string& path, int busy_timeout_ms) {
  Database probe(path, OpenMode::kReadOnly, busy_timeout_ms);
  const auto application_id = std::stoll(probe.pragma_text("application_id"));
  if (application_id == kApplicationId) return;  // the version is checked again by migrate()
  Statement count(probe, "SELECT count(*) FROM sqlite_schema");
  count.step();
  if (application_id != 0 || count.column_int(0) != 0) {
    throw StorageError("database '" + path + "' is an SQLite database but not an autogyro results file " +
                       "(application_id " + std::to_string(application_id) + ", " +
                       std::to_string(count.column_int(0)) + " schema objects); left unchanged");
  }
}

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

int record_wal_frames(void* context, sqlite3* /*connection*/, const char* /*schema*/, int frames) {
  *static_cast<int*>(context) = frames;
  return SQLITE_OK;
}

}  // namespace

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

// ---- Series encoding --------------------------------------------------------------------------------

std::vector<unsigned char> encode_f64le(const std::vector<double>& samples) {
  std::vector<unsigned char> bytes(samples.size() * sizeof(double));
  if constexpr (std::endian::native == std::endian::little) {
    if (!samples.empty()) std::memcpy(bytes.data(), samples.data(), bytes.size());
  } else {
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const auto bits = std::bit_cast<std::uint64_t>(samples[k]);
      for (int b = 0; b < 8; ++b) bytes[8 * k + b] = static_cast<unsigned char>(bits >> (8 * b));
    }
  }
  return bytes;
}

std::vector<double> decode_f64le(const std::vector<unsigned char>& bytes, std::int64_t sample_count,
                                 std::string_view what) {
  if (sample_count < 0 || bytes.size() != static_cast<std::size_t>(sample_count) * sizeof(double)) {
    throw StorageError(std::string(what) + ": series BLOB has " + std::to_string(bytes.size()) +
                       " bytes, expected 8 * sample_count = 8 * " + std::to_string(sample_count));
  }
  std::vector<double> samples(static_cast<std::size_t>(sample_count));
  if constexpr (std::endian::native == std::endian::little) {
    if (!samples.empty()) std::memcpy(samples.data(), bytes.data(), bytes.size());
  } else {
    for (std::size_t k = 0; k < samples.size(); ++k) {
      std::uint64_t bits = 0;
      for (int b = 0; b < 8; ++b) bits |= std::uint64_t{bytes[8 * k + b]} << (8 * b);
      samples[k] = std::bit_cast<double>(bits);
    }
  }
  return samples;
}

// ---- ResultsStore -----------------------------------------------------------------------------------

namespace {
// The job columns in the order read_job() expects.
constexpr const char* kJobColumns =
    "id, kind, name, spec_text, spec_hash, job_seed, run_count, status, created_at, provenance_json";

JobRecord read_job(const Statement& row) {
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

std::string run_name(const std::string& path, std::int64_t job_id, std::int64_t run_index) {
  return "database '" + path + "': job " + std::to_string(job_id) + " run " + std::to_string(run_index);
}

// ---- Campaign evaluations (shared by the store and the reader) --------------------------------------

constexpr const char* kEvaluationColumns =
    "job_id, evaluation_index, stage, point_key, gains_json, seed_set, seed_count, objective, feasible, status, "
    "failure_count, message, wall_time_s, created_at";

CampaignEvaluationRecord read_evaluation_row(const Statement& row) {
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

CampaignRunRecord read_campaign_run_row(const Statement& row) {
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
void complete_evaluation(Database& database, CampaignEvaluationRecord& record, bool with_runs) {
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

std::vector<CampaignEvaluationRecord> read_evaluations(Database& database, std::int64_t job_id, bool with_runs) {
  Statement select(database, std::string("SELECT ") + kEvaluationColumns +
                                 " FROM campaign_evaluation WHERE job_id = ?1 ORDER BY evaluation_index");
  select.bind(1, job_id);
  std::vector<CampaignEvaluationRecord> records;
  while (select.step()) records.push_back(read_evaluation_row(select));
  for (CampaignEvaluationRecord& record : records) complete_evaluation(database, record, with_runs);
  return records;
}

}  // namespace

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
      database.migrate(migrations());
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
  Statement upsert_equilibrium{database,
                               "INSERT OR REPLACE INTO equilibrium_cache(parameters_hash, wind_speed_m_s, "
                               "pitch_at_max_rad, max_altitude_m, payload_json) VALUES (?1, ?2, ?3, ?4, ?5)"};
  Statement select_equilibrium{database,
                               "SELECT pitch_at_max_rad, max_altitude_m, payload_json FROM equilibrium_cache "
                               "WHERE parameters_hash = ?1 AND wind_speed_m_s = ?2"};
};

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

void ResultsStore::store_equilibrium(const EquilibriumRecord& record) {
  Impl& s = *impl_;
  s.transaction("storing an equilibrium", [&] {
    Use use(s.upsert_equilibrium);
    use->bind(1, std::string_view(record.parameters_hash)).bind(2, record.wind_speed_m_s);
    bind_finite_or_null(*use, 3, record.pitch_at_max_rad.value_or(std::numeric_limits<double>::quiet_NaN()));
    bind_finite_or_null(*use, 4, record.max_altitude_m.value_or(std::numeric_limits<double>::quiet_NaN()));
    bind_text_or_null(*use, 5, record.payload_json);
    use->step();
  });
}

std::optional<EquilibriumRecord> ResultsStore::find_equilibrium(const std::string& parameters_hash,
                                                                double wind_speed_m_s) {
  Use use(impl_->select_equilibrium);
  use->bind(1, std::string_view(parameters_hash)).bind(2, wind_speed_m_s);
  if (!use->step()) return std::nullopt;
  EquilibriumRecord record;
  record.parameters_hash = parameters_hash;
  record.wind_speed_m_s = wind_speed_m_s;
  record.pitch_at_max_rad = column_optional_double(*use, 0);
  record.max_altitude_m = column_optional_double(*use, 1);
  record.payload_json = use->column_text(2);
  return record;
}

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

std::vector<RunRecord> ResultsReader::runs(std::int64_t job_id) {
  Statement select(database_,
                   "SELECT job_id, run_index, seed, parameters_json, status, failure_reason, attempts, lease_owner, "
                   "lease_expires_at, started_at, finished_at, wall_time_s, solver_json "
                   "FROM run WHERE job_id = ?1 ORDER BY run_index");
  select.bind(1, job_id);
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

MetricTable ResultsReader::metrics(std::int64_t job_id) {
  Statement select(database_, "SELECT run_index, name, value FROM metric WHERE job_id = ?1");
  select.bind(1, job_id);
  MetricTable table;
  while (select.step()) {
    table[select.column_int(0)][select.column_text(1)] = column_optional_double(select, 2);
  }
  return table;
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
  while (select.step()) channels.push_back(select.column_text(0));
  return channels;
}

std::optional<SeriesRecord> ResultsReader::series(std::int64_t job_id, std::int64_t run_index,
                                                  const std::string& channel) {
  Statement select(database_,
                   "SELECT unit, t0, dt, sample_count, dtype, data FROM series "
                   "WHERE job_id = ?1 AND run_index = ?2 AND channel = ?3");
  select.bind(1, job_id).bind(2, run_index).bind(3, std::string_view(channel));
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

}  // namespace autogyro::storage
