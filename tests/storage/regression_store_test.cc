// Regression baselines and verdict history (schema v3): round trip, replacement by name, and the
// in-place migration of a v2 file.
#include "storage/regression_store.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

namespace autogyro::storage {
namespace {

namespace fs = std::filesystem;

fs::path fresh_path(const std::string& name) {
  const fs::path path = fs::temp_directory_path() / ("autogyro-regression-store-" + std::to_string(::getpid()) + "-" + name);
  for (const std::string suffix : {"", "-wal", "-shm"}) fs::remove(path.string() + suffix);
  return path;
}
void remove_database(const fs::path& path) {
  for (const std::string suffix : {"", "-wal", "-shm"}) fs::remove(path.string() + suffix);
}

BaselineRecord sample_baseline(const std::string& name, double value) {
  BaselineRecord baseline;
  baseline.name = name;
  baseline.suite_name = "suite";
  baseline.suite_hash = "hash";
  baseline.created_at = 1000.0;
  baseline.provenance_json = R"({"git_commit":"abc"})";
  CaseSnapshot flight;
  flight.name = "flight";
  flight.kind = "scenario";
  flight.job_id = 7;
  flight.run_count = 1;
  flight.steps = 6000;
  flight.rhs_evaluations = 24000;
  flight.wall_time_s = 0.5;
  flight.digest = "d1";
  flight.quantities = {{"tension_max_n", value, 0.0, 1}, {"z_not_finite", std::nan(""), 0.0, 1}};
  CaseSnapshot batch;
  batch.name = "batch";
  batch.kind = "job";
  batch.run_count = 4;
  batch.failed_count = 2;
  batch.failed_runs = {1, 3};
  batch.message = "run 1: x; run 3: y";
  batch.quantities = {{"e_rms_m", 2.5, 0.25, 4}};
  baseline.cases = {flight, batch};
  return baseline;
}

TEST(RegressionStore, BaselinesRoundTripAndAreReplacedByName) {
  ResultsStore store(":memory:");
  EXPECT_FALSE(find_baseline(store.database(), "ci").has_value());
  const StoredBaseline first = store_baseline(store, sample_baseline("ci", 1234.5));
  EXPECT_FALSE(first.replaced);
  store_baseline(store, sample_baseline("other", 1.0));
  const StoredBaseline second = store_baseline(store, sample_baseline("ci", 999.0));
  EXPECT_TRUE(second.replaced);
  EXPECT_EQ(baseline_names(store.database()), (std::vector<std::string>{"ci", "other"}));
  const std::optional<BaselineRecord> read = find_baseline(store.database(), "ci");
  ASSERT_TRUE(read.has_value());
  EXPECT_EQ(read->id, second.id);
  ASSERT_EQ(read->cases.size(), 2u);
  EXPECT_EQ(read->cases[0].name, "flight");  // suite order kept
  EXPECT_EQ(read->cases[0].job_id, 7);
  EXPECT_EQ(read->cases[0].rhs_evaluations, 24000);
  ASSERT_EQ(read->cases[0].quantities.size(), 2u);
  EXPECT_EQ(read->cases[0].quantities[0].value, 999.0);
  EXPECT_TRUE(std::isnan(read->cases[0].quantities[1].value));
  EXPECT_EQ(read->cases[1].failed_runs, (std::vector<std::int64_t>{1, 3}));
  EXPECT_EQ(read->cases[1].quantities[0].n, 4);
  EXPECT_EQ(read->cases[1].quantities[0].sd, 0.25);
  EXPECT_THROW(store_baseline(store, sample_baseline("", 1.0)), std::invalid_argument);
}

TEST(RegressionStore, RegressionHistoryRoundTrips) {
  ResultsStore store(":memory:");
  RegressionRecord regression;
  regression.baseline_name = "ci";
  regression.suite_name = "suite";
  regression.suite_hash = "h";
  regression.provenance_json = R"({"threads":2})";
  regression.verdict = "DIFF";
  regression.pass_count = 1;
  regression.diff_count = 1;
  CaseVerdict pass{"a", "scenario", "PASS", "", 3, "q", 1e-13, true, {}, {}, {}};
  pass.quantities.push_back({"q", "result", 1.0, 1.0 + 1e-13, 1e-13, 1e-9, "PASS", ""});
  CaseVerdict diff{"b", "job", "DIFF", "1 of 2", 4, "r", 0.5, false, {}, {}, {}};
  diff.quantities.push_back({"r", "result", 2.0, 3.0, 1.0, 0.1, "DIFF", "Welch"});
  diff.quantities.push_back({"steps", "cost", 10.0, 10.0, 0.0, 0.2, "PASS", ""});
  regression.cases = {pass, diff};
  const std::int64_t id = store_regression(store, regression);
  const std::optional<RegressionRecord> read = find_regression(store.database(), id);
  ASSERT_TRUE(read.has_value());
  EXPECT_EQ(read->verdict, "DIFF");
  ASSERT_EQ(read->cases.size(), 2u);
  EXPECT_TRUE(read->cases[0].bitwise_identical);
  EXPECT_EQ(read->cases[1].job_id, 4);
  ASSERT_EQ(read->cases[1].quantities.size(), 2u);
  EXPECT_EQ(read->cases[1].quantities[0].note, "Welch");
  EXPECT_EQ(read->cases[1].quantities[1].category, "cost");
  EXPECT_FALSE(find_regression(store.database(), id + 1).has_value());
}

TEST(RegressionStore, AVersionTwoFileIsMigratedInPlaceKeepingItsJobs) {
  const fs::path path = fresh_path("v2.db");
  {
    ResultsStore store(path.string());
    JobRecord job;
    job.kind = JobKind::kBatch;
    job.name = "old";
    job.spec_text = "[job]";
    job.spec_hash = "h";
    store.create_job(job, 2, {{1, ""}, {2, ""}});
  }
  {
    // Make it a v2 file: v3 only adds the regression tables.
    Database database(path.string());
    database.execute(
        "DROP TABLE regression_quantity; DROP TABLE regression_case; DROP TABLE regression; "
        "DROP TABLE baseline_quantity; DROP TABLE baseline_case; DROP TABLE baseline;");
    database.execute("PRAGMA user_version = 2");
  }
  EXPECT_THROW(ResultsReader reader(path.string()), StorageError);  // readers do not migrate
  {
    ResultsStore store(path.string());
    EXPECT_EQ(store.database().user_version(), 3);
    store_baseline(store, sample_baseline("ci", 1.0));
  }
  ResultsReader reader(path.string());
  EXPECT_EQ(reader.database().user_version(), kSchemaVersion);
  EXPECT_EQ(reader.runs(1).size(), 2u);
  EXPECT_TRUE(find_baseline(reader.database(), "ci").has_value());
  remove_database(path);
}

}  // namespace
}  // namespace autogyro::storage
