// The OpenMP batch executor: runs a list of claimed runs on N threads, one single-threaded
// simulation per thread, and hands every result to ONE thread, the caller's, which is the only
// thread that may touch the results store (engineering-notes A3: workers compute, one thread writes).
//
//   caller's thread                                 compute thread (std::thread)
//   ---------------                                 ----------------------------
//   execute_batch() ── starts ──────────────────►   #pragma omp parallel for schedule(dynamic, 1)
//     loop: wait on the result queue (bounded)  ◄──   each OpenMP thread: work(item) -> push result
//           sink(up to K results, or older than T)    (blocks while the queue is full: backpressure)
//           progress(counts), tick() every period
//     joins the compute thread, returns the summary
//
// Determinism: the executor adds no state shared between items (no RNG, no accumulator): each
// result is the work function of its own item, so the set of results does not depend on the
// thread count, the claim batch size or the order in which items finish. Only the ORDER in which
// results reach the sink varies; consumers must not depend on it (the store does not).
//
// Nested parallelism is turned off inside the region (omp_set_max_active_levels(1), dynamic
// adjustment off): a work function that opens its own parallel region runs it on one thread
// (engineering-notes pitfall 16).
//
// Errors:
//   - An exception thrown by the work function never leaves the parallel region: it becomes a
//     failed record for that item ("work function threw: <what>") and the other items go on.
//   - An exception thrown by the sink, progress or tick callback (on the caller's thread) stops
//     the batch as the stop flag does: no new item starts, items in flight finish, their results
//     are discarded (not sunk), the compute thread is joined, and execute_batch() rethrows it.
//     Runs whose results were discarded stay leased by the caller's claim; the caller releases
//     them or lets their lease expire.
//   - std::invalid_argument for options out of range (before anything runs).
//
// Thread safety: execute_batch() may be called from any thread; the callbacks are all called on
// that thread, never concurrently with each other. The work function is called concurrently from
// up to `threads` OpenMP threads and must be safe for that (it reads shared data only).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <vector>

#include "storage/results_store.h"

namespace autogyro::batch {

// Computes the result of one claimed run. Should not throw (batch::execute_run never does); if it
// does, the executor records the item as failed. The executor addresses the returned record to
// its claim (job_id, run_index, worker_id and attempt are overwritten from the item).
using WorkFunction = std::function<storage::RunResultRecord(const storage::ClaimedRun&)>;

// Receives finished results, in finishing order, on the caller's thread. The records may be
// moved from. Called with 1..sink_batch_size records.
using ResultSink = std::function<void(std::vector<storage::RunResultRecord>& results)>;

// Counts so far in this batch, reported on the caller's thread each time results arrive.
struct BatchProgress {
  std::int64_t total = 0;     // items in the batch
  std::int64_t finished = 0;  // results computed (done + failed), whether sunk yet or not
  std::int64_t failed = 0;    // of which failed records
};

struct BatchCallbacks {
  ResultSink sink;                                       // required
  std::function<void(const BatchProgress&)> progress;    // optional
  std::function<void()> tick;                            // optional: about every tick_period
};

struct ExecutorOptions {
  int threads = 0;                    // OpenMP threads; 0: omp_get_max_threads(). Never more than items.
  std::size_t sink_batch_size = 16;   // K: at most this many records per sink call (>= 1)
  std::chrono::milliseconds sink_delay{1000};  // T: a result waits at most this long for the sink (>= 0)
  std::size_t queue_capacity = 0;     // results computed but not yet taken by the caller; 0: 4 x threads
  std::chrono::milliseconds tick_period{250};  // how often tick() is called while the batch runs (> 0)
};

struct BatchSummary {
  int threads = 0;                    // threads actually used
  std::int64_t finished = 0;          // results handed to the sink
  std::int64_t failed = 0;            // of which failed records
  std::int64_t discarded = 0;         // results computed but not sunk (a callback threw)
  std::vector<std::size_t> not_started;  // indices of items skipped because of the stop flag
  double wall_time_s = 0;             // of the whole call [s]
  double sink_time_s = 0;             // inside the sink [s]
  double work_time_s = 0;             // sum over items of the time inside the work function [s]
};

// Runs every item through `work` and hands the results to callbacks.sink; returns when every
// started item's result has been sunk. `stop`, when given and set (by any thread or a signal
// handler), stops items from starting; items already started finish and are sunk. Items skipped
// are listed in BatchSummary::not_started (their claims are still held by the caller).
// @throws std::invalid_argument if callbacks.sink is empty or an option is out of range;
//         rethrows what a callback threw (see Errors above); std::system_error if no thread can start.
BatchSummary execute_batch(const std::vector<storage::ClaimedRun>& items, const WorkFunction& work,
                           const BatchCallbacks& callbacks, const ExecutorOptions& options = {},
                           const std::atomic<bool>* stop = nullptr);

// The thread count used for `requested` (0: omp_get_max_threads()), at least 1.
int resolve_thread_count(int requested);

// The largest thread count any command accepts (--threads, WorkerOptions::threads):
// max(256, 4 x the hardware threads). 0 means one thread per core (OpenMP's default).
int max_thread_count();

}  // namespace autogyro::batch
