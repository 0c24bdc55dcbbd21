// Issue 26 (an outside abuse test): no command destroys a user's file. Each test fails before the
// output rule of storage/output_files.h and passes after it. Quick tier.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "core/scenario_keys.h"
#include "jobs/campaign_spec.h"
#include "jobs/job_spec.h"
#include "tests/support/worker_test_support.h"

namespace autogyro::jobs {
namespace {

namespace fs = std::filesystem;
using namespace testing_support;

const char* const kShortScenario =
    "name = \"short\"\nduration_s = 5\n[wind]\nspeeds_m_s = [10]\nchange_times_s = []\n";

// Every file under `dir` (but the results database, which readers may checkpoint) with its
// bytes, to show that a refusal wrote nothing.
std::map<std::string, std::string> tree(const std::string& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_regular_file() && name.rfind("R.db", 0) != 0) files[entry.path().string()] = read_text(entry.path().string());
  }
  return files;
}

// The names of the files that differ between two trees (added, removed or changed).
std::string changed(const std::map<std::string, std::string>& before, const std::map<std::string, std::string>& after) {
  std::string names;
  for (const auto& [name, text] : before) {
    const auto found = after.find(name);
    if (found == after.end()) names += " removed:" + name;
    else if (found->second != text) names += " changed:" + name + fmt::format(" ({} -> {} bytes)", text.size(), found->second.size());
  }
  for (const auto& [name, text] : after) {
    if (!before.count(name)) names += " added:" + name;
  }
  return names;
}

// A database with two jobs of the same design (so that compare 1 2 works), worked to the end.
std::string two_jobs(const std::string& dir) {
  write_text(dir + "/tiny.toml", tiny_spec(2, 10.0));
  const std::string db = dir + "/R.db";
  EXPECT_EQ(cli({"submit", dir + "/tiny.toml", "--db", db}).exit_code, 0);
  EXPECT_EQ(cli({"submit", dir + "/tiny.toml", "--db", db}).exit_code, 0);
  const CliOutcome worked = cli({"--quiet", "worker", "--once", "--db", db});
  EXPECT_EQ(worked.exit_code, 0) << worked.err;
  return db;
}

// Item 1: the page named as the scenario the command reads.
TEST(OutputRule, SimulateRefusesAPageThatIsItsScenarioBeforeTheFlight) {
  const std::string dir = fresh_directory("rule-scenario");
  write_text(dir + "/S.toml", kShortScenario);
  fs::create_symlink("S.toml", dir + "/link.html");
  const auto before = tree(dir);
  for (const std::string& page : {dir + "/S.toml", dir + "/./S.toml", dir + "/link.html"}) {
    const CliOutcome outcome = cli({"simulate", dir + "/S.toml", "--out", dir + "/D", "--report", page});
    EXPECT_EQ(outcome.exit_code, 2) << page;
    EXPECT_NE(outcome.err.find("is the scenario file '" + dir + "/S.toml' that this command reads"), std::string::npos)
        << outcome.err;
    EXPECT_EQ(outcome.out, "") << "refused before the flight";
  }
  EXPECT_EQ(changed(before, tree(dir)), "") << "no S-*.csv table, no D/, the scenario whole";
  EXPECT_FALSE(fs::exists(dir + "/D"));
}

// Item 2: the page named as one of the flight's own files.
TEST(OutputRule, SimulateRefusesAPageThatIsOneOfItsFlightFiles) {
  const std::string dir = fresh_directory("rule-flight-files");
  write_text(dir + "/S.toml", kShortScenario);
  ASSERT_EQ(cli({"--quiet", "simulate", dir + "/S.toml", "--out", dir + "/D"}).exit_code, 0);
  const auto before = tree(dir);
  for (const char* name : {"timeseries.csv", "metrics.json"}) {
    const CliOutcome outcome =
        cli({"--quiet", "simulate", dir + "/S.toml", "--out", dir + "/D", "--report", dir + "/D/" + name});
    EXPECT_EQ(outcome.exit_code, 2) << name;
    EXPECT_NE(outcome.err.find("is also the output of --out"), std::string::npos) << outcome.err;
    EXPECT_EQ(outcome.out.find("wrote"), std::string::npos) << outcome.out;
  }
  EXPECT_EQ(changed(before, tree(dir)), "");
  // --out naming a file: refused, the file kept.
  const CliOutcome file = cli({"simulate", dir + "/S.toml", "--out", dir + "/S.toml"});
  EXPECT_EQ(file.exit_code, 2);
  EXPECT_NE(file.err.find("is a file, not a folder"), std::string::npos) << file.err;
  EXPECT_EQ(read_text(dir + "/S.toml"), kShortScenario);
}

