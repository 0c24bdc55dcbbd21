#include "storage/equilibrium_cache.h"
#include "storage/results_store.h"
#include "storage/series_codec.h"

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <thread>

namespace autogyro::storage {
namespace {

namespace fs = std::filesystem;

void remove_database_files(const fs::path& path) {
  std::error_code ignored;
  fs::remove_all(path, ignored);
  fs::remove(path.string() + "-wal", ignored);
  fs::remove(path.string() + "-shm", ignored);
}

// Paths handed out by temporary_path(), removed when the test process exits normally (forked
// children leave with _exit and remove nothing).
struct TemporaryFiles {
  std::vector<fs::path> paths;
  ~TemporaryFiles() {
    for (const fs::path& path : paths) {
      std::error_code ignored;
      fs::permissions(path, fs::perms::owner_all, fs::perm_options::add, ignored);
      remove_database_files(path);
    }
  }
};
TemporaryFiles temporary_files;

fs::path temporary_path(const std::string& name) {
  auto path = fs::temp_directory_path() / ("autogyro-store-test-" + std::to_string(::getpid()) + "-" + name);
  remove_database_files(path);
  temporary_files.paths.push_back(path);
  return path;
}

std::string file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::uint64_t test_seed(std::uint64_t job_seed, std::uint64_t index) {
  std::uint64_t z = job_seed * 0x9E3779B97F4A7C15ULL + index + 1;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

JobRecord batch_job(const std::string& name = "wind sweep") {
  JobRecord job;
  job.kind = JobKind::kBatch;
  job.name = name;
  job.spec_text = "[job]\nname = \"" + name + "\"\nruns = 10\n";
  job.spec_hash = "sha256:0123abcd";
  job.job_seed = 0xFEDCBA9876543210ULL;  // above INT64_MAX: checks the signed round trip
  job.provenance_json = R"({"commit": "abc123", "sqlite": "3.40.1"})";
  return job;
}

std::vector<RunSeed> run_seeds(std::int64_t count, std::uint64_t job_seed = 42) {
  std::vector<RunSeed> seeds;
  for (std::int64_t i = 0; i < count; ++i) {
    seeds.push_back({test_seed(job_seed, static_cast<std::uint64_t>(i)),
                     R"({"wind_speed_m_s": )" + std::to_string(8 + i % 5) + "}"});
  }
  return seeds;
}

std::int64_t make_job(ResultsStore& store, std::int64_t count, const std::string& name = "wind sweep") {
  return store.create_job(batch_job(name), count, run_seeds(count));
}

// A stand-in for a simulation: a pure function of the claim's seed and index. Every 7th run fails.
RunResultRecord simulate(const ClaimedRun& claim) {
  RunResultRecord result = result_for(claim);
  const double x = static_cast<double>(claim.seed % 1000003) / 1000003.0;
  result.metrics = {{"max_tension_n", 1000.0 + 500.0 * x},
                    {"rms_altitude_error_m", x * x},
                    {"time_in_band_s", 600.0 * (1.0 - x)}};
  std::vector<double> altitude(50);
  for (std::size_t k = 0; k < altitude.size(); ++k) altitude[k] = 100.0 + x * static_cast<double>(k);
  result.series = {{"altitude", "m", 0.0, 0.5, altitude}, {"tension", "N", 0.0, 0.5, {x, 2 * x, 3 * x}}};
  result.solver_json = R"({"steps": )" + std::to_string(claim.seed % 1000) + "}";
  result.wall_time_s = 0.25;
  if (claim.run_index % 7 == 3) {
    result.failed = true;
    result.failure_reason = "tether went slack at t = 12.5 s";
  }
  return result;
}

// Everything stored about a job's runs that must not depend on who computed them or when.
struct RunContent {
  RunStatus status = RunStatus::kPending;
  std::string failure_reason;
  std::string solver_json;
  std::map<std::string, std::optional<double>> metrics;
  std::map<std::string, std::vector<double>> series;
  bool operator==(const RunContent&) const = default;
};

std::map<std::int64_t, RunContent> job_content(const fs::path& path, std::int64_t job_id) {
  ResultsReader reader(path.string());
  std::map<std::int64_t, RunContent> content;
  const MetricTable metrics = reader.metrics(job_id);
  for (const RunRecord& run : reader.runs(job_id)) {
    RunContent& entry = content[run.run_index];
    entry.status = run.status;
    entry.failure_reason = run.failure_reason;
    entry.solver_json = run.solver_json;
    if (auto found = metrics.find(run.run_index); found != metrics.end()) entry.metrics = found->second;
    for (const std::string& channel : reader.series_channels(job_id, run.run_index)) {
      entry.series[channel] = reader.series(job_id, run.run_index, channel)->samples;
    }
  }
  return content;
}

// Claims and computes runs until none is left; returns how many it finished.
int work_until_empty(ResultsStore& store, const std::string& worker, std::int64_t batch) {
  int finished = 0;
  for (;;) {
    const auto claimed = store.claim_runs(worker, 60.0, batch);
    if (claimed.empty()) return finished;
    std::vector<RunResultRecord> results;
    for (const ClaimedRun& claim : claimed) results.push_back(simulate(claim));
    for (ResultOutcome outcome : store.store_results(results)) {
      if (outcome != ResultOutcome::kStored) throw std::runtime_error("result refused: " + std::string(to_string(outcome)));
    }
    finished += static_cast<int>(claimed.size());
  }
}

std::int64_t count_rows(const fs::path& path, const std::string& sql) {
  Database database(path.string(), OpenMode::kReadOnly);
  Statement statement(database, sql);
  statement.step();
  return statement.column_int(0);
}

// Fixes a clock the test moves by hand.
struct ManualClock {
  std::shared_ptr<double> now = std::make_shared<double>(1000.0);
  Clock clock() const {
    return [now = now] { return *now; };
  }
  void advance(double seconds) const { *now += seconds; }
};

// ---- Schema and migrations ------------------------------------------------------------------------

TEST(StoreSchema, AFreshFileGetsVersionOneAndTheApplicationId) {
  const auto path = temporary_path("fresh.db");
  {
    ResultsStore store(path.string());
    make_job(store, 3);
  }
  {
    Database database(path.string(), OpenMode::kReadOnly);
    EXPECT_EQ(database.user_version(), kSchemaVersion);
    EXPECT_EQ(std::stoll(database.pragma_text("application_id")), kApplicationId);
    EXPECT_EQ(database.pragma_text("journal_mode"), "wal");
  }
  const std::string schema_sql = "SELECT count(*) FROM sqlite_schema";
  const auto objects = count_rows(path, schema_sql);
  EXPECT_GE(objects, 5);
  // Reopening migrates nothing and keeps the data.
  { ResultsStore again(path.string()); }
  Database database(path.string(), OpenMode::kReadOnly);
  EXPECT_EQ(database.user_version(), kSchemaVersion);
  EXPECT_EQ(count_rows(path, schema_sql), objects);
  EXPECT_EQ(count_rows(path, "SELECT count(*) FROM run"), 3);
  ResultsReader reader(path.string());
  const auto job = reader.job(1);
  ASSERT_TRUE(job.has_value());
  EXPECT_EQ(job->job_seed, 0xFEDCBA9876543210ULL);
  EXPECT_EQ(job->provenance_json, batch_job().provenance_json);
  EXPECT_EQ(job->run_count, 3);
  EXPECT_EQ(job->kind, JobKind::kBatch);
}

TEST(StoreSchema, ANewerSchemaIsRefusedAndTheFileLeftUnchanged) {
  const auto path = temporary_path("newer.db");
  {
    ResultsStore store(path.string());
    make_job(store, 2);
  }
  {
    Database database(path.string());
    database.execute("PRAGMA user_version = " + std::to_string(kSchemaVersion + 1));
  }
  const std::string before = file_bytes(path);
  try {
    ResultsStore store(path.string());
    FAIL() << "opened a newer schema";
  } catch (const StorageError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    EXPECT_NE(message.find("schema version " + std::to_string(kSchemaVersion + 1)), std::string::npos) << message;
    EXPECT_NE(message.find("newer"), std::string::npos) << message;
  }
  EXPECT_THROW(ResultsReader reader(path.string()), StorageError);
  EXPECT_EQ(file_bytes(path), before);
}

TEST(StoreSchema, AnotherApplicationsDatabaseIsRefusedAndLeftUnchanged) {
  const auto path = temporary_path("foreign.db");
  {
    Database database(":memory:");  // build the foreign file in rollback-journal mode via VACUUM INTO
    database.execute("CREATE TABLE customers(name TEXT)");
    database.execute("VACUUM INTO '" + path.string() + "'");
  }
  const std::string before = file_bytes(path);
  ASSERT_EQ(before[18], 1);  // file format: legacy (rollback journal)
  try {
    ResultsStore store(path.string());
    FAIL() << "opened a foreign database";
  } catch (const StorageError& error) {
    EXPECT_NE(std::string(error.what()).find("not an autogyro results file"), std::string::npos) << error.what();
  }
  EXPECT_THROW(ResultsReader reader(path.string()), StorageError);
  EXPECT_EQ(file_bytes(path), before);  // in particular not switched to WAL
}

TEST(StoreSchema, StoresOpeningANewFileAtTheSameTimeMigrateItOnce) {
  // Workers started together on a new file: only one creates the schema, none fails.
  for (int round = 0; round < 20; ++round) {
    const auto path = temporary_path("simultaneous-" + std::to_string(round) + ".db");
    std::atomic<int> ready{0};
    std::atomic<int> failures{0};
    std::string message;
    std::mutex message_mutex;
    auto open = [&] {
      ++ready;
      while (ready.load() < 3) std::this_thread::yield();
      try {
        ResultsStore store(path.string());
      } catch (const std::exception& error) {
        ++failures;
        const std::lock_guard lock(message_mutex);
        message = error.what();
      }
    };
    std::thread a(open), b(open), c(open);
    a.join();
    b.join();
    c.join();
    ASSERT_EQ(failures.load(), 0) << "round " << round << ": " << message;
    Database database(path.string(), OpenMode::kReadOnly);
    EXPECT_EQ(database.user_version(), kSchemaVersion);
  }
}

// ---- Claiming --------------------------------------------------------------------------------------

TEST(StoreClaim, TwoStoresInTwoThreadsClaimEveryRunExactlyOnce) {
  const auto path = temporary_path("threads.db");
  constexpr std::int64_t kRuns = 300;
  {
    ResultsStore store(path.string());
    make_job(store, kRuns);
  }
  std::vector<std::pair<std::int64_t, std::int64_t>> claimed[2];
  std::atomic<bool> failed{false};
  std::atomic<int> ready{0};
  std::atomic<int> first_claims{0};
  auto worker = [&](int which) {
    try {
      ResultsStore store(path.string());
      const std::string id = "thread-" + std::to_string(which);
      ++ready;
      while (ready.load() < 2) std::this_thread::yield();  // start together
      for (;;) {
        // One thread claims singly, the other in batches: both paths race.
        std::vector<ClaimedRun> runs;
        if (which == 0) {
          if (auto run = store.claim_next_run(id, 60.0)) runs.push_back(*run);
        } else {
          runs = store.claim_runs(id, 60.0, 7);
        }
        if (runs.empty()) return;
        for (const ClaimedRun& run : runs) claimed[which].emplace_back(run.job_id, run.run_index);
        if (claimed[which].size() == runs.size()) {
          // After its first claim each thread waits for the other's, so both surely race (SQLite's
          // busy handler backs off for milliseconds and could let one thread take everything).
          ++first_claims;
          const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
          while (first_claims.load() < 2 && std::chrono::steady_clock::now() < give_up) std::this_thread::yield();
        }
        std::this_thread::sleep_for(std::chrono::microseconds(200));  // "compute", lock released
      }
    } catch (...) {
      failed = true;
    }
  };
  std::thread first(worker, 0);
  std::thread second(worker, 1);
  first.join();
  second.join();
  ASSERT_FALSE(failed);
  std::vector<std::pair<std::int64_t, std::int64_t>> all = claimed[0];
  all.insert(all.end(), claimed[1].begin(), claimed[1].end());
  std::sort(all.begin(), all.end());
  ASSERT_EQ(all.size(), static_cast<std::size_t>(kRuns)) << "duplicates or missing runs";
  for (std::int64_t i = 0; i < kRuns; ++i) EXPECT_EQ(all[static_cast<std::size_t>(i)], std::pair(std::int64_t{1}, i));
  EXPECT_FALSE(claimed[0].empty());
  EXPECT_FALSE(claimed[1].empty());
  EXPECT_EQ(count_rows(path, "SELECT count(*) FROM run WHERE status = 'running' AND attempts = 1"), kRuns);
}

TEST(StoreClaim, TwoProcessesClaimAndFinishEveryRunExactlyOnce) {
  const auto path = temporary_path("processes.db");
  constexpr std::int64_t kRuns = 200;
  {
    ResultsStore store(path.string());
    make_job(store, kRuns);
  }  // no connection is open across fork()
  pid_t children[2];
  for (int k = 0; k < 2; ++k) {
    children[k] = ::fork();
    ASSERT_GE(children[k], 0);
    if (children[k] == 0) {
      int code = 0;
      try {
        ResultsStore store(path.string());
        work_until_empty(store, "process-" + std::to_string(k), k == 0 ? 1 : 5);
      } catch (...) {
        code = 1;
      }
      ::_exit(code);
    }
  }
  for (pid_t child : children) {
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child failed, status " << status;
  }
  ResultsReader reader(path.string());
  const auto runs = reader.runs(1);
  ASSERT_EQ(runs.size(), static_cast<std::size_t>(kRuns));
  for (const RunRecord& run : runs) {
    EXPECT_TRUE(run.status == RunStatus::kDone || run.status == RunStatus::kFailed) << run.run_index;
    EXPECT_EQ(run.attempts, 1) << "run " << run.run_index << " claimed twice";
    EXPECT_TRUE(run.lease_owner == "process-0" || run.lease_owner == "process-1") << run.lease_owner;
  }
  EXPECT_EQ(count_rows(path, "SELECT count(*) FROM metric"), 3 * kRuns);
  EXPECT_EQ(count_rows(path, "SELECT count(*) FROM series"), 2 * kRuns);
  EXPECT_EQ(reader.job(1)->status, JobStatus::kDone);
}

TEST(StoreClaim, ClaimsInJobAndIndexOrderAndOnlyTheRequestedJob) {
  ResultsStore store(":memory:");
  const auto first = make_job(store, 3, "first");
  const auto second = make_job(store, 3, "second");
  const auto from_second = store.claim_runs("w", 10.0, 2, second);
  ASSERT_EQ(from_second.size(), 2u);
  EXPECT_EQ(from_second[0].job_id, second);
  EXPECT_EQ(from_second[0].run_index, 0);
  EXPECT_EQ(from_second[1].run_index, 1);
  const auto next = store.claim_next_run("w", 10.0);
  ASSERT_TRUE(next.has_value());
  EXPECT_EQ(next->job_id, first);
  EXPECT_EQ(next->run_index, 0);
  EXPECT_EQ(next->attempt, 1);
  EXPECT_EQ(next->seed, run_seeds(3)[0].seed);
  EXPECT_EQ(next->parameters_json, run_seeds(3)[0].parameters_json);
  EXPECT_EQ(store.claim_runs("w", 10.0, 100).size(), 3u);  // first 1, 2 and second 2
  EXPECT_FALSE(store.claim_next_run("w", 10.0).has_value());
  EXPECT_THROW(store.claim_next_run("w", 0.0), std::invalid_argument);
  EXPECT_THROW(store.claim_next_run("", 10.0), std::invalid_argument);
  EXPECT_THROW(store.create_job(batch_job(), 4, run_seeds(3)), std::invalid_argument);
}

// ---- Leases ----------------------------------------------------------------------------------------

TEST(StoreLease, AnExpiredLeaseIsRequeuedAndALateResultIsNotWrittenTwice) {
  const auto path = temporary_path("lease.db");
  ManualClock time;
  ResultsStore first(path.string(), {.clock = time.clock()});
  ResultsStore second(path.string(), {.clock = time.clock()});
  const auto job_id = make_job(first, 1);

  const auto original = first.claim_next_run("worker-a", 10.0);
  ASSERT_TRUE(original.has_value());
  time.advance(5.0);
  EXPECT_FALSE(second.claim_next_run("worker-b", 10.0).has_value()) << "lease still valid";
  time.advance(6.0);  // 11 s after the claim: the lease has expired
  const auto retaken = second.claim_next_run("worker-b", 10.0);
  ASSERT_TRUE(retaken.has_value());
  EXPECT_EQ(retaken->run_index, original->run_index);
  EXPECT_EQ(retaken->attempt, 2);

  // worker-a finishes late, with different numbers: refused, nothing written.
  RunResultRecord late = simulate(*original);
  late.metrics = {{"max_tension_n", -1.0}};
  EXPECT_EQ(first.store_results({late}), std::vector{ResultOutcome::kLeaseLost});
  EXPECT_EQ(count_rows(path, "SELECT count(*) FROM metric"), 0);

  EXPECT_EQ(second.store_results({simulate(*retaken)}), std::vector{ResultOutcome::kStored});
  // Any later copy is refused: the first accepted result stays.
  EXPECT_EQ(second.store_results({simulate(*retaken)}), std::vector{ResultOutcome::kAlreadyFinished});
  EXPECT_EQ(first.store_results({late}), std::vector{ResultOutcome::kAlreadyFinished});

  ResultsReader reader(path.string());
  const auto runs = reader.runs(job_id);
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].attempts, 2);
  EXPECT_EQ(runs[0].status, RunStatus::kDone);
  EXPECT_EQ(runs[0].lease_owner, "worker-b");
  EXPECT_FALSE(runs[0].lease_expires_at.has_value());
  EXPECT_EQ(runs[0].finished_at, 1011.0);
  EXPECT_EQ(count_rows(path, "SELECT count(*) FROM metric"), 3);
  EXPECT_EQ(*reader.metrics(job_id).at(0).at("max_tension_n"), simulate(*retaken).metrics[0].value);
  EXPECT_EQ(reader.job(job_id)->status, JobStatus::kDone);
}

TEST(StoreLease, AResultOfAnExpiredButNotRequeuedLeaseIsAccepted) {
  ManualClock time;
  ResultsStore store(":memory:", {.clock = time.clock()});
  make_job(store, 1);
  const auto claim = store.claim_next_run("slow", 10.0);
  time.advance(100.0);
  EXPECT_EQ(store.store_results({simulate(*claim)}), std::vector{ResultOutcome::kStored});
}

TEST(StoreLease, HeartbeatExtendsTheLeasesOfThatWorkerOnly) {
  ManualClock time;
  ResultsStore store(":memory:", {.clock = time.clock()});
  make_job(store, 3);
  const auto mine = store.claim_runs("mine", 10.0, 2);
  const auto theirs = store.claim_next_run("theirs", 10.0);
  time.advance(8.0);
  EXPECT_EQ(store.heartbeat("mine", 10.0), 2);  // until t + 18
  time.advance(5.0);                             // t + 13: only "theirs" has expired
  const auto retaken = store.claim_runs("other", 10.0, 10);
  ASSERT_EQ(retaken.size(), 1u);
  EXPECT_EQ(retaken[0].run_index, theirs->run_index);
  EXPECT_EQ(store.heartbeat("theirs", 10.0), 0) << "a lost lease is not extended";
  EXPECT_EQ(store.store_results({simulate(mine[0]), simulate(mine[1])}),
            (std::vector{ResultOutcome::kStored, ResultOutcome::kStored}));
}

TEST(StoreLease, ARunThatKeepsLosingItsLeaseFailsAfterMaxAttempts) {
  ManualClock time;
  ResultsStore store(":memory:", {.clock = time.clock(), .max_attempts = 2});
  const auto job_id = make_job(store, 1);
  ASSERT_EQ(store.claim_next_run("a", 1.0)->attempt, 1);
  time.advance(2.0);
  ASSERT_EQ(store.claim_next_run("b", 1.0)->attempt, 2);
  time.advance(2.0);
  EXPECT_FALSE(store.claim_next_run("c", 1.0).has_value()) << "failed, not requeued a third time";
  const auto job = store.job(job_id);
  EXPECT_EQ(job->status, JobStatus::kDone);
}

TEST(StoreLease, ReleasedRunsArePendingAgainAndTheirClaimIsUndone) {
  const auto path = temporary_path("release.db");
  ResultsStore store(path.string());
  const auto job_id = make_job(store, 4);
  const auto claimed = store.claim_runs("ctrl-c", 60.0, 3);
  EXPECT_EQ(store.release_runs("ctrl-c"), 3);
  EXPECT_EQ(store.store_results({simulate(claimed[0])}), std::vector{ResultOutcome::kLeaseLost});
  ResultsReader reader(path.string());
  const auto summary = reader.job_summary(job_id);
  EXPECT_EQ(summary->pending, 4);
  for (const RunRecord& run : reader.runs(job_id)) EXPECT_EQ(run.attempts, 0);
  EXPECT_EQ(store.claim_next_run("next", 60.0)->attempt, 1);
}

// ---- Results ----------------------------------------------------------------------------------------

TEST(StoreResults, AFailureInTheMiddleOfABatchWritesNothing) {
  const auto path = temporary_path("atomic.db");
  ResultsStore store(path.string());
  const auto job_id = make_job(store, 3);
  const auto claimed = store.claim_runs("w", 60.0, 3);
  {  // A database-level failure on the second run's second metric, after other rows were written.
    Database database(path.string());
    database.execute(
        "CREATE TRIGGER fail_on_boom BEFORE INSERT ON metric WHEN NEW.name = 'boom' "
        "BEGIN SELECT RAISE(ABORT, 'injected failure'); END");
  }
  RunResultRecord bad = simulate(claimed[1]);
  bad.metrics.push_back({"boom", 1.0});
  try {
    store.store_results({simulate(claimed[0]), bad, simulate(claimed[2])});
    FAIL() << "the injected failure was not reported";
  } catch (const StorageError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("injected failure"), std::string::npos) << message;
    EXPECT_NE(message.find("run 1"), std::string::npos) << message;
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
  }
  // A malformed record (duplicate metric) is also caught half-way: same outcome.
  RunResultRecord duplicate = simulate(claimed[1]);
  duplicate.metrics.push_back(duplicate.metrics.front());
  EXPECT_THROW(store.store_results({simulate(claimed[0]), duplicate}), std::invalid_argument);

