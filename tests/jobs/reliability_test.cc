// The defects of issue 12 (an outside abuse test): each test fails before its fix. Quick tier.
#include <nlohmann/json.hpp>
#include <sqlite3.h>
#include <sys/stat.h>
#include <sys/types.h>

#include <csignal>
#include <thread>

#include "batch/batch_executor.h"
#include "batch/worker.h"
#include "batch/worker_support.h"
#include "jobs/cli_checks.h"
#include "jobs/job_spec.h"
#include "jobs/scenario_file.h"
#include "storage/database.h"
#include "tests/support/worker_test_support.h"

namespace autogyro::jobs {
namespace {

using namespace testing_support;

// The bytes of the database file (and whether -wal/-shm exist), to check that a refusal changed nothing.
std::string snapshot(const std::string& db) {
  std::string text = read_text(db);
  text += std::filesystem::exists(db + "-wal") ? "|wal:" + read_text(db + "-wal") : "|no-wal";
  return text;
}

// A submitted job of `runs` tiny runs in a fresh directory; returns the database path.
std::string submitted(const std::string& dir, int runs = 2, const std::string& spec_text = "") {
  const std::string spec = dir + "/tiny.toml";
  write_text(spec, spec_text.empty() ? tiny_spec(runs, 20.0) : spec_text);
  const std::string db = dir + "/R.db";
  const CliOutcome outcome = cli({"submit", spec, "--db", db});
  EXPECT_EQ(outcome.exit_code, 0) << outcome.err;
  return db;
}

// A job whose flights cannot start: no equilibrium at a mean wind of 1 m/s.
std::string unstartable_spec(int runs) {
  return fmt::format(
      "[job]\nname = \"calm\"\nruns = {}\nseed = 3\n"
      "[scenario]\nduration_s = 20\n[scenario.wind]\nspeeds_m_s = [1.0]\nchange_times_s = []\n"
      "[scenario.controller]\nhold_pitch_deg = 10.0\nhold_until_s = 10.0\n",
      runs);
}

// ---- item 2: TOML nesting and size limits ------------------------------------------------------

TEST(Reliability, DeeplyDottedOrNestedTomlIsRefusedBeforeParsing) {
  const std::string dir = fresh_directory("toml-limits");
  std::string header = "[a";
  for (int k = 0; k < 50000; ++k) header += ".a";
  write_text(dir + "/dotted.toml", header + "]\nx = 1\n");
  std::string arrays = "x = ";
  for (int k = 0; k < 20000; ++k) arrays += "[";
  write_text(dir + "/nested.toml", arrays + "\n");
  std::string inline_tables = "x = ";
  for (int k = 0; k < 20000; ++k) inline_tables += "{a=";
  write_text(dir + "/inline.toml", inline_tables + "\n");
  std::string key = "a";
  for (int k = 0; k < 64; ++k) key += ".a";  // 65 parts
  write_text(dir + "/key.toml", key + " = 1\n");
  const std::string db = dir + "/R.db";
  for (const char* name : {"dotted", "nested", "inline", "key"}) {
    const std::string file = dir + "/" + name + ".toml";
    for (const std::vector<std::string>& arguments :
         {std::vector<std::string>{"simulate", file, "--out", dir + "/out"}, {"submit", file, "--db", db},
          {"run", file, "--db", db}}) {
      const CliOutcome outcome = cli(arguments);
      EXPECT_EQ(outcome.exit_code, 2) << name << " " << arguments[0];
      EXPECT_NE(outcome.err.find(file + ":1:"), std::string::npos) << outcome.err;
      EXPECT_NE(outcome.err.find("at most 64"), std::string::npos) << outcome.err;
      EXPECT_LT(outcome.err.size(), 400u) << outcome.err;
    }
  }
  EXPECT_FALSE(std::filesystem::exists(db));
  // 64 parts, nesting 64 deep, dots inside strings and numbers: within the limits (toml++ decides).
  std::string ok_key = "a";
  for (int k = 0; k < 63; ++k) ok_key += ".a";
  EXPECT_NO_THROW(parse_toml(ok_key + " = 1.5\n", "ok"));
  EXPECT_NO_THROW(parse_toml("x = " + std::string(64, '[') + std::string(64, ']') + "\n", "ok")) << "arrays 64 deep";
  EXPECT_NO_THROW(parse_toml("s = \"" + std::string(1000, '.') + "\"\nt = '''" + std::string(1000, '.') +
                                 "'''\n# " + std::string(1000, '.') + "\nv = [" + std::string("1.5, ") + "2.5]\n",
                             "ok"));
}

TEST(Reliability, ATomlFileOverFourMebibytesIsRefused) {
  const std::string dir = fresh_directory("toml-size");
  const std::string file = dir + "/big.toml";
  write_text(file, "# " + std::string(kMaxTomlBytes, 'x') + "\n");
  const CliOutcome outcome = cli({"simulate", file, "--out", dir + "/out"});
  EXPECT_EQ(outcome.exit_code, 2);
  EXPECT_NE(outcome.err.find("at most 4194304 bytes"), std::string::npos) << outcome.err.substr(0, 300);
  const CliOutcome submit = cli({"submit", file, "--db", dir + "/R.db"});
  EXPECT_EQ(submit.exit_code, 2);
  EXPECT_NE(submit.err.find("at most 4194304 bytes"), std::string::npos) << submit.err.substr(0, 300);
  EXPECT_THROW(parse_toml(std::string(kMaxTomlBytes + 1, ' '), "text"), SpecError);
}

// ---- item 3: one rule for --threads -----------------------------------------------------------

TEST(Reliability, ThreadCountsBeyondTheLimitAreRefusedByEveryCommand) {
  const std::string dir = fresh_directory("threads");
  const std::string spec = dir + "/tiny.toml";
  write_text(spec, tiny_spec(1, 20.0));
  const std::string limit = std::to_string(batch::max_thread_count());
  EXPECT_GE(batch::max_thread_count(), 256);
  for (const std::vector<std::string>& arguments :
       {std::vector<std::string>{"equilibrium", "--method", "timemarch", "--threads", "100000"},
        {"regress", spec, "--baseline", "b", "--db", dir + "/R.db", "--threads", "100000"},
        {"run", spec, "--db", dir + "/R.db", "--threads", "100000"},
        {"worker", "--once", "--db", dir + "/R.db", "--threads", "100000"},
        {"tune", spec, "--db", dir + "/R.db", "--threads", "100000"},
        {"run", spec, "--db", dir + "/R.db", "--threads", "-1"},
        {"run", spec, "--db", dir + "/R.db", "--threads", "99999999999999999999"}}) {
    const CliOutcome outcome = cli(arguments);
    EXPECT_EQ(outcome.exit_code, 2) << arguments[0];
    EXPECT_NE(outcome.err.find("--threads"), std::string::npos) << outcome.err;
    EXPECT_NE(outcome.err.find("from 0 to " + limit), std::string::npos) << outcome.err;
    EXPECT_NE(outcome.err.find(arguments.back()), std::string::npos) << "the value typed: " << outcome.err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/R.db"));
  batch::WorkerOptions options;
  options.threads = 100000;
  std::ostringstream out, err;
  EXPECT_THROW(batch::run_worker(options, job_spec_preparer(), out, err), std::invalid_argument);
}

// ---- item 4: an output that is the database ---------------------------------------------------

TEST(Reliability, AnOutputThatIsTheDatabaseIsRefusedByFileIdentity) {
  const std::string dir = fresh_directory("output-is-db");
  const std::string db = submitted(dir);
  std::filesystem::create_symlink(db, dir + "/link.csv");
  ASSERT_EQ(link(db.c_str(), (dir + "/hard.csv").c_str()), 0);
  const std::string before = snapshot(db);
  for (const std::string& output : {db, dir + "/./R.db", dir + "/link.csv", dir + "/hard.csv", db + "-wal", db + "-shm"}) {
    const CliOutcome exported = cli({"export", "1", "--db", db, "--csv", output});
    EXPECT_EQ(exported.exit_code, 2) << output;
    EXPECT_NE(exported.err.find("is the results database"), std::string::npos) << exported.err;
    const CliOutcome report = cli({"report", "1", "--db", db, "--out", output});
    EXPECT_EQ(report.exit_code, 2) << output;
    EXPECT_NE(report.err.find("is the results database"), std::string::npos) << report.err;
  }
  // A page whose tables (<stem>-<table>.csv) could be named like the database.
  const std::string tables_db = dir + "/page-runs.csv";
  std::filesystem::copy_file(db, tables_db);
  const CliOutcome page = cli({"report", "1", "--db", tables_db, "--out", dir + "/page.html"});
  EXPECT_EQ(page.exit_code, 2);
  EXPECT_NE(page.err.find("page-runs.csv"), std::string::npos) << page.err;
  EXPECT_EQ(snapshot(db), before);
  EXPECT_TRUE(std::filesystem::is_symlink(dir + "/link.csv"));
  EXPECT_EQ(cli({"export", "1", "--db", db, "--csv", dir + "/fine.csv"}).exit_code, 0);
}

// ---- item 5: export writes through links and special files ------------------------------------

TEST(Reliability, ExportWritesThroughSymbolicLinksAndFifos) {
  const std::string dir = fresh_directory("export-through");
  const std::string db = submitted(dir);
  write_text(dir + "/target.csv", "old\n");
  std::filesystem::create_symlink("target.csv", dir + "/link.csv");
  const CliOutcome linked = cli({"export", "1", "--db", db, "--csv", dir + "/link.csv"});
  ASSERT_EQ(linked.exit_code, 0) << linked.err;
  EXPECT_TRUE(std::filesystem::is_symlink(dir + "/link.csv")) << "the link is kept";
  EXPECT_EQ(read_text(dir + "/target.csv").rfind("run_index,seed,status", 0), 0u) << "and its target written";

  const std::string fifo = dir + "/pipe";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
  std::string received;
  std::thread reader([&] { received = read_text(fifo); });
  const CliOutcome piped = cli({"export", "1", "--db", db, "--csv", fifo});
  reader.join();
  EXPECT_EQ(piped.exit_code, 0) << piped.err;
  EXPECT_EQ(received.rfind("run_index,seed,status", 0), 0u) << received;
  struct stat info {};
  ASSERT_EQ(::stat(fifo.c_str(), &info), 0);
  EXPECT_TRUE(S_ISFIFO(info.st_mode)) << "the FIFO is still a FIFO";
  EXPECT_FALSE(std::filesystem::exists(fifo + ".tmp" + std::to_string(getpid())));

  const CliOutcome directory = cli({"export", "1", "--db", db, "--csv", dir});
  EXPECT_EQ(directory.exit_code, 2);
  EXPECT_NE(directory.err.find("is a directory"), std::string::npos) << directory.err;
}

// ---- items 6 and 7: replay of a run never computed, and of one that could not start -----------

TEST(Reliability, ReplayOfARunWithoutAStoredResultSaysSoAndExitsTwo) {
  const std::string dir = fresh_directory("replay-pending");
  const std::string db = submitted(dir);
  const CliOutcome outcome = cli({"replay", "1", "0", "--db", db, "--out", dir + "/replay"});
  EXPECT_EQ(outcome.exit_code, 2) << outcome.out;
  EXPECT_NE(outcome.err.find("no stored result"), std::string::npos) << outcome.err;
  EXPECT_NE(outcome.err.find("pending"), std::string::npos) << outcome.err;
  EXPECT_EQ(outcome.out.find("reproduced"), std::string::npos) << outcome.out;
}

TEST(Reliability, ReplayOfARunThatCouldNotStartReproducesItsStoredFailure) {
  const std::string dir = fresh_directory("replay-unstartable");
  const std::string db = submitted(dir, 1, unstartable_spec(1));
  ASSERT_EQ(cli({"worker", "--once", "--accept-failures", "--db", db}).exit_code, 0);
  {
    storage::ResultsReader reader(db);
    ASSERT_EQ(reader.runs(1).at(0).status, storage::RunStatus::kFailed);
  }
  const CliOutcome outcome = cli({"replay", "1", "0", "--db", db, "--out", dir + "/replay"});
  EXPECT_EQ(outcome.exit_code, 0) << outcome.out << outcome.err;
  EXPECT_NE(outcome.out.find("failure reproduced exactly"), std::string::npos) << outcome.out;
}

// ---- item 8: a directory as a job spec -------------------------------------------------------

TEST(Reliability, ADirectoryAsAJobSpecIsRefused) {
  const std::string dir = fresh_directory("spec-directory");
  std::filesystem::create_directories(dir + "/d.toml");
  for (const char* command : {"submit", "run"}) {
    const CliOutcome outcome = cli({command, dir + "/d.toml", "--db", dir + "/R.db"});
    EXPECT_EQ(outcome.exit_code, 2) << command;
    EXPECT_NE(outcome.err.find("d.toml: is a directory"), std::string::npos) << outcome.err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/R.db"));
}

// ---- item 10: gravity 0 ------------------------------------------------------------------------

TEST(Reliability, ZeroGravityIsRefusedAtOnceNamingTheParameter) {
  const std::string dir = fresh_directory("gravity");
  write_text(dir + "/g0.toml", "duration_s = 20\n[model]\ngravity_m_s2 = 0\n");
  const auto start = std::chrono::steady_clock::now();
  const CliOutcome outcome = cli({"simulate", dir + "/g0.toml", "--out", dir + "/out"});
  EXPECT_EQ(outcome.exit_code, 2) << outcome.out;
  EXPECT_NE(outcome.err.find("gravity_m_s2"), std::string::npos) << outcome.err;
  EXPECT_NE(outcome.err.find("(0, 100]"), std::string::npos) << outcome.err;
  EXPECT_EQ(outcome.err.find("weight_per_length"), std::string::npos) << outcome.err;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 2.0);
  const CliOutcome set = cli({"equilibrium", "--wind", "10", "--beta", "10", "--set", "gravity_m_s2=0"});
  EXPECT_EQ(set.exit_code, 2);
  EXPECT_NE(set.err.find("gravity_m_s2"), std::string::npos) << set.err;
}

// ---- item 11: a NUL character in a name --------------------------------------------------------

TEST(Reliability, ANameWithANulCharacterIsStoredWhole) {
  const std::string dir = fresh_directory("nul-name");
  std::string spec = tiny_spec(1, 20.0);
  spec.replace(spec.find("name = \"tiny\""), 13, "name = \"before\\u0000after\"");
  const std::string db = submitted(dir, 1, spec);
  storage::ResultsReader reader(db);
  EXPECT_EQ(reader.job(1)->name, std::string("before\0after", 12));
  const nlohmann::json status = nlohmann::json::parse(cli({"status", "1", "--db", db, "--json"}).out);
  EXPECT_EQ(status["jobs"][0]["name"].get<std::string>(), std::string("before\0after", 12));
}

// ---- item 12: id messages ----------------------------------------------------------------------

TEST(Reliability, IdMessagesShowWhatWasTypedAndTheRealRange) {
  const std::string dir = fresh_directory("ids");
  const std::string db = submitted(dir);
  const CliOutcome huge = cli({"export", "99999999999999999999", "--db", db, "--csv", dir + "/x.csv"});
  EXPECT_EQ(huge.exit_code, 2);
  EXPECT_NE(huge.err.find("'99999999999999999999' is out of range"), std::string::npos) << huge.err;
  EXPECT_NE(huge.err.find("1 to 9223372036854775807"), std::string::npos) << huge.err;
  EXPECT_EQ(huge.err.find("no job 9223372036854775807"), std::string::npos) << huge.err;
  for (const std::vector<std::string>& arguments :
       {std::vector<std::string>{"cancel", "--db", db, "--", "-7"}, {"resume", "--db", db, "--", "-7"},
        {"status", "--db", db, "--", "-7"}, {"report", "--db", db, "--out", dir + "/r.html", "--", "-7"},
        {"replay", "--db", db, "--out", dir + "/r", "--", "-7", "0"}}) {
    const CliOutcome outcome = cli(arguments);
    EXPECT_EQ(outcome.exit_code, 2) << arguments[0];
    EXPECT_NE(outcome.err.find("'-7' is out of range: expected a job id, a whole number from 1 to 9223372036854775807"),
              std::string::npos)
        << outcome.err;
    EXPECT_LT(outcome.err.find('\n'), 200u) << outcome.err;
  }
  const CliOutcome run = cli({"replay", "1", "x", "--db", db, "--out", dir + "/r"});
  EXPECT_EQ(run.exit_code, 2);
  EXPECT_NE(run.err.find("'x' is not a whole number: expected a run index"), std::string::npos) << run.err;
  EXPECT_EQ(whole_number_problem("12", "a job id", 1, 20), "");
}

// ---- item 13: read-only archives ---------------------------------------------------------------

TEST(Reliability, AReadOnlyArchiveIsReadWithoutCreatingWalOrShmFiles) {
  const std::string dir = fresh_directory("read-only-archive");
  const std::string db = submitted(dir);
  { storage::ResultsStore last_writer(db); }  // closing the last connection checkpoints and removes the WAL
  ASSERT_FALSE(std::filesystem::exists(db + "-wal")) << "the last writer closed removes the WAL";
  ASSERT_FALSE(std::filesystem::exists(db + "-shm"));
  const std::string before = read_text(db);
  ASSERT_EQ(chmod(dir.c_str(), 0555), 0);  // root may still write, but the archive says it is read-only
  const CliOutcome status = cli({"status", "--db", db});
  const CliOutcome exported = cli({"export", "1", "--db", db, "--csv", ::testing::TempDir() + "/archive.csv"});
  const CliOutcome report = cli({"report", "1", "--db", db, "--out", ::testing::TempDir() + "/archive.html"});
  const bool wal = std::filesystem::exists(db + "-wal"), shm = std::filesystem::exists(db + "-shm");
  chmod(dir.c_str(), 0755);
  EXPECT_EQ(status.exit_code, 0) << status.err;
  EXPECT_EQ(exported.exit_code, 0) << exported.err;
  EXPECT_EQ(report.exit_code, 0) << report.err;
  EXPECT_FALSE(wal) << "a reader of a read-only archive created a -wal file";
  EXPECT_FALSE(shm) << "a reader of a read-only archive created a -shm file";
  EXPECT_EQ(read_text(db), before);

  EXPECT_NE(storage::read_only_uri(db).find("?mode=ro"), std::string::npos);
  EXPECT_EQ(storage::read_only_uri(db).find("immutable"), std::string::npos) << "a writable file is read normally";
  EXPECT_EQ(storage::read_only_uri(":memory:"), ":memory:");
  EXPECT_NE(storage::read_only_uri(dir + "/a b?#%.db").find("a%20b%3F%23%25.db"), std::string::npos);
}

// ---- item 14: run and worker exit 1 when runs failed -------------------------------------------

TEST(Reliability, RunAndWorkerExitOneWhenARunFailedUnlessFailuresAreAccepted) {
  const std::string dir = fresh_directory("failed-runs");
  const std::string spec = dir + "/calm.toml";
  write_text(spec, unstartable_spec(1));
  const CliOutcome failed = cli({"run", spec, "--db", dir + "/a.db"});
  EXPECT_EQ(failed.exit_code, 1) << failed.out << failed.err;
  EXPECT_NE(failed.err.find("1 of 1 runs failed"), std::string::npos) << failed.err;
  EXPECT_NE(failed.err.find("--accept-failures"), std::string::npos) << failed.err;
  EXPECT_EQ(cli({"run", spec, "--db", dir + "/b.db", "--accept-failures"}).exit_code, 0);

  ASSERT_EQ(cli({"submit", spec, "--db", dir + "/c.db"}).exit_code, 0);
  EXPECT_EQ(cli({"worker", "--once", "--db", dir + "/c.db"}).exit_code, 1);
  ASSERT_EQ(cli({"submit", spec, "--db", dir + "/d.db"}).exit_code, 0);
  EXPECT_EQ(cli({"worker", "--once", "--accept-failures", "--db", dir + "/d.db"}).exit_code, 0);

  const std::string good = dir + "/good.toml";
  write_text(good, tiny_spec(1, 20.0));
  EXPECT_EQ(cli({"run", good, "--db", dir + "/e.db"}).exit_code, 0);
}

// ---- also seen: locks, dead workers, a second SIGTERM ------------------------------------------

TEST(Reliability, AWorkerWaitsOutALockLongerThanItsBusyTimeout) {
  const std::string dir = fresh_directory("busy-retry");
  const std::string db = submitted(dir, 1);
  sqlite3* other = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &other), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(other, "BEGIN EXCLUSIVE", nullptr, nullptr, nullptr), SQLITE_OK);
  std::thread holder([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(900));
    sqlite3_exec(other, "ROLLBACK", nullptr, nullptr, nullptr);
  });
  batch::WorkerOptions options;
  options.database_path = db;
  options.once = true;
  options.threads = 1;
  options.handle_signals = false;
  options.busy_timeout_ms = 300;  // 3 tries of 300 ms outlast the 0.9 s lock
  options.busy_retries = 4;
  std::ostringstream out, err;
  batch::WorkerSummary summary;
  EXPECT_NO_THROW(summary = batch::run_worker(options, job_spec_preparer(), out, err)) << err.str();
  holder.join();
  sqlite3_close(other);
  EXPECT_EQ(summary.done, 1) << err.str();
  EXPECT_NE(err.str().find("trying again"), std::string::npos) << err.str();
}