// Item 3: a page written in place lost the previous one on a full disk or a kill. The child's
// file-size limit (ulimit -f, what a full disk does to a write) stops the page mid-write.
TEST(OutputRule, AFullDiskOrAKillDuringReportOrCompareLeavesThePreviousPageWhole) {
  const std::string dir = fresh_directory("rule-full-disk");
  const std::string db = two_jobs(dir);
  const std::string page = dir + "/page.html";
  for (const std::vector<std::string>& command :
       {std::vector<std::string>{"report", "1"}, std::vector<std::string>{"compare", "1", "2"}}) {
    std::vector<std::string> arguments = {"--quiet"};
    arguments.insert(arguments.end(), command.begin(), command.end());
    for (const std::string& argument : {std::string("--db"), db, std::string("--out"), page}) arguments.push_back(argument);
    const CliOutcome good = cli(arguments);
    ASSERT_EQ(good.exit_code, 0) << good.err;
    const auto before = tree(dir);
    ASSERT_GT(read_text(page).size(), 200000u);  // larger than the limit below
    std::string line;
    for (const std::string& argument : arguments) line += " '" + argument + "'";
    for (const bool killed : {false, true}) {
      const std::string script = std::string("ulimit -f 128; ") + (killed ? "" : "trap '' XFSZ; ") + "exec " + kAutogyro + line;
      const pid_t child = spawn({"/bin/bash", "-c", script}, dir + "/child.out", dir + "/child.err");
      const int status = wait_for(child);
      const std::string err = read_text(dir + "/child.err");
      fs::remove(dir + "/child.out");
      fs::remove(dir + "/child.err");
      if (killed) {
        EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGXFSZ) << command[0] << " " << status << " " << err;
      } else {
        EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 2) << command[0] << " " << status;
        EXPECT_NE(err.find("disk full"), std::string::npos) << err;
      }
      // A failed write removes its temporary files; a kill leaves them (hidden), never a half page.
      std::size_t temporaries = 0;
      for (const auto& entry : fs::directory_iterator(dir)) {
        if (entry.path().filename().string().rfind(".page", 0) == 0) {
          ++temporaries;
          fs::remove(entry.path());
        }
      }
      if (!killed) {
        EXPECT_EQ(temporaries, 0u) << command[0];
      }
      EXPECT_EQ(changed(before, tree(dir)), "") << command[0] << (killed ? " killed" : " on a full disk") << ": the page or a table changed";
    }
  }
}

// Item 4: a directory as the page wrote its tables beside it before refusing.
TEST(OutputRule, ReportAndCompareRefuseADirectoryBeforeWritingAnyTable) {
  const std::string dir = fresh_directory("rule-directory");
  const std::string db = two_jobs(dir);
  fs::create_directory(dir + "/DIR");
  const auto before = tree(dir);
  for (const std::vector<std::string>& arguments :
       {std::vector<std::string>{"report", "1", "--db", db, "--out", dir + "/DIR"},
        std::vector<std::string>{"compare", "1", "2", "--db", db, "--out", dir + "/DIR"}}) {
    const CliOutcome outcome = cli(arguments);
    EXPECT_EQ(outcome.exit_code, 2) << arguments[0];
    EXPECT_NE(outcome.err.find("--out '" + dir + "/DIR' is a directory"), std::string::npos) << outcome.err;
  }
  EXPECT_EQ(changed(before, tree(dir)), "") << "no DIR-*.csv table written";
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_NE(entry.path().filename().string().rfind("DIR-", 0), 0u) << entry.path();
  }
}

