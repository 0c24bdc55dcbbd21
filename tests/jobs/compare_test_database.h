// Two jobs over the same design for the compare tests: written through the store as workers
// write them (create_job, claim, store_results), the report tests' seeds, parameters and metrics
// (tests/reports/report_test_database.h) with B's metrics edited.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "storage/results_store.h"
#include "tests/reports/report_test_database.h"

namespace autogyro::jobs::testing {

using MetricEdit = std::function<void(std::int64_t run, std::map<std::string, double>& metrics)>;

const char* const kSpecA = R"toml([job]
name = "seed law"
runs = 12
[scenario]
name = "short"
[scenario.metrics]
tension_limit_n = 1350.0
)toml";

// A job of `runs` runs over the report tests' design (seeds and parameters by run index), with
// the report tests' metrics edited by `edit`; `parameters` may replace a run's parameters JSON.
inline std::int64_t add_job(storage::ResultsStore& store, const std::string& name, std::int64_t runs, const MetricEdit& edit,
                     const std::function<std::string(std::int64_t)>& parameters = nullptr, std::uint64_t seed_offset = 0,
                     const std::string& spec_text = kSpecA) {
  storage::JobRecord job;
  job.kind = storage::JobKind::kBatch;
  job.name = name;
  job.spec_text = spec_text;
  job.spec_hash = "hash-" + name;
  job.job_seed = 7;
  job.provenance_json = R"({"git_commit": "abc"})";
  std::vector<storage::RunSeed> seeds;
  for (std::int64_t i = 0; i < runs; ++i) {
    const std::uint64_t seed = 1000003ULL * static_cast<std::uint64_t>(i + 1) + 17 + (i == 4 ? seed_offset : 0);
    seeds.push_back({seed, parameters ? parameters(i) : reports::testing::parameters_json(i)});
  }
  const std::int64_t id = store.create_job(job, runs, seeds);
  std::vector<storage::RunResultRecord> results;
  for (const storage::ClaimedRun& claim : store.claim_runs("test-worker", 600.0, runs, id)) {
    storage::RunResultRecord result = storage::result_for(claim);
    std::map<std::string, double> metrics = reports::testing::run_metrics(claim.run_index, false);
    edit(claim.run_index, metrics);
    result.failed = claim.run_index == 3 && name == "tracking";  // one failed run in B
    if (result.failed) result.failure_reason = "ground strike at t = 99 s";
    for (const auto& [metric, value] : metrics) result.metrics.push_back({metric, value});
    result.wall_time_s = 1.0;
    results.push_back(std::move(result));
  }
  store.store_results(results);
  return id;
}

// B: the deficit lower by 2 m (plus a little run-to-run spread), the tension higher by 30 N, the
// pitch RMS unchanged.
inline void tracking_metrics(std::int64_t run, std::map<std::string, double>& m) {
  m["altitude_deficit_mean_m"] -= 2.0 + 0.1 * static_cast<double>(run % 3);
  m["tension_max_n"] += 30.0 + static_cast<double>(run % 2);
}

}  // namespace autogyro::jobs::testing