  EXPECT_EQ(count_rows(path, "SELECT count(*) FROM metric"), 0);
  EXPECT_EQ(count_rows(path, "SELECT count(*) FROM series"), 0);
  EXPECT_EQ(count_rows(path, "SELECT count(*) FROM run WHERE status = 'running'"), 3);

  {
    Database database(path.string());
    database.execute("DROP TRIGGER fail_on_boom");
  }
  EXPECT_EQ(store.store_results({simulate(claimed[0]), simulate(claimed[1]), simulate(claimed[2])}),
            std::vector<ResultOutcome>(3, ResultOutcome::kStored));
  EXPECT_EQ(count_rows(path, "SELECT count(*) FROM metric"), 9);
  ResultsReader reader(path.string());
  EXPECT_EQ(reader.job(job_id)->status, JobStatus::kDone);
}

TEST(StoreResults, NonFiniteMetricsAreStoredAsNull) {
  const auto path = temporary_path("null.db");
  ResultsStore store(path.string());
  const auto job_id = make_job(store, 1);
  RunResultRecord result = result_for(*store.claim_next_run("w", 60.0));
  result.metrics = {{"finite", -0.125},
                    {"nan", std::numeric_limits<double>::quiet_NaN()},
                    {"plus_inf", std::numeric_limits<double>::infinity()},
                    {"minus_inf", -std::numeric_limits<double>::infinity()}};
  ASSERT_EQ(store.store_results({result}), std::vector{ResultOutcome::kStored});
  EXPECT_EQ(count_rows(path, "SELECT count(*) FROM metric WHERE value IS NULL"), 3);
  ResultsReader reader(path.string());
  const auto values = reader.metrics(job_id).at(0);
  EXPECT_EQ(values.at("finite"), -0.125);
  EXPECT_FALSE(values.at("nan").has_value());
  EXPECT_FALSE(values.at("plus_inf").has_value());
  EXPECT_FALSE(values.at("minus_inf").has_value());
  EXPECT_EQ(reader.metric_names(job_id), (std::vector<std::string>{"finite", "minus_inf", "nan", "plus_inf"}));
  const auto column = reader.metric_values(job_id, "finite");
  ASSERT_EQ(column.size(), 1u);
  EXPECT_EQ(column[0].first, 0);
  EXPECT_EQ(column[0].second, -0.125);
}