TEST(Reliability, TheLeasesOfADeadWorkerOnThisHostAreRequeuedAtOnce) {
  const std::string dir = fresh_directory("dead-worker");
  const std::string db = submitted(dir, 2);
  const pid_t child = fork();
  if (child == 0) _exit(0);
  ASSERT_GT(child, 0);
  wait_for(child);  // reaped: no process has this pid now
  const std::string live = batch::make_worker_id();
  const std::string dead = live.substr(0, live.find(':')) + ":" + std::to_string(child) + ":deadbeef";
  EXPECT_TRUE(batch::detail::lease_owner_is_gone(dead));
  EXPECT_FALSE(batch::detail::lease_owner_is_gone(live)) << "this process";
  EXPECT_FALSE(batch::detail::lease_owner_is_gone("elsewhere:" + std::to_string(child) + ":deadbeef")) << "another host";
  EXPECT_FALSE(batch::detail::lease_owner_is_gone("test"));
  {
    storage::ResultsStore store(db);
    ASSERT_EQ(store.claim_runs(dead, 3600, 2).size(), 2u);
  }
  // status sees it dead now, not when its hour-long lease expires.
  const CliOutcome status = cli({"status", "1", "--db", db});
  EXPECT_NE(status.out.find("run 0: " + dead + " (attempt 1"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("DEAD (no such process on this host"), std::string::npos) << status.out;
  // A worker finds the dead worker's runs at once, long before their one-hour lease expires.
  const CliOutcome outcome = cli({"worker", "--once", "--db", db});
  EXPECT_EQ(outcome.exit_code, 0) << outcome.err;
  storage::ResultsReader reader(db);
  EXPECT_EQ(reader.job_summary(1)->done, 2);
  for (const storage::RunRecord& run : reader.runs(1)) EXPECT_EQ(run.attempts, 2);
  // Issue 27: the takeover is said.
  EXPECT_NE(outcome.err.find("job 1 run 0 is on attempt 2: an earlier claim's lease expired or its worker died"), std::string::npos)
      << outcome.err;
}

// Issue 27: a worker claims what it executes at once, so status shows as running only the runs in
// flight and cancel reaches every run not started.
TEST(Reliability, AOneThreadWorkerHoldsOneRunAndCancelReachesTheRest) {
  const std::string dir = fresh_directory("claims");
  const std::string db = submitted(dir, 4, tiny_spec(4, 600.0));
  const pid_t worker = spawn({kAutogyro, "--quiet", "worker", "--once", "--threads", "1", "--db", db}, dir + "/w.out", dir + "/w.err");
  bool seen = false;
  for (int k = 0; k < 200 && !seen; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
    storage::ResultsReader reader(db);
    const auto summary = reader.job_summary(1);
    if (summary && summary->running > 0) {
      seen = true;
      EXPECT_EQ(summary->running, 1) << "a one-thread worker holds one run at a time";
    }
  }
  ASSERT_TRUE(seen) << "the worker never held a run";
  const CliOutcome cancelled = cli({"cancel", "1", "--db", db});
  EXPECT_EQ(cancelled.exit_code, 0) << cancelled.err;
  EXPECT_NE(cancelled.out.find("job 1: 3 pending runs cancelled"), std::string::npos) << cancelled.out;
  wait_for(worker);
  storage::ResultsReader reader(db);
  EXPECT_EQ(reader.job_summary(1)->cancelled, 3);
}

TEST(Reliability, WorkerOnceWaitsForTheExpiredLeaseOfAnotherHostsWorkerAndRunsItsRun) {
  const std::string dir = fresh_directory("other-host-lease");
  const std::string db = submitted(dir, 2);
  {
    storage::ResultsStore store(db);
    ASSERT_EQ(store.claim_runs("elsewhere:4242:0badf00d", 2.0, 2).size(), 2u);  // both runs, a 2 s lease nobody renews
  }
  // Another host's worker cannot be checked: the lease expiry decides. Before, --once found
  // nothing pending and exited at once with both runs left 'running'.
  const CliOutcome outcome = cli({"worker", "--once", "--threads", "1", "--db", db});
  EXPECT_EQ(outcome.exit_code, 0) << outcome.err;
  EXPECT_NE(outcome.err.find("waiting for 2 runs leased by other workers (job 1 run 0 by elsewhere:4242:0badf00d, unknown, "
                             "lease expires in"),
            std::string::npos)
      << outcome.err;
  storage::ResultsReader reader(db);
  EXPECT_EQ(reader.job_summary(1)->done, 2);
  EXPECT_EQ(reader.job_summary(1)->running, 0);
  for (const storage::RunRecord& run : reader.runs(1)) EXPECT_EQ(run.attempts, 2) << "claimed again after the lease expired";
}

TEST(Reliability, ASecondSigtermReleasesTheClaimedRuns) {
  const std::string dir = fresh_directory("second-sigterm");
  const std::string db = submitted(dir, 4, tiny_spec(4, 600.0));
  const pid_t child = spawn({kAutogyro, "worker", "--once", "--threads", "1", "--db", db}, dir + "/child.out", dir + "/child.err");
  ASSERT_GT(child, 0);
  const bool running = wait_until(db, 1, child, [](const storage::JobSummary& s) { return s.running >= 1; });
  kill(child, SIGTERM);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // two signals at once would merge into one
  kill(child, SIGTERM);
  const int status = wait_for(child);
  ASSERT_TRUE(running) << read_text(dir + "/child.err");
  // The second signal kills the worker after it released its runs; on a fast machine the graceful
  // stop of the first may already have finished the run in flight and exited. Either way no run
  // may be left 'running'.
  EXPECT_TRUE((WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) || WIFEXITED(status)) << "status " << status;
  storage::ResultsReader reader(db);
  const storage::JobSummary summary = *reader.job_summary(1);
  EXPECT_EQ(summary.running, 0) << "the aborted worker left runs 'running'";
  EXPECT_EQ(summary.pending + summary.done, 4);
}

}  // namespace
}  // namespace autogyro::jobs
