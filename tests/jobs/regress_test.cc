// `autogyro regress` without flights: bad suites, unknown baselines, the baseline JSON, the
// statistics and the tolerance lookup (the end-to-end runs are in regress_long_test.cc).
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

TEST_F(Regress, UnknownBaselineExitsTwoNamingItAndRunsNothing) {
  const CliOutcome outcome = regress("flight.toml", "nosuch");
  EXPECT_EQ(outcome.exit_code, 2);
  EXPECT_NE(outcome.err.find("unknown baseline 'nosuch'"), std::string::npos) << outcome.err;
  EXPECT_NE(outcome.err.find("nosuch.json"), std::string::npos) << outcome.err;
  EXPECT_NE(outcome.err.find("--update-baseline"), std::string::npos) << outcome.err;
  storage::ResultsReader reader(path("r.db"));
  EXPECT_TRUE(reader.job_summaries().empty());
  // A bad --set is refused the same way, before anything runs.
  const CliOutcome bad_set = regress("flight.toml", "x", {"--update-baseline", "--set", "chord_m=-1"});
  EXPECT_EQ(bad_set.exit_code, 2);
  EXPECT_NE(bad_set.err.find("chord_m"), std::string::npos) << bad_set.err;
  // An unreadable database.
  write(dir_ / "junk.db", std::string(4096, 'x'));
  const CliOutcome junk = run({"regress", path("flight.toml"), "--baseline", "x", "--db", path("junk.db")});
  EXPECT_EQ(junk.exit_code, 2);
  EXPECT_NE(junk.err.find("junk.db"), std::string::npos) << junk.err;
}

struct BadSuite {
  const char* text;
  const char* message;
};

