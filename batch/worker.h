// The worker service (`autogyro worker`): claims pending runs from the results file by lease,
// executes them on N threads with the batch executor and stores the results, until nothing is
// pending (--once) or until stopped.
//
//   open the store (the process's single read-write connection; ONE thread uses it: this one)
//   loop: claim up to claim_batch runs (requeues expired leases of dead workers first)
//         prepare each new job once from its spec text with the JobPreparer from jobs (cached by
//           job id; a spec that no longer parses fails its runs with the parse error as reason)
//         execute_batch(claims, execute_run): results stored in one transaction per up to
//           store_batch results or store_period; leases renewed (heartbeat) every heartbeat period
//         nothing pending: --once returns; otherwise poll every poll_period
//
// Signals: while run_worker() runs, SIGINT and SIGTERM make it stop claiming; the runs in flight
// finish and are stored, claimed runs not started are released (back to 'pending'), and it
// returns normally. A second SIGINT/SIGTERM (`timeout` may send one to the process and one to its
// group) releases the claimed runs (back to 'pending', as a clean stop does; results not yet stored
// are lost), then restores the default action and re-raises it: the process dies. A third kills at once.
// Leases of dead workers on the same host (host:pid of the worker id, no such process) are requeued
// by the next claim at once, without waiting for them to expire.
// A lock held by another connection is waited for busy_timeout_ms, and a store call tried again
// busy_retries times, before the worker gives up (exit 2; computed results not stored are lost).
// The previous handlers are restored on return.
// A worker killed outright (SIGKILL, power loss) leaves its runs 'running'; the next claim by any
// worker after their lease expired puts them back to 'pending' (ResultsStore::claim_runs). As a
// result is written with its run's status in one transaction, nothing stored is lost or doubled.
//
// Determinism: a run's result is a pure function of (spec, run index, seed); the worker adds no
// shared state, so the stored results do not depend on --threads, the claim batch size, MPI,
// interruptions or which worker ran which run.
//
// Errors: std::invalid_argument for options out of range or a database that does not exist
// (a worker never creates one; `submit` does), storage::StorageError for a database that cannot
// be opened (read-only, corrupt, locked, not an autogyro file) or fails while running. In the
// latter case the worker first tries to release its claimed runs.
//
// Thread safety: one run_worker() per process at a time (it installs process-wide signal handlers).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "batch/run_execution.h"

namespace autogyro::batch {

struct WorkerOptions {
  std::string database_path = "autogyro.db";
  int threads = 0;                        // OpenMP threads; 0: omp_get_max_threads() (1 per rank with mpi)
  bool once = false;                      // return when nothing is pending (else poll until stopped)
  std::optional<std::int64_t> job_id;     // work on this job only
  std::vector<std::int64_t> job_ids;      // or on these jobs only (not with mpi): claims fill up
                                          // from them in order (a regression suite's cases)
  bool mpi = false;                       // rank 0 writes, other ranks compute (batch/mpi_worker.h)
  double lease_seconds = 60.0;            // lease of a claimed run [s] (> 0)
  double heartbeat_seconds = 0.0;         // lease renewal period [s]; 0: min(10, lease / 3)
  double poll_seconds = 1.0;              // wait between claims when nothing is pending [s]
  std::int64_t claim_batch = 0;           // runs per claim; 0: the threads (what it executes at once)
  std::size_t store_batch = 16;           // results per store transaction (at most)
  double store_period_s = 1.0;            // a result waits at most this long to be stored [s]
  std::string worker_id;                  // "": hostname:pid:random
  int busy_timeout_ms = 30000;            // wait for another connection's write lock [ms] ...
  int busy_retries = 4;                   // ... and try a store call again this often before giving up
  bool handle_signals = true;             // install the SIGINT/SIGTERM handlers
  const std::atomic<bool>* stop = nullptr;  // optional: set to stop as a signal would
  std::string progress_label;             // "": "worker" or "worker (job N)"
  // Optional: sees every batch of results after the store call, on the worker's thread, with the
  // store's outcome of each (an in-process caller that keeps the records, e.g. regress).
  std::function<void(const std::vector<storage::RunResultRecord>&, const std::vector<storage::ResultOutcome>&)>
      on_stored;
  // The build's revision (jobs: build_git_commit()). A clean build's revision lets the worker share
  // true maxima with the other workers of the file through its equilibrium cache
  // (batch/maximum_archive.h); empty or "-dirty": each worker keeps them in memory only.
  std::string model_revision;
};

struct WorkerSummary {
  std::string worker_id;
  std::int64_t done = 0;                  // results stored as 'done'
  std::int64_t failed = 0;                // results stored as 'failed'
  std::int64_t refused = 0;               // results the store refused (lease lost, cancelled, ...)
  std::int64_t released = 0;              // claimed runs released unstarted (interrupted)
  std::int64_t stored_after_stop = 0;     // results stored after the stop (runs in flight or awaiting storage)
  std::int64_t batches = 0;               // claims that returned work
  bool interrupted = false;               // stopped by a signal or the stop flag
  int threads = 0;                        // compute threads (per rank with mpi)
  int ranks = 1;                          // MPI ranks (1 without mpi)
  double wall_time_s = 0;                 // of run_worker() [s]
  double compute_wall_time_s = 0;         // inside batches, from claim to last result stored [s]
  double store_time_s = 0;                // inside ResultsStore::store_results() [s]
  double storage_time_s = 0;              // inside any store call (claims, heartbeats, stores, release) [s]
  double run_time_s = 0;                  // sum of the runs' own compute times [s]
};

// Runs the service loop. `prepare` turns each claimed job's stored spec text into a PreparedJob
// (jobs: job_spec_preparer()); it is called on this thread, once per job. Progress (runs done,
// failed, rate, ETA) goes to `err` through ProgressReporter; the final summary line to `out`.
// @throws as listed under Errors above.
WorkerSummary run_worker(const WorkerOptions& options, const JobPreparer& prepare, std::ostream& out, std::ostream& err);

// "host:pid:8 hex digits".
std::string make_worker_id();

// A worker id split into its host and pid; nullopt for a name not of make_worker_id()'s form.
struct WorkerIdentity {
  std::string host;
  long pid = 0;
};
std::optional<WorkerIdentity> parse_worker_id(const std::string& worker_id);

// Whether the worker holding a lease is alive, as far as this process can tell at once:
//   kAlive    it runs on this host and a process with its pid exists (kill(pid, 0) succeeds or
//             fails with EPERM), or it is this process;
//   kGone     it ran on this host and no process with its pid exists (ESRCH): dead now, and the
//             next claim requeues its runs without waiting for the lease to expire;
//   kUnknown  another host or a name of another form: only its lease expiry tells.
// A pid reused by another process reads as alive (the lease expiry then decides).
enum class LeaseOwnerState { kAlive, kGone, kUnknown };
LeaseOwnerState lease_owner_state(const std::string& lease_owner);
std::string_view to_string(LeaseOwnerState state);  // "alive", "dead", "unknown"
// This host's name as worker ids carry it.
std::string this_host_name();

// The summary as one line: "6 runs done, 0 failed in 12.3 s (29.3 runs/min on 2 threads); storage
// 0.05 % of the time (0.002 s storing results)", plus refusals and interruption when there were any.
std::string describe(const WorkerSummary& summary);

// True from the first SIGINT/SIGTERM received during run_worker() until the next run_worker().
bool stop_signal_received();

}  // namespace autogyro::batch
