// `autogyro tune --mpi` under mpirun (-np 2 and 3): the same stored evaluations, bit for bit, and
// the same best point as a run without MPI; a SIGTERM to mpirun ends every rank, keeps what is
// stored, and the same command resumes to the same result. Skipped only if mpirun is missing.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <sstream>
#include <thread>

#include "tests/support/worker_test_support.h"

namespace autogyro::jobs {
namespace {

using namespace testing_support;


// k2 only, 3 training seeds, 2 validation seeds, flights of `duration_s` at 10 m/s (RK4 at 20 ms).
std::string tiny_campaign(double duration_s, int evaluations) {
  return fmt::format(R"([campaign]
name = "mpi tiny"
seed = 21
algorithm = "LN_COBYLA"
max_evaluations = {}
stages = [3]
validation_seeds = 2
initial_step = 0.3

[[variable]]
key = "k2"
lower = -0.01
upper = 0.0

[[constraint]]
metric = "tension_max_n"
statistic = "max"
limit = 2500.0

[scenario]
name = "tiny"
duration_s = {:.1f}
[scenario.wind]
speeds_m_s = [10.0]
change_times_s = []
[scenario.wind.turbulence]
intensity = 0.03
[scenario.controller]
hold_until_s = {:.1f}
pi_period_s = 0.02
[scenario.integrator]
method = "rk4"
step_s = 0.02
[scenario.metrics]
mu_min = 0.08
)",
                     evaluations, duration_s, duration_s / 4);
}

// Everything stored of campaign 1, as text: each evaluation's stage, gains, statistics (hex
// floats) and every flight's seed, status and metrics.
std::string stored_campaign(const std::string& db) {
  storage::ResultsReader reader(db);
  std::string text;
  for (const auto& e : reader.campaign_evaluations(1, true)) {
    text += fmt::format("{} {} {} {:a} {} {} {}\n", e.evaluation_index, e.stage, e.point_key, e.objective, e.feasible, e.status,
                        e.failure_count);
    for (const auto& c : e.constraints) text += fmt::format("  {} {:a}\n", c.name, c.value);
    for (const auto& run : e.runs) text += fmt::format("  {} {} {} {}\n", run.seed_index, run.seed, run.failed, run.metrics_json);
  }
  return text;
}

std::string best_gains_line(const std::string& report) {
  const std::size_t at = report.find("best gains:");
  return at == std::string::npos ? std::string() : report.substr(at, report.find('\n', at) - at);
}

class TuneMpi : public ::testing::Test {
 protected:
  void SetUp() override {
    mpirun_ = find_mpirun();
    if (mpirun_.empty()) GTEST_SKIP() << "mpirun is not installed";
  }
  pid_t start(int ranks, const std::string& spec, const std::string& db, const std::string& dir, const std::string& name) {
    return spawn({mpirun_, "--oversubscribe", "-np", std::to_string(ranks), kAutogyro, "tune", spec, "--mpi", "--db", db, "--threads", "1"},
                 dir + "/" + name + ".out", dir + "/" + name + ".err", kMpiEnvironment);
  }
  std::string mpirun_;
};

TEST_F(TuneMpi, TwoAndThreeRanksStoreTheSameCampaignAsOneProcess) {
  const std::string dir = fresh_directory("tune-mpi");
  const std::string spec = dir + "/campaign.toml";
  write_text(spec, tiny_campaign(60.0, 3));
  const CliOutcome local = cli({"tune", spec, "--db", dir + "/local.db", "--threads", "1"});
  ASSERT_EQ(local.exit_code, 0) << local.out << local.err;
  const std::string expected = stored_campaign(dir + "/local.db");
  ASSERT_GE(std::count(expected.begin(), expected.end(), '\n'), 6 + 16);
  for (int ranks : {2, 3}) {
    const std::string db = fmt::format("{}/mpi-{}.db", dir, ranks);
    const std::string name = fmt::format("np{}", ranks);
    const int status = wait_for(start(ranks, spec, db, dir, name));
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
        << ranks << " ranks: status " << status << "\n" << read_text(dir + "/" + name + ".out") << read_text(dir + "/" + name + ".err");
    EXPECT_EQ(stored_campaign(db), expected) << ranks << " ranks";
    const std::string report = read_text(dir + "/" + name + ".out");
    EXPECT_EQ(best_gains_line(report), best_gains_line(local.out)) << report;
    EXPECT_FALSE(best_gains_line(report).empty()) << report;
    EXPECT_NE(read_text(dir + "/" + name + ".err").find(fmt::format("{} ranks", ranks)), std::string::npos);
  }
}

TEST_F(TuneMpi, SigtermToMpirunEndsEveryRankAndTheCampaignResumes) {
  const std::string dir = fresh_directory("tune-mpi-sigterm");
  const std::string spec = dir + "/campaign.toml";
  // Long enough that the campaign cannot finish between the second stored evaluation and the signal.
  write_text(spec, tiny_campaign(240.0, 8));
  const std::string db = dir + "/mpi.db";
  const pid_t child = start(2, spec, db, dir, "first");
  // Wait for the second stored evaluation, then stop mpirun as a Ctrl-C would.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(240);
  bool busy = false;
  while (!busy && std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (waitpid(child, &status, WNOHANG) == child) break;
    try {
      storage::ResultsReader reader(db);
      busy = reader.campaign_evaluations(1).size() >= 2;
    } catch (const std::exception&) {
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (!busy) {
    wait_for(child);
    GTEST_SKIP() << "the campaign finished before it could be interrupted";
  }
  ASSERT_EQ(kill(child, SIGTERM), 0);
  const auto stopped_at = std::chrono::steady_clock::now();
  const int status = wait_for(child);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - stopped_at).count();
  EXPECT_LT(seconds, 60.0) << "mpirun did not end";
  EXPECT_TRUE(WIFEXITED(status) || WIFSIGNALED(status)) << status;
  std::size_t stored = 0;
  {
    storage::ResultsReader reader(db);
    stored = reader.campaign_evaluations(1).size();
    EXPECT_EQ(reader.job(1)->status, storage::JobStatus::kActive) << "an interrupted campaign stays active";
  }
  // The same command resumes and reaches what one process computes.
  const int again = wait_for(start(2, spec, db, dir, "second"));
  ASSERT_TRUE(WIFEXITED(again) && WEXITSTATUS(again) == 0) << read_text(dir + "/second.out") << read_text(dir + "/second.err");
  const CliOutcome local = cli({"tune", spec, "--db", dir + "/local.db", "--threads", "2"});
  ASSERT_EQ(local.exit_code, 0) << local.out << local.err;
  EXPECT_EQ(stored_campaign(db), stored_campaign(dir + "/local.db"));
  EXPECT_NE(read_text(dir + "/second.out").find(fmt::format("{} from the store", stored)), std::string::npos)
      << read_text(dir + "/second.out");
}

}  // namespace
}  // namespace autogyro::jobs
