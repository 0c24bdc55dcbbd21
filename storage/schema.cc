#include "storage/schema.h"

#include "storage/regression_store.h"
#include "storage/results_store.h"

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

}  // namespace

const std::vector<std::string>& results_schema_migrations() {
  static const std::vector<std::string> list = {kSchemaV1, kSchemaV2, regression_schema_v3()};
  return list;
}
static_assert(kApplicationId == 1095194962, "kSchemaV1 spells the application id in decimal");

}  // namespace autogyro::storage
