#include "jobs/job_spec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "jobs/scenario_file.h"
#include "storage/digest.h"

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
  return storage::sha256_hex(all);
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

// A job that flies two controller modes and two PI laws at every design point, with a sampled
// chord and an intensity before and after the "each" entries.
std::string each_job(const std::string& runs, const std::string& sampling) {
  return "[job]\nruns = " + runs + "\nseed = 11\nsampling = \"" + sampling + "\"\n"
         "[scenario]\nduration_s = 100\n[scenario.wind]\nspeeds_m_s = [8, 10]\nchange_times_s = [50]\nramp_s = 10\n"
         "[[vary]]\nkey = \"model.chord_m\"\ndistribution = \"uniform\"\nlow = 0.05\nhigh = 0.07\n"
         "[[vary]]\nkey = \"controller.mode\"\ndistribution = \"each\"\nvalues = [\"adaptive\", \"hold\"]\n"
         "[[vary]]\nkey = \"controller.pi.law\"\ndistribution = \"each\"\nvalues = [\"seed\", \"command_sign\"]\n"
         "[[vary]]\nkey = \"wind.turbulence.intensity\"\ndistribution = \"normal\"\nmean = 0.05\nsd = 0.01\n";
}

TEST(JobSpec, EachFliesEveryDesignPointOncePerValuePairedOnSeedAndSampledValues) {
  for (const std::string sampling : {"monte_carlo", "latin_hypercube"}) {
    const JobSpec spec = parse_job_spec(each_job("12", sampling), "job.toml");
    EXPECT_EQ(spec.runs_per_design_point, 4);
    EXPECT_EQ(design_point_count(spec), 3);
    const std::vector<RunDesign> designs = design_runs(spec);
    ASSERT_EQ(designs.size(), 12u);
    const std::vector<std::pair<std::string, std::string>> combinations = {
        {"adaptive", "seed"}, {"hold", "seed"}, {"adaptive", "command_sign"}, {"hold", "command_sign"}};
    std::vector<double> chords;
    for (std::int64_t r = 0; r < 12; ++r) {
      const nlohmann::json values = nlohmann::json::parse(designs[r].parameters_json);
      const nlohmann::json first = nlohmann::json::parse(designs[r - r % 4].parameters_json);
      // The first "each" entry varies fastest; the values are stored as strings.
      ASSERT_TRUE(values["controller.mode"].is_string()) << designs[r].parameters_json;
      EXPECT_EQ(values["controller.mode"].get<std::string>(), combinations[r % 4].first);
      EXPECT_EQ(values["controller.pi.law"].get<std::string>(), combinations[r % 4].second);
      // The runs of one design point share their seed and every sampled value exactly.
      EXPECT_EQ(designs[r].seed, designs[r - r % 4].seed);
      EXPECT_EQ(values["model.chord_m"].get<double>(), first["model.chord_m"].get<double>());
      EXPECT_EQ(values["wind.turbulence.intensity"].get<double>(), first["wind.turbulence.intensity"].get<double>());
      if (r % 4 == 0) chords.push_back(values["model.chord_m"].get<double>());
      if (r >= 4) {
        EXPECT_NE(designs[r].seed, designs[r - 4].seed);
      }
      EXPECT_EQ(design_run(spec, r).parameters_json, designs[r].parameters_json);
    }
    // Latin hypercube over the 3 design points: one chord in each third of the range.
    if (sampling == "latin_hypercube") {
      std::vector<int> strata(3, 0);
      for (double chord : chords) ++strata[static_cast<int>((chord - 0.05) / 0.02 * 3)];
      for (int count : strata) EXPECT_EQ(count, 1);
    }
    // The design points are the runs of the same job without its "each" entries: same seeds,
    // same sampled values (each parameter keeps its random stream).
    std::string without = each_job("3", sampling);
    const auto cut = without.find("[[vary]]\nkey = \"controller.mode\"");
    const auto resume = without.find("[[vary]]\nkey = \"wind.turbulence");
    without = without.substr(0, cut) +
              "[[vary]]\nkey = \"controller.hold_pitch_deg\"\nvalue = 8.5\n"
              "[[vary]]\nkey = \"controller.hold_until_s\"\nvalue = 60\n" +
              without.substr(resume);
    const std::vector<RunDesign> plain = design_runs(parse_job_spec(without, "job.toml"));
    for (std::int64_t d = 0; d < 3; ++d) {
      const nlohmann::json paired = nlohmann::json::parse(designs[4 * d].parameters_json);
      const nlohmann::json alone = nlohmann::json::parse(plain[d].parameters_json);
      EXPECT_EQ(designs[4 * d].seed, plain[d].seed);
      EXPECT_EQ(paired["model.chord_m"].get<double>(), alone["model.chord_m"].get<double>());
      EXPECT_EQ(paired["wind.turbulence.intensity"].get<double>(), alone["wind.turbulence.intensity"].get<double>());
    }
    // The string values reach the scenario, and both runs of a pair fly the same wind seed.
    const core::ClosedLoopScenario adaptive = scenario_for_run(spec, designs[4].seed, designs[4].parameters_json);
    const core::ClosedLoopScenario hold = scenario_for_run(spec, designs[7].seed, designs[7].parameters_json);
    EXPECT_EQ(adaptive.supervisor.mode, core::SupervisorMode::kAdaptive);
    EXPECT_EQ(hold.supervisor.mode, core::SupervisorMode::kHold);
    EXPECT_EQ(adaptive.braking.law, core::BrakingLaw::kSeed);
    EXPECT_EQ(hold.braking.law, core::BrakingLaw::kCommandSign);
    EXPECT_EQ(adaptive.wind.turbulence.seed, hold.wind.turbulence.seed);
    EXPECT_EQ(adaptive.parameters.chord, hold.parameters.chord);
  }
}

