#include "jobs/job_spec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "jobs/scenario_file.h"

namespace autogyro::jobs {
namespace {

const char* kBase = "[job]\nruns = 8\nseed = 3\n[scenario]\nduration_s = 100\n[scenario.wind]\nspeeds_m_s = [8, 10]\nchange_times_s = [50]\nramp_s = 10\n";

std::string error_of(const std::string& text) {
  try {
    parse_job_spec(text, "job.toml");
  } catch (const SpecError& error) {
    return error.what();
  }
  return "";
}

TEST(JobSpec, TheRobustnessExampleParsesAndDesignsDistinctRuns) {
  const JobSpec spec = load_job_spec_file(AUTOGYRO_SOURCE_DIR "/examples/seed-paper-robustness.toml");
  EXPECT_EQ(spec.name, "seed-paper-robustness");
  EXPECT_EQ(spec.run_count, 16);
  EXPECT_EQ(spec.varied.size(), 4u);
  EXPECT_EQ(spec.hash.size(), 64u);
  const std::vector<RunDesign> designs = design_runs(spec);
  ASSERT_EQ(designs.size(), 16u);
  // Latin hypercube: each sixteenth of the intensity range holds exactly one run.
  std::vector<int> strata(16, 0);
  for (const RunDesign& design : designs) {
    const double intensity = nlohmann::json::parse(design.parameters_json)["wind.turbulence.intensity"];
    ASSERT_GE(intensity, 0.03);
    ASSERT_LT(intensity, 0.08);
    ++strata[static_cast<int>((intensity - 0.03) / 0.05 * 16)];
  }
  for (int count : strata) EXPECT_EQ(count, 1);
  // Designs are a pure function of (job seed, run index).
  EXPECT_EQ(design_run(spec, 5).parameters_json, designs[5].parameters_json);
  EXPECT_EQ(design_run(spec, 5).seed, designs[5].seed);
  EXPECT_NE(designs[5].seed, designs[6].seed);
  // The sampled values reach the scenario, and so does the run's own wind seed.
  const core::ClosedLoopScenario scenario = scenario_for_run(spec, designs[5].seed, designs[5].parameters_json);
  const nlohmann::json values = nlohmann::json::parse(designs[5].parameters_json);
  EXPECT_DOUBLE_EQ(scenario.wind.turbulence.turbulence_intensity, values["wind.turbulence.intensity"].get<double>());
  EXPECT_DOUBLE_EQ(scenario.wind.schedule.levels[0].speed_m_s, values["wind.speeds_m_s[0]"].get<double>());
  EXPECT_DOUBLE_EQ(scenario.parameters.tether_axial_stiffness, values["model.tether_axial_stiffness_n"].get<double>());
  EXPECT_NE(scenario.wind.turbulence.seed, scenario_for_run(spec, designs[6].seed, designs[6].parameters_json).wind.turbulence.seed);
}

TEST(JobSpec, MonteCarloNormalSamplesHaveTheirMoments) {
  const JobSpec spec = parse_job_spec(std::string(kBase).replace(std::string(kBase).find("runs = 8"), 8, "runs = 4000") +
                                          "[[vary]]\nkey = \"model.chord_m\"\ndistribution = \"normal\"\nmean = 0.06\nsd = 0.002\n",
                                      "job.toml");
  double sum = 0, squares = 0;
  for (const RunDesign& design : design_runs(spec)) {
    const double chord = nlohmann::json::parse(design.parameters_json)["model.chord_m"];
    sum += chord;
    squares += chord * chord;
  }
  const double mean = sum / 4000, sd = std::sqrt(squares / 4000 - mean * mean);
  EXPECT_NEAR(mean, 0.06, 4 * 0.002 / std::sqrt(4000.0));
  EXPECT_NEAR(sd / 0.002, 1.0, 4 * std::sqrt(0.5 / 4000));
}

TEST(JobSpec, BadSpecsNameTheKeyTheValueAndWhatIsAllowed) {
  const std::string base = kBase;
  auto with_vary = [&](const std::string& vary) { return base + "[[vary]]\n" + vary; };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"[jobs]\nruns = 2", "unknown key 'jobs'"},
      {"[job]\nrunz = 2", "unknown key 'job.runz'"},
      {"[job]\nruns = 0", "job.runs = 0"},
      {"[job]\nruns = 100001", "[1, 100000]"},
      {"[job]\nruns = 2.5", "a whole number"},
      {"[job]\nruns = \"ten\"", "not a string"},
      {"[job]\nseed = -1", "job.seed = -1"},
      {"[job]\nsampling = \"sobol\"", "\"latin_hypercube\""},
      {"[job]\nvary_wind_seed = 1", "true or false"},
      {"scenario = 5", "a table [scenario]"},
      {"[scenario]\nduration_s = 1e7", "scenario.duration_s = 10000000"},
      {"[scenario]\nduraton_s = 10", "unknown key 'scenario.duraton_s'"},
      {"[scenario.model]\nchord_m = 0", "chord_m"},
      {"[scenario.controller.pi]\nkp2 = \"big\"", "scenario.controller.pi.kp2"},
      {with_vary("distribution = \"uniform\"\nlow = 1\nhigh = 2"), "vary[0].key = missing"},
      {with_vary("key = \"model.chord_m\"\ndistribution = \"uniform\"\nlow = 0.1\nhigh = 0.05"), "empty or inverted"},
      {with_vary("key = \"model.chord_m\"\ndistribution = \"uniform\"\nlow = 0.1"), "low and high"},
      {with_vary("key = \"model.chord_m\"\ndistribution = \"normal\"\nmean = 0.06\nsd = 0"), "vary[0].sd = 0"},
      {with_vary("key = \"model.chord_m\"\ndistribution = \"beta\"\nvalue = 1"), "\"lognormal\""},
      {with_vary("key = \"model.chord_m\"\ndistribution = \"choice\"\nvalues = []"), "non-empty array"},
      {with_vary("key = \"model.chord_m\"\ndistribution = \"fixed\""), "vary[0].value = missing"},
      {with_vary("key = \"model.wingspan_m\"\nvalue = 3"), "unknown parameter 'wingspan_m'"},
      {with_vary("key = \"controller.adaptive.k9\"\nvalue = 3"), "unknown key 'scenario.controller.adaptive.k9'"},
      {with_vary("key = \"model.chord_m\"\ndistribution = \"uniform\"\nlow = -0.1\nhigh = 0.1"), "chord_m"},
      {with_vary("key = \"wind.speeds_m_s[5]\"\nvalue = 9"), "beyond the 2 elements"},
      {with_vary("key = \"model..chord_m\"\nvalue = 9"), "empty path element"},
      {with_vary("key = \"model.chord_m\"\nvalue = 0.05\nunit = \"m\""), "unknown key 'vary[0].unit'"},
      {with_vary("key = \"model.chord_m\"\nvalue = 0.05\n") + "[[vary]]\nkey = \"model.chord_m\"\nvalue = 0.06", "each key varied once"},
      {"vary = 3", "[[vary]] tables"},
      {"[record]\nseries_period_s = -1", "record.series_period_s = -1"},
      {"[job\nruns = 2", "job.toml:1"},
  };
  for (const auto& [text, expected] : cases) {
    const std::string& spec = text;
    const std::string message = error_of(spec);
    EXPECT_NE(message.find(expected), std::string::npos) << "spec:\n" << spec << "\nmessage: " << message;
    EXPECT_EQ(message.rfind("job.toml", 0), 0u) << message;
  }
  EXPECT_GE(cases.size(), 20u);
}

