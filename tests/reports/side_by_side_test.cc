// The "Side by side" section of the job report for a paired ("each") job: a small database written
// through storage::ResultsStore as workers write it (as tests/reports/report_test_database.h does),
// where every design point is flown once per controller mode on one seed. The tables' numbers are
// checked against statistics recomputed here from what was stored.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "reports/comparison.h"
#include "reports/html_report.h"
#include "storage/results_store.h"
#include "tests/reports/report_test_database.h"

namespace autogyro::reports {
namespace {

namespace fs = std::filesystem;
using testing::count_of;
using testing::parse_csv;
using testing::read_text;

constexpr double kT975With5 = 2.570581835636314;  // t_{0.975, 5}
constexpr double kT975With4 = 2.776445105197793;  // t_{0.975, 4}

constexpr int kDesignPoints = 6;
const std::vector<std::string> kModes = {"adaptive", "hold"};

std::string mode_of(std::int64_t run) { return kModes[static_cast<std::size_t>(run % 2)]; }
std::int64_t point_of(std::int64_t run) { return run / 2; }
double intensity_of(std::int64_t point) { return 0.03 + 0.01 * static_cast<double>((point * 5) % 6); }

// Metrics of run r: the hold law sits 3 + 0.5 d metres lower at every level; run 7 (point 3,
// hold) fails with partial metrics; tension_p99_n is never stored.
std::map<std::string, double> metrics_of(std::int64_t run) {
  const double d = static_cast<double>(point_of(run));
  const bool hold = mode_of(run) == "hold";
  std::map<std::string, double> m;
  for (int level = 1; level <= 3; ++level) {
    const std::string prefix = "level_" + std::to_string(level) + "_";
    m[prefix + "mean_wind_m_s"] = 6.0 + 2.0 * level;
    m[prefix + "altitude_deficit_mean_m"] = 1.0 + level + 40.0 * intensity_of(point_of(run)) + (hold ? 3.0 + 0.5 * d : 0.0);
    m[prefix + "constrained_deficit_mean_m"] = m[prefix + "altitude_deficit_mean_m"] - 0.2;
    m[prefix + "pitch_error_mean_deg"] = (hold ? 4.0 : 0.5) + 0.1 * level - 0.05 * d;
    m[prefix + "settled_time_above_tension_limit_s"] = hold && level == 3 ? 100.0 + 10.0 * d : 0.0;
  }
  m["tension_max_n"] = (hold ? 2100.0 : 1400.0) + 25.0 * d;
  m["time_above_tension_limit_s"] = hold ? 200.0 + 20.0 * d : 0.0;
  m["mu_min"] = (hold ? 0.09 : 0.11) - 0.001 * d;
  m["altitude_deficit_mean_m"] = 5.0 + d;
  m["failed"] = run == 7 ? 1.0 : 0.0;
  return m;
}

// A job of 12 runs (6 design points x 2 modes); run 11 is left pending.
std::int64_t add_paired_job(storage::ResultsStore& store) {
  storage::JobRecord job;
  job.kind = storage::JobKind::kBatch;
  job.name = "mode comparison";
  job.spec_text = "[job]\nruns = 12\n[[vary]]\nkey = \"controller.mode\"\ndistribution = \"each\"\nvalues = [\"adaptive\", \"hold\"]\n";
  job.spec_hash = "5e1f0c2d3b4a59687766554433221100ffeeddccbbaa99887766554433221100";
  job.job_seed = 7;
  std::vector<storage::RunSeed> seeds;
  for (std::int64_t r = 0; r < 2 * kDesignPoints; ++r) {
    const std::uint64_t seed = 900001ULL * static_cast<std::uint64_t>(point_of(r) + 3);
    seeds.push_back({seed, "{\"controller.mode\":\"" + mode_of(r) + "\",\"wind.turbulence.intensity\":" +
                               std::to_string(intensity_of(point_of(r))) + "}"});
  }
  const std::int64_t id = store.create_job(job, 2 * kDesignPoints, seeds);
  const std::vector<storage::ClaimedRun> claims = store.claim_runs("test-worker", 600.0, 2 * kDesignPoints - 1, id);
  std::vector<storage::RunResultRecord> results;
  for (const storage::ClaimedRun& claim : claims) {
    EXPECT_NE(claim.run_index, 11);
    storage::RunResultRecord result = storage::result_for(claim);
    result.failed = claim.run_index == 7;
    if (result.failed) result.failure_reason = "pitch control lost";
    for (const auto& [name, value] : metrics_of(claim.run_index)) result.metrics.push_back({name, value});
    result.wall_time_s = 1.0;
    results.push_back(std::move(result));
  }
  store.store_results(results);
  return id;
}

class SideBySide : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ = fs::temp_directory_path() / ("autogyro-side-by-side-test-" + std::to_string(::getpid()) + "-" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(directory_);
    fs::create_directories(directory_);
    database_ = (directory_ / "results.db").string();
  }
  void TearDown() override {
    std::error_code ignored;
    if (!HasFailure()) fs::remove_all(directory_, ignored);
  }
  std::string out(const std::string& name) const { return (directory_ / name).string(); }

