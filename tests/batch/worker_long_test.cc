// End-to-end tests of the job queue: submit, run, worker (threads, SIGKILL and lease expiry,
// SIGINT), status, cancel, resume, export, and bad inputs. Real (tiny) simulations.
#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/stat.h>

#include <algorithm>
#include <csignal>
#include <nlohmann/json.hpp>
#include <sstream>

#include "batch/worker.h"
#include "jobs/job_spec.h"
#include "storage/results_store.h"
#include "tests/support/worker_test_support.h"
#include "tests/support/csv.h"

namespace autogyro::jobs {
namespace {

using namespace testing_support;
using test_support::parse_csv;

TEST(WorkerService, RunDoesEveryRunAndTheThreadCountChangesNothing) {
  const std::string dir = fresh_directory("run-threads");
  const std::string spec = dir + "/tiny.toml";
  write_text(spec, tiny_spec());
  const CliOutcome one = cli({"run", spec, "--db", dir + "/one.db", "--threads", "1"});
  ASSERT_EQ(one.exit_code, 0) << one.err << one.out;
  EXPECT_NE(one.out.find("6 runs: 0 pending, 0 running, 6 done, 0 failed, 0 cancelled"), std::string::npos) << one.out;
  for (const char* metric : {"e_zmax_rms_m", "tension_max_n", "altitude_deficit_mean_m"}) {
    EXPECT_NE(one.out.find(metric), std::string::npos) << metric << " in\n" << one.out;
  }
  const CliOutcome two = cli({"run", spec, "--db", dir + "/two.db", "--threads", "2"});
  ASSERT_EQ(two.exit_code, 0) << two.err << two.out;
  expect_same_results(dir + "/one.db", dir + "/two.db");

  // The same spec submitted again to the same file is a second job with the same results.
  const CliOutcome again = cli({"run", spec, "--db", dir + "/one.db", "--threads", "2"});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  expect_same_results(dir + "/one.db", dir + "/one.db", 1, 2);

  // status --json: one object per job with its counts.
  const CliOutcome status = cli({"status", "--db", dir + "/one.db", "--json"});
  ASSERT_EQ(status.exit_code, 0) << status.err;
  const nlohmann::json document = nlohmann::json::parse(status.out);
  ASSERT_EQ(document["jobs"].size(), 2u);
  for (const nlohmann::json& job : document["jobs"]) {
    EXPECT_EQ(job["name"], "tiny");
    EXPECT_EQ(job["kind"], "batch");
    EXPECT_EQ(job["status"], "done");
    EXPECT_EQ(job["runs"], 6);
    EXPECT_EQ(job["done"], 6);
    EXPECT_EQ(job["pending"], 0);
    EXPECT_EQ(job["running"], 0);
    EXPECT_EQ(job["failed"], 0);
    EXPECT_EQ(job["cancelled"], 0);
  }
  const CliOutcome one_job = cli({"status", "2", "--db", dir + "/one.db", "--json"});
  ASSERT_EQ(one_job.exit_code, 0) << one_job.err;
  EXPECT_EQ(nlohmann::json::parse(one_job.out)["jobs"][0]["id"], 2);
  const CliOutcome table = cli({"status", "--db", dir + "/one.db"});
  EXPECT_EQ(table.exit_code, 0);
  EXPECT_NE(table.out.find("tiny"), std::string::npos) << table.out;

  // export: one row per run, the sampled parameters and every metric as columns.
  const std::string csv = dir + "/runs.csv";
  const CliOutcome exported = cli({"export", "1", "--csv", csv, "--db", dir + "/one.db"});
  ASSERT_EQ(exported.exit_code, 0) << exported.err;
  const std::vector<std::vector<std::string>> rows = parse_csv(read_text(csv));
  ASSERT_EQ(rows.size(), 7u);
  const std::vector<std::string>& header = rows[0];
  ASSERT_GE(header.size(), 6u);
  EXPECT_EQ(std::vector<std::string>(header.begin(), header.begin() + 6),
            (std::vector<std::string>{"run_index", "seed", "status", "failure_reason", "controller.adaptive.k1",
                                      "wind.turbulence.intensity"}));
  storage::ResultsReader reader(dir + "/one.db");
  const std::vector<std::string> metric_names = reader.metric_names(1);
  EXPECT_EQ(std::vector<std::string>(header.begin() + 6, header.end()), metric_names);
  const std::vector<storage::RunRecord> runs = reader.runs(1);
  const storage::MetricTable metrics = reader.metrics(1);
  const std::size_t tension_column = 6 + static_cast<std::size_t>(
      std::find(metric_names.begin(), metric_names.end(), "tension_max_n") - metric_names.begin());
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const std::vector<std::string>& row = rows[k + 1];
    ASSERT_EQ(row.size(), header.size()) << "row " << k + 1;
    EXPECT_EQ(row[0], std::to_string(runs[k].run_index));
    EXPECT_EQ(row[1], std::to_string(runs[k].seed));
    EXPECT_EQ(row[2], "done");
    EXPECT_EQ(row[3], "");
    const nlohmann::json parameters = nlohmann::json::parse(runs[k].parameters_json);
    EXPECT_EQ(std::stod(row[4]), parameters["controller.adaptive.k1"].get<double>());  // round-trip text
    EXPECT_EQ(std::stod(row[5]), parameters["wind.turbulence.intensity"].get<double>());
    EXPECT_EQ(std::stod(row[tension_column]), *metrics.at(runs[k].run_index).at("tension_max_n"));
  }
}

TEST(WorkerService, AKilledWorkersRunsAreRequeuedAfterTheLeaseAndTheResultsAreUnchanged) {
  const std::string dir = fresh_directory("sigkill");
  const std::string spec = dir + "/tiny.toml";
  write_text(spec, tiny_spec());
  const std::string killed_db = dir + "/killed.db";
  const CliOutcome submitted = cli({"submit", spec, "--db", killed_db});
  ASSERT_EQ(submitted.exit_code, 0) << submitted.err;
  EXPECT_EQ(submitted.out, "1\n");

  const pid_t child = spawn({kAutogyro, "worker", "--once", "--threads", "1", "--lease-seconds", "2", "--db", killed_db},
                            dir + "/child.out", dir + "/child.err");
  ASSERT_GT(child, 0);
  const bool first_stored = wait_until(killed_db, 1, child, [](const storage::JobSummary& s) { return s.done >= 1; });
  kill(child, SIGKILL);
  const int status = wait_for(child);
  ASSERT_TRUE(first_stored) << "the worker ended before storing a result: " << read_text(dir + "/child.err");
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);

