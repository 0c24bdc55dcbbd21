// `autogyro status`: times, throughput, ETA, failure reasons, leases and their workers' liveness,
// and --watch. Quick tier (no flight is flown: results are stored by hand on a test clock).
#include "jobs/job_status.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <nlohmann/json.hpp>
#include <thread>

#include "tests/support/worker_test_support.h"

namespace autogyro::jobs {
namespace {

using namespace testing_support;

constexpr const char* kOtherHost = "elsewhere:123:0000abcd";

storage::RunResultRecord result(const storage::ClaimedRun& claim, const std::string& failure, double simulated_s, double wall_s) {
  storage::RunResultRecord record = storage::result_for(claim);
  record.failed = !failure.empty();
  record.failure_reason = failure;
  record.solver_json = fmt::format("{{\"simulated_s\": {}}}", simulated_s);
  record.wall_time_s = wall_s;
  return record;
}

// A job of 5 runs: claimed at t = 1000 s by a worker of another host; at t = 1360 s run 0 done,
// runs 1 and 2 failed for the same reason, run 3 still running, run 4 pending.
struct StoredJob {
  std::string db;
  double now = 1000.0;
};

StoredJob stored_job(const std::string& name) {
  StoredJob job;
  job.db = fresh_directory(name) + "/S.db";
  storage::StoreOptions options;
  options.clock = [&job] { return job.now; };
  storage::ResultsStore store(job.db, options);
  storage::JobRecord record;
  record.name = "timed";
  std::vector<storage::RunSeed> seeds(5);
  store.create_job(record, 5, seeds);
  const std::vector<storage::ClaimedRun> claims = store.claim_runs(kOtherHost, 3600, 4, 1);
  EXPECT_EQ(claims.size(), 4u);
  job.now = 1360.0;
  store.store_results({result(claims[0], "", 30, 10), result(claims[1], "tension limit exceeded", 15, 5),
                       result(claims[2], "tension limit exceeded", 15, 5)});
  return job;
}

TEST(JobStatus, Iso8601TimesAreUtc) {
  EXPECT_EQ(iso8601_utc(0), "1970-01-01T00:00:00Z");
  EXPECT_EQ(iso8601_utc(1000.9), "1970-01-01T00:16:40Z");
  EXPECT_EQ(iso8601_utc(1797502796), "2026-12-17T10:19:56Z");
  EXPECT_EQ(iso8601_utc(NAN), "-");
}

TEST(JobStatus, TimesThroughputEtaAndFailureReasons) {
  const StoredJob job = stored_job("status-fields");
  storage::ResultsReader reader(job.db);
  const JobStatusReport report = job_status(reader, *reader.job_summary(1), 1360.0);
  ASSERT_TRUE(report.started_at);
  EXPECT_DOUBLE_EQ(*report.started_at, 1000.0);
  EXPECT_FALSE(report.finished_at) << "runs are left";
  EXPECT_DOUBLE_EQ(report.elapsed_s.value(), 360.0);
  EXPECT_EQ(report.finished, 3);
  EXPECT_DOUBLE_EQ(report.runs_per_hour.value(), 30.0);          // 3 runs in 6 minutes
  EXPECT_DOUBLE_EQ(report.simulated_per_wall_s.value(), 60.0 / 360.0);
  EXPECT_DOUBLE_EQ(report.simulated_per_compute_s.value(), 3.0);  // 60 simulated s in 20 s of runs
  EXPECT_DOUBLE_EQ(report.eta_s.value(), 240.0) << "2 runs left at 30 runs/h";
  ASSERT_EQ(report.failure_reasons.size(), 1u);
  EXPECT_EQ(report.failure_reasons[0], (std::pair<std::string, std::int64_t>{"tension limit exceeded", 2}));
  ASSERT_EQ(report.leases.size(), 1u);
  EXPECT_EQ(report.leases[0].run_index, 3);
  EXPECT_EQ(report.leases[0].owner, kOtherHost);
  EXPECT_EQ(report.leases[0].state, batch::LeaseOwnerState::kUnknown) << "another host";
  EXPECT_DOUBLE_EQ(report.leases[0].lease_left_s, 4600.0 - 1360.0);

  const std::string text = format_job_status(report);
  EXPECT_NE(text.find("ETA 4m00s for 2 runs left; started 1970-01-01T00:16:40Z, running for 6m00s"), std::string::npos) << text;
  EXPECT_NE(text.find("throughput 30 runs/h, 0.167 simulated s per wall s"), std::string::npos) << text;
  EXPECT_NE(text.find("2 x tension limit exceeded"), std::string::npos) << text;
  EXPECT_NE(text.find(std::string("run 3: ") + kOtherHost), std::string::npos) << text;

  const nlohmann::json json = job_status_json(report);
  EXPECT_EQ(json["started_at_utc"], "1970-01-01T00:16:40Z");
  EXPECT_TRUE(json["finished_at_utc"].is_null());
  EXPECT_EQ(json["eta_s"], 240.0);
  EXPECT_EQ(json["failure_reasons"][0]["count"], 2);
  EXPECT_EQ(json["running_runs"][0]["owner_state"], "unknown");
  EXPECT_EQ(json["pending"], 1) << "the counts stay as they were";
}

TEST(JobStatus, NoEtaWhenEveryWorkerHoldingARunIsDead) {
  const StoredJob job = stored_job("status-dead");
  storage::ResultsReader reader(job.db);
  const JobStatusReport report =
      job_status(reader, *reader.job_summary(1), 1360.0, [](const std::string&) { return batch::LeaseOwnerState::kGone; });
  EXPECT_FALSE(report.eta_s);
  EXPECT_NE(report.eta_note.find("dead"), std::string::npos) << report.eta_note;
  EXPECT_NE(format_job_status(report).find("DEAD"), std::string::npos);
  // An owner of another host whose lease ran out is presumed dead too.
  const JobStatusReport later = job_status(reader, *reader.job_summary(1), 5000.0);
  EXPECT_FALSE(later.eta_s);
  EXPECT_LT(later.leases.at(0).lease_left_s, 0);
}

TEST(JobStatus, AFinishedJobHasItsFinishTime) {
  StoredJob job;
  job.db = fresh_directory("status-finished") + "/S.db";
  {
    storage::StoreOptions options;
    options.clock = [&job] { return job.now; };
    storage::ResultsStore store(job.db, options);
    storage::JobRecord record;
    record.name = "short";
    store.create_job(record, 2, std::vector<storage::RunSeed>(2));
    const std::vector<storage::ClaimedRun> claims = store.claim_runs("w:1:1", 60, 2, 1);
    job.now = 1030.0;
    store.store_results({result(claims[0], "", 20, 10)});
    job.now = 1045.0;
    store.store_results({result(claims[1], "", 20, 10)});
  }
  storage::ResultsReader reader(job.db);
  const JobStatusReport report = job_status(reader, *reader.job_summary(1), 99999.0);
  EXPECT_DOUBLE_EQ(report.finished_at.value(), 1045.0);
  EXPECT_DOUBLE_EQ(report.elapsed_s.value(), 45.0) << "to the last result, not to now";
  EXPECT_DOUBLE_EQ(report.eta_s.value(), 0.0);
  EXPECT_NE(format_job_status(report).find("finished 1970-01-01T00:17:25Z; started 1970-01-01T00:16:40Z, 45s elapsed"), std::string::npos)
      << format_job_status(report);
}

TEST(JobStatus, ADeadWorkerOfThisHostIsDeadNowNotWhenItsLeaseExpires) {
  const pid_t child = fork();
  if (child == 0) _exit(0);
  ASSERT_GT(child, 0);
  wait_for(child);  // reaped: no process has this pid now
  const std::string dead = batch::this_host_name() + ":" + std::to_string(child) + ":deadbeef";
  EXPECT_EQ(batch::lease_owner_state(dead), batch::LeaseOwnerState::kGone);
  EXPECT_EQ(batch::lease_owner_state(batch::make_worker_id()), batch::LeaseOwnerState::kAlive) << "this process";
  EXPECT_EQ(batch::lease_owner_state(batch::this_host_name() + ":1:00000000"), batch::LeaseOwnerState::kAlive)
      << "init exists (kill gives EPERM or succeeds)";
  EXPECT_EQ(batch::lease_owner_state("elsewhere:" + std::to_string(child) + ":deadbeef"), batch::LeaseOwnerState::kUnknown);
  EXPECT_EQ(batch::lease_owner_state("test"), batch::LeaseOwnerState::kUnknown);

  const std::string db = fresh_directory("status-dead-pid") + "/S.db";
  {
    storage::ResultsStore store(db);
    storage::JobRecord record;
    record.name = "held";
    store.create_job(record, 1, std::vector<storage::RunSeed>(1));
    ASSERT_EQ(store.claim_runs(dead, 3600, 1, 1).size(), 1u);  // an hour-long lease
  }
  storage::ResultsReader reader(db);
  const JobStatusReport report = job_status(reader, *reader.job_summary(1), storage::wall_clock_seconds());
  ASSERT_EQ(report.leases.size(), 1u);
  EXPECT_EQ(report.leases[0].state, batch::LeaseOwnerState::kGone);
  EXPECT_GT(report.leases[0].lease_left_s, 3500) << "dead although the lease runs for an hour";
  const CliOutcome status = cli({"status", "--db", db, "--json"});
  ASSERT_EQ(status.exit_code, 0) << status.err;
  EXPECT_EQ(nlohmann::json::parse(status.out)["jobs"][0]["running_runs"][0]["owner_state"], "dead") << status.out;
}

TEST(StatusCommand, WatchEndsWhenEveryJobIsFinishedAndOnCtrlC) {
  const std::string dir = fresh_directory("status-watch");
  const std::string db = dir + "/W.db";
  {
    storage::ResultsStore store(db);
    storage::JobRecord record;
    record.name = "watched";
    store.create_job(record, 1, std::vector<storage::RunSeed>(1));
  }
  // A pending run: --watch goes on until Ctrl-C, then exits 130.
  std::thread interrupter([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(700));
    kill(getpid(), SIGINT);
  });
  const CliOutcome interrupted = cli({"status", "--db", db, "--watch", "0.2"});
  interrupter.join();
  EXPECT_EQ(interrupted.exit_code, 130) << interrupted.err;
  EXPECT_EQ(interrupted.out.rfind("==== autogyro status at", 0), 0u) << "blocks, not a redraw, when stdout is no terminal";
  EXPECT_NE(interrupted.out.find("==== autogyro status at", 1), std::string::npos) << "refreshed\n" << interrupted.out;
  EXPECT_NE(interrupted.out.find("ETA unknown: no worker holds a run"), std::string::npos) << interrupted.out;

  {
    storage::ResultsStore store(db);
    const std::vector<storage::ClaimedRun> claims = store.claim_runs("w:1:1", 60, 1, 1);
    store.store_results({result(claims.at(0), "", 20, 1)});
  }
  const CliOutcome done = cli({"status", "1", "--db", db, "--watch"});
  EXPECT_EQ(done.exit_code, 0) << done.err;
  EXPECT_EQ(done.out.find("==== autogyro status at", 1), std::string::npos) << "one block: the job is finished\n" << done.out;
  EXPECT_NE(done.out.find("finished"), std::string::npos) << done.out;

  const CliOutcome bad = cli({"status", "--db", db, "--watch", "soon"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--watch 'soon': expected a refresh period in seconds from 0.1 to 86400"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace autogyro::jobs
