// The campaign tables of schema v2: evaluations with constraints and per-seed runs, lookups by
// exact point key, and the in-place migration of a v1 file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>

#include "storage/results_store.h"

namespace autogyro::storage {
namespace {

namespace fs = std::filesystem;

fs::path fresh_path(const std::string& name) {
  const fs::path path = fs::temp_directory_path() / ("autogyro-campaign-store-" + std::to_string(::getpid()) + "-" + name);
  for (const std::string suffix : {"", "-wal", "-shm"}) fs::remove(path.string() + suffix);
  return path;
}

JobRecord campaign_job() {
  JobRecord job;
  job.name = "tune k";
  job.spec_text = "[campaign]\nname = \"tune k\"\n";
  job.spec_hash = "abc123";
  job.job_seed = 0xFFFFFFFFFFFFFFF1ULL;
  return job;
}

CampaignEvaluationRecord evaluation(std::int64_t job_id, std::int64_t stage, const std::string& key, double objective) {
  CampaignEvaluationRecord record;
  record.job_id = job_id;
  record.stage = stage;
  record.point_key = key;
  record.gains_json = R"({"k1": -0.0003})";
  record.seed_set = "training[0:2]";
  record.seed_count = 2;
  record.objective = objective;
  record.feasible = false;
  record.status = "failures";
  record.failure_count = 1;
  record.message = "ground strike";
  record.wall_time_s = 1.5;
  record.constraints = {{"tension_max_n p95", 1234.5, 1200.0}, {"failure_rate", 0.5, 0.25}};
  record.runs = {{0, 0xFFFFFFFFFFFFFFFEULL, false, "", R"({"tension_max_n": 1200.25})", 0.7},
                 {1, 42, true, "ground strike", "", 0.8}};
  return record;
}

TEST(CampaignStore, EvaluationsRoundTripExactlyAndAreFoundByStageAndKey) {
  ResultsStore store(":memory:");
  const std::int64_t id = store.create_campaign(campaign_job());
  EXPECT_EQ(store.find_job_by_hash(JobKind::kCampaign, "abc123"), id);
  EXPECT_FALSE(store.find_job_by_hash(JobKind::kBatch, "abc123").has_value());
  const double objective = 0.1 + 0.2;  // not exactly representable in decimal: must round-trip bit for bit
  EXPECT_EQ(store.store_evaluation(evaluation(id, 0, "k1=-0x1.3a92a30553261p-12", objective)), 0);
  EXPECT_EQ(store.store_evaluation(evaluation(id, 1, "k1=-0x1.3a92a30553261p-12", 7.0)), 1);
  // The same (stage, key) again: nothing written, the stored index returned.
  EXPECT_EQ(store.store_evaluation(evaluation(id, 0, "k1=-0x1.3a92a30553261p-12", 99.0)), 0);

  const auto found = store.find_evaluation(id, 0, "k1=-0x1.3a92a30553261p-12");
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(found->objective, objective);
  EXPECT_EQ(found->status, "failures");
  EXPECT_FALSE(found->feasible);
  EXPECT_EQ(found->message, "ground strike");
  ASSERT_EQ(found->constraints.size(), 2u);
  EXPECT_EQ(found->constraints[0].name, "tension_max_n p95");
  EXPECT_EQ(found->constraints[0].value, 1234.5);
  EXPECT_EQ(found->constraints[1].limit, 0.25);
  ASSERT_EQ(found->runs.size(), 2u);
  EXPECT_EQ(found->runs[0].seed, 0xFFFFFFFFFFFFFFFEULL);
  EXPECT_EQ(found->runs[0].metrics_json, R"({"tension_max_n": 1200.25})");
  EXPECT_TRUE(found->runs[1].failed);
  EXPECT_EQ(found->runs[1].failure_reason, "ground strike");
  EXPECT_FALSE(store.find_evaluation(id, 2, "k1=-0x1.3a92a30553261p-12").has_value());
  EXPECT_FALSE(store.find_evaluation(id, 0, "k1=-0x1.3a92a30553261p-11").has_value());

  // A run is found by key and seed at any stage.
  const auto run = store.find_campaign_run(id, "k1=-0x1.3a92a30553261p-12", 42);
  ASSERT_TRUE(run.has_value());
  EXPECT_TRUE(run->failed);
  EXPECT_FALSE(store.find_campaign_run(id, "k1=-0x1.3a92a30553261p-12", 43).has_value());

  const auto all = store.evaluations(id);
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[1].stage, 1);
  EXPECT_TRUE(all[1].runs.empty());  // without runs unless asked
  EXPECT_EQ(store.evaluations(id, true)[1].runs.size(), 2u);
}

TEST(CampaignStore, NonFiniteValuesAreNullAndBadRecordsAreRefused) {
  ResultsStore store(":memory:");
  const std::int64_t id = store.create_campaign(campaign_job());
  CampaignEvaluationRecord record = evaluation(id, 0, "x=0x0p+0", std::numeric_limits<double>::infinity());
  record.constraints[0].value = std::numeric_limits<double>::quiet_NaN();
  store.store_evaluation(record);
  const auto found = store.find_evaluation(id, 0, "x=0x0p+0");
  ASSERT_TRUE(found.has_value());
  EXPECT_TRUE(std::isnan(found->objective));
  EXPECT_TRUE(std::isnan(found->constraints[0].value));
  record.point_key = "";
  EXPECT_THROW(store.store_evaluation(record), std::invalid_argument);
  record.point_key = "y";
  record.status = "great";
  EXPECT_THROW(store.store_evaluation(record), std::invalid_argument);
  record.status = "ok";
  record.constraints[1].name = record.constraints[0].name;
  EXPECT_THROW(store.store_evaluation(record), std::invalid_argument);
  record.constraints.pop_back();
  record.job_id = id + 100;
  EXPECT_THROW(store.store_evaluation(record), StorageError);
}

TEST(CampaignStore, ACampaignStaysActiveUntilMarkedDone) {
  ResultsStore store(":memory:");
  const std::int64_t id = store.create_campaign(campaign_job());
  // A batch job finishing elsewhere must not finish the campaign (it has no runs).
  JobRecord batch = campaign_job();
  batch.kind = JobKind::kBatch;
  batch.spec_hash = "other";
  const std::int64_t batch_id = store.create_job(batch, 1, {{7, ""}});
  const auto claim = store.claim_next_run("w", 60.0, batch_id);
  ASSERT_TRUE(claim.has_value());
  RunResultRecord result = result_for(*claim);
  store.store_results({result});
  EXPECT_EQ(store.job(id)->status, JobStatus::kActive);
  EXPECT_EQ(store.job(id)->kind, JobKind::kCampaign);
  EXPECT_EQ(store.job(batch_id)->status, JobStatus::kDone);
  store.set_campaign_done(id);
  EXPECT_EQ(store.job(id)->status, JobStatus::kDone);
  store.set_campaign_done(id, false);
  EXPECT_EQ(store.job(id)->status, JobStatus::kActive);
  EXPECT_THROW(store.set_campaign_done(id + 100), StorageError);
}

TEST(CampaignStore, AVersionOneFileIsMigratedInPlaceAndKeepsItsData) {
  const fs::path path = fresh_path("v1.db");
  {
    ResultsStore store(path.string());
    JobRecord job = campaign_job();
    job.kind = JobKind::kBatch;
    store.create_job(job, 2, {{1, ""}, {2, R"({"a": 1})"}});
  }
  {
    // Make it a v1 file: v2 only adds the campaign tables.
    Database database(path.string());
    database.execute("DROP TABLE campaign_run; DROP TABLE campaign_constraint; DROP TABLE campaign_evaluation;");
    database.execute("PRAGMA user_version = 1");
  }
  EXPECT_THROW(ResultsReader reader(path.string()), StorageError);  // readers do not migrate
  {
    ResultsStore store(path.string());
    const std::int64_t id = store.create_campaign(campaign_job());
    store.store_evaluation(evaluation(id, 0, "k", 1.0));
  }
  ResultsReader reader(path.string());
  EXPECT_EQ(reader.database().user_version(), kSchemaVersion);
  EXPECT_EQ(reader.runs(1).size(), 2u);
  ASSERT_EQ(reader.campaign_evaluations(2, true).size(), 1u);
  EXPECT_EQ(reader.campaign_evaluations(2, true)[0].runs.size(), 2u);
  for (const std::string suffix : {"", "-wal", "-shm"}) fs::remove(path.string() + suffix);
}

}  // namespace
}  // namespace autogyro::storage
