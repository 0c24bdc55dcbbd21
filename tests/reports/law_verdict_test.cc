// A job page that flies two laws answers which one is better (issue 27): per KPI with paired
// intervals, where the better law loses (a level), and every KPI row and the runs table per law.
// Quick tier: a synthetic job written through the store as a worker writes it.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "reports/html_report.h"
#include "storage/results_store.h"
#include "tests/support/csv.h"

namespace autogyro::reports {
namespace {

namespace fs = std::filesystem;

const char* const kSpec = R"toml([job]
name = "two laws"
runs = 12
[[vary]]
key = "controller.mode"
distribution = "each"
values = ["adaptive", "map_schedule"]
[scenario]
name = "short"
duration_s = 3000.0
[scenario.wind]
speeds_m_s = [8.0, 10.0]
change_times_s = [1500.0]
[scenario.metrics]
tension_limit_n = 1500.0
)toml";

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// 6 design points (seeds) x 2 laws. map_schedule: 2 m below the constrained maximum (adaptive 9 m),
// never above the tension limit (adaptive 2000 s), no failure (adaptive 2 of 6); but at level 1 it
// is 5 m below against adaptive's 3 m.
// `second` and `first`: the parameters JSON of the better and the other value's runs.
std::int64_t two_law_job(storage::ResultsStore& store, const std::string& spec = kSpec,
                         const std::string& first = "{\"controller.mode\": \"adaptive\"}",
                         const std::string& second = "{\"controller.mode\": \"map_schedule\"}") {
  storage::JobRecord job;
  job.kind = storage::JobKind::kBatch;
  job.name = "two laws";
  job.spec_text = spec;
  job.spec_hash = "two-laws";
  std::vector<storage::RunSeed> seeds;
  for (int run = 0; run < 12; ++run) {
    const bool map = run % 2 == 1;
    seeds.push_back({static_cast<std::uint64_t>(1000 + run / 2), map ? second : first});
  }
  const std::int64_t id = store.create_job(job, 12, seeds);
  std::vector<storage::RunResultRecord> results;
  for (const storage::ClaimedRun& claim : store.claim_runs("test", 600.0, 12, id)) {
    storage::RunResultRecord result = storage::result_for(claim);
    const bool map = claim.run_index % 2 == 1;
    const double noise = 0.1 * static_cast<double>(claim.run_index / 2);
    const double level_1 = (map ? 5.0 : 3.0) + noise, level_2 = (map ? -1.0 : 15.0) + noise;
    result.failed = !map && claim.run_index / 2 < 2;
    if (result.failed) result.failure_reason = "mu outside [0.1, 0.5] for 40 s (longer than 30 s)";
    result.metrics = {{"settled_constrained_deficit_mean_m", (level_1 + level_2) / 2},
                      {"settled_deficit_mean_m", (level_1 + level_2) / 2 + 0.5},
                      {"time_above_tension_limit_s", map ? 0.0 : 2000.0 + 10 * noise},
                      {"tension_max_n", map ? 1400.0 : 1700.0},
                      {"mu_min", 0.11},
                      {"level_1_mean_wind_m_s", 8.0},
                      {"level_2_mean_wind_m_s", 10.0},
                      {"level_1_constrained_deficit_mean_m", level_1},
                      {"level_2_constrained_deficit_mean_m", level_2},
                      {"level_1_altitude_deficit_mean_m", level_1},
                      {"level_2_altitude_deficit_mean_m", level_2}};
    result.wall_time_s = 1.0;
    results.push_back(std::move(result));
  }
  store.store_results(results);
  return id;
}

TEST(LawVerdict, TheJobPageNamesTheBetterLawPerKpiAndWhereItLoses) {
  const fs::path dir = fs::path(::testing::TempDir()) / "law-verdict";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string db = (dir / "R.db").string();
  std::int64_t id = 0;
  {
    storage::ResultsStore store(db);
    id = two_law_job(store);
  }
  const std::string page = (dir / "page.html").string();
  ReportOptions options;
  options.plot_threads = 1;
  write_job_report(db, id, page, options);
  const std::string html = read(page);
  const std::smatch headline = [&] {
    std::smatch match;
    std::regex_search(html, match, std::regex("<p class=\"headline\">([^<]*)</p>"));
    return match;
  }();
  ASSERT_FALSE(headline.empty());
  const std::string text = headline[1];
  EXPECT_EQ(text.rfind("map_schedule is the better law (decided by the settled deficit below the constrained maximum)", 0), 0u) << text;
  EXPECT_NE(text.find("2 of 6 flights failed"), std::string::npos) << text;
  EXPECT_NE(text.find("It loses on level 1 (8.000 m/s) against adaptive"), std::string::npos) << text;
  EXPECT_NE(html.find("paired difference -7"), std::string::npos) << "the paired deficit difference with its interval";
  EXPECT_NE(html.find("<b>All laws together:</b>"), std::string::npos) << "pooled figures are labelled as such";

  // The KPI table and the runs table, per law.
  const auto kpi = test_support::parse_csv(read(csv_path_for(page, "kpi")));
  ASSERT_FALSE(kpi.empty());
  EXPECT_EQ(kpi[0][0], "law");
  int adaptive_rows = 0, map_rows = 0;
  for (const auto& row : kpi) adaptive_rows += row[0] == "adaptive", map_rows += row[0] == "map_schedule";
  EXPECT_GT(adaptive_rows, 0);
  EXPECT_EQ(adaptive_rows, map_rows);
  const auto runs = test_support::parse_csv(read(csv_path_for(page, "runs")));
  ASSERT_EQ(runs.size(), 13u);
  EXPECT_EQ(runs[0][3], "law");
  EXPECT_EQ(runs[1][3], "adaptive");
  EXPECT_EQ(runs[2][3], "map_schedule");
  EXPECT_NE(std::find(runs[0].begin(), runs[0].end(), "parameter:controller.mode"), runs[0].end());
  EXPECT_NE(html.find("<section id=\"sensitivity-2\">"), std::string::npos) << "the sensitivity within each law, not across them";
  EXPECT_EQ(html.find("<section id=\"sensitivity\">"), std::string::npos);
  const auto failures = test_support::parse_csv(read(csv_path_for(page, "failures")));
  ASSERT_GT(failures.size(), 2u);
  EXPECT_EQ(failures[0][0], "law");
  EXPECT_EQ(failures[1][0], "adaptive");
  EXPECT_EQ(failures[1][1], "run_failed");
  EXPECT_EQ(failures[1][2], "2") << "2 of the adaptive law's 6 flights failed";
  const auto levels = test_support::parse_csv(read(csv_path_for(page, "levels")));
  ASSERT_GT(levels.size(), 2u);
  EXPECT_EQ(levels[0][3], "law");
  EXPECT_EQ(levels[1][3], "adaptive");
  EXPECT_EQ(levels[2][3], "map_schedule");
}

// Any "each" key is compared the same way: here two tension margins of one law.
TEST(LawVerdict, AnyEachKeysValuesAreComparedNamedByKeyAndValue) {
  const fs::path dir = fs::path(::testing::TempDir()) / "each-verdict";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string db = (dir / "R.db").string();
  std::string spec = kSpec;
  spec.replace(spec.find("key = \"controller.mode\""), 23, "key = \"controller.tracking.tension_margin_n\"");
  spec.replace(spec.find("values = [\"adaptive\", \"map_schedule\"]"), 37, "values = [0.0, 50.0]");
  std::int64_t id = 0;
  {
    storage::ResultsStore store(db);
    id = two_law_job(store, spec, "{\"controller.tracking.tension_margin_n\": 0.0}", "{\"controller.tracking.tension_margin_n\": 50.0}");
  }
  const std::string page = (dir / "page.html").string();
  ReportOptions options;
  options.plot_threads = 1;
  write_job_report(db, id, page, options);
  const std::string html = read(page);
  EXPECT_NE(html.find("controller.tracking.tension_margin_n = 50.0 is the better value (decided by"), std::string::npos);
  EXPECT_NE(html.find("All values together:"), std::string::npos);
  const auto kpi = test_support::parse_csv(read(csv_path_for(page, "kpi")));
  ASSERT_FALSE(kpi.empty());
  EXPECT_EQ(kpi[0][0], "value");
  EXPECT_EQ(kpi[1][0], "controller.tracking.tension_margin_n = 0.0");
}

}  // namespace
}  // namespace autogyro::reports
