// Throughput of ResultsStore::store_results for realistic runs (20 metrics, 8 series channels of
// 1000 float64 samples, about 64 KB per run), batched 1, 10 and 100 runs per transaction. It only
// prints runs per second; there is no timing assertion (timings belong to the machine, not the code).
#include "storage/results_store.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

namespace autogyro::storage {
namespace {

namespace fs = std::filesystem;

RunResultRecord typical_result(const ClaimedRun& claim) {
  RunResultRecord result = result_for(claim);
  for (int m = 0; m < 20; ++m) {
    result.metrics.push_back({"metric_" + std::to_string(m), 0.001 * static_cast<double>(claim.run_index * 20 + m)});
  }
  for (int c = 0; c < 8; ++c) {
    std::vector<double> samples(1000);
    for (std::size_t k = 0; k < samples.size(); ++k) samples[k] = static_cast<double>(k) * 0.5 + c;
    result.series.push_back({"channel_" + std::to_string(c), "m", 0.0, 0.1, std::move(samples)});
  }
  result.solver_json = R"({"steps": 12345, "rhs_evaluations": 23456, "jacobian_evaluations": 12})";
  result.wall_time_s = 1.5;
  return result;
}

TEST(StoreThroughput, Report) {
  constexpr std::int64_t kRuns = 1000;
  for (const std::int64_t batch : {1, 10, 100}) {
    const fs::path path = fs::temp_directory_path() /
                          ("autogyro-store-throughput-" + std::to_string(::getpid()) + "-" + std::to_string(batch) + ".db");
    fs::remove(path);
    double seconds = 0.0;
    {
      ResultsStore store(path.string());
      JobRecord job;
      job.name = "throughput";
      job.spec_text = "[job]";
      job.spec_hash = "h";
      const auto job_id = store.create_job(job, kRuns, std::vector<RunSeed>(kRuns, RunSeed{1, ""}));
      for (std::int64_t done = 0; done < kRuns; done += batch) {
        const auto claimed = store.claim_runs("bench", 600.0, batch, job_id);
        std::vector<RunResultRecord> results;
        for (const ClaimedRun& claim : claimed) results.push_back(typical_result(claim));
        const auto start = std::chrono::steady_clock::now();
        const auto outcomes = store.store_results(results);
        seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        ASSERT_EQ(outcomes, std::vector<ResultOutcome>(claimed.size(), ResultOutcome::kStored));
      }
    }
    std::printf("store_results, %3lld runs per transaction: %8.0f runs/s (%.1f MB/s of series)\n",
                static_cast<long long>(batch), static_cast<double>(kRuns) / seconds,
                static_cast<double>(kRuns) * 8 * 1000 * 8 / seconds / 1e6);
    ResultsReader reader(path.string());
    EXPECT_EQ(reader.job_summary(1)->done, kRuns);
    fs::remove(path);
    fs::remove(path.string() + "-wal");
    fs::remove(path.string() + "-shm");
  }
}

}  // namespace
}  // namespace autogyro::storage