  std::int64_t running_at_kill = 0;
  {
    storage::ResultsReader reader(killed_db);
    const storage::JobSummary summary = *reader.job_summary(1);
    ASSERT_LT(summary.done, 6) << "the worker finished everything before it was killed";
    running_at_kill = summary.running;
    EXPECT_EQ(summary.done + summary.running + summary.pending, 6);
  }
  // The dead worker's leases (2 s, renewed every 2/3 s) run out; the next worker requeues them.
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  const CliOutcome second = cli({"worker", "--once", "--threads", "2", "--lease-seconds", "2", "--db", killed_db});
  ASSERT_EQ(second.exit_code, 0) << second.err;

  const CliOutcome reference = cli({"run", spec, "--db", dir + "/reference.db", "--threads", "2"});
  ASSERT_EQ(reference.exit_code, 0) << reference.err;
  expect_same_results(dir + "/reference.db", killed_db);
  storage::ResultsReader reader(killed_db);
  EXPECT_EQ(reader.job_summary(1)->done, 6);
  std::int64_t claimed_twice = 0;
  for (const storage::RunRecord& run : reader.runs(1)) claimed_twice += run.attempts == 2 ? 1 : 0;
  EXPECT_EQ(claimed_twice, running_at_kill);
}

TEST(WorkerService, SigintStoresTheRunsInFlightReleasesTheRestAndExitsZero) {
  const std::string dir = fresh_directory("sigint");
  const std::string spec = dir + "/tiny.toml";
  write_text(spec, tiny_spec());
  const std::string db = dir + "/interrupted.db";
  ASSERT_EQ(cli({"submit", spec, "--db", db}).exit_code, 0);

  const pid_t child = spawn({kAutogyro, "worker", "--once", "--threads", "1", "--db", db}, dir + "/child.out", dir + "/child.err");
  ASSERT_GT(child, 0);
  std::int64_t done_at_signal = 0;
  const bool busy = wait_until(db, 1, child, [&](const storage::JobSummary& s) {
    done_at_signal = s.done;
    return s.done >= 1 && s.running >= 1;
  });
  kill(child, SIGINT);
  const int status = wait_for(child);
  ASSERT_TRUE(WIFEXITED(status)) << "status " << status << "\n" << read_text(dir + "/child.err");
  EXPECT_EQ(WEXITSTATUS(status), 0) << read_text(dir + "/child.err");
  {
    storage::ResultsReader reader(db);
    const storage::JobSummary summary = *reader.job_summary(1);
    EXPECT_EQ(summary.running, 0) << "nothing may be left 'running' after a clean stop";
    EXPECT_EQ(summary.done + summary.pending, 6);
    EXPECT_GE(summary.done, done_at_signal);
    if (busy && summary.pending > 0) {
      EXPECT_NE(read_text(dir + "/child.out").find("interrupted"), std::string::npos) << read_text(dir + "/child.out");
      for (const storage::RunRecord& run : reader.runs(1)) {
        if (run.status == storage::RunStatus::kPending) {
          EXPECT_EQ(run.attempts, 0) << "a released claim is undone";
        }
      }
    }
  }
  // Another worker finishes the job; the results are those of an uninterrupted run.
  ASSERT_EQ(cli({"worker", "--once", "--db", db}).exit_code, 0);
  ASSERT_EQ(cli({"run", spec, "--db", dir + "/reference.db"}).exit_code, 0);
  expect_same_results(dir + "/reference.db", db);
}