TEST(StoreResults, SeriesRoundTripBitForBit) {
  const auto path = temporary_path("series.db");
  ResultsStore store(path.string());
  const auto job_id = make_job(store, 1);
  RunResultRecord result = result_for(*store.claim_next_run("w", 60.0));
  const std::vector<double> awkward = {0.0,
                                       -0.0,
                                       1.0 / 3.0,
                                       -1e308,
                                       std::numeric_limits<double>::denorm_min(),
                                       std::numeric_limits<double>::infinity(),
                                       std::numeric_limits<double>::quiet_NaN()};
  std::vector<double> long_series(1000);
  for (std::size_t k = 0; k < long_series.size(); ++k) long_series[k] = std::sin(0.01 * static_cast<double>(k));
  result.series = {{"awkward", "", -1.5, 0.001, awkward},
                   {"altitude", "m", 0.0, 0.1, long_series},
                   {"empty", "N", 0.0, 1.0, {}}};
  ASSERT_EQ(store.store_results({result}), std::vector{ResultOutcome::kStored});

  ResultsReader reader(path.string());
  EXPECT_EQ(reader.series_channels(job_id, 0), (std::vector<std::string>{"altitude", "awkward", "empty"}));
  const auto back = reader.series(job_id, 0, "awkward");
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->unit, "");
  EXPECT_EQ(back->t0_s, -1.5);
  EXPECT_EQ(back->dt_s, 0.001);
  ASSERT_EQ(back->samples.size(), awkward.size());
  for (std::size_t k = 0; k < awkward.size(); ++k) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(back->samples[k]), std::bit_cast<std::uint64_t>(awkward[k])) << k;
  }
  EXPECT_EQ(reader.series(job_id, 0, "altitude")->samples, long_series);
  EXPECT_TRUE(reader.series(job_id, 0, "empty")->samples.empty());
  EXPECT_FALSE(reader.series(job_id, 0, "missing").has_value());
  EXPECT_EQ(count_rows(path, "SELECT length(data) FROM series WHERE channel = 'altitude'"), 8000);
  // Little-endian on disk: 1.0 is 00 00 00 00 00 00 f0 3f.
  EXPECT_EQ(encode_f64le({1.0}), (std::vector<unsigned char>{0, 0, 0, 0, 0, 0, 0xf0, 0x3f}));

  {  // A BLOB whose size disagrees with sample_count (bypassing the CHECK) is refused on read.
    Database database(path.string());
    database.execute("PRAGMA ignore_check_constraints = 1");
    database.execute("UPDATE series SET data = zeroblob(7) WHERE channel = 'altitude'");
  }
  try {
    reader.series(job_id, 0, "altitude");
    FAIL() << "read a truncated BLOB";
  } catch (const StorageError& error) {
    EXPECT_NE(std::string(error.what()).find("8 * sample_count"), std::string::npos) << error.what();
  }
}

