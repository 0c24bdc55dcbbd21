#include "batch/batch_executor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <map>
#include <stdexcept>
#include <thread>

#include "batch/seeds.h"

namespace autogyro::batch {
namespace {

std::vector<storage::ClaimedRun> make_items(std::int64_t count, std::uint64_t job_seed = 42) {
  std::vector<storage::ClaimedRun> items;
  for (std::int64_t i = 0; i < count; ++i) {
    storage::ClaimedRun item;
    item.job_id = 7;
    item.run_index = i;
    item.seed = derive_run_seed(job_seed, static_cast<std::uint64_t>(i));
    item.parameters_json = "{\"x\":" + std::to_string(i) + "}";
    item.worker_id = "test-worker";
    item.attempt = 1;
    items.push_back(item);
  }
  return items;
}

// A deterministic stand-in for a simulation: a pure function of (run index, seed), with a
// run-dependent amount of floating-point work so that items finish out of order on 2 threads,
// NaN samples, and a "failed flight" for every fifth run.
storage::RunResultRecord fake_work(const storage::ClaimedRun& item) {
  storage::RunResultRecord record;
  std::uint64_t state = item.seed;
  double accumulator = 0;
  const int steps = 2000 + static_cast<int>((item.seed >> 40) % 20000);
  storage::SeriesRecord series{"signal", "m", 0.0, 0.5, {}};
  for (int k = 0; k < steps; ++k) {
    state = mix64(state);
    accumulator += std::sin(static_cast<double>(state >> 11) * 0x1.0p-53 * 6.283185307179586) / (1 + k);
    if (k % 500 == 0) series.samples.push_back(accumulator);
  }
  series.samples.push_back(NAN);
  record.metrics.push_back({"sum", accumulator});
  record.metrics.push_back({"steps", static_cast<double>(steps)});
  record.series.push_back(series);
  record.failed = item.run_index % 5 == 3;
  if (record.failed) record.failure_reason = "fake flight failed";
  record.solver_json = "{\"steps\":" + std::to_string(steps) + "}";
  return record;
}

bool bitwise_equal(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void expect_same_records(const storage::RunResultRecord& a, const storage::RunResultRecord& b) {
  EXPECT_EQ(a.job_id, b.job_id);
  EXPECT_EQ(a.run_index, b.run_index);
  EXPECT_EQ(a.worker_id, b.worker_id);
  EXPECT_EQ(a.attempt, b.attempt);
  EXPECT_EQ(a.failed, b.failed);
  EXPECT_EQ(a.failure_reason, b.failure_reason);
  EXPECT_EQ(a.solver_json, b.solver_json);
  ASSERT_EQ(a.metrics.size(), b.metrics.size());
  for (std::size_t k = 0; k < a.metrics.size(); ++k) {
    EXPECT_EQ(a.metrics[k].name, b.metrics[k].name);
    EXPECT_TRUE(bitwise_equal(a.metrics[k].value, b.metrics[k].value)) << a.metrics[k].name;
  }
  ASSERT_EQ(a.series.size(), b.series.size());
  for (std::size_t c = 0; c < a.series.size(); ++c) {
    ASSERT_EQ(a.series[c].samples.size(), b.series[c].samples.size());
    for (std::size_t k = 0; k < a.series[c].samples.size(); ++k) {
      EXPECT_TRUE(bitwise_equal(a.series[c].samples[k], b.series[c].samples[k])) << "sample " << k;
    }
  }
}

// Runs the items as a worker would: claims of `claim_size` items, one execute_batch each.
std::vector<storage::RunResultRecord> run_all(const std::vector<storage::ClaimedRun>& items, int threads,
                                              std::size_t claim_size, std::size_t sink_batch = 3) {
  std::vector<storage::RunResultRecord> results;
  ExecutorOptions options;
  options.threads = threads;
  options.sink_batch_size = sink_batch;
  options.sink_delay = std::chrono::milliseconds(5);
  const std::thread::id caller = std::this_thread::get_id();
  BatchCallbacks callbacks;
  callbacks.sink = [&](std::vector<storage::RunResultRecord>& batch) {
    EXPECT_EQ(std::this_thread::get_id(), caller) << "the sink must run on the caller's thread";
    EXPECT_LE(batch.size(), sink_batch);
    for (auto& record : batch) results.push_back(std::move(record));
  };
  for (std::size_t begin = 0; begin < items.size(); begin += claim_size) {
    const std::vector<storage::ClaimedRun> claim(items.begin() + static_cast<std::ptrdiff_t>(begin),
                                                 items.begin() + static_cast<std::ptrdiff_t>(std::min(items.size(), begin + claim_size)));
    const BatchSummary summary = execute_batch(claim, fake_work, callbacks, options);
    EXPECT_EQ(summary.finished, static_cast<std::int64_t>(claim.size()));
    EXPECT_TRUE(summary.not_started.empty());
    EXPECT_LE(summary.threads, std::max(threads, 1));
  }
  std::sort(results.begin(), results.end(), [](const auto& a, const auto& b) { return a.run_index < b.run_index; });
  return results;
}

TEST(BatchExecutor, ResultsAreBitwiseIndependentOfThreadsAndClaimSizes) {
  const std::vector<storage::ClaimedRun> items = make_items(23);
  const std::vector<storage::RunResultRecord> reference = run_all(items, 1, items.size());
  ASSERT_EQ(reference.size(), items.size());
  for (std::size_t k = 0; k < items.size(); ++k) {
    EXPECT_EQ(reference[k].run_index, static_cast<std::int64_t>(k));
    EXPECT_EQ(reference[k].job_id, 7);
    EXPECT_EQ(reference[k].worker_id, "test-worker");
    EXPECT_EQ(reference[k].attempt, 1);
  }
  for (int threads : {1, 2, 3}) {
    for (std::size_t claim_size : {std::size_t{1}, std::size_t{4}, std::size_t{23}}) {
      SCOPED_TRACE(testing::Message() << threads << " threads, claims of " << claim_size);
      const std::vector<storage::RunResultRecord> results = run_all(items, threads, claim_size, 1 + claim_size % 5);
      ASSERT_EQ(results.size(), reference.size());
      for (std::size_t k = 0; k < results.size(); ++k) expect_same_records(results[k], reference[k]);
    }
  }
}

TEST(BatchExecutor, AnExceptionInTheWorkFunctionFailsThatItemOnly) {
  const std::vector<storage::ClaimedRun> items = make_items(9);
  std::vector<storage::RunResultRecord> results;
  BatchCallbacks callbacks;
  callbacks.sink = [&](std::vector<storage::RunResultRecord>& batch) {
    for (auto& record : batch) results.push_back(std::move(record));
  };
  std::vector<BatchProgress> reports;
  callbacks.progress = [&](const BatchProgress& progress) { reports.push_back(progress); };
  ExecutorOptions options;
  options.threads = 2;
  const BatchSummary summary = execute_batch(
      items,
      [](const storage::ClaimedRun& item) -> storage::RunResultRecord {
        if (item.run_index == 4) throw std::runtime_error("solver exploded");
        if (item.run_index == 6) throw 17;  // not even a std::exception
        storage::RunResultRecord record;
        record.metrics.push_back({"index", static_cast<double>(item.run_index)});
        return record;
      },
      callbacks, options);
  EXPECT_EQ(summary.finished, 9);
  EXPECT_EQ(summary.failed, 2);
  ASSERT_EQ(results.size(), 9u);
  std::sort(results.begin(), results.end(), [](const auto& a, const auto& b) { return a.run_index < b.run_index; });
  for (const storage::RunResultRecord& record : results) {
    EXPECT_EQ(record.worker_id, "test-worker");
    if (record.run_index == 4) {
      EXPECT_TRUE(record.failed);
      EXPECT_NE(record.failure_reason.find("solver exploded"), std::string::npos) << record.failure_reason;
    } else if (record.run_index == 6) {
      EXPECT_TRUE(record.failed);
      EXPECT_FALSE(record.failure_reason.empty());
    } else {
      EXPECT_FALSE(record.failed) << record.run_index;
      ASSERT_EQ(record.metrics.size(), 1u);
      EXPECT_EQ(record.metrics[0].value, static_cast<double>(record.run_index));
    }
  }
  ASSERT_FALSE(reports.empty());
  EXPECT_EQ(reports.back().finished, 9);
  EXPECT_EQ(reports.back().failed, 2);
  EXPECT_EQ(reports.back().total, 9);
}

TEST(BatchExecutor, TheStopFlagStopsStartingItemsAndKeepsTheOnesInFlight) {
  const std::vector<storage::ClaimedRun> items = make_items(10);
  std::atomic<bool> stop{false};
  std::vector<std::int64_t> sunk;
  BatchCallbacks callbacks;
  callbacks.sink = [&](std::vector<storage::RunResultRecord>& batch) {
    for (const auto& record : batch) sunk.push_back(record.run_index);
  };
  ExecutorOptions options;
  options.threads = 1;
  const BatchSummary summary = execute_batch(
      items,
      [&](const storage::ClaimedRun& item) {
        if (item.run_index == 2) stop.store(true);  // e.g. Ctrl-C while run 2 is in flight
        return fake_work(item);
      },
      callbacks, options, &stop);
  // Run 2 was in flight when the flag was set: it finished and was sunk; 3..9 never started.
  EXPECT_EQ(sunk, (std::vector<std::int64_t>{0, 1, 2}));
  EXPECT_EQ(summary.finished, 3);
  EXPECT_EQ(summary.not_started, (std::vector<std::size_t>{3, 4, 5, 6, 7, 8, 9}));

  // Set before the batch: nothing starts.
  sunk.clear();
  const BatchSummary none = execute_batch(items, fake_work, callbacks, options, &stop);
  EXPECT_TRUE(sunk.empty());
  EXPECT_EQ(none.not_started.size(), items.size());
}

TEST(BatchExecutor, TwoThreadsStopWithEveryStartedItemSunk) {
  const std::vector<storage::ClaimedRun> items = make_items(40);
  std::atomic<bool> stop{false};
  std::vector<std::int64_t> sunk;
  BatchCallbacks callbacks;
  callbacks.sink = [&](std::vector<storage::RunResultRecord>& batch) {
    for (const auto& record : batch) sunk.push_back(record.run_index);
  };
  ExecutorOptions options;
  options.threads = 2;
  const BatchSummary summary = execute_batch(
      items,
      [&](const storage::ClaimedRun& item) {
        if (item.run_index == 5) stop.store(true);
        return fake_work(item);
      },
      callbacks, options, &stop);
  std::sort(sunk.begin(), sunk.end());
  std::vector<std::int64_t> expected_sunk;
  for (std::size_t k = 0; k < items.size(); ++k) {
    if (std::find(summary.not_started.begin(), summary.not_started.end(), k) == summary.not_started.end()) {
      expected_sunk.push_back(static_cast<std::int64_t>(k));
    }
  }
  EXPECT_EQ(sunk, expected_sunk);  // started <=> sunk, nothing lost
  EXPECT_GE(sunk.size(), 5u);  // 0..3 and 5 (4 may have been skipped by its thread)
  EXPECT_LE(sunk.size(), 8u);  // at most one more item per thread after the flag
}

TEST(BatchExecutor, ASinkFailureStopsTheBatchAndIsRethrown) {
  const std::vector<storage::ClaimedRun> items = make_items(12);
  int calls = 0;
  BatchCallbacks callbacks;
  callbacks.sink = [&](std::vector<storage::RunResultRecord>&) {
    if (++calls == 2) throw std::runtime_error("disk full");
  };
  ExecutorOptions options;
  options.threads = 2;
  options.sink_batch_size = 1;
  EXPECT_THROW(
      {
        try {
          execute_batch(items, fake_work, callbacks, options);
        } catch (const std::runtime_error& error) {
          EXPECT_STREQ(error.what(), "disk full");
          throw;
        }
      },
      std::runtime_error);
  EXPECT_EQ(calls, 2);  // not called again after it threw
}

TEST(BatchExecutor, TicksComeOnTheCallersThreadWhileRunsAreLong) {
  const std::vector<storage::ClaimedRun> items = make_items(2);
  const std::thread::id caller = std::this_thread::get_id();
  int ticks = 0;
  BatchCallbacks callbacks;
  callbacks.sink = [](std::vector<storage::RunResultRecord>&) {};
  callbacks.tick = [&] {
    EXPECT_EQ(std::this_thread::get_id(), caller);
    ++ticks;
  };
  ExecutorOptions options;
  options.threads = 2;
  options.tick_period = std::chrono::milliseconds(5);
  execute_batch(
      items,
      [](const storage::ClaimedRun& item) {
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        return fake_work(item);
      },
      callbacks, options);
  EXPECT_GE(ticks, 1);
}

TEST(BatchExecutor, RefusesBadOptionsAndHandlesAnEmptyBatch) {
  BatchCallbacks callbacks;
  EXPECT_THROW(execute_batch(make_items(1), fake_work, callbacks), std::invalid_argument);
  callbacks.sink = [](std::vector<storage::RunResultRecord>&) {};
  ExecutorOptions options;
  options.sink_batch_size = 0;
  EXPECT_THROW(execute_batch(make_items(1), fake_work, callbacks, options), std::invalid_argument);
  options = {};
  options.threads = -1;
  EXPECT_THROW(execute_batch(make_items(1), fake_work, callbacks, options), std::invalid_argument);
  const BatchSummary empty = execute_batch({}, fake_work, callbacks);
  EXPECT_EQ(empty.finished, 0);
  EXPECT_GE(resolve_thread_count(0), 1);
  EXPECT_EQ(resolve_thread_count(3), 3);
}

}  // namespace
}  // namespace autogyro::batch
