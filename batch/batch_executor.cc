#include "batch/batch_executor.h"

#include <omp.h>

#include <algorithm>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

namespace autogyro::batch {
namespace {

using SteadyClock = std::chrono::steady_clock;

double seconds_since(SteadyClock::time_point start) {
  return std::chrono::duration<double>(SteadyClock::now() - start).count();
}

// Results on their way from the OpenMP threads to the caller's thread. Bounded: a producer
// waits while it is full, so a slow sink slows the computation instead of filling memory.
class ResultQueue {
 public:
  explicit ResultQueue(std::size_t capacity) : capacity_(capacity) {}

  // Called by OpenMP threads. Never throws except std::bad_alloc.
  void push(storage::RunResultRecord&& record) {
    std::unique_lock<std::mutex> lock(mutex_);
    not_full_.wait(lock, [&] { return queue_.size() < capacity_; });
    queue_.push_back(std::move(record));
    lock.unlock();
    not_empty_.notify_one();
  }

  // Called by the compute thread once the parallel region has ended.
  void close() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closed_ = true;
    }
    not_empty_.notify_all();
  }

  // Called by the caller's thread: waits until results are queued, the queue is closed, or the
  // deadline passes; moves every queued result to `out`. Returns true once the queue is closed
  // and empty (nothing more will come).
  bool take_until(SteadyClock::time_point deadline, std::vector<storage::RunResultRecord>& out) {
    std::unique_lock<std::mutex> lock(mutex_);
    not_empty_.wait_until(lock, deadline, [&] { return !queue_.empty() || closed_; });
    for (storage::RunResultRecord& record : queue_) out.push_back(std::move(record));
    queue_.clear();
    const bool finished = closed_;
    lock.unlock();
    not_full_.notify_all();
    return finished;
  }

 private:
  std::size_t capacity_;
  std::mutex mutex_;
  std::condition_variable not_empty_, not_full_;
  std::deque<storage::RunResultRecord> queue_;
  bool closed_ = false;
};

storage::RunResultRecord failed_record(const storage::ClaimedRun& item, const std::string& reason) {
  storage::RunResultRecord record = storage::result_for(item);
  record.failed = true;
  record.failure_reason = reason;
  return record;
}

// One item, inside the parallel region: nothing may escape.
storage::RunResultRecord run_item(const WorkFunction& work, const storage::ClaimedRun& item) noexcept {
  try {
    storage::RunResultRecord record;
    try {
      record = work(item);
    } catch (const std::exception& error) {
      record = failed_record(item, std::string("work function threw: ") + error.what());
    } catch (...) {
      record = failed_record(item, "work function threw a non-standard exception");
    }
    record.job_id = item.job_id;
    record.run_index = item.run_index;
    record.worker_id = item.worker_id;
    record.attempt = item.attempt;
    if (record.failed && record.failure_reason.empty()) record.failure_reason = "failed (no reason given)";
    return record;
  } catch (...) {
    // Copying the claim's strings failed (out of memory): the smallest record we can make.
    storage::RunResultRecord record;
    record.job_id = item.job_id;
    record.run_index = item.run_index;
    record.attempt = item.attempt;
    record.failed = true;
    return record;
  }
}

}  // namespace

int max_thread_count() {
  const unsigned hardware = std::thread::hardware_concurrency();
  return std::max(256, 4 * static_cast<int>(std::min(hardware, 1u << 20)));
}

int resolve_thread_count(int requested) {
  if (requested < 0) throw std::invalid_argument("threads = " + std::to_string(requested) + ": expected >= 0 (0: all)");
  return requested > 0 ? requested : std::max(1, omp_get_max_threads());
}