TEST(StoreResults, MalformedSeriesAreRefused) {
  ResultsStore store(":memory:");
  make_job(store, 1);
  RunResultRecord result = result_for(*store.claim_next_run("w", 60.0));
  result.series = {{"altitude", "m", 0.0, 0.0, {1.0}}};
  EXPECT_THROW(store.store_results({result}), std::invalid_argument);
  result.series = {{"altitude", "m", 0.0, 0.1, {1.0}}, {"altitude", "m", 0.0, 0.1, {2.0}}};
  EXPECT_THROW(store.store_results({result}), std::invalid_argument);
  result.series = {{"altitude", "m", 0.0, 0.1, {1.0}}};
  EXPECT_EQ(store.store_results({result}), std::vector{ResultOutcome::kStored});
}

TEST(StoreCrash, AKilledWorkersRunsAreRequeuedAndTheFinalContentEqualsAnUninterruptedRun) {
  constexpr std::int64_t kRuns = 30;
  constexpr double kLease = 30.0;
  const auto reference_path = temporary_path("reference.db");
  {
    ResultsStore store(reference_path.string());
    make_job(store, kRuns);
    work_until_empty(store, "reference", 4);
  }

  const auto path = temporary_path("crash.db");
  {
    ResultsStore store(path.string());
    make_job(store, kRuns);
  }
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The doomed worker: finishes some runs, holds others, dies in the middle of a write.
    ResultsStore store(path.string(), {.clock = [] { return 1000.0; }});
    auto claimed = store.claim_runs("doomed", kLease, 10);
    std::vector<RunResultRecord> some;
    for (int k = 0; k < 4; ++k) some.push_back(simulate(claimed[static_cast<std::size_t>(k)]));
    if (store.store_results(some) != std::vector<ResultOutcome>(4, ResultOutcome::kStored)) ::_exit(3);
    store.claim_runs("doomed", kLease, 5);
    Database half_written(path.string());
    half_written.execute("BEGIN IMMEDIATE");
    half_written.execute("INSERT INTO metric VALUES (1, 5, 'max_tension_n', 1.0)");
    half_written.execute("UPDATE run SET status = 'done', lease_expires_at = NULL WHERE job_id = 1 AND run_index = 5");
    ::raise(SIGKILL);
    ::_exit(4);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "child status " << status;

  // The survivor sees 11 runs still leased to the dead worker until the lease expires.
  ManualClock time;
  ResultsStore survivor(path.string(), {.clock = time.clock()});
  EXPECT_EQ(count_rows(path, "SELECT count(*) FROM run WHERE status = 'running'"), 11);
  EXPECT_EQ(count_rows(path, "SELECT count(*) FROM metric WHERE run_index = 5"), 0) << "uncommitted write survived";
  const auto before_expiry = survivor.claim_runs("survivor", kLease, 100);
  EXPECT_EQ(before_expiry.size(), static_cast<std::size_t>(kRuns - 15));
  for (const ClaimedRun& claim : before_expiry) ASSERT_EQ(survivor.store_results({simulate(claim)})[0], ResultOutcome::kStored);
  time.advance(kLease + 1.0);
  EXPECT_EQ(work_until_empty(survivor, "survivor", 3), 11);

  EXPECT_EQ(job_content(path, 1), job_content(reference_path, 1));
  ResultsReader reader(path.string());
  EXPECT_EQ(reader.job(1)->status, JobStatus::kDone);
  int retried = 0;
  for (const RunRecord& run : reader.runs(1)) {
    const bool held_by_dead_worker = run.run_index >= 4 && run.run_index < 15;
    EXPECT_EQ(run.attempts, held_by_dead_worker ? 2 : 1) << run.run_index;
    retried += run.attempts == 2;
  }
  EXPECT_EQ(retried, 11);
}

