// Tuning campaigns on the full closed-loop model (long tier, about a minute on 2 cores): the
// tuner beats the seed's gains on a cheap scenario with the tension constraint met out of sample,
// through the command line, and resumes a finished campaign without flying again; and the real
// model's campaign is bit-identical with 1 and 2 threads.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "jobs/campaign_spec.h"
#include "jobs/cli.h"
#include "jobs/tune_campaign.h"
#include "storage/results_store.h"

namespace autogyro::jobs {
namespace {

namespace fs = std::filesystem;

// The example's scenario (examples/tuning-campaign.toml), shortened to `duration` with the step
// at half of it.
std::string scenario_text(double duration_s, double hold_until_s) {
  return "[scenario]\nname = \"step-8-10\"\nduration_s = " + std::to_string(duration_s) +
         "\n[scenario.wind]\nspeeds_m_s = [8.0, 10.0]\nchange_times_s = [" + std::to_string(duration_s / 2) +
         "]\nramp_s = 60.0\n[scenario.wind.turbulence]\nmodel = \"kaimal\"\nintensity = 0.03\n"
         "[scenario.controller]\nhold_until_s = " + std::to_string(hold_until_s) +
         "\npi_period_s = 0.02\n[scenario.integrator]\nmethod = \"rk4\"\nstep_s = 0.02\n[scenario.metrics]\nmu_min = 0.08\n";
}

struct TemporaryDirectory {
  fs::path path = fs::temp_directory_path() / ("autogyro-tune-long-" + std::to_string(::getpid()));
  TemporaryDirectory() { fs::create_directories(path); }
  ~TemporaryDirectory() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
};

TEST(TuneCampaignLong, TheTunerBeatsTheSeedGainsWithTheTensionConstraintMetOutOfSample) {
  // k1 alone: a positive k1 (the seed's is -0.0003) keeps beta_r lower after the step, closer
  // to the maximum and with a lower peak tension (examples/tuning-campaign.toml finds the same).
  const std::string spec_text = R"(
[campaign]
name = "long-test"
seed = 99
algorithm = "LN_COBYLA"
max_evaluations = 5
stages = [2]
validation_seeds = 3
initial_step = 0.25
x_tolerance = 0.02

[[variable]]
key = "k1"
lower = -0.003
upper = 0.003

[[constraint]]
metric = "tension_max_n"
statistic = "p95"
limit = 1450.0
in_sample_margin = 0.03

[[constraint]]
metric = "failure_rate"
limit = 0.5
)" + scenario_text(1800.0, 300.0);
  TemporaryDirectory directory;
  const fs::path spec_path = directory.path / "campaign.toml";
  std::ofstream(spec_path) << spec_text;
  const std::string database = (directory.path / "tune.db").string();

  std::ostringstream out, err;
  const int code = run_cli({"tune", spec_path.string(), "--db", database, "--threads", "2"}, out, err);
  ASSERT_EQ(code, 0) << out.str() << err.str();
  const std::string report = out.str();
  for (const char* expected : {"best gains:", "seed paper gains:", "in sample (training[0:2], 2 seeds)",
                               "out of sample (validation[0:3], 3 fresh seeds)", "tension_max_n p95 <= 1450",
                               "constraints met out of sample: yes"}) {
    EXPECT_NE(report.find(expected), std::string::npos) << expected << " in\n" << report;
  }

  // The stored evaluations tell the same: the winner's validation beats the seed's on the same seeds.
  const CampaignSpec spec = load_campaign_spec_file(spec_path.string());
  storage::ResultsStore store(database);
  optimize::CampaignOptions options;
  options.threads = 2;
  std::atomic<int> flights{0};
  core::ModelCache cache;
  options.simulator = [&](const core::ClosedLoopScenario& scenario) {
    ++flights;
    return batch::simulate_flight(scenario, cache);
  };
  const optimize::CampaignSummary result = run_campaign(spec, store, options);  // a resume: all stored
  EXPECT_EQ(flights.load(), 0);
  EXPECT_EQ(result.evaluations_computed, 0);
  EXPECT_TRUE(result.resumed);
  ASSERT_TRUE(result.validated);
  ASSERT_TRUE(result.feasible_found);
  EXPECT_LT(result.best_in_sample.objective, result.reference_in_sample.objective);
  EXPECT_LT(result.best_validation.objective, result.reference_validation.objective)
      << "best k1 = " << result.best_in_sample.point[0];
  EXPECT_LE(result.best_validation.constraint_values[0], 1450.0);
  EXPECT_EQ(result.best_validation.failures, 0);
  EXPECT_GT(result.best_in_sample.point[0], 0.0);
}

TEST(TuneCampaignLong, RealFlightsGiveTheSameCampaignWithOneAndTwoThreads) {
  const std::string spec_text = R"(
[campaign]
name = "threads"
seed = 5
algorithm = "LN_BOBYQA"
max_evaluations = 3
stages = [2]
validation_seeds = 0

[[variable]]
key = "k2"
lower = -0.01
upper = 0.0

[[constraint]]
metric = "tension_max_n"
statistic = "max"
limit = 2000.0
)" + scenario_text(600.0, 150.0);
  const CampaignSpec spec = parse_campaign_spec(spec_text, "threads.toml");
  std::vector<std::vector<double>> objectives;
  for (int threads : {1, 2}) {
    storage::ResultsStore store(":memory:");
    optimize::CampaignOptions options;
    options.threads = threads;
    const optimize::CampaignSummary result = run_campaign(spec, store, options);
    ASSERT_EQ(result.status, optimize::CampaignStatus::kCompleted);
    std::vector<double> values;
    for (const auto& e : store.evaluations(result.campaign_id, true)) {
      values.push_back(e.objective);
      values.push_back(e.constraints[0].value);
      for (const auto& run : e.runs) EXPECT_FALSE(run.failed) << run.failure_reason;
    }
    objectives.push_back(values);
  }
  EXPECT_EQ(objectives[0], objectives[1]);
  EXPECT_GE(objectives[0].size(), 6u);
}

}  // namespace
}  // namespace autogyro::jobs
