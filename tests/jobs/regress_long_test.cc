// `autogyro regress` end to end: record a baseline, pass against it, DIFF under a perturbed
// parameter and a cost regression, FAIL for a failing run and a case the baseline lacks. Cheap
// cases (60 s flights, a 3-run batch of 40 s flights, a 2 x 3 trim map), but every test flies
// the suite two or three times, which takes seconds to tens of seconds on a loaded machine.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <unistd.h>

#include "jobs/cli.h"
#include "jobs/regress_compare.h"
#include "jobs/regress_suite.h"
#include "storage/regression_store.h"
#include "storage/results_store.h"

namespace autogyro::jobs {
namespace {

namespace fs = std::filesystem;

struct CliOutcome {
  int exit_code;
  std::string out;
  std::string err;
};

CliOutcome run(std::vector<std::string> arguments) {
  std::ostringstream out, err;
  const int code = run_cli(arguments, out, err);
  return {code, out.str(), err.str()};
}

void write(const fs::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

std::string read(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

constexpr const char* kScenario = R"(name = "short"
duration_s = 60.0
[wind]
speeds_m_s = [10.0]
[wind.turbulence]
model = "kaimal"
intensity = 0.05
seed = 3
[record]
period_s = 1.0
)";

constexpr const char* kJob = R"([job]
name = "short-batch"
runs = 3
seed = 11
[scenario]
name = "short"
duration_s = 40.0
[scenario.wind]
speeds_m_s = [10.0]
[scenario.wind.turbulence]
model = "kaimal"
[[vary]]
key = "wind.turbulence.intensity"
distribution = "uniform"
low = 0.03
high = 0.06
[record]
series_period_s = 10.0
)";

constexpr const char* kFullSuite = R"([suite]
name = "unit"
baseline_dir = "baselines"
[tolerances]
rel = 1e-9
[[case]]
name = "flight"
kind = "scenario"
file = "short.toml"
[[case]]
name = "batch"
kind = "job"
file = "batch.toml"
[[case]]
name = "trim"
kind = "equilibrium"
winds_m_s = [8.0, 10.0]
beta_deg = [6.0, 10.0, 14.0]
)";

constexpr const char* kFlightSuite = R"([suite]
name = "unit-flight"
baseline_dir = "baselines"
[[case]]
name = "flight"
kind = "scenario"
file = "short.toml"
)";

class Regress : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / (std::string("autogyro-regress-") + info->name() + "-" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    write(dir_ / "short.toml", kScenario);
    write(dir_ / "batch.toml", kJob);
    write(dir_ / "full.toml", kFullSuite);
    write(dir_ / "flight.toml", kFlightSuite);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  CliOutcome regress(const std::string& suite, const std::string& baseline, std::vector<std::string> extra = {}) {
    std::vector<std::string> arguments = {"regress", path(suite), "--baseline", baseline, "--db", path("r.db"),
                                          "--threads", "2"};
    arguments.insert(arguments.end(), extra.begin(), extra.end());
    return run(arguments);
  }
  fs::path dir_;
};

TEST_F(Regress, UnperturbedSuitePassesAgainstItsJustRecordedBaseline) {
  const CliOutcome record = regress("full.toml", "nightly", {"--update-baseline"});
  ASSERT_EQ(record.exit_code, 0) << record.out << record.err;
  EXPECT_NE(record.out.find("recorded baseline 'nightly'"), std::string::npos) << record.out;
  ASSERT_TRUE(fs::exists(dir_ / "baselines" / "nightly.json"));

  const CliOutcome again = regress("full.toml", "nightly", {"--out", path("page.html")});
  EXPECT_EQ(again.exit_code, 0) << again.out << again.err;
  for (const char* line : {"PASS  flight", "PASS  batch", "PASS  trim", "PASS: suite 'unit'", "3 PASS, 0 DIFF, 0 FAIL"}) {
    EXPECT_NE(again.out.find(line), std::string::npos) << line << " in\n" << again.out;
  }
  // Same code, same seeds: every case bitwise identical.
  std::size_t identical = 0;
  for (std::size_t at = again.out.find("bitwise identical"); at != std::string::npos; at = again.out.find("bitwise identical", at + 1)) {
    ++identical;
  }
  EXPECT_EQ(identical, 3u) << again.out;
  EXPECT_TRUE(fs::exists(dir_ / "page.html"));
  EXPECT_TRUE(fs::exists(dir_ / "page-quantities.csv"));

  // The runs are ordinary jobs: 1 flight + 1 batch + 1 trim job per regress call.
  storage::ResultsReader reader(path("r.db"));
  const std::vector<storage::JobSummary> jobs = reader.job_summaries();
  ASSERT_EQ(jobs.size(), 6u);
  EXPECT_EQ(jobs[1].job.run_count, 3);
  EXPECT_EQ(jobs[1].done + jobs[1].failed, 3);
  // Recording again replaces the baseline and says so.
  const CliOutcome replace = regress("flight.toml", "nightly", {"--update-baseline"});
  EXPECT_EQ(replace.exit_code, 0);
  EXPECT_NE(replace.out.find("replaced baseline 'nightly'"), std::string::npos) << replace.out;
}