  // CSV rows keyed by "<first cell>|<column cell>" (quantity or metric, and the compared value),
  // then column name -> text.
  static std::map<std::string, std::map<std::string, std::string>> keyed(const std::string& path) {
    const auto rows = parse_csv(read_text(path));
    std::map<std::string, std::map<std::string, std::string>> table;
    for (std::size_t r = 1; r < rows.size(); ++r) {
      const std::string key = rows[r][0] + "|" + rows[r][2];
      for (std::size_t c = 0; c < rows[0].size() && c < rows[r].size(); ++c) table[key][rows[0][c]] = rows[r][c];
    }
    return table;
  }

  fs::path directory_;
  std::string database_;
};

double mean_of(const std::vector<double>& values) {
  double sum = 0;
  for (double v : values) sum += v;
  return sum / static_cast<double>(values.size());
}

double sd_of(const std::vector<double>& values) {
  const double m = mean_of(values);
  double squares = 0;
  for (double v : values) squares += (v - m) * (v - m);
  return std::sqrt(squares / static_cast<double>(values.size() - 1));
}

void expect_close(const std::string& text, double expected, const std::string& what) {
  ASSERT_FALSE(text.empty()) << what;
  EXPECT_NEAR(std::stod(text), expected, 1e-12 * std::max(1.0, std::fabs(expected))) << what;
}

TEST_F(SideBySide, FindComparisonRecoversColumnsAndDesignPointsFromTheRuns) {
  std::vector<storage::RunRecord> runs;
  // Two "each" keys (4 combinations, the first key fastest) over 2 design points.
  const std::vector<std::string> laws = {"seed", "command_sign"};
  for (std::int64_t r = 0; r < 8; ++r) {
    storage::RunRecord run;
    run.run_index = r;
    run.seed = 1000 + static_cast<std::uint64_t>(r / 4);
    run.parameters_json = "{\"model.chord_m\":" + std::to_string(0.05 + 0.01 * static_cast<double>(r / 4)) +
                          ",\"controller.mode\":\"" + kModes[r % 2] + "\",\"controller.pi.law\":\"" + laws[(r / 2) % 2] + "\"}";
    runs.push_back(run);
  }
  const ComparisonDesign design = find_comparison(runs);
  ASSERT_FALSE(design.empty());
  EXPECT_EQ(design.keys, (std::vector<std::string>{"controller.mode", "controller.pi.law"}));
  EXPECT_EQ(design.labels, (std::vector<std::string>{"controller.mode = adaptive; controller.pi.law = seed",
                                                     "controller.mode = hold; controller.pi.law = seed",
                                                     "controller.mode = adaptive; controller.pi.law = command_sign",
                                                     "controller.mode = hold; controller.pi.law = command_sign"}));
  EXPECT_EQ(design.design_points, 2);
  for (std::int64_t r = 0; r < 8; ++r) {
    EXPECT_EQ(design.column_of_run.at(r), static_cast<std::size_t>(r % 4));
    EXPECT_EQ(design.design_point_of_run.at(r), r / 4);
  }
  // Paired differences: per design point, column minus baseline; a missing value drops the pair.
  const std::map<std::int64_t, double> values = {{0, 1.0}, {1, 4.0}, {4, 2.0}, {5, 7.0}, {2, 9.0}};
  EXPECT_EQ(paired_differences(design, 1, 0, values), (std::vector<double>{3.0, 5.0}));
  EXPECT_EQ(paired_differences(design, 2, 0, values), (std::vector<double>{8.0}));

  // Runs of distinct seeds (a job without "each") have no comparison.
  for (std::int64_t r = 0; r < 8; ++r) runs[static_cast<std::size_t>(r)].seed = 5000 + static_cast<std::uint64_t>(r);
  EXPECT_TRUE(find_comparison(runs).empty());
}

TEST_F(SideBySide, ComparisonMetricsAreTheStoredOnesInLevelOrder) {
  const std::vector<std::string> stored = {"level_10_altitude_deficit_mean_m", "level_1_altitude_deficit_mean_m",
                                           "level_1_pitch_error_mean_deg", "level_2_altitude_deficit_mean_m",
                                           "level_1_mean_wind_m_s", "mu_min", "tension_max_n", "solver_steps"};
  EXPECT_EQ(comparison_metrics(stored),
            (std::vector<std::string>{"level_1_altitude_deficit_mean_m", "level_1_pitch_error_mean_deg",
                                      "level_2_altitude_deficit_mean_m", "level_10_altitude_deficit_mean_m",
                                      "tension_max_n", "mu_min"}));
}

TEST_F(SideBySide, PairedJobReportShowsTheModesSideBySideWithPairedDifferences) {
  std::int64_t id = 0;
  {
    storage::ResultsStore store(database_);
    id = add_paired_job(store);
  }
  const ReportFiles files = write_job_report(database_, id, out("report.html"));
  EXPECT_TRUE(files.warnings.empty()) << files.warnings.front();
  const std::string html = read_text(files.html_path);

  // The section comes right after the verdict, before the statistics and the provenance tables.
  EXPECT_LT(html.find("<section id=\"verdict\""), html.find("<section id=\"side-by-side\">"));
  const auto side = html.find("<section id=\"side-by-side\">");
  ASSERT_NE(side, std::string::npos);
  EXPECT_LT(side, html.find("<section id=\"provenance\">"));
  EXPECT_LT(html.find("</header>"), side);
  EXPECT_LT(html.find("<a href=\"#side-by-side\">Side by side</a>"), html.find("<a href=\"#provenance\">"));
  for (const char* text : {"<th>adaptive</th>", "<th>hold</th>", "<th>hold - adaptive</th>", "6 design points",
                           "controller.mode", "level 1 (8 m/s): settled altitude deficit below the true maximum [m]"}) {
    EXPECT_NE(html.find(text), std::string::npos) << text;
  }
  // One figure of the per-level deficit (the batch page's own figures come after it).
  const auto caption = html.find("Settled altitude deficit below the true maximum altitude");
  ASSERT_NE(caption, std::string::npos);
  const std::size_t next_section = html.find("<section id=", side + 1);
  EXPECT_LT(caption, next_section);
  EXPECT_EQ(count_of(html.substr(side, next_section - side), "<svg"), 1u);

  const auto table = keyed(csv_path_for(out("report.html"), "side-by-side"));
  // Runs and failures per column: hold has 5 finished runs (run 11 pending), one failed.
  EXPECT_EQ(table.at("runs|adaptive").at("count"), "6");
  EXPECT_EQ(table.at("runs|adaptive").at("n"), "6");
  EXPECT_EQ(table.at("runs|hold").at("count"), "6");
  EXPECT_EQ(table.at("runs|hold").at("n"), "5");
  EXPECT_EQ(table.at("failed_runs|hold").at("count"), "1");
  expect_close(table.at("failed_runs|hold").at("value"), 0.2, "hold failure rate");
  EXPECT_EQ(table.at("failed_runs|adaptive").at("count"), "0");
  // Means with t intervals over each column's finished runs (failed runs' partial metrics included).
  for (const std::string metric : {"level_1_altitude_deficit_mean_m", "level_3_settled_time_above_tension_limit_s",
                                   "tension_max_n", "mu_min", "level_2_pitch_error_mean_deg"}) {
    for (std::size_t c = 0; c < 2; ++c) {
      std::vector<double> values;
      for (std::int64_t r = static_cast<std::int64_t>(c); r < 11; r += 2) values.push_back(metrics_of(r).at(metric));
      const auto& row = table.at(metric + "|" + kModes[c]);
      const double t = values.size() == 6 ? kT975With5 : kT975With4;
      const double half = t * sd_of(values) / std::sqrt(static_cast<double>(values.size()));
      EXPECT_EQ(row.at("n"), std::to_string(values.size())) << metric;
      expect_close(row.at("value"), mean_of(values), metric + " mean");
      if (half > 0) {
        expect_close(row.at("ci_lower"), mean_of(values) - half, metric + " lower");
        expect_close(row.at("ci_upper"), mean_of(values) + half, metric + " upper");
      }
    }
  }
  // A metric that is not stored has no row; one outside the list (altitude_deficit_mean_m) neither.
  EXPECT_EQ(table.count("tension_p99_n|adaptive"), 0u);
  EXPECT_EQ(table.count("altitude_deficit_mean_m|adaptive"), 0u);

  // Paired differences against the first value: 5 pairs (design point 5 has no finished hold run).
  const auto differences = keyed(csv_path_for(out("report.html"), "side-by-side-differences"));
  for (const std::string metric : {"level_1_altitude_deficit_mean_m", "level_3_constrained_deficit_mean_m", "tension_max_n"}) {
    std::vector<double> paired;
    for (std::int64_t d = 0; d < 5; ++d) paired.push_back(metrics_of(2 * d + 1).at(metric) - metrics_of(2 * d).at(metric));
    const auto& row = differences.at(metric + "|hold");
    EXPECT_EQ(row.at("baseline"), "adaptive");
    EXPECT_EQ(row.at("n_pairs"), "5");
    const double half = kT975With4 * sd_of(paired) / std::sqrt(5.0);
    expect_close(row.at("mean_difference"), mean_of(paired), metric + " paired mean");
    expect_close(row.at("ci_lower"), mean_of(paired) - half, metric + " paired lower");
    expect_close(row.at("ci_upper"), mean_of(paired) + half, metric + " paired upper");
  }
  // The deficit difference is 3 + 0.5 d exactly: mean 4 over d = 0..4.
  expect_close(differences.at("level_2_altitude_deficit_mean_m|hold").at("mean_difference"), 4.0, "deficit difference");
}

TEST_F(SideBySide, JobsWithoutEachHaveNoSideBySideSection) {
  std::int64_t id = 0;
  {
    storage::ResultsStore store(database_);
    id = testing::add_job(store, 12, storage::JobKind::kBatch, "sweep", "[job]\nruns = 12\n").id;
  }
  const ReportFiles files = write_job_report(database_, id, out("report.html"));
  const std::string html = read_text(files.html_path);
  EXPECT_EQ(html.find("<section id=\"side-by-side\">"), std::string::npos);
  EXPECT_EQ(html.find("#side-by-side"), std::string::npos);
  EXPECT_FALSE(fs::exists(csv_path_for(out("report.html"), "side-by-side")));
}

}  // namespace
}  // namespace autogyro::reports
