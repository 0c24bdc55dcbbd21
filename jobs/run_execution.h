// Executes one run of a job: the unit of work of every worker, thread or MPI rank.
//
// execute_run() never throws: an invalid sampled scenario, a failed flight or any exception
// becomes a failed RunResultRecord with its reason, so a batch always goes on. The record carries
// the metrics (all of core::RunMetrics), the decimated series, solver statistics and wall time.
//
// Thread safety: may run concurrently on any number of threads (a spec is read-only).
#pragma once

#include <cstdint>
#include <string>

#include "core/closed_loop.h"
#include "jobs/job_spec.h"
#include "storage/results_store.h"

namespace autogyro::jobs {

// Runs run `run_index` of `spec` with `seed` and `parameters_json` (as stored by the design).
// The record's job_id, worker_id and attempt are left for the caller (result_for(claim)).
storage::RunResultRecord execute_run(const JobSpec& spec, std::int64_t run_index, std::uint64_t seed,
                                     const std::string& parameters_json) noexcept;

// The same flight with its full ClosedLoopRun (for replay, which writes the files of simulate).
core::ClosedLoopRun execute_flight(const JobSpec& spec, std::uint64_t seed, const std::string& parameters_json);

// Channels stored per run: name, unit, and how each is read from a sample.
const std::vector<std::pair<std::string, std::string>>& series_channels();

}  // namespace autogyro::jobs
