// What `autogyro status` says about a job: counts, times, throughput, ETA, failure reasons and
// the lease of every running run with whether its worker is alive. Computed from the results file
// (storage::ResultsReader) and a clock; printed as text or JSON by jobs/service_commands.cc.
//
// Definitions (times on the store's clock: seconds since the UNIX epoch, printed as ISO 8601 UTC):
//   started      the earliest start of any run's claim (a requeued run counts from its last claim);
//   finished     the latest result stored, once no run is pending or running (else none);
//   elapsed      (finished, or now while runs are left) - started;
//   throughput   runs finished (done + failed) per hour of elapsed time, and simulated seconds (of
//                the finished runs' flights, from their solver statistics) per wall second elapsed
//                (and per second of the runs' own compute time: per thread);
//   ETA          the runs left (pending + running) at the throughput so far; none when nothing is
//                finished yet or no worker holds a run of the job that is not known dead (nobody
//                is working on it: see eta_note).
//
// A tuning campaign has no runs: its progress is its evaluations (done of the budget, the best
// feasible objective so far and its constraints, an ETA at the evaluation rate so far).
// Liveness of a lease's worker: batch::lease_owner_state() (same host: its pid checked now).
//
// Thread safety: plain functions; a reader is used by one thread at a time.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "batch/worker.h"
#include "storage/results_store.h"

namespace autogyro::jobs {

struct RunLeaseStatus {
  std::int64_t run_index = 0;
  std::string owner;                  // the worker id
  batch::LeaseOwnerState state = batch::LeaseOwnerState::kUnknown;
  double lease_left_s = 0;            // < 0: expired that long ago
  std::int64_t attempt = 0;
  std::optional<double> running_for_s;  // since this claim
};

// Where a tuning campaign is (its evaluations are its progress; it has no runs).
struct CampaignProgress {
  std::int64_t evaluations = 0;            // stored so far
  std::int64_t budget = 0;                 // the spec's max_evaluations summed over its stages (the
                                           // optimiser may stop earlier); 0 when the spec cannot be read
  std::int64_t feasible = 0;               // evaluations that met every constraint
  std::optional<std::int64_t> best_index;  // the best feasible evaluation (lowest objective)
  std::optional<double> best_objective;
  std::string objective_name;              // e.g. "altitude_deficit_mean_m mean" ("" when unknown)
  std::vector<storage::CampaignConstraintValue> best_constraints;  // at the best evaluation, each with the limit
                                                                   // applied to it (in sample: less the margin)
  std::optional<double> last_evaluation_at;  // store clock [s]
  std::optional<double> eta_s;             // evaluations left at the rate so far (while active)
};

struct JobStatusReport {
  storage::JobSummary summary;
  std::optional<double> started_at;   // store clock [s since the epoch]
  std::optional<double> finished_at;
  std::optional<double> elapsed_s;
  std::int64_t finished = 0;          // runs done or failed
  std::optional<double> runs_per_hour;
  std::optional<double> simulated_per_wall_s;     // simulated s per elapsed wall s
  std::optional<double> simulated_per_compute_s;  // simulated s per s of the runs' compute time
  std::optional<double> eta_s;
  std::string eta_note;               // why there is no ETA, or "" ("done", "no worker holds a run", ...)
  std::vector<std::pair<std::string, std::int64_t>> failure_reasons;  // most frequent first
  std::vector<RunLeaseStatus> leases;  // the running runs, by index
  std::optional<CampaignProgress> campaign;  // a tuning campaign's evaluations
};

using LivenessCheck = std::function<batch::LeaseOwnerState(const std::string& lease_owner)>;

// The report of one job at `now_s`. `liveness` defaults to batch::lease_owner_state.
JobStatusReport job_status(storage::ResultsReader& reader, const storage::JobSummary& summary, double now_s,
                           const LivenessCheck& liveness = {});

// "2026-12-17T10:19:56Z" (UTC, whole seconds; "-" for a non-finite time).
std::string iso8601_utc(double seconds_since_epoch);

// The report as text: a line of counts, then times, throughput and ETA, failure reasons and the
// running runs' leases, each line indented by two spaces.
std::string format_job_status(const JobStatusReport& report);

// The report as the JSON object of `status --json` (the counts as before, plus the fields above;
// times both as numbers [s] and as ISO 8601 text).
nlohmann::json job_status_json(const JobStatusReport& report);

}  // namespace autogyro::jobs