TEST(WorkerService, CancelAndResume) {
  const std::string dir = fresh_directory("cancel");
  const std::string spec = dir + "/tiny.toml";
  write_text(spec, tiny_spec(4));
  const std::string db = dir + "/jobs.db";
  ASSERT_EQ(cli({"submit", spec, "--db", db}).exit_code, 0);
  const CliOutcome cancelled = cli({"cancel", "1", "--db", db});
  ASSERT_EQ(cancelled.exit_code, 0) << cancelled.err;
  EXPECT_NE(cancelled.out.find("4 pending runs cancelled"), std::string::npos) << cancelled.out;
  nlohmann::json job = nlohmann::json::parse(cli({"status", "1", "--db", db, "--json"}).out)["jobs"][0];
  EXPECT_EQ(job["status"], "cancelled");
  EXPECT_EQ(job["cancelled"], 4);
  EXPECT_EQ(job["pending"], 0);

  // A worker finds nothing to do in a cancelled job.
  const CliOutcome idle = cli({"worker", "--once", "--db", db});
  EXPECT_EQ(idle.exit_code, 0) << idle.err;
  EXPECT_NE(idle.out.find("0 runs done"), std::string::npos) << idle.out;

  const CliOutcome resumed = cli({"resume", "1", "--db", db});
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_NE(resumed.out.find("4 cancelled or failed runs requeued"), std::string::npos) << resumed.out;
  job = nlohmann::json::parse(cli({"status", "1", "--db", db, "--json"}).out)["jobs"][0];
  EXPECT_EQ(job["status"], "active");
  EXPECT_EQ(job["pending"], 4);
  EXPECT_EQ(job["cancelled"], 0);
}

// Workers on one file share the true maxima through its equilibrium cache (under the build's
// revision): the second job of the same spec reads them back, and its results are the same bits.
TEST(WorkerService, WorkersShareTheTrueMaximaThroughTheFileAndResultsDoNotChange) {
  const std::string dir = fresh_directory("archive");
  const std::string spec = dir + "/tiny.toml";
  write_text(spec, tiny_spec(2));
  const std::string db = dir + "/jobs.db";
  auto count_rows = [&] {
    storage::ResultsReader reader(db);
    storage::Statement rows(reader.database(), "SELECT count(*) FROM equilibrium_cache");
    rows.step();
    return rows.column_int(0);
  };
  for (int job = 1; job <= 2; ++job) {
    ASSERT_EQ(cli({"submit", spec, "--db", db}).exit_code, 0);
    batch::WorkerOptions options;
    options.database_path = db;
    options.threads = 2;
    options.once = true;
    options.job_id = job;
    options.handle_signals = false;
    options.model_revision = "test-revision";
    std::ostringstream out, err;
    const batch::WorkerSummary summary = batch::run_worker(options, job_spec_preparer(), out, err);
    EXPECT_EQ(summary.done, 2) << err.str();
    if (job == 1) {
      EXPECT_GT(count_rows(), 0);  // the first job's workers stored them
    }
  }
  const std::int64_t rows = count_rows();
  expect_same_results(db, db, 1, 2);
  EXPECT_EQ(count_rows(), rows);  // the second job computed none
}

// The file's bytes, and those of its -wal, to check that a refused command changed nothing.
std::string snapshot(const std::string& path) { return read_text(path) + "|" + read_text(path + "-wal"); }

