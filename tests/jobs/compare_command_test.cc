// `autogyro compare JOB_A JOB_B`: two jobs written through the store as workers write them, the
// same design (seeds, sampled parameters) with B's metrics shifted; the page's verdict and tables
// checked against the stored values (paired differences and their t intervals recomputed here),
// and the designs that differ refused with exit code 2 and a message naming what differs.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <sstream>

#include "jobs/cli.h"
#include "jobs/compare_command.h"
#include "reports/job_comparison.h"
#include "storage/results_store.h"
#include "tests/jobs/compare_test_database.h"

namespace autogyro::jobs {
namespace {

namespace fs = std::filesystem;
using reports::testing::count_of;
using reports::testing::parse_csv;
using reports::testing::read_text;
using testing::add_job;
using testing::kSpecA;
using testing::MetricEdit;
using testing::tracking_metrics;

class Compare : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ = fs::temp_directory_path() / ("autogyro-compare-" + std::to_string(::getpid()) + "-" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(directory_);
    fs::create_directories(directory_);
    database_ = (directory_ / "jobs.db").string();
  }
  void TearDown() override {
    std::error_code ignored;
    if (!HasFailure()) fs::remove_all(directory_, ignored);
  }
  int compare(std::int64_t a, std::int64_t b, const fs::path& page, std::string* out_text, std::string* err_text) {
    std::ostringstream out, err;
    const int code = run_cli({"compare", std::to_string(a), std::to_string(b), "--db", database_, "--out", page.string()}, out, err);
    if (out_text) *out_text = out.str();
    if (err_text) *err_text = err.str();
    return code;
  }
  fs::path directory_;
  std::string database_;
};

TEST_F(Compare, JobsWhoseSpecsDifferAreRefusedUnlessEveryDifferingKeyIsNamed) {
  const std::string spec_b = std::string(kSpecA) + "[scenario.controller]\nmode = \"map_schedule\"\n";
  std::string edited = spec_b;
  edited.replace(edited.find("tension_limit_n = 1350.0"), 24, "tension_limit_n = 1500.0");
  std::int64_t a = 0, b = 0;
  {
    storage::ResultsStore store(database_);
    a = add_job(store, "seed", 12, [](std::int64_t, std::map<std::string, double>&) {});
    b = add_job(store, "tracking", 12, tracking_metrics, nullptr, 0, edited);
  }
  std::ostringstream out, err;
  const fs::path page = directory_ / "compare.html";
  const int refused = run_cli({"compare", std::to_string(a), std::to_string(b), "--db", database_, "--out", page.string(),
                               "--allow-different", "scenario.controller.mode"},
                              out, err);
  EXPECT_EQ(refused, 2);
  EXPECT_NE(err.str().find("differ in 2 keys of their specs"), std::string::npos) << err.str();
  EXPECT_NE(err.str().find("scenario.controller.mode: A (absent), B \"map_schedule\""), std::string::npos) << err.str();
  EXPECT_NE(err.str().find("scenario.metrics.tension_limit_n: A 1350.0, B 1500.0"), std::string::npos) << err.str();
  EXPECT_NE(err.str().find("--allow-different scenario.metrics.tension_limit_n"), std::string::npos) << err.str();
  EXPECT_FALSE(fs::exists(page)) << "refused before any page";
  std::ostringstream out2, err2;
  const int allowed = run_cli({"compare", std::to_string(a), std::to_string(b), "--db", database_, "--out", page.string(),
                               "--allow-different", "scenario.controller.mode", "--allow-different", "scenario.metrics"},
                              out2, err2);
  EXPECT_EQ(allowed, 0) << err2.str();
  EXPECT_NE(out2.str().find("the specs differ in (allowed):\n  scenario.controller.mode"), std::string::npos) << out2.str();
  EXPECT_NE(read_text(page.string()).find("What differs between the jobs (2 keys)"), std::string::npos);
}

TEST_F(Compare, TheHeadlineLeadsWithTheDeficitTheTensionLimitAndTheFailures) {
  std::int64_t a = 0, b = 0;
  {
    storage::ResultsStore store(database_);
    a = add_job(store, "seed", 12, [](std::int64_t, std::map<std::string, double>&) {});
    b = add_job(store, "tracking", 12, tracking_metrics);
  }
  std::string out;
  ASSERT_EQ(compare(a, b, directory_ / "compare.html", &out, nullptr), 0);
  const std::string headline = out.substr(0, out.find('\n'));
  EXPECT_NE(headline.find("failed runs 1 of 12 in B against 0 of 12 in A"), std::string::npos) << headline;
  EXPECT_LT(headline.find("failed runs"), headline.find("Over all")) << headline;
}

TEST_F(Compare, PairedDifferencesMatchTheDatabaseAndTheVerdictSaysWhichIsBetter) {
  std::int64_t a = 0, b = 0;
  {
    storage::ResultsStore store(database_);
    a = add_job(store, "seed", 12, [](std::int64_t, std::map<std::string, double>&) {});
    b = add_job(store, "tracking", 12, tracking_metrics);
  }
  const fs::path page = directory_ / "out" / "compare.html";
  std::string out, err;
  ASSERT_EQ(compare(a, b, page, &out, &err), 0) << err;

  // The paired deficit differences by hand: B's failed run 3 is left out (n = 11).
  std::vector<double> d;
  for (std::int64_t i = 0; i < 12; ++i) {
    if (i == 3) continue;
    d.push_back(-(2.0 + 0.1 * static_cast<double>(i % 3)));
  }
  double mean = 0, squares = 0;
  for (double x : d) mean += x / static_cast<double>(d.size());
  for (double x : d) squares += (x - mean) * (x - mean);
  const double half = 2.228138852 * std::sqrt(squares / 10.0) / std::sqrt(11.0);  // t_{0.975, 10}

  const auto rows = parse_csv(read_text((directory_ / "out" / "compare-differences.csv").string()));
  ASSERT_GE(rows.size(), 4u);
  const std::vector<std::string>& header = rows.front();
  auto column = [&](const std::string& name) {
    for (std::size_t k = 0; k < header.size(); ++k) {
      if (header[k] == name) return k;
    }
    ADD_FAILURE() << "no column " << name;
    return std::size_t{0};
  };
  std::map<std::string, std::vector<std::string>> by_kpi;
  for (std::size_t r = 1; r < rows.size(); ++r) by_kpi[rows[r][column("kpi")]] = rows[r];
  ASSERT_TRUE(by_kpi.count("altitude_deficit_mean_m"));
  const auto& deficit = by_kpi["altitude_deficit_mean_m"];
  EXPECT_EQ(deficit[column("n")], "11");
  EXPECT_NEAR(std::stod(deficit[column("mean_difference")]), mean, 1e-12);
  EXPECT_NEAR(std::stod(deficit[column("ci_lower")]), mean - half, 1e-8);
  EXPECT_NEAR(std::stod(deficit[column("ci_upper")]), mean + half, 1e-8);
  EXPECT_EQ(deficit[column("judgement")], "B better");
  EXPECT_EQ(by_kpi["tension_max_n"][column("judgement")], "B worse");
  EXPECT_EQ(by_kpi["pitch_tracking_rms_deg"][column("judgement")], "no significant difference");
  EXPECT_EQ(by_kpi["pitch_tracking_rms_deg"][column("significant")], "0");

  // The page: the verdict first, with the judged KPIs; every section; one ECDF per KPI and the
  // forest plot; the tension limit from the stored spec drawn.
  const std::string html = read_text(page.string());
  const std::size_t verdict = html.find("<section id=\"verdict\"");
  ASSERT_NE(verdict, std::string::npos);
  EXPECT_NE(html.find("verdict-block warn"), std::string::npos);  // better on one KPI, worse on another
  for (const char* section : {"differences", "distributions", "pairs", "design", "provenance"}) {
    const std::size_t at = html.find(std::string("<section id=\"") + section + "\"");
    EXPECT_NE(at, std::string::npos) << section;
    EXPECT_LT(verdict, at) << section;
  }
  EXPECT_NE(html.find("better on 1, worse on 1"), std::string::npos);
  EXPECT_NE(html.find("B better</b> on <code>altitude_deficit_mean_m</code>"), std::string::npos);
  EXPECT_EQ(count_of(html, "<svg"), by_kpi.size() + 1);
  EXPECT_NE(html.find("tension limit 1350 N"), std::string::npos);
  EXPECT_EQ(html.find("could not be drawn"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_NE(out.find("altitude_deficit_mean_m"), std::string::npos) << out;
  EXPECT_NE(out.find("B better"), std::string::npos) << out;

  // The pairs: one row per design point and KPI, A and B as stored.
  const auto pairs = parse_csv(read_text((directory_ / "out" / "compare-pairs.csv").string()));
  std::size_t deficit_pairs = 0;
  for (std::size_t r = 1; r < pairs.size(); ++r) {
    if (pairs[r][2] != "altitude_deficit_mean_m") continue;
    ++deficit_pairs;
    const std::int64_t run = std::stoll(pairs[r][0]);
    EXPECT_EQ(std::stod(pairs[r][3]), reports::testing::run_metrics(run, false).at("altitude_deficit_mean_m"));
  }
  EXPECT_EQ(deficit_pairs, 11u);
}

TEST_F(Compare, DesignsThatDifferAreRefusedNamingWhatDiffers) {
  std::int64_t a = 0, fewer = 0, other_parameter = 0, other_seed = 0;
  const MetricEdit same = [](std::int64_t, std::map<std::string, double>&) {};
  {
    storage::ResultsStore store(database_);
    a = add_job(store, "seed", 12, same);
    fewer = add_job(store, "short", 10, same);
    other_parameter = add_job(store, "moved", 12, same, [](std::int64_t i) {
      if (i != 6) return reports::testing::parameters_json(i);
      std::ostringstream json;  // run 6 with another turbulence intensity, the rest as in A
      json.precision(17);
      json << "{\"wind.turbulence.intensity\": 0.5, \"controller.adaptive.k1\": " << reports::testing::adaptive_k1(6)
           << ", \"model.tether_length_m\": 1000}";
      return json.str();
    });
    other_seed = add_job(store, "reseeded", 12, same, nullptr, 1);
  }
  const fs::path page = directory_ / "refused.html";
  std::string err;
  EXPECT_EQ(compare(a, fewer, page, nullptr, &err), 2);
  EXPECT_NE(err.find("has 12 runs"), std::string::npos) << err;
  EXPECT_NE(err.find("has 10"), std::string::npos) << err;
  EXPECT_EQ(compare(a, other_parameter, page, nullptr, &err), 2);
  EXPECT_NE(err.find("at run 6: parameter wind.turbulence.intensity"), std::string::npos) << err;
  EXPECT_NE(err.find("0.5 in job 3"), std::string::npos) << err;
  EXPECT_EQ(compare(a, other_seed, page, nullptr, &err), 2);
  EXPECT_NE(err.find("at run 4: seed"), std::string::npos) << err;
  EXPECT_EQ(compare(a, a, page, nullptr, &err), 2);
  EXPECT_NE(err.find("compared with itself"), std::string::npos) << err;
  EXPECT_EQ(compare(a, 99, page, nullptr, &err), 2);
  EXPECT_NE(err.find("job 99 is not in"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(page));
}

TEST(CompareLimits, TheStoredSpecsGiveTheTensionAndAdvanceRatioLimits) {
  const std::vector<reports::KpiLimit> limits = limits_of_spec(kSpecA, "A");
  ASSERT_EQ(limits.size(), 4u);
  EXPECT_EQ(limits[0].kpi, "tension_max_n");
  EXPECT_EQ(limits[0].value, 1350.0);
  EXPECT_EQ(limits[0].label, "tension limit (A)");
  EXPECT_TRUE(limits_of_spec("not toml [", "B").empty());
}

}  // namespace
}  // namespace autogyro::jobs
