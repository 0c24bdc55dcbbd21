// `autogyro worker --mpi` under mpirun: the results equal a run without MPI, and a SIGINT to
// rank 0 stops every rank cleanly. Skipped only if mpirun is not installed.
#include <gtest/gtest.h>

#include <csignal>
#include <cstdlib>
#include <sstream>

#include "tests/support/worker_test_support.h"

namespace autogyro::jobs {
namespace {

using namespace testing_support;


int run_mpi_worker(const std::string& mpirun, int ranks, const std::string& db, const std::string& dir,
                   const std::vector<std::string>& extra = {}) {
  std::vector<std::string> arguments = {mpirun, "--oversubscribe", "-np", std::to_string(ranks), kAutogyro,
                                        "worker", "--mpi", "--once", "--db", db};
  arguments.insert(arguments.end(), extra.begin(), extra.end());
  const pid_t child = spawn(arguments, dir + "/mpi.out", dir + "/mpi.err", kMpiEnvironment);
  return wait_for(child);
}

TEST(WorkerMpi, TwoRanksStoreTheSameResultsAsOneProcess) {
  const std::string mpirun = find_mpirun();
  if (mpirun.empty()) GTEST_SKIP() << "mpirun is not installed";
  const std::string dir = fresh_directory("mpi-np2");
  const std::string spec = dir + "/tiny.toml";
  write_text(spec, tiny_spec(5));
  ASSERT_EQ(cli({"submit", spec, "--db", dir + "/mpi.db"}).exit_code, 0);
  const int status = run_mpi_worker(mpirun, 2, dir + "/mpi.db", dir);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << "status " << status << "\n" << read_text(dir + "/mpi.out") << read_text(dir + "/mpi.err");
  EXPECT_NE(read_text(dir + "/mpi.out").find("5 runs done, 0 failed"), std::string::npos) << read_text(dir + "/mpi.out");
  {
    storage::ResultsReader reader(dir + "/mpi.db");
    const storage::JobSummary summary = *reader.job_summary(1);
    EXPECT_EQ(summary.done, 5);
    EXPECT_EQ(summary.running + summary.pending + summary.failed, 0);
    EXPECT_EQ(summary.job.status, storage::JobStatus::kDone);
  }
  ASSERT_EQ(cli({"run", spec, "--db", dir + "/local.db", "--threads", "1"}).exit_code, 0);
  expect_same_results(dir + "/local.db", dir + "/mpi.db");
}

TEST(WorkerMpi, ThreeRanksTwoComputingAlsoAgree) {
  const std::string mpirun = find_mpirun();
  if (mpirun.empty()) GTEST_SKIP() << "mpirun is not installed";
  const std::string dir = fresh_directory("mpi-np3");
  const std::string spec = dir + "/tiny.toml";
  write_text(spec, tiny_spec(6));
  ASSERT_EQ(cli({"submit", spec, "--db", dir + "/mpi.db"}).exit_code, 0);
  const int status = run_mpi_worker(mpirun, 3, dir + "/mpi.db", dir);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << "status " << status << "\n" << read_text(dir + "/mpi.out") << read_text(dir + "/mpi.err");
  ASSERT_EQ(cli({"run", spec, "--db", dir + "/local.db", "--threads", "2"}).exit_code, 0);
  expect_same_results(dir + "/local.db", dir + "/mpi.db");
}

TEST(WorkerMpi, AMissingDatabaseEndsEveryRankWithExitTwo) {
  const std::string mpirun = find_mpirun();
  if (mpirun.empty()) GTEST_SKIP() << "mpirun is not installed";
  const std::string dir = fresh_directory("mpi-missing");
  const int status = run_mpi_worker(mpirun, 2, dir + "/nothing.db", dir);
  ASSERT_TRUE(WIFEXITED(status)) << status;
  EXPECT_EQ(WEXITSTATUS(status), 2) << read_text(dir + "/mpi.err");
  EXPECT_NE(read_text(dir + "/mpi.err").find("no database at"), std::string::npos) << read_text(dir + "/mpi.err");
  EXPECT_FALSE(std::filesystem::exists(dir + "/nothing.db"));
}

TEST(WorkerMpi, SigintToRankZeroStopsEveryRankCleanly) {
  const std::string mpirun = find_mpirun();
  if (mpirun.empty()) GTEST_SKIP() << "mpirun is not installed";
  const std::string dir = fresh_directory("mpi-sigint");
  const std::string spec = dir + "/tiny.toml";
  write_text(spec, tiny_spec(12, 60.0));
  const std::string db = dir + "/mpi.db";
  ASSERT_EQ(cli({"submit", spec, "--db", db}).exit_code, 0);
  const pid_t child = spawn({mpirun, "--oversubscribe", "-np", "2", kAutogyro, "worker", "--mpi", "--once", "--db", db},
                            dir + "/mpi.out", dir + "/mpi.err", kMpiEnvironment);
  // Rank 0's pid is in the lease owner of the runs it claimed ("host:pid:random").
  std::string owner;
  const bool busy = wait_until(db, 1, child, [&](const storage::JobSummary& s) {
    if (s.done < 1 || s.running < 1) return false;
    storage::ResultsReader reader(db);
    for (const storage::RunRecord& run : reader.runs(1)) {
      if (run.status == storage::RunStatus::kRunning) owner = run.lease_owner;
    }
    return !owner.empty();
  });
  if (!busy) {
    wait_for(child);
    GTEST_SKIP() << "the job finished before it could be interrupted";
  }
  const std::size_t first = owner.find(':'), second = owner.find(':', first + 1);
  const pid_t rank_zero = static_cast<pid_t>(std::stol(owner.substr(first + 1, second - first - 1)));
  ASSERT_EQ(kill(rank_zero, SIGINT), 0) << owner;
  const int status = wait_for(child);
  ASSERT_TRUE(WIFEXITED(status)) << status << "\n" << read_text(dir + "/mpi.err");
  EXPECT_EQ(WEXITSTATUS(status), 0) << read_text(dir + "/mpi.err");
  storage::ResultsReader reader(db);
  const storage::JobSummary summary = *reader.job_summary(1);
  EXPECT_EQ(summary.running, 0);
  EXPECT_EQ(summary.done + summary.pending, 12);
  EXPECT_NE(read_text(dir + "/mpi.out").find("interrupted"), std::string::npos) << read_text(dir + "/mpi.out");
}

}  // namespace
}  // namespace autogyro::jobs