// The rule in the other commands: export, equilibrium, regress, replay, submit.
TEST(OutputRule, EveryCommandThatWritesAFileRefusesItsInputsAndRepeatedOutputs) {
  const std::string dir = fresh_directory("rule-commands");
  const std::string db = two_jobs(dir);
  write_text(dir + "/keep.csv", "keep\n");
  const auto before = tree(dir);
  const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
      {{"export", "1", "--db", db, "--csv", dir + "/x.csv", "--json", dir + "/x.csv"}, "is also the output of --csv"},
      {{"export", "1", "--db", db, "--csv", dir + "/x.csv", "--series", dir}, "is a directory"},
      {{"equilibrium", "--wind", "10", "--beta", "10", "--csv", dir}, "is a directory"},
      {{"replay", "1", "0", "--db", db, "--out", dir + "/keep.csv"}, "is a file, not a folder"},
      {{"submit", dir + "/tiny.toml", "--db", dir + "/tiny.toml"}, "is the job spec"},
      {{"run", dir + "/tiny.toml", "--db", dir + "/tiny.toml"}, "is the job spec"},
  };
  for (const auto& [arguments, expected] : cases) {
    const CliOutcome outcome = cli(arguments);
    EXPECT_EQ(outcome.exit_code, 2) << arguments[0] << " " << outcome.err;
    EXPECT_NE(outcome.err.find(expected), std::string::npos) << outcome.err;
  }
  EXPECT_EQ(changed(before, tree(dir)), "");

  // regress: the page may not be the suite, nor a case file.
  write_text(dir + "/case.toml", kShortScenario);
  write_text(dir + "/suite.toml", "[suite]\nname = \"s\"\n[[case]]\nname = \"c\"\nkind = \"scenario\"\nfile = \"case.toml\"\n");
  const auto suite_before = tree(dir);
  for (const std::string& page : {dir + "/suite.toml", dir + "/case.toml"}) {
    const CliOutcome outcome = cli({"regress", dir + "/suite.toml", "--baseline", "b", "--update-baseline", "--db",
                                    dir + "/regress.db", "--out", page});
    EXPECT_EQ(outcome.exit_code, 2) << outcome.out << outcome.err;
    EXPECT_NE(outcome.err.find("that this command reads"), std::string::npos) << outcome.err;
  }
  EXPECT_EQ(changed(suite_before, tree(dir)), "");
}

