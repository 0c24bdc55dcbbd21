// Pieces shared by the local worker (batch/worker.cc) and the MPI worker (batch/mpi_worker.cc).
// Internal to batch/ (the jobs subcommands use require_existing_database()); not a public interface.
#pragma once

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <thread>
#include <vector>

#include "batch/batch_executor.h"
#include "batch/progress.h"
#include "batch/run_execution.h"
#include "batch/worker.h"
#include "storage/results_store.h"

namespace autogyro::batch::detail {

// The process-wide stop flag set by the SIGINT/SIGTERM handler (lock-free, so signal-safe).
std::atomic<bool>& stop_flag();

// Installs the SIGINT/SIGTERM handlers for its lifetime (first signal: set stop_flag() and write
// `message` to stderr; second: default action, re-raised) and clears stop_flag(). Restores the
// previous handlers on destruction. `install` false: only clears the flag.
inline constexpr const char* kStopMessage = "autogyro worker: stopping: finishing the runs in flight (press Ctrl-C again to abort)";
//
// With `on_abort`, the second signal does not kill at once: a watcher thread calls on_abort()
// (the worker releases its claimed runs there, so they are not left 'running' until their lease
// expires), then the default action is restored and the signal re-raised. A third signal kills at
// once (on_abort stuck on a locked database).
class SignalGuard {
 public:
  explicit SignalGuard(bool install, const std::string& message = kStopMessage, std::function<void()> on_abort = {});
  ~SignalGuard();
  SignalGuard(const SignalGuard&) = delete;
  SignalGuard& operator=(const SignalGuard&) = delete;

 private:
  bool installed_;
  struct sigaction previous_interrupt_ {};
  struct sigaction previous_terminate_ {};
  std::function<void()> on_abort_;
  std::atomic<bool> watching_{false};
  std::thread watcher_;
};

// Whether the worker named by a lease owner ("host:pid:tag", make_worker_id()) is certainly gone:
// it ran on this host and no process with its pid exists (kill(pid, 0) fails with ESRCH). Any
// other owner (another host, an unparsable name, this process, a live pid) is not known to be gone.
bool lease_owner_is_gone(const std::string& lease_owner);

// Calls `call`; while it throws a StorageError for a lock held by another connection (after the
// store's busy timeout), tries again up to `retries` times, saying so on `err`.
template <typename Call>
auto retry_when_busy(int retries, std::ostream& err, const char* what, Call&& call) -> decltype(call()) {
  for (int attempt = 0;; ++attempt) {
    try {
      return call();
    } catch (const storage::StorageError& error) {
      if (!error.is_busy() || attempt >= retries) throw;
      err << "autogyro worker: " << what << ": the database is locked by another connection; trying again ("
          << attempt + 1 << " of " << retries << ")\n";
    }
  }
}

// Prepared jobs by job id: each job's spec text is prepared (parsed, with the JobPreparer) once. A
// spec that does not parse is kept as its error message, and its runs fail with it.
// Thread safety: prepare() on one thread; find() may then be called concurrently (read-only).
class SpecCache {
 public:
  struct Entry {
    std::shared_ptr<const PreparedJob> job;  // null when the text did not parse (or the job is gone)
    std::string error;
  };
  explicit SpecCache(JobPreparer prepare) : prepare_(std::move(prepare)) {}
  // Prepares the job unless cached. `load_text` returns the spec text (nullopt: no such job).
  void prepare(std::int64_t job_id, const std::function<std::optional<std::string>()>& load_text);
  bool contains(std::int64_t job_id) const { return entries_.count(job_id) != 0; }
  const Entry& find(std::int64_t job_id) const;  // prepared before

 private:
  JobPreparer prepare_;
  std::map<std::int64_t, Entry> entries_;
};

// The work function of every worker: execute_run() with the claim's prepared job and the worker's
// model cache, or a failed record naming why the spec is not usable. Never throws.
storage::RunResultRecord execute_claim(const SpecCache& specs, core::ModelCache& cache,
                                       const storage::ClaimedRun& claim) noexcept;
// execute_claim() as the batch executor's work function (holds `specs` and `cache` by reference).
WorkFunction execute_claim_function(const SpecCache& specs, core::ModelCache& cache);

// Progress of a worker over its life: runs finished (done and failed) out of the runs left in its
// scope. A new ProgressReporter (bar, rate, ETA) starts when more work than expected appears. The
// first bar's 0 % line announces the set-up (reference equilibria); its ETA excludes it.
class WorkerProgress {
 public:
  WorkerProgress(std::ostream& stream, std::string label);
  void set_remaining(std::int64_t remaining);  // runs still pending or running in scope, not yet finished here
  void update(std::int64_t finished, std::int64_t failed);
  void finish(const std::string& detail);

 private:
  std::ostream& stream_;
  std::string label_;
  std::unique_ptr<ProgressReporter> reporter_;
  std::int64_t total_ = 0, base_ = 0, finished_ = 0, failed_ = 0;  // base_: finished before this bar
  bool announced_setup_ = false;  // the first bar names the set-up (its 0 % line)
};

// Tallies what store_results() answered for `results` into `summary`: run time, done or failed
// when stored (and stored after a stop, when `after_stop`), refused otherwise, each refused result
// named on `err` after `who` ("autogyro worker", "autogyro worker --mpi").
void tally_stored(const std::vector<storage::RunResultRecord>& results, const std::vector<storage::ResultOutcome>& outcomes,
                  bool after_stop, const char* who, std::ostream& err, WorkerSummary& summary);

// Runs left (pending + running) in the worker's scope: one job or every active job.
std::int64_t remaining_runs(storage::ResultsReader& reader, std::optional<std::int64_t> job_id);

// The leases that workers other than `worker_id` hold on runs of the worker's scope
// (options.job_id, options.job_ids, or every active job), by (job, run).
std::vector<storage::LeaseRecord> leases_held_elsewhere(storage::ResultsReader& reader, const WorkerOptions& options,
                                                        const std::string& worker_id);

// What a --once worker waits for, as one line: "2 runs leased by other workers (job 1 run 3 by
// host:42:0abc, alive, lease expires in 40 s; ...)". `now_s` on the store's clock.
std::string describe_leases_waited_for(const std::vector<storage::LeaseRecord>& leases, double now_s);

// @throws std::invalid_argument naming the path if no file exists there (a worker, status, ...
// never creates a database; only submit and run do).
void require_existing_database(const std::string& path);

// Checks the options a worker uses. @throws std::invalid_argument naming the option.
void validate_worker_options(const WorkerOptions& options);

double heartbeat_period_s(const WorkerOptions& options);

// Seconds since `start` on the steady clock.
double seconds_since(std::chrono::steady_clock::time_point start);

}  // namespace autogyro::batch::detail
