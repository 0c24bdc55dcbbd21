// Executes one run of a job: the unit of work of every worker, thread or MPI rank.
//
// execute_run() never throws: an invalid sampled scenario, a failed flight or any exception
// becomes a failed RunResultRecord with its reason, so a batch always goes on. The record carries
// the metrics (all of core::RunMetrics), the decimated series, solver statistics and wall time.
//
// The runner knows no spec format: jobs turns a spec into a PreparedJob (jobs/job_spec.h:
// prepared_job(), job_spec_preparer()), whose scenario factory builds each run's scenario.
//
// Thread safety: may run concurrently on any number of threads (a PreparedJob is read-only and its
// factory must be safe to call concurrently).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "core/closed_loop.h"
#include "storage/results_store.h"

namespace autogyro::batch {

// The scenario of one run from its seed and its sampled values (parameters_json, as stored by the
// job's design). May throw for a sampled value that makes the scenario invalid (execute_run then
// records the run as failed with the message). Called concurrently: must be thread-safe.
using ScenarioFactory = std::function<core::ClosedLoopScenario(std::uint64_t seed, const std::string& parameters_json)>;

// A job as the runner executes it: how each run's scenario is built and which series are stored.
struct PreparedJob {
  ScenarioFactory scenario_for_run;
  double series_period_s = 10.0;         // decimated series stored for every run (0: none)
  double flagged_series_period_s = 1.0;  // series stored for failed runs (0: as series_period_s)
};

// Turns a stored job's spec text into a PreparedJob (jobs parses the spec: job_spec_preparer()).
// @throws for a spec that does not parse; the worker then fails the job's runs with the message.
using JobPreparer = std::function<PreparedJob(std::int64_t job_id, const std::string& spec_text)>;

// Runs run `run_index` of `job` with `seed` and `parameters_json` (as stored by the design).
// `cache` is the caller's model cache (core/model_cache.h: the worker's, shared by its threads);
// the result does not depend on what it holds.
// The record's job_id, worker_id and attempt are left for the caller (result_for(claim)).
// `progress`, when given, sees the simulated time as core::run_closed_loop reports it (replay).
storage::RunResultRecord execute_run(const PreparedJob& job, std::int64_t run_index, std::uint64_t seed,
                                     const std::string& parameters_json, core::ModelCache& cache,
                                     const std::function<void(double)>& progress = {}) noexcept;

// The record execute_run() stores for a flight already flown from `scenario` (metrics, failure,
// decimated series, solver statistics; wall_time_s left 0), e.g. for `simulate --report`.
storage::RunResultRecord flight_record(const PreparedJob& job, const core::ClosedLoopScenario& scenario,
                                       const core::ClosedLoopRun& run);

// The same flight with its full ClosedLoopRun (for replay, which writes the files of simulate).
core::ClosedLoopRun execute_flight(const PreparedJob& job, std::uint64_t seed, const std::string& parameters_json,
                                   core::ModelCache& cache, const std::function<void(double)>& progress = {});

// Channels stored per run: name, unit, and how each is read from a sample.
const std::vector<std::pair<std::string, std::string>>& series_channels();

}  // namespace autogyro::batch