TEST_F(Regress, BadSuiteFilesAreRefusedNamingKeyValueAndWhatIsAllowed) {
  const BadSuite cases[] = {
      {"[[case]]\nname = \"a\"\nkind = \"scenario\"\nfile = \"short.toml\"\n", "[suite] is missing"},
      {"[suite]\nname = \"s\"\n", "no [[case]] tables"},
      {"[suite]\nname = \"\"\n[[case]]\nname = \"a\"\nkind = \"scenario\"\nfile = \"short.toml\"\n", "suite.name"},
      {"[suite]\nname = \"s\"\ncolour = 1\n[[case]]\nname = \"a\"\nkind = \"scenario\"\nfile = \"short.toml\"\n", "colour"},
      {"[suite]\nname = \"s\"\n[[case]]\nname = \"a\"\nkind = \"flight\"\nfile = \"short.toml\"\n", "case[0].kind = \"flight\""},
      {"[suite]\nname = \"s\"\n[[case]]\nname = \"a\"\nkind = \"scenario\"\nfile = \"missing.toml\"\n", "case[0].file = \"missing.toml\""},
      {"[suite]\nname = \"s\"\n[[case]]\nname = \"a\"\nkind = \"scenario\"\n", "case[0].file = (missing)"},
      {"[suite]\nname = \"s\"\n[[case]]\nname = \"a\"\nkind = \"scenario\"\nfile = \"short.toml\"\n[[case]]\nname = \"a\"\nkind = "
       "\"job\"\nfile = \"batch.toml\"\n",
       "case[1].name = \"a\""},
      {"[suite]\nname = \"s\"\n[tolerances]\nrel = -1\n[[case]]\nname = \"a\"\nkind = \"scenario\"\nfile = \"short.toml\"\n",
       "tolerances.rel = -1"},
      {"[suite]\nname = \"s\"\n[tolerances]\nwall_rel = \"big\"\n[[case]]\nname = \"a\"\nkind = \"scenario\"\nfile = \"short.toml\"\n",
       "tolerances.wall_rel"},
      {"[suite]\nname = \"s\"\n[tolerances.metrics]\n\"tension_*\" = 3\n[[case]]\nname = \"a\"\nkind = \"scenario\"\nfile = "
       "\"short.toml\"\n",
       "tension_*"},
      {"[suite]\nname = \"s\"\n[tolerances.metrics]\n\"tension_*\" = { rel = 1e-3, relative = 2 }\n[[case]]\nname = \"a\"\nkind = "
       "\"scenario\"\nfile = \"short.toml\"\n",
       "relative"},
      {"[suite]\nname = \"s\"\n[[case]]\nname = \"a\"\nkind = \"equilibrium\"\nwinds_m_s = [10.0]\n", "case[0].beta_deg"},
      {"[suite]\nname = \"s\"\n[[case]]\nname = \"a\"\nkind = \"equilibrium\"\nwinds_m_s = [0.0]\nbeta_deg = [10.0]\n",
       "case[0].winds_m_s = 0"},
      {"[suite]\nname = \"s\"\n[[case]]\nname = \"a\"\nkind = \"scenario\"\nfile = \"short.toml\"\nduration_s = -5\n",
       "case[0].duration_s = -5"},
      {"[suite]\nname = \"s\"\nconfidence = 1.5\n[[case]]\nname = \"a\"\nkind = \"scenario\"\nfile = \"short.toml\"\n",
       "suite.confidence = 1.5"},
      {"[suite]\nname = \"s\"\n[[case]]\nname = \"a\"\nkind = \"scenario\"\nfile = \"short.toml\"\n[case.tolerances]\nrhs = 1\n",
       "rhs"},
      {"[suite]\nname = \"s\"\n[[case]]\nname = \"a\"\nkind = \"scenario\"\nfile = \"short.toml\"\n[case.tolerances]\nrhs_rel = 1\nx = 2\n",
       "case[0].tolerances.x"},
      {"[suite\nname = \"s\"\n", "bad.toml"},
  };
  int index = 0;
  for (const BadSuite& bad : cases) {
    const fs::path file = dir_ / "bad.toml";
    write(file, bad.text);
    const CliOutcome outcome = run({"regress", file.string(), "--baseline", "x", "--db", path("bad.db"), "--update-baseline"});
    EXPECT_EQ(outcome.exit_code, 2) << index << ": " << bad.text;
    EXPECT_NE(outcome.err.find(bad.message), std::string::npos) << index << ": expected '" << bad.message << "' in\n" << outcome.err;
    ++index;
  }
  // Nothing ran for any of them.
  if (fs::exists(path("bad.db"))) {
    storage::ResultsReader reader(path("bad.db"));
    EXPECT_TRUE(reader.job_summaries().empty());
  }
}