// Every run's seed and parameters as one text, hashed: a golden value of the designs.
std::string design_digest(const JobSpec& spec) {
  std::string all;
  for (const RunDesign& design : design_runs(spec)) all += std::to_string(design.seed) + " " + design.parameters_json + "\n";
  return sha256_hex(all);
}

// Jobs without an "each" entry design exactly the runs they designed before "each" existed (the
// committed regression baselines and stored jobs depend on it): golden digests taken before the
// change, for a Latin-hypercube job (the robustness example) and a Monte Carlo one with choice.
TEST(JobSpec, DesignsWithoutEachAreUnchangedBitForBit) {
  const JobSpec robustness = load_job_spec_file(AUTOGYRO_SOURCE_DIR "/examples/seed-paper-robustness.toml");
  EXPECT_EQ(design_digest(robustness), "c1a9552627873e7c68544d386d9ac42eaba5dbd2ccaa5cbd30de45fd3fbc7609");
  const JobSpec monte_carlo = parse_job_spec(std::string(kBase) +
                                                 "[[vary]]\nkey = \"model.chord_m\"\ndistribution = \"uniform\"\nlow = 0.05\nhigh = 0.07\n"
                                                 "[[vary]]\nkey = \"controller.pi.kp2\"\ndistribution = \"choice\"\nvalues = [50, 100, 200]\n",
                                             "job.toml");
  EXPECT_EQ(design_digest(monte_carlo), "d681a7b0914c9f85f54a58e6f8a2fc0dd5943669f6b2d5f3e7bcb8c37314bbda");
  EXPECT_EQ(design_runs(monte_carlo)[3].parameters_json, "{\"controller.pi.kp2\":200.0,\"model.chord_m\":0.05812276159412628}");
}

}  // namespace
}  // namespace autogyro::jobs