// ---- Jobs -------------------------------------------------------------------------------------------

TEST(StoreJobs, CancelResumeAndSummariesCountRunsByStatus) {
  const auto path = temporary_path("cancel.db");
  ResultsStore store(path.string());
  const auto job_id = make_job(store, 10);
  const auto other_id = make_job(store, 2, "other");
  const auto claimed = store.claim_runs("w", 60.0, 3, job_id);
  RunResultRecord failed = simulate(claimed[1]);
  failed.failed = true;
  failed.failure_reason = "integrator: too much work";
  ASSERT_EQ(store.store_results({simulate(claimed[0]), failed}),
            (std::vector{ResultOutcome::kStored, ResultOutcome::kStored}));

  EXPECT_EQ(store.cancel_job(job_id), 7);
  EXPECT_FALSE(store.claim_next_run("w", 60.0, job_id).has_value()) << "a cancelled job hands out no runs";
  // The run already running when the job was cancelled may still deliver.
  EXPECT_EQ(store.store_results({simulate(claimed[2])}), std::vector{ResultOutcome::kStored});
  {
    ResultsReader reader(path.string());
    const auto summaries = reader.job_summaries();
    ASSERT_EQ(summaries.size(), 2u);
    const JobSummary& summary = summaries[0];
    EXPECT_EQ(summary.job.id, job_id);
    EXPECT_EQ(summary.job.status, JobStatus::kCancelled);
    EXPECT_EQ(summary.job.name, "wind sweep");
    EXPECT_EQ(summary.job.run_count, 10);
    EXPECT_EQ(summary.done, 2);
    EXPECT_EQ(summary.failed, 1);
    EXPECT_EQ(summary.cancelled, 7);
    EXPECT_EQ(summary.pending + summary.running, 0);
    EXPECT_EQ(summaries[1].job.id, other_id);
    EXPECT_EQ(summaries[1].pending, 2);
    EXPECT_EQ(summaries[1].job.status, JobStatus::kActive);
    EXPECT_EQ(reader.runs(job_id)[1].failure_reason, "integrator: too much work");
    EXPECT_EQ(reader.metrics(job_id).count(1), 1u) << "a failed run keeps its partial metrics";
  }

  EXPECT_EQ(store.resume_job(job_id), 8);  // 7 cancelled + 1 failed
  {
    ResultsReader reader(path.string());
    const auto summary = reader.job_summary(job_id);
    EXPECT_EQ(summary->job.status, JobStatus::kActive);
    EXPECT_EQ(summary->pending, 8);
    EXPECT_EQ(summary->done, 2);
    EXPECT_EQ(reader.metrics(job_id).count(1), 0u) << "the failed attempt's results are gone";
    EXPECT_EQ(reader.runs(job_id)[1].failure_reason, "");
  }
  EXPECT_EQ(work_until_empty(store, "w", 4), 10);  // 8 of this job, 2 of the other
  ResultsReader reader(path.string());
  const auto summary = reader.job_summary(job_id);
  EXPECT_EQ(summary->job.status, JobStatus::kDone);
  EXPECT_EQ(summary->done + summary->failed, 10);
  EXPECT_EQ(reader.runs(job_id)[1].attempts, 2);
  EXPECT_FALSE(reader.job_summary(999).has_value());
  EXPECT_THROW(store.cancel_job(999), StorageError);
  EXPECT_EQ(store.resume_job(job_id), 1);  // run 3 fails in simulate(): requeued again
}

