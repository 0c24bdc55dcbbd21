#include "jobs/replay_command.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <sstream>

#include "batch/run_execution.h"
#include "jobs/job_spec.h"
#include "storage/results_store.h"

namespace autogyro::jobs {
namespace {

const char* kSpec =
    "[job]\nname = \"tiny\"\nruns = 2\nseed = 11\n"
    "[scenario]\nduration_s = 40\n[scenario.wind]\nspeeds_m_s = [10]\nchange_times_s = []\n"
    "[scenario.wind.turbulence]\nintensity = 0.05\n[scenario.controller]\nhold_pitch_deg = 10\nhold_until_s = 20\n"
    "[[vary]]\nkey = \"controller.pi.kp2\"\ndistribution = \"uniform\"\nlow = 80\nhigh = 120\n"
    "[record]\nseries_period_s = 5\n";

std::string stored_job(const std::string& name) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::filesystem::remove(path);
  const JobSpec spec = parse_job_spec(kSpec, "tiny.toml");
  storage::ResultsStore store(path);
  storage::JobRecord job;
  job.kind = storage::JobKind::kBatch;
  job.name = spec.name;
  job.spec_text = spec.text;
  job.spec_hash = spec.hash;
  job.job_seed = spec.seed;
  std::vector<storage::RunSeed> seeds;
  for (const RunDesign& design : design_runs(spec)) seeds.push_back({design.seed, design.parameters_json});
  const std::int64_t id = store.create_job(job, spec.run_count, seeds);
  EXPECT_EQ(id, 1);
  core::ModelCache cache;
  for (const storage::ClaimedRun& claim : store.claim_runs("test", 60, 10)) {
    storage::RunResultRecord record =
        batch::execute_run(prepared_job(spec), claim.run_index, claim.seed, claim.parameters_json, cache);
    storage::RunResultRecord owned = storage::result_for(claim);
    record.job_id = owned.job_id;
    record.worker_id = owned.worker_id;
    record.attempt = owned.attempt;
    store.store_results({record});
  }
  return path;
}

TEST(Replay, AStoredRunIsReproducedBitForBit) {
  const std::string db = stored_job("replay.db");
  std::ostringstream out, err;
  ReplayArguments arguments{1, 1, db, ::testing::TempDir() + "/replay-1-1"};
  EXPECT_EQ(run_replay(arguments, out, err), 0) << out.str() << err.str();
  EXPECT_NE(out.str().find("reproduced exactly"), std::string::npos) << out.str();
  EXPECT_TRUE(std::filesystem::exists(arguments.out_dir + "/timeseries.csv"));
  EXPECT_TRUE(std::filesystem::exists(arguments.out_dir + "/metrics.json"));
}

TEST(Replay, AChangedStoredMetricIsReported) {
  const std::string db = stored_job("replay-tampered.db");
  {
    sqlite3* handle = nullptr;
    ASSERT_EQ(sqlite3_open(db.c_str(), &handle), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(handle, "UPDATE metric SET value = value + 1e-9 WHERE run_index = 0 AND name = 'tension_max_n'",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(handle);
  }
  std::ostringstream out, err;
  EXPECT_EQ(run_replay({1, 0, db, ::testing::TempDir() + "/replay-1-0"}, out, err), 1);
  EXPECT_NE(err.str().find("tension_max_n"), std::string::npos) << err.str();
}

TEST(Replay, UnknownJobsAndRunsAreRefused) {
  const std::string db = stored_job("replay-unknown.db");
  std::ostringstream out, err;
  EXPECT_THROW(run_replay({7, 0, db, ::testing::TempDir() + "/x"}, out, err), std::invalid_argument);
  EXPECT_THROW(run_replay({1, 9, db, ::testing::TempDir() + "/x"}, out, err), std::invalid_argument);
  EXPECT_THROW(run_replay({1, 0, ::testing::TempDir() + "/missing.db", ::testing::TempDir() + "/x"}, out, err),
               std::invalid_argument);
}

}  // namespace
}  // namespace autogyro::jobs