TEST_F(Regress, PerturbedChordGivesDiffAndNamesTheQuantities) {
  ASSERT_EQ(regress("full.toml", "nightly", {"--update-baseline"}).exit_code, 0);
  // Blade chord +2 % (0.06 m -> 0.0612 m) in every case.
  const CliOutcome perturbed = regress("full.toml", "nightly", {"--set", "chord_m=0.0612"});
  EXPECT_EQ(perturbed.exit_code, 1) << perturbed.out << perturbed.err;
  EXPECT_NE(perturbed.out.find("DIFF  flight"), std::string::npos) << perturbed.out;
  EXPECT_NE(perturbed.out.find("DIFF  trim"), std::string::npos) << perturbed.out;
  // The trim's altitude and rotor speed at 10 m/s and beta = 10 deg move and are named.
  EXPECT_NE(perturbed.out.find("w10_b10_"), std::string::npos) << perturbed.out;
  EXPECT_NE(perturbed.out.find("DIFF: suite 'unit'"), std::string::npos) << perturbed.out;

  // The stored verdicts: the trim's z at 10 m/s, 10 deg changed by more than 1e-9 relative.
  storage::ResultsStore store(path("r.db"));
  const auto regression = storage::find_regression(store.database(), 1);
  ASSERT_TRUE(regression.has_value());
  EXPECT_EQ(regression->verdict, "DIFF");
  bool found = false;
  for (const storage::CaseVerdict& verdict : regression->cases) {
    if (verdict.name != "trim") continue;
    for (const storage::ComparedQuantity& q : verdict.quantities) {
      if (q.name != "w10_b10_z_m") continue;
      found = true;
      EXPECT_EQ(q.verdict, "DIFF");
      EXPECT_GT(std::fabs(q.difference), 1e-6 * std::fabs(q.baseline));
      EXPECT_NEAR(q.difference, q.current - q.baseline, 1e-9);
    }
  }
  EXPECT_TRUE(found);
}

TEST_F(Regress, RunFailingWhereTheBaselinesDidNotAndMissingCasesGiveFail) {
  ASSERT_EQ(regress("flight.toml", "ci", {"--update-baseline"}).exit_code, 0);
  // The same case now flies with an advance-ratio band it leaves at once: its run fails.
  std::string failing = kScenario;
  failing += "[metrics]\nmu_min = 0.45\nmu_excursion_limit_s = 10.0\n";
  write(dir_ / "short.toml", failing);
  // And a case the baseline lacks.
  write(dir_ / "flight.toml", std::string(kFlightSuite) + "[[case]]\nname = \"new-trim\"\nkind = \"equilibrium\"\n"
                                                          "winds_m_s = [10.0]\nbeta_deg = [10.0]\n");
  const CliOutcome outcome = regress("flight.toml", "ci");
  EXPECT_EQ(outcome.exit_code, 1) << outcome.out << outcome.err;
  EXPECT_NE(outcome.out.find("FAIL  flight"), std::string::npos) << outcome.out;
  EXPECT_NE(outcome.out.find("failed where the baseline's did not"), std::string::npos) << outcome.out;
  EXPECT_NE(outcome.out.find("FAIL  new-trim"), std::string::npos) << outcome.out;
  EXPECT_NE(outcome.out.find("the baseline has no case"), std::string::npos) << outcome.out;
  EXPECT_NE(outcome.err.find("another version of the suite"), std::string::npos) << outcome.err;
}

TEST_F(Regress, MoreSolverCostThanTheToleranceGivesDiff) {
  ASSERT_EQ(regress("flight.toml", "ci", {"--update-baseline"}).exit_code, 0);
  // A baseline file whose flight needed 10 % fewer RHS evaluations and steps: imported, then DIFF.
  nlohmann::json baseline = nlohmann::json::parse(read(dir_ / "baselines" / "ci.json"));
  baseline["name"] = "cheaper";
  const double rhs = baseline["cases"][0]["rhs_evaluations"].get<double>();
  ASSERT_GT(rhs, 1000);
  baseline["cases"][0]["rhs_evaluations"] = rhs / 1.1;
  write(dir_ / "baselines" / "cheaper.json", baseline.dump(2));
  const CliOutcome outcome = regress("flight.toml", "cheaper");
  EXPECT_EQ(outcome.exit_code, 1) << outcome.out << outcome.err;
  EXPECT_NE(outcome.err.find("imported baseline 'cheaper'"), std::string::npos) << outcome.err;
  EXPECT_NE(outcome.out.find("DIFF  flight"), std::string::npos) << outcome.out;
  EXPECT_NE(outcome.out.find("DIFF rhs_evaluations"), std::string::npos) << outcome.out;
  // Results are unchanged: still bitwise identical.
  EXPECT_NE(outcome.out.find("bitwise identical"), std::string::npos) << outcome.out;
  // Fewer evaluations than the baseline is no regression.
  baseline["name"] = "dearer";
  baseline["cases"][0]["rhs_evaluations"] = rhs * 1.5;
  write(dir_ / "baselines" / "dearer.json", baseline.dump(2));
  EXPECT_EQ(regress("flight.toml", "dearer").exit_code, 0);
}

}  // namespace
}  // namespace autogyro::jobs