TEST(StoreJobs, TheEquilibriumCacheFindsByParametersHashAndWind) {
  ResultsStore store(":memory:");
  EquilibriumCache cache(store.database());
  EXPECT_FALSE(cache.find("p1", 10.0).has_value());
  cache.store({"p1", 10.0, 0.05, 812.5, R"({"tension_n": 5000})"});
  cache.store({"p1", 12.0, std::nullopt, std::numeric_limits<double>::quiet_NaN(), ""});
  cache.store({"p1", 10.0, 0.06, 815.0, ""});  // replaces
  const auto found = cache.find("p1", 10.0);
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(found->pitch_at_max_rad, 0.06);
  EXPECT_EQ(found->max_altitude_m, 815.0);
  EXPECT_EQ(found->payload_json, "");
  const auto none = cache.find("p1", 12.0);
  ASSERT_TRUE(none.has_value());
  EXPECT_FALSE(none->pitch_at_max_rad.has_value());
  EXPECT_FALSE(none->max_altitude_m.has_value());
  EXPECT_FALSE(cache.find("p2", 10.0).has_value());
}

// ---- Read-only access and errors ----------------------------------------------------------------------

TEST(StoreReader, CannotWriteAndLeavesTheFileUnchanged) {
  const auto path = temporary_path("reader.db");
  {
    ResultsStore store(path.string());
    make_job(store, 2);
  }
  const std::string before = file_bytes(path);
  {
    ResultsReader reader(path.string());
    EXPECT_THROW(reader.database().execute("DELETE FROM run"), StorageError);
    try {  // even with query_only switched off, the connection itself is read-only
      reader.database().execute("PRAGMA query_only = 0; INSERT INTO equilibrium_cache VALUES ('h', 1.0, NULL, NULL, NULL)");
      FAIL() << "wrote through the reader";
    } catch (const StorageError& error) {
      EXPECT_NE(std::string(error.what()).find("readonly"), std::string::npos) << error.what();
    }
    EXPECT_EQ(reader.runs(1).size(), 2u);
  }
  EXPECT_EQ(file_bytes(path), before);
  EXPECT_THROW(ResultsReader reader(temporary_path("absent.db").string()), StorageError);
}

