// `autogyro report`: writes the page and its CSVs and prints their paths; exit 2 with a clear
// message for an unknown job, a missing or unreadable database, or a run not in the job.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "jobs/cli.h"
#include "tests/reports/report_test_database.h"

namespace autogyro::jobs {
namespace {

namespace fs = std::filesystem;

struct CliOutcome {
  int exit_code;
  std::string out;
  std::string err;
};

CliOutcome run(const std::vector<std::string>& arguments) {
  std::ostringstream out, err;
  const int code = run_cli(arguments, out, err);
  return {code, out.str(), err.str()};
}

class ReportCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ = fs::temp_directory_path() /
                 ("autogyro-report-command-" + std::to_string(::getpid()) + "-" +
                  ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(directory_);
    fs::create_directories(directory_);
    database_ = (directory_ / "results.db").string();
    storage::ResultsStore store(database_);
    job_ = reports::testing::add_job(store, 6, storage::JobKind::kBatch, "cli sweep", "[job]\nruns = 6\n").id;
  }
  void TearDown() override {
    std::error_code ignored;
    if (!HasFailure()) fs::remove_all(directory_, ignored);
  }

  fs::path directory_;
  std::string database_;
  std::int64_t job_ = 0;
};

TEST_F(ReportCommand, WritesThePageAndPrintsEveryPath) {
  const std::string page = (directory_ / "out" / "report.html").string();
  const CliOutcome outcome = run({"report", std::to_string(job_), "--db", database_, "--out", page});
  EXPECT_EQ(outcome.exit_code, 0) << outcome.err;
  EXPECT_TRUE(outcome.err.empty()) << outcome.err;
  EXPECT_NE(outcome.out.find(page), std::string::npos) << outcome.out;
  for (const char* table : {"provenance", "kpi", "failures", "sensitivity", "levels", "worst-runs", "runs"}) {
    const std::string csv = (directory_ / "out" / ("report-" + std::string(table) + ".csv")).string();
    EXPECT_NE(outcome.out.find(csv), std::string::npos) << table << "\n" << outcome.out;
    EXPECT_TRUE(fs::exists(csv)) << csv;
  }
  const std::string html = reports::testing::read_text(page);
  EXPECT_NE(html.find("<section id=\"kpi\">"), std::string::npos);
  EXPECT_GT(reports::testing::count_of(html, "<svg"), 10u);
}

TEST_F(ReportCommand, RunOptionAddsTheFlightFigures) {
  const std::string page = (directory_ / "run.html").string();
  const CliOutcome outcome = run({"report", std::to_string(job_), "--db", database_, "--out", page, "--run", "2"});
  EXPECT_EQ(outcome.exit_code, 0) << outcome.err;
  EXPECT_NE(reports::testing::read_text(page).find("<section id=\"run\">"), std::string::npos);
  const CliOutcome missing = run({"report", std::to_string(job_), "--db", database_, "--out", page, "--run", "6"});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("run 6 is not in job"), std::string::npos) << missing.err;
}

TEST_F(ReportCommand, UnknownJobExitsTwoWithAMessage) {
  const std::string page = (directory_ / "none.html").string();
  const CliOutcome outcome = run({"report", std::to_string(job_ + 7), "--db", database_, "--out", page});
  EXPECT_EQ(outcome.exit_code, 2);
  EXPECT_NE(outcome.err.find("job " + std::to_string(job_ + 7) + " is not in " + database_), std::string::npos) << outcome.err;
  EXPECT_FALSE(fs::exists(page));
}

TEST_F(ReportCommand, MissingOrUnreadableDatabaseExitsTwo) {
  const std::string page = (directory_ / "none.html").string();
  const CliOutcome missing = run({"report", "1", "--db", (directory_ / "absent.db").string(), "--out", page});
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("no database at"), std::string::npos) << missing.err;
  const std::string garbage = (directory_ / "garbage.db").string();
  std::ofstream(garbage) << "not a database, only some text that SQLite will refuse to read as one.............\n";
  const CliOutcome unreadable = run({"report", "1", "--db", garbage, "--out", page});
  EXPECT_EQ(unreadable.exit_code, 2);
  EXPECT_NE(unreadable.err.find("cannot read the database"), std::string::npos) << unreadable.err;
  EXPECT_FALSE(fs::exists(page));
  // --out is required.
  EXPECT_EQ(run({"report", "1", "--db", database_}).exit_code, 2);
}

}  // namespace
}  // namespace autogyro::jobs