TEST(JobSpec, EachAndChoiceTakeNumbersAndStrings) {
  const JobSpec spec = parse_job_spec(std::string(kBase) +
                                          "[[vary]]\nkey = \"controller.mode\"\ndistribution = \"choice\"\nvalues = [\"adaptive\", \"hold\"]\n"
                                          "[[vary]]\nkey = \"controller.pi.kp2\"\ndistribution = \"each\"\nvalues = [50, 100.5]\n",
                                      "job.toml");
  EXPECT_EQ(spec.runs_per_design_point, 2);
  std::set<std::string> modes;
  const std::vector<RunDesign> designs = design_runs(spec);
  for (std::size_t r = 0; r < designs.size(); ++r) {
    const nlohmann::json values = nlohmann::json::parse(designs[r].parameters_json);
    ASSERT_TRUE(values["controller.mode"].is_string());
    ASSERT_TRUE(values["controller.pi.kp2"].is_number());
    EXPECT_EQ(values["controller.pi.kp2"].get<double>(), r % 2 == 0 ? 50.0 : 100.5);
    modes.insert(values["controller.mode"].get<std::string>());
    const core::ClosedLoopScenario scenario = scenario_for_run(spec, designs[r].seed, designs[r].parameters_json);
    EXPECT_EQ(scenario.supervisor.mode,
              values["controller.mode"] == "hold" ? core::SupervisorMode::kHold : core::SupervisorMode::kAdaptive);
    EXPECT_DOUBLE_EQ(scenario.braking.proportional_nm_per_rad, values["controller.pi.kp2"].get<double>());
  }
  EXPECT_EQ(modes, (std::set<std::string>{"adaptive", "hold"}));
}

TEST(JobSpec, BadEachSpecsAreRefusedAtSubmitNamingTheKeyAndValue) {
  const std::string base = std::string(kBase) + "[[vary]]\n";
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {each_job("6", "monte_carlo"), {"job.runs = 6", "multiple of n = 4", "2 (controller.mode) x 2 (controller.pi.law)"}},
      {each_job("2", "monte_carlo"), {"job.runs = 2", "multiple of n = 4"}},
      {base + "key = \"controller.mode\"\ndistribution = \"each\"\nvalues = [\"adaptive\", \"hover\"]",
       {"vary[0] (controller.mode = \"hover\")", "scenario.controller.mode = \"hover\""}},
      {base + "key = \"controller.pi.law\"\ndistribution = \"choice\"\nvalues = [\"seed\", \"sign\"]", {"controller.pi.law = \"sign\""}},
      {base + "key = \"controller.mode\"\ndistribution = \"each\"\nvalues = [\"hold\", \"hold\"]", {"vary[0].values[1] = \"hold\"", "each value once"}},
      {base + "key = \"controller.mode\"\ndistribution = \"each\"\nvalues = []", {"vary[0].values = []", "non-empty array of numbers or strings"}},
      {base + "key = \"controller.mode\"\ndistribution = \"each\"", {"vary[0].values = missing"}},
      {base + "key = \"controller.mode\"\ndistribution = \"each\"\nvalues = [true]", {"vary[0].values[0] = true", "a number or a string"}},
      {base + "key = \"controller.mode\"\ndistribution = \"each\"\nvalues = \"hold\"", {"vary[0].values = \"hold\""}},
      {base + "key = \"model.chord_m\"\ndistribution = \"each\"\nvalues = [\"wide\"]", {"model.chord_m = \"wide\""}},
      {base + "key = \"model.chord_m\"\ndistribution = \"each\"\nvalues = [0.06, -1]", {"vary[0] (model.chord_m = -1)", "chord_m"}},
  };
  for (const auto& [spec, expected] : cases) {
    const std::string message = error_of(spec);
    ASSERT_FALSE(message.empty()) << "accepted:\n" << spec;
    EXPECT_EQ(message.rfind("job.toml", 0), 0u) << message;
    for (const std::string& part : expected) EXPECT_NE(message.find(part), std::string::npos) << "spec:\n" << spec << "\nmessage: " << message;
  }
}

}  // namespace
}  // namespace autogyro::jobs