TEST(StoreErrors, ALockedDatabaseGivesAClearErrorAndChangesNothing) {
  const auto path = temporary_path("locked.db");
  ResultsStore store(path.string(), {.busy_timeout_ms = 100});
  make_job(store, 2);
  Database holder(path.string());
  holder.execute("BEGIN IMMEDIATE");
  ResultsStore blocked(path.string(), {.busy_timeout_ms = 100});  // opening needs no write
  try {
    blocked.create_job(batch_job(), 2, run_seeds(2));
    FAIL() << "wrote through another connection's write lock";
  } catch (const StorageError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    EXPECT_NE(message.find("creating a job"), std::string::npos) << message;
    EXPECT_NE(message.find("locked"), std::string::npos) << message;
    EXPECT_NE(message.find("100 ms"), std::string::npos) << message;
  }
  EXPECT_THROW(blocked.claim_next_run("w", 60.0), StorageError);
  holder.execute("ROLLBACK");
  EXPECT_EQ(count_rows(path, "SELECT count(*) FROM job"), 1);
  EXPECT_EQ(count_rows(path, "SELECT count(*) FROM run WHERE status = 'pending'"), 2);
  EXPECT_TRUE(blocked.claim_next_run("w", 60.0).has_value()) << "works once the lock is gone";
}

