// Issue 14's messages about input: "did you mean" for unknown keys and commands, the line and
// column of the value a message is about, the hint when a file is given to the wrong command, and
// the deprecated spelling of the brake torque bounds (read, warned about, same scenario).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "core/scenario_keys.h"
#include "jobs/job_spec.h"
#include "jobs/scenario_file.h"
#include "tests/support/worker_test_support.h"

namespace autogyro::jobs {
namespace {

using namespace testing_support;

std::string scenario_error(const std::string& text) {
  try {
    const toml::table table = parse_toml(text, "test.toml");
    TableReader reader(table, "", "test.toml");
    read_scenario(reader);
    reader.finish();
  } catch (const SpecError& error) {
    return error.what();
  }
  return "";
}

std::string job_error(const std::string& text) {
  try {
    parse_job_spec(text, "job.toml");
  } catch (const SpecError& error) {
    return error.what();
  }
  return "";
}

TEST(DidYouMean, NearestNameIsATypoDistanceAwayOrNothing) {
  const std::vector<std::string> names = {"duration_s", "fidelity", "name"};
  EXPECT_EQ(core::nearest_name("duratoin_s", names), "duration_s");  // a swap
  EXPECT_EQ(core::nearest_name("duration", names), "duration_s");    // two deletions
  EXPECT_EQ(core::nearest_name("fidelty", names), "fidelity");
  EXPECT_FALSE(core::nearest_name("wobble", names).has_value());
  EXPECT_FALSE(core::nearest_name("name", names).has_value());  // itself: nothing to suggest
  EXPECT_FALSE(core::nearest_name("x", {"y"}).has_value());      // one letter for another is no typo
  EXPECT_EQ(core::nearest_scenario_key("controller.adaptive.k4"), "controller.adaptive.k1");
  EXPECT_EQ(core::nearest_scenario_key("wind.speed_m_s[0]"), "wind.speeds_m_s");
  EXPECT_EQ(core::nearest_scenario_key("model.chord"), "model.chord_m");
}

TEST(DidYouMean, UnknownKeysOfScenarioJobAndVaryNameTheNearestKnownKey) {
  EXPECT_NE(scenario_error("duratoin_s = 10").find("unknown key 'duratoin_s'; did you mean 'duration_s'?"), std::string::npos)
      << scenario_error("duratoin_s = 10");
  const std::string pi = scenario_error("[controller.pi]\nkp = 100");
  EXPECT_NE(pi.find("did you mean 'controller.pi.kp2'?"), std::string::npos) << pi;
  const std::string job = job_error("[job]\nrunz = 2\n[scenario]\n");
  EXPECT_NE(job.find("unknown key 'job.runz'; did you mean 'job.runs'?"), std::string::npos) << job;
  const std::string vary = job_error("[job]\nruns = 2\n[scenario]\n[[vary]]\nkey = \"controller.adaptive.k4\"\nvalue = 3\n");
  EXPECT_NE(vary.find("did you mean 'controller.adaptive.k1'?"), std::string::npos) << vary;
  // Nothing near: no suggestion, the list of allowed keys as before.
  const std::string far = scenario_error("[controller.adaptive]\nzzzzzz = 3");
  EXPECT_EQ(far.find("did you mean"), std::string::npos) << far;
  EXPECT_NE(far.find("allowed here: "), std::string::npos) << far;
}

TEST(DidYouMean, AnUnknownCommandNamesTheNearestCommand) {
  const CliOutcome typo = cli({"simulat", "examples/seed-paper.toml"});
  EXPECT_EQ(typo.exit_code, 2);
  EXPECT_NE(typo.err.find("unknown command 'simulat'; did you mean 'simulate'?"), std::string::npos) << typo.err;
  EXPECT_NE(typo.err.find("The commands: "), std::string::npos) << typo.err;
  const CliOutcome far = cli({"fly"});
  EXPECT_EQ(far.exit_code, 2);
  EXPECT_NE(far.err.find("unknown command 'fly'"), std::string::npos) << far.err;
  EXPECT_EQ(far.err.find("did you mean"), std::string::npos) << far.err;
  EXPECT_EQ(cli({"--version"}).exit_code, 0);
}

TEST(LineAndColumn, MessagesAboutAValuePointAtIt) {
  // FILE:LINE:COLUMN: key = value ... (the column of the value, 1-based)
  EXPECT_EQ(scenario_error("[controller]\nhold_pitch_deg = 50").rfind("test.toml:2:18: controller.hold_pitch_deg = 50 is not allowed", 0), 0u)
      << scenario_error("[controller]\nhold_pitch_deg = 50");
  EXPECT_EQ(scenario_error("duration_s = 10\n[wind]\nspeeds_m_s = [8, 61]\nchange_times_s = [100]")
                .rfind("test.toml:3:18: wind.speeds_m_s[1] = 61 is not allowed", 0),
            0u)
      << scenario_error("duration_s = 10\n[wind]\nspeeds_m_s = [8, 61]\nchange_times_s = [100]");
  EXPECT_EQ(scenario_error("\n\n[controller.adaptive]\n  speed = 3").rfind("test.toml:4:3: unknown key 'controller.adaptive.speed'", 0), 0u)
      << scenario_error("\n\n[controller.adaptive]\n  speed = 3");
  EXPECT_EQ(job_error("[job]\nruns = 0\n[scenario]\n").rfind("job.toml:2:8: job.runs = 0 is not allowed", 0), 0u)
      << job_error("[job]\nruns = 0\n[scenario]\n");
  // A parse error keeps toml++'s position.
  EXPECT_EQ(scenario_error("duration_s = 10\n[wind\n").rfind("test.toml:2:", 0), 0u) << scenario_error("duration_s = 10\n[wind\n");
}

TEST(WrongCommand, AFileGivenToTheWrongCommandSaysWhichCommandTakesIt) {
  const std::string dir = fresh_directory("wrong-command");
  const std::string scenario = dir + "/flight.toml";
  write_text(scenario, "name = \"one\"\nduration_s = 20\n[wind]\nspeeds_m_s = [10.0]\nchange_times_s = []\n");
  const std::string job = dir + "/job.toml";
  write_text(job, tiny_spec(2, 20.0));
  for (const char* command : {"run", "submit"}) {
    const CliOutcome outcome = cli({command, scenario, "--db", dir + "/R.db"});
    EXPECT_EQ(outcome.exit_code, 2) << command;
    EXPECT_NE(outcome.err.find(scenario + ": this is a scenario file (one flight); use autogyro simulate " + scenario),
              std::string::npos)
        << outcome.err;
  }
  EXPECT_FALSE(std::filesystem::exists(dir + "/R.db"));
  const CliOutcome simulate = cli({"simulate", job, "--out", dir + "/out"});
  EXPECT_EQ(simulate.exit_code, 2);
  EXPECT_NE(simulate.err.find(job + ": this is a job spec (a batch of runs"), std::string::npos) << simulate.err;
  EXPECT_NE(simulate.err.find("use autogyro run " + job), std::string::npos) << simulate.err;
  const CliOutcome campaign = cli({"simulate", AUTOGYRO_SOURCE_DIR "/examples/tuning-campaign.toml", "--out", dir + "/out"});
  EXPECT_EQ(campaign.exit_code, 2);
  EXPECT_NE(campaign.err.find("this is a tuning campaign spec"), std::string::npos) << campaign.err;
  EXPECT_NE(campaign.err.find("use autogyro tune "), std::string::npos) << campaign.err;
}

TEST(DeprecatedKeys, TheOldTorqueSpellingIsReadAsTheNewWithAWarning) {
  const std::string old_text = "[controller.pi]\ntorque_min_nm = -0.75\ntorque_max_nm = -0.125\n";
  const std::string new_text = "[controller.pi]\ntorque_min_n_m = -0.75\ntorque_max_n_m = -0.125\n";
  const toml::table old_table = parse_toml(old_text, "old.toml");
  const toml::table new_table = parse_toml(new_text, "new.toml");
  TableReader old_reader(old_table, "", "old.toml");
  TableReader new_reader(new_table, "", "new.toml");
  ::testing::internal::CaptureStderr();
  const core::ClosedLoopScenario old_scenario = read_scenario(old_reader);
  old_reader.finish();
  const std::string warnings = ::testing::internal::GetCapturedStderr();
  ::testing::internal::CaptureStderr();
  const core::ClosedLoopScenario new_scenario = read_scenario(new_reader);
  new_reader.finish();
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(old_scenario.braking.torque_min_nm, -0.75);
  EXPECT_EQ(old_scenario.braking.torque_max_nm, -0.125);
  EXPECT_EQ(new_scenario.braking.torque_min_nm, old_scenario.braking.torque_min_nm);
  EXPECT_EQ(new_scenario.braking.torque_max_nm, old_scenario.braking.torque_max_nm);
  EXPECT_NE(warnings.find("old.toml:2:17: warning: controller.pi.torque_min_nm is deprecated"), std::string::npos) << warnings;
  EXPECT_NE(warnings.find("write controller.pi.torque_min_n_m"), std::string::npos) << warnings;
  EXPECT_NE(warnings.find("controller.pi.torque_max_nm is deprecated"), std::string::npos) << warnings;
  EXPECT_EQ(std::count(warnings.begin(), warnings.end(), '\n'), 2) << warnings;

  // Both spellings at once: refused, naming both.
  const std::string both = scenario_error("[controller.pi]\ntorque_min_nm = -1\ntorque_min_n_m = -1\n");
  EXPECT_NE(both.find("either torque_min_n_m or its deprecated spelling torque_min_nm, not both"), std::string::npos) << both;
  // The registry takes the old key too ([[vary]] keys, campaign variables).
  core::ClosedLoopScenario varied;
  core::set_scenario_value(varied, "controller.pi.torque_min_nm", -0.5);
  EXPECT_EQ(varied.braking.torque_min_nm, -0.5);
  EXPECT_EQ(core::renamed_scenario_key("controller.pi.torque_max_nm"), "controller.pi.torque_max_n_m");
  EXPECT_FALSE(core::renamed_scenario_key("controller.pi.kp2").has_value());
}

// The regression suites fly the seed's scenario with the seed paper's mu_min = 0.1 (as their
// baselines recorded it); the example flies it with the calibrated 0.09. Nothing else may differ.
TEST(ExampleFlights, TheRegressionCopyOfTheSeedFlightDiffersOnlyInItsMuCheck) {
  toml::table seed = parse_toml_file(AUTOGYRO_SOURCE_DIR "/examples/seed-paper.toml");
  toml::table copy = parse_toml_file(AUTOGYRO_SOURCE_DIR "/examples/regression/seed-paper-mu-0.1.toml");
  EXPECT_EQ(seed["metrics"]["mu_min"].value_or(-1.0), 0.09);
  EXPECT_EQ(copy["metrics"]["mu_min"].value_or(-1.0), 0.1);
  seed["metrics"].as_table()->erase("mu_min");
  copy["metrics"].as_table()->erase("mu_min");
  EXPECT_TRUE(seed == copy);
}

}  // namespace
}  // namespace autogyro::jobs