BatchSummary execute_batch(const std::vector<storage::ClaimedRun>& items, const WorkFunction& work,
                           const BatchCallbacks& callbacks, const ExecutorOptions& options,
                           const std::atomic<bool>* stop) {
  if (!callbacks.sink) throw std::invalid_argument("execute_batch: a result sink is required");
  if (!work) throw std::invalid_argument("execute_batch: a work function is required");
  if (options.sink_batch_size < 1) throw std::invalid_argument("execute_batch: sink_batch_size must be >= 1");
  if (options.sink_delay.count() < 0) throw std::invalid_argument("execute_batch: sink_delay must be >= 0");
  if (options.tick_period.count() <= 0) throw std::invalid_argument("execute_batch: tick_period must be > 0");

  const auto start = SteadyClock::now();
  BatchSummary summary;
  const std::int64_t count = static_cast<std::int64_t>(items.size());
  summary.threads = static_cast<int>(std::min<std::int64_t>(resolve_thread_count(options.threads), std::max<std::int64_t>(count, 1)));
  if (count == 0) return summary;

  const std::size_t capacity =
      options.queue_capacity > 0 ? options.queue_capacity : 4 * static_cast<std::size_t>(summary.threads);
  ResultQueue queue(capacity);
  std::atomic<bool> abort_batch{false};  // a callback threw: start nothing more
  std::vector<char> started(items.size(), 0);
  std::vector<double> work_seconds(items.size(), 0.0);
  const int threads = summary.threads;

  // The OpenMP region runs on its own thread so that the caller's thread stays free for the sink
  // and the ticks (heartbeats) however long a run takes. Items are taken in index order.
  std::thread compute([&] {
    omp_set_dynamic(0);
    omp_set_max_active_levels(1);
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (std::int64_t index = 0; index < count; ++index) {
      if ((stop != nullptr && stop->load()) || abort_batch.load()) continue;
      const std::size_t k = static_cast<std::size_t>(index);
      started[k] = 1;
      const auto item_start = SteadyClock::now();
      storage::RunResultRecord record = run_item(work, items[k]);
      work_seconds[k] = seconds_since(item_start);
      try {
        queue.push(std::move(record));
      } catch (...) {
        // Out of memory while queueing: the run stays leased and is requeued after its lease.
      }
    }
    queue.close();
  });

  std::exception_ptr callback_error;
  std::vector<storage::RunResultRecord> arrived, pending;
  SteadyClock::time_point oldest_pending{};
  SteadyClock::time_point next_tick = start + options.tick_period;
  BatchProgress progress{count, 0, 0};

  auto guarded = [&](auto&& call) {
    if (callback_error) return;
    try {
      call();
    } catch (...) {
      callback_error = std::current_exception();
      abort_batch.store(true);
    }
  };
  auto sink_pending = [&] {
    while (!pending.empty()) {
      const std::size_t n = std::min(pending.size(), options.sink_batch_size);
      std::vector<storage::RunResultRecord> chunk(std::make_move_iterator(pending.begin()),
                                                  std::make_move_iterator(pending.begin() + static_cast<std::ptrdiff_t>(n)));
      pending.erase(pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(n));
      if (callback_error) {
        summary.discarded += static_cast<std::int64_t>(n);
        continue;
      }
      std::int64_t failed = 0;
      for (const storage::RunResultRecord& record : chunk) failed += record.failed ? 1 : 0;
      const auto sink_start = SteadyClock::now();
      guarded([&] { callbacks.sink(chunk); });
      summary.sink_time_s += seconds_since(sink_start);
      if (callback_error) {
        summary.discarded += static_cast<std::int64_t>(n);
      } else {
        summary.finished += static_cast<std::int64_t>(n);
        summary.failed += failed;
      }
    }
  };

  try {
    for (bool finished = false; !finished;) {
      SteadyClock::time_point deadline = next_tick;
      if (!pending.empty()) deadline = std::min(deadline, oldest_pending + options.sink_delay);
      arrived.clear();
      finished = queue.take_until(deadline, arrived);
      const auto now = SteadyClock::now();
      if (!arrived.empty()) {
        if (pending.empty()) oldest_pending = now;
        for (storage::RunResultRecord& record : arrived) {
          ++progress.finished;
          progress.failed += record.failed ? 1 : 0;
          pending.push_back(std::move(record));
        }
        if (callbacks.progress) guarded([&] { callbacks.progress(progress); });
      }
      if (finished || pending.size() >= options.sink_batch_size ||
          (!pending.empty() && now >= oldest_pending + options.sink_delay)) {
        sink_pending();
      }
      if (now >= next_tick) {
        if (callbacks.tick) guarded([&] { callbacks.tick(); });
        next_tick = SteadyClock::now() + options.tick_period;
      }
    }
  } catch (...) {
    // Only std::bad_alloc can get here; keep draining so the compute thread can finish.
    if (!callback_error) callback_error = std::current_exception();
    abort_batch.store(true);
    std::vector<storage::RunResultRecord> rest;
    while (!queue.take_until(SteadyClock::now() + std::chrono::milliseconds(50), rest)) rest.clear();
  }
  compute.join();

  for (std::size_t k = 0; k < items.size(); ++k) {
    if (!started[k]) summary.not_started.push_back(k);
    summary.work_time_s += work_seconds[k];
  }
  summary.wall_time_s = seconds_since(start);
  if (callback_error) std::rethrow_exception(callback_error);
  return summary;
}

}  // namespace autogyro::batch