TEST(RegressBaseline, JsonRoundTripsEveryBitAndIsStable) {
  storage::BaselineRecord baseline;
  baseline.name = "rt";
  baseline.suite_name = "suite";
  baseline.suite_hash = std::string(64, 'a');
  baseline.created_at = 1765670400.123456789;
  baseline.provenance_json = R"({"git_commit":"abc","libraries":{"SUNDIALS":"6.4.1"},"threads":2})";
  storage::CaseSnapshot snapshot;
  snapshot.name = "c";
  snapshot.kind = "job";
  snapshot.run_count = 4;
  snapshot.failed_count = 1;
  snapshot.failed_runs = {2};
  snapshot.message = "run 2: tension";
  snapshot.steps = 123456;
  snapshot.rhs_evaluations = 493824;
  snapshot.wall_time_s = 0.1 + 0.2;
  snapshot.digest = std::string(64, 'f');
  const double awkward[] = {0.1, 1.0 / 3.0, 1e-300, 4.9406564584124654e-324, -2.5e300, 123456789.0123456789,
                            std::nextafter(1.0, 2.0)};
  int k = 0;
  for (double value : awkward) snapshot.quantities.push_back({"q" + std::to_string(k++), value, value / 7, 3});
  snapshot.quantities.push_back({"not_finite", std::nan(""), 0.0, 0});
  baseline.cases.push_back(snapshot);

  const std::string text = baseline_to_json(baseline);
  const storage::BaselineRecord back = baseline_from_json(text, "rt.json");
  EXPECT_EQ(baseline_to_json(back), text);  // stable
  EXPECT_EQ(back.name, "rt");
  EXPECT_EQ(std::memcmp(&back.created_at, &baseline.created_at, sizeof(double)), 0);
  ASSERT_EQ(back.cases.size(), 1u);
  const storage::CaseSnapshot& c = back.cases[0];
  EXPECT_EQ(c.failed_runs, std::vector<std::int64_t>{2});
  EXPECT_EQ(c.digest, snapshot.digest);
  EXPECT_EQ(c.wall_time_s, snapshot.wall_time_s);
  ASSERT_EQ(c.quantities.size(), snapshot.quantities.size());
  for (const storage::QuantitySnapshot& original : snapshot.quantities) {
    bool matched = false;
    for (const storage::QuantitySnapshot& read : c.quantities) {
      if (read.name != original.name) continue;
      matched = true;
      if (std::isnan(original.value)) {
        EXPECT_TRUE(std::isnan(read.value));
      } else {
        EXPECT_EQ(std::memcmp(&read.value, &original.value, sizeof(double)), 0) << original.name;
        EXPECT_EQ(std::memcmp(&read.sd, &original.sd, sizeof(double)), 0) << original.name;
      }
      EXPECT_EQ(read.n, original.n);
    }
    EXPECT_TRUE(matched) << original.name;
  }
  // Keys in a stable (sorted) order.
  EXPECT_LT(text.find("\"cases\""), text.find("\"created_at\""));
  EXPECT_LT(text.find("\"created_at\""), text.find("\"format\""));
  EXPECT_THROW(baseline_from_json("{\"format\": \"other\"}", "x.json"), SpecError);
  EXPECT_THROW(baseline_from_json("not json", "x.json"), SpecError);
}

TEST(RegressStatistics, WelchIntervalMatchesAHandComputation) {
  // Means 10 and 12, sd 2 and 3, n 10 and 12: se^2 = 0.4 + 0.75 = 1.15, Welch-Satterthwaite
  // df = 1.15^2 / (0.4^2/9 + 0.75^2/11) = 19.19, t_{0.975, 19.19} = 2.0907 (interpolated from
  // the tables: 2.093 at 19, 2.086 at 20), half-width 2.0907 sqrt(1.15) = 2.2420.
  const DifferenceInterval interval = welch_interval(10, 2, 10, 12, 3, 12, 0.95);
  EXPECT_NEAR(interval.lower, 2 - 2.2420, 2e-3);
  EXPECT_NEAR(interval.upper, 2 + 2.2420, 2e-3);
  // Newcombe's interval of 0/16 vs 4/16 failures at 95 % (Newcombe 1998, method 10) excludes 0.
  const DifferenceInterval rates = proportion_difference_interval(0, 16, 4, 16, 0.95);
  EXPECT_GT(rates.lower, 0.0);
  EXPECT_LT(rates.upper, 0.55);
  const DifferenceInterval same = proportion_difference_interval(1, 16, 1, 16, 0.95);
  EXPECT_LT(same.lower, 0.0);
  EXPECT_GT(same.upper, 0.0);
}

TEST(RegressCompare, BatchMeansPassInsideTheWelchIntervalAndDiffOutside) {
  SuiteCase suite_case;
  suite_case.name = "b";
  suite_case.kind = CaseKind::kJob;
  storage::CaseSnapshot base;
  base.name = "b";
  base.kind = "job";
  base.run_count = 16;
  base.quantities = {{"tension_max_n", 1000.0, 50.0, 16}};
  storage::CaseSnapshot near = base, far = base;
  near.quantities[0].value = 1020.0;  // 0.4 sd: inside the 99 % interval
  far.quantities[0].value = 1100.0;   // 2 sd of the data, 11 standard errors: outside
  EXPECT_EQ(compare_case(suite_case, &base, near, 0.99).verdict, "PASS");
  const storage::CaseVerdict verdict = compare_case(suite_case, &base, far, 0.99);
  EXPECT_EQ(verdict.verdict, "DIFF");
  EXPECT_EQ(verdict.worst_name, "tension_max_n");
  EXPECT_NEAR(verdict.worst_relative, 0.1, 1e-12);
  // A wide enough tolerance passes it anyway.
  suite_case.tolerances.metrics["tension_*"] = {0.2, 0.0};
  EXPECT_EQ(compare_case(suite_case, &base, far, 0.99).verdict, "PASS");
  // A quantity missing from the current results is a FAIL.
  storage::CaseSnapshot empty = base;
  empty.quantities.clear();
  EXPECT_EQ(compare_case(suite_case, &base, empty, 0.99).verdict, "FAIL");
}