// The tests run as root in CI, where chmod does not stop writes; the store checks the permission
// bits itself, so these refusals hold for root too.
TEST(StoreErrors, AReadOnlyFileIsRefusedAndLeftUnchanged) {
  const auto path = temporary_path("readonly.db");
  {
    ResultsStore store(path.string());
    make_job(store, 2);
  }
  fs::permissions(path, fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  const std::string before = file_bytes(path);
  try {
    ResultsStore store(path.string());
    FAIL() << "opened a 0444 file for writing";
  } catch (const StorageError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    EXPECT_NE(message.find("read-only (mode 0444)"), std::string::npos) << message;
  }
  EXPECT_EQ(file_bytes(path), before);
  {
    ResultsReader reader(path.string());  // reading is still fine
    EXPECT_EQ(reader.job_summary(1)->pending, 2);
  }
  fs::permissions(path, fs::perms::owner_write, fs::perm_options::add);
}

TEST(StoreErrors, AReadOnlyDirectoryIsRefused) {
  const auto directory = temporary_path("readonly-dir");
  fs::remove_all(directory);
  fs::create_directory(directory);
  const auto path = directory / "results.db";
  {
    ResultsStore store(path.string());
    make_job(store, 1);
  }
  const std::string before = file_bytes(path);
  fs::permissions(directory, fs::perms::owner_read | fs::perms::owner_exec | fs::perms::group_read |
                                 fs::perms::group_exec | fs::perms::others_read | fs::perms::others_exec);
  try {
    ResultsStore store(path.string());
    FAIL() << "opened a store in a 0555 directory";
  } catch (const StorageError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find("directory"), std::string::npos) << message;
    EXPECT_NE(message.find("read-only (mode 0555)"), std::string::npos) << message;
  }
  EXPECT_THROW(ResultsStore store((directory / "new.db").string()), StorageError);
  EXPECT_FALSE(fs::exists(directory / "new.db"));
  fs::permissions(directory, fs::perms::owner_all, fs::perm_options::add);
  EXPECT_EQ(file_bytes(path), before);
  fs::remove_all(directory);
}

TEST(StoreErrors, ACorruptFileGivesAClearErrorAndIsLeftUnchanged) {
  const auto path = temporary_path("corrupt.db");
  {
    std::ofstream out(path, std::ios::binary);
    out << std::string(8192, 'x');
  }
  const std::string before = file_bytes(path);
  try {
    ResultsStore store(path.string());
    FAIL() << "opened a corrupt file";
  } catch (const StorageError& error) {
    const std::string message = error.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    EXPECT_NE(message.find("not a database"), std::string::npos) << message;
  }
  EXPECT_THROW(ResultsReader reader(path.string()), StorageError);
  EXPECT_EQ(file_bytes(path), before);
  EXPECT_FALSE(fs::exists(path.string() + "-wal"));

  // A real store whose table pages were overwritten: the damage surfaces as a StorageError
  // naming the file at the first query that touches it.
  const auto damaged = temporary_path("damaged.db");
  {
    ResultsStore store(damaged.string());
    make_job(store, 50);
  }
  {
    std::fstream file(damaged, std::ios::binary | std::ios::in | std::ios::out);
    file.seekp(4096);
    const std::string garbage(fs::file_size(damaged) - 4096, '\x5a');
    file.write(garbage.data(), static_cast<std::streamsize>(garbage.size()));
  }
  try {
    ResultsReader reader(damaged.string());
    reader.job_summaries();
    reader.runs(1);
    FAIL() << "read a damaged file without an error";
  } catch (const StorageError& error) {
    EXPECT_NE(std::string(error.what()).find(damaged.string()), std::string::npos) << error.what();
  }
}

}  // namespace
}  // namespace autogyro::storage