TEST(WorkerService, BadInputExitsTwoWithAMessageAndChangesNothing) {
  const std::string dir = fresh_directory("bad-input");
  const std::string spec = dir + "/tiny.toml";
  write_text(spec, tiny_spec(3));
  const std::string db = dir + "/jobs.db";
  ASSERT_EQ(cli({"submit", spec, "--db", db}).exit_code, 0);
  const std::string before = snapshot(db);

  struct Case {
    std::vector<std::string> arguments;
    std::string expected;
  };
  const std::string bad_spec = dir + "/bad.toml";
  write_text(bad_spec, "[job]\nruns = 0\n");
  const std::vector<Case> cases = {
      {{"submit", dir + "/missing.toml", "--db", db}, "missing.toml"},
      {{"submit", bad_spec, "--db", db}, "job.runs = 0"},
      {{"run", bad_spec, "--db", db}, "job.runs = 0"},
      {{"status", "42", "--db", db}, "no job 42"},
      {{"cancel", "42", "--db", db}, "no job 42"},
      {{"resume", "42", "--db", db}, "no job 42"},
      {{"export", "42", "--csv", dir + "/x.csv", "--db", db}, "no job 42"},
      {{"worker", "--once", "--job", "42", "--db", db}, "no job 42"},
      {{"export", "1", "--csv", dir + "/no-such-dir/x.csv", "--db", db}, "cannot write"},
      {{"status", "--db", dir + "/nothing.db"}, "no database at"},
      {{"worker", "--once", "--db", dir + "/nothing.db"}, "no database at"},
      {{"cancel", "1", "--db", dir + "/nothing.db"}, "no database at"},
      {{"worker", "--threads", "-2", "--db", db}, "--threads"},
      {{"status", "zero", "--db", db}, "zero"},
  };
  for (const Case& c : cases) {
    const CliOutcome outcome = cli(c.arguments);
    EXPECT_EQ(outcome.exit_code, 2) << c.arguments[0] << " " << c.expected << "\n" << outcome.out;
    EXPECT_NE(outcome.err.find(c.expected), std::string::npos) << "expected '" << c.expected << "' in: " << outcome.err;
  }
  EXPECT_EQ(snapshot(db), before);
  EXPECT_FALSE(std::filesystem::exists(dir + "/nothing.db"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/x.csv"));

  // A read-only file (refused even for root, who could write it).
  const std::string read_only = dir + "/read-only.db";
  std::filesystem::copy_file(db, read_only);
  ASSERT_EQ(chmod(read_only.c_str(), 0444), 0);
  const std::string read_only_before = snapshot(read_only);
  for (const std::vector<std::string>& arguments :
       {std::vector<std::string>{"submit", spec, "--db", read_only}, {"worker", "--once", "--db", read_only},
        {"cancel", "1", "--db", read_only}, {"run", spec, "--db", read_only}}) {
    const CliOutcome outcome = cli(arguments);
    EXPECT_EQ(outcome.exit_code, 2) << arguments[0];
    EXPECT_NE(outcome.err.find("read-only"), std::string::npos) << arguments[0] << ": " << outcome.err;
  }
  EXPECT_EQ(snapshot(read_only), read_only_before);
  EXPECT_EQ(cli({"status", "--db", read_only}).exit_code, 0) << "reading a read-only file is fine";

  // A file that is not a database.
  const std::string corrupt = dir + "/corrupt.db";
  std::string garbage;
  for (int k = 0; k < 400; ++k) garbage += "this is not an SQLite database. ";
  write_text(corrupt, garbage);
  for (const std::vector<std::string>& arguments :
       {std::vector<std::string>{"submit", spec, "--db", corrupt}, {"status", "--db", corrupt}, {"worker", "--once", "--db", corrupt},
        {"export", "1", "--csv", dir + "/y.csv", "--db", corrupt}}) {
    const CliOutcome outcome = cli(arguments);
    EXPECT_EQ(outcome.exit_code, 2) << arguments[0];
    EXPECT_NE(outcome.err.find("corrupt.db"), std::string::npos) << arguments[0] << ": " << outcome.err;
  }
  EXPECT_EQ(read_text(corrupt), garbage);
}

TEST(WorkerService, ALockedDatabaseIsReportedAfterTheBusyTimeout) {
  const std::string dir = fresh_directory("locked");
  const std::string spec = dir + "/tiny.toml";
  write_text(spec, tiny_spec(3));
  const std::string db = dir + "/jobs.db";
  ASSERT_EQ(cli({"submit", spec, "--db", db}).exit_code, 0);
  sqlite3* other = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &other), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(other, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr), SQLITE_OK);
  const CliOutcome outcome = cli({"cancel", "1", "--db", db});  // waits the 5 s busy timeout
  EXPECT_EQ(outcome.exit_code, 2);
  EXPECT_NE(outcome.err.find("locked"), std::string::npos) << outcome.err;
  sqlite3_exec(other, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(other);
  const nlohmann::json job = nlohmann::json::parse(cli({"status", "1", "--db", db, "--json"}).out)["jobs"][0];
  EXPECT_EQ(job["pending"], 3) << "the refused cancel changed nothing";
  EXPECT_EQ(job["status"], "active");
}

TEST(WorkerService, WorkerIdsAreHostPidAndRandom) {
  const std::string a = batch::make_worker_id(), b = batch::make_worker_id();
  EXPECT_NE(a, b);
  EXPECT_NE(a.find(fmt::format(":{}:", getpid())), std::string::npos) << a;
}

}  // namespace
}  // namespace autogyro::jobs