// A flight that fails now exactly as in the baseline passes (nothing differs), but its message
// says so; a new failure is a FAIL, and a run that succeeds is not flagged.
TEST(RegressCompare, APassWhoseRunsFailAsInTheBaselineIsFlagged) {
  SuiteCase suite_case;
  suite_case.name = "crash";
  suite_case.kind = CaseKind::kScenario;
  storage::CaseSnapshot base;
  base.name = "crash";
  base.kind = "scenario";
  base.run_count = 1;
  base.failed_count = 1;
  base.failed_runs = {0};
  base.message = "ground strike at 12 s";
  base.quantities = {{"altitude_final_m", 0.0, 0.0, 1}};
  const storage::CaseVerdict same = compare_case(suite_case, &base, base, 0.99);
  EXPECT_EQ(same.verdict, "PASS");
  EXPECT_EQ(same.message.rfind(kFailsAsBaseline, 0), 0u) << same.message;
  EXPECT_NE(same.message.find("1 of 1 run(s) failed now and in the baseline (run 0): ground strike at 12 s"), std::string::npos)
      << same.message;
  storage::CaseSnapshot flying = base;
  flying.failed_count = 0;
  flying.failed_runs.clear();
  flying.message.clear();
  EXPECT_EQ(compare_case(suite_case, &flying, flying, 0.99).message, "");
  EXPECT_EQ(compare_case(suite_case, &flying, base, 0.99).verdict, "FAIL");  // a new failure
}

TEST(RegressSuite, ToleranceLookupPrefersExactThenLongestGlobThenSuite) {
  const fs::path dir = fs::temp_directory_path() / ("autogyro-regress-suite-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  write(dir / "short.toml", kScenario);
  const std::string text = R"([suite]
name = "t"
[tolerances]
rel = 1e-9
[tolerances.metrics]
"tension_*" = { rel = 1e-3 }
"level_*" = { abs = 0.5 }
[[case]]
name = "a"
kind = "scenario"
file = "short.toml"
[case.tolerances]
abs = 1e-6
[case.tolerances.metrics]
"tension_max_n" = { rel = 0.1 }
"tension_p*" = { rel = 0.2 }
)";
  const Suite suite = parse_suite(text, (dir / "suite.toml").string());
  fs::remove_all(dir);
  ASSERT_EQ(suite.cases.size(), 1u);
  const SuiteCase& c = suite.cases[0];
  EXPECT_DOUBLE_EQ(tolerance_for(c, "tension_max_n").rel, 0.1);
  EXPECT_DOUBLE_EQ(tolerance_for(c, "tension_p99_n").rel, 0.2);
  EXPECT_DOUBLE_EQ(tolerance_for(c, "tension_mean_n").rel, 1e-3);  // the suite's glob
  EXPECT_DOUBLE_EQ(tolerance_for(c, "level_1_e_zmax_end_m").abs, 0.5);
  EXPECT_DOUBLE_EQ(tolerance_for(c, "energy_harvested_j").rel, 1e-9);  // the case's defaults
  EXPECT_DOUBLE_EQ(tolerance_for(c, "energy_harvested_j").abs, 1e-6);
  EXPECT_DOUBLE_EQ(tolerance_for(c, "energy_harvested_j").allowed(1000.0), 1e-6 + 1e-6);
}

}  // namespace
}  // namespace autogyro::jobs