// Item 5: status --watch on a database that is deleted (or replaced) while it watches.
TEST(OutputRule, StatusWatchExitsTwoWhenItsDatabaseGoesAway) {
  const std::string dir = fresh_directory("rule-watch");
  write_text(dir + "/tiny.toml", tiny_spec(2, 10.0));
  const std::string db = dir + "/R.db";
  ASSERT_EQ(cli({"submit", dir + "/tiny.toml", "--db", db}).exit_code, 0);  // pending: the watch would go on
  for (const bool replaced : {false, true}) {
    const pid_t child = spawn({kAutogyro, "status", "--db", db, "--watch", "0.2"}, dir + "/watch.out", dir + "/watch.err",
                              {"CI=true"});
    std::this_thread::sleep_for(std::chrono::milliseconds(600));
    if (replaced) {
      fs::copy_file(db, db + ".copy");
      fs::rename(db + ".copy", db);
    } else {
      fs::rename(db, db + ".kept");
    }
    int status = 0;
    pid_t done = 0;
    for (int k = 0; k < 100 && done == 0; ++k) {
      done = waitpid(child, &status, WNOHANG);
      if (done == 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    if (done == 0) {
      kill(child, SIGKILL);
      wait_for(child);
      FAIL() << "status --watch went on after its database " << (replaced ? "was replaced" : "was deleted");
    }
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 2) << status;
    EXPECT_NE(read_text(dir + "/watch.err").find(replaced ? "was replaced by another file" : "was deleted"), std::string::npos)
        << read_text(dir + "/watch.err");
    if (!replaced) fs::rename(db + ".kept", db);
  }
}

// Item 6: every numeric key of [controller.tracking] in the registry is a campaign variable, by
// its scenario key (the spelling of docs/controllers.md) and by its bare name.
TEST(OutputRule, EveryTrackingKeyInTheRegistryCanBeTunedUnderBothSpellings) {
  const std::string prefix = "controller.tracking.";
  std::set<std::string> tunable;
  for (const auto& [name, key] : tunable_variables()) tunable.insert(key);
  int checked = 0;
  for (const core::ScenarioKeyInfo& info : core::scenario_key_catalogue()) {
    if (info.name.rfind(prefix, 0) != 0 || info.kind != core::ScenarioKeyKind::kNumber) continue;
    EXPECT_TRUE(tunable.count(info.name)) << info.name << " is in the registry but campaigns cannot tune it";
    const double lower = info.range.lower_open ? info.range.lower + 1e-3 : info.range.lower;
    const double upper = std::isfinite(info.range.upper) ? info.range.upper : lower + 10;
    for (const std::string& spelling : {info.name, info.name.substr(prefix.size())}) {
      const std::string spec = fmt::format(
          "[campaign]\nname = \"c\"\nmax_evaluations = 4\n"
          "[scenario]\nduration_s = 600\n[scenario.wind]\nspeeds_m_s = [10]\nchange_times_s = []\n"
          "[scenario.controller]\nmode = \"map_schedule\"\n"
          "[[variable]]\nkey = \"{}\"\nlower = {:.17g}\nupper = {:.17g}\ninitial = {:.17g}\n"
          "[objective]\nmetric = \"settled_deficit_mean_m\"\n",
          spelling, lower, upper, lower);
      try {
        const CampaignSpec parsed = parse_campaign_spec(spec, "campaign.toml");
        ASSERT_EQ(parsed.variables.size(), 1u);
        EXPECT_EQ(parsed.variables[0].scenario_key, info.name) << spelling;
        EXPECT_EQ(parsed.variables[0].name, info.name.substr(prefix.size())) << spelling;
      } catch (const std::exception& error) {
        ADD_FAILURE() << spelling << ": " << error.what();
      }
    }
    ++checked;
  }
  EXPECT_GE(checked, 18);
}

// Item 7: "each" lists are checked for repeats in one pass (a 200000-value list took 13-26 s).
TEST(OutputRule, EachListsAreCheckedForRepeatsWithTheFirstIndexNamed) {
  const auto spec_with = [](const std::string& values) {
    return "[job]\nruns = 4\n[[vary]]\nkey = \"controller.hold_pitch_deg\"\ndistribution = \"each\"\nvalues = [" + values +
           "]\n[scenario]\nduration_s = 60\n";
  };
  EXPECT_NO_THROW(parse_job_spec(spec_with("8.0, 9.0, 10.0, 11.0"), "spec.toml"));
  for (const auto& [values, message] :
       std::vector<std::pair<std::string, std::string>>{{"8.0, 9.0, 10.0, 9", "values[3] = 9 is not allowed"},
                                                        {"8.0, 9.0, 9.0, 11.0", "(it is also values[1])"}}) {
    try {
      parse_job_spec(spec_with(values), "spec.toml");
      ADD_FAILURE() << values;
    } catch (const std::exception& error) {
      EXPECT_NE(std::string(error.what()).find(message), std::string::npos) << error.what();
    }
  }
  // A list over the job's limit is refused as such, before its values are checked one by one.
  std::string many;
  for (int k = 0; k < 200000; ++k) {
    if (k > 0) many += ',';
    many += std::to_string(k);
  }
  try {
    parse_job_spec("[job]\nruns = 4\n[[vary]]\nkey = \"controller.hold_pitch_deg\"\ndistribution = \"each\"\nvalues = [" +
                       many + "]\n[scenario]\nduration_s = 60\n",
                   "spec.toml");
    ADD_FAILURE() << "200000 each values accepted";
  } catch (const std::exception& error) {
    EXPECT_NE(std::string(error.what()).find("combinations of \"each\" values in all"), std::string::npos) << error.what();
  }
}

// Items 8 and 9: --run under the id rule (the text typed, the real range, no clamping, a short
// message).
TEST(OutputRule, ExportRunIsCheckedOnTheTextTyped) {
  const std::string dir = fresh_directory("rule-run-id");
  const std::string db = two_jobs(dir);
  for (const std::string& typed : {std::string("99999999999999999999"), std::string("-1"), std::string(300, '9')}) {
    const CliOutcome outcome = cli({"export", "1", "--db", db, "--series", dir + "/s.csv", "--run", typed});
    EXPECT_EQ(outcome.exit_code, 2) << typed;
    EXPECT_NE(outcome.err.find("is out of range: expected a run index, a whole number from 0 to 9223372036854775807"),
              std::string::npos)
        << outcome.err;
    EXPECT_EQ(outcome.err.find("clamped"), std::string::npos);
    EXPECT_LT(outcome.err.find('\n'), 200u) << outcome.err;
    EXPECT_FALSE(fs::exists(dir + "/s.csv"));
  }
  const CliOutcome seed = cli({"simulate", dir + "/tiny.toml", "--out", dir + "/D", "--seed", "99999999999999999999"});
  EXPECT_EQ(seed.exit_code, 2);
  EXPECT_NE(seed.err.find("'99999999999999999999' is out of range: expected a wind seed"), std::string::npos) << seed.err;
}

}  // namespace
}  // namespace autogyro::jobs
