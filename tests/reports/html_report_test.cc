// The HTML report of a job, built from small databases written through storage::ResultsStore
// (tests/reports/report_test_database.h): sections, figures, escaping, and CSV numbers equal to
// statistics recomputed here from the metrics that were stored.
#include "reports/html_report.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "reports/report_page.h"
#include "storage/database.h"
#include "tests/reports/report_test_database.h"

namespace autogyro::reports {
namespace {

namespace fs = std::filesystem;
using testing::count_of;
using testing::parse_csv;
using testing::read_text;
using testing::StoredJob;

constexpr double kT975With11 = 2.2009851600916384;  // t_{0.975, 11}
constexpr double kT975With9 = 2.262157162798205;    // t_{0.975, 9}
constexpr double kZ975 = 1.959963984540054;

class ReportHtml : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ = fs::temp_directory_path() /
                 ("autogyro-report-test-" + std::to_string(::getpid()) + "-" +
                  ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(directory_);
    fs::create_directories(directory_);
    database_ = (directory_ / "results.db").string();
  }
  void TearDown() override {
    std::error_code ignored;
    if (!HasFailure()) fs::remove_all(directory_, ignored);
  }

  StoredJob make_job(std::int64_t runs, storage::JobKind kind = storage::JobKind::kBatch,
                     const std::string& name = "turbulence sweep",
                     const std::string& spec = "[job]\nname = \"turbulence sweep\"\nruns = 12\n") {
    storage::ResultsStore store(database_);
    return testing::add_job(store, runs, kind, name, spec);
  }

  std::string out(const std::string& name) const { return (directory_ / name).string(); }

  // The CSV as a map metric (first column) -> column name -> text.
  static std::map<std::string, std::map<std::string, std::string>> keyed_csv(const std::string& path) {
    const auto rows = parse_csv(read_text(path));
    std::map<std::string, std::map<std::string, std::string>> table;
    if (rows.empty()) return table;
    for (std::size_t r = 1; r < rows.size(); ++r) {
      for (std::size_t c = 0; c < rows[0].size() && c < rows[r].size(); ++c) table[rows[r][0]][rows[0][c]] = rows[r][c];
    }
    return table;
  }

  fs::path directory_;
  std::string database_;
};

// Independent re-implementations of what the report must compute.
double type7(std::vector<double> values, double p) {
  std::sort(values.begin(), values.end());
  const double h = (static_cast<double>(values.size()) - 1) * p;
  const auto below = static_cast<std::size_t>(h);
  const std::size_t above = std::min(below + 1, values.size() - 1);
  return values[below] + (h - static_cast<double>(below)) * (values[above] - values[below]);
}

std::vector<double> finite_values(const StoredJob& job, const std::string& metric) {
  std::vector<double> values;
  for (const auto& [run, metrics] : job.metrics) {
    const double value = metrics.at(metric);
    if (std::isfinite(value)) values.push_back(value);
  }
  return values;
}

double number(const std::string& text) {
  EXPECT_FALSE(text.empty());
  return std::stod(text);
}

void expect_close(double actual, double expected, const std::string& what) {
  EXPECT_NEAR(actual, expected, 1e-12 * std::max(1.0, std::fabs(expected))) << what;
}

TEST_F(ReportHtml, BatchPageHasEverySectionAndFigure) {
  const StoredJob job = make_job(12);
  const ReportFiles files = write_job_report(database_, job.id, out("report.html"));
  EXPECT_EQ(files.html_path, out("report.html"));
  EXPECT_TRUE(files.warnings.empty()) << files.warnings.front();
  const std::string html = read_text(files.html_path);
  for (const char* id : {"laws", "provenance", "kpi", "further-metrics", "failures", "inputs", "distributions", "sensitivity", "levels",
                         "worst-runs", "bands", "runs"}) {
    EXPECT_NE(html.find("<section id=\"" + std::string(id) + "\">"), std::string::npos) << id;
  }
  EXPECT_EQ(html.find("<section id=\"run\">"), std::string::npos);
  // The answer first, provenance last.
  const std::size_t verdict = html.find("<section id=\"verdict\" class=\"verdict-block fail\">");
  ASSERT_NE(verdict, std::string::npos);
  EXPECT_LT(verdict, html.find("<section id=\"kpi\">"));
  EXPECT_GT(html.find("<section id=\"provenance\">"), html.find("<section id=\"runs\">"));
  // 6 distributions (3 metrics) + 3 bands + the tornado chart + 4 scatter plots.
  EXPECT_EQ(files.figure_count, 14);
  EXPECT_EQ(count_of(html, "<svg"), 14u);
  EXPECT_EQ(count_of(html, "</svg>"), 14u);
  EXPECT_EQ(count_of(html, "<figure"), 14u);
  for (const char* id : {"figure-band-altitude", "figure-band-pitch", "figure-band-tension", "figure-tornado"}) {
    EXPECT_NE(html.find(id), std::string::npos) << id;
  }
  // Limits and truths drawn: the tension limit, the true beta|zmax and z_max.
  for (const char* text : {"limit 1500 N", "true beta|zmax (P50 over runs)", "constrained beta_c (P50 over runs)",
                           "true maximum z_max (P50 over runs)", "12 runs: 12 finished (10 done, 2 failed)"}) {
    EXPECT_NE(html.find(text), std::string::npos) << text;
  }
  // Self-contained: no script, no external resource, ids unique across the inlined SVGs.
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<link"), std::string::npos);
  EXPECT_EQ(html.find(" src="), std::string::npos);
  EXPECT_EQ(html.find("@import"), std::string::npos);
  EXPECT_EQ(html.find("id='gpPt0'"), std::string::npos);
  EXPECT_EQ(count_of(html, "id='f0-gpPt0'"), 1u);
  // Provenance fields, spec, hash and units on axes.
  for (const char* text : {"provenance.git_commit", "0123abcd4567", "provenance.versions.SUNDIALS", "6.4.1", "test-host",
                           "0f3c9a7d5e2b8c41", "20250601", "wall_time.total_s", "<pre class=\"spec\">[job]", "maximum tether tension [N]",
                           "fraction of runs >= x", "Spearman rank correlation rho", "wind.turbulence.intensity"}) {
    EXPECT_NE(html.find(text), std::string::npos) << text;
  }
  // The constant parameter is listed as an input but not correlated.
  EXPECT_NE(html.find("model.tether_length_m"), std::string::npos);
  EXPECT_EQ(html.find("against model.tether_length_m"), std::string::npos);
  // Every CSV is where the page says and starts with its header.
  for (const char* table : {"provenance", "kpi", "further-metrics", "failures", "failure-reasons", "inputs", "sensitivity", "levels",
                            "worst-runs", "runs"}) {
    const std::string path = csv_path_for(out("report.html"), table);
    EXPECT_NE(std::find(files.csv_paths.begin(), files.csv_paths.end(), path), files.csv_paths.end()) << table;
    EXPECT_TRUE(fs::exists(path)) << path;
    EXPECT_NE(html.find("href=\"report-" + std::string(table) + ".csv\""), std::string::npos) << table;
  }
}

TEST_F(ReportHtml, KpiCsvEqualsStatisticsOfTheStoredMetrics) {
  const StoredJob job = make_job(12);
  write_job_report(database_, job.id, out("report.html"));
  const auto kpi = keyed_csv(csv_path_for(out("report.html"), "kpi"));
  const char* const metrics[] = {"settled_deficit_mean_m", "settled_constrained_deficit_mean_m", "e_zmax_rms_m", "altitude_deficit_mean_m", "pitch_tracking_rms_deg", "tension_max_n",
                                 "tension_p99_n", "time_above_tension_limit_s", "brake_saturation_fraction", "mu_min",
                                 "mu_max", "energy_harvested_j", "solver_rhs_evaluations", "solver_steps"};
  ASSERT_EQ(kpi.size(), std::size(metrics));
  for (const char* metric : metrics) {
    SCOPED_TRACE(metric);
    ASSERT_TRUE(kpi.count(metric));
    const auto& row = kpi.at(metric);
    std::vector<double> values = finite_values(job, metric);
    const double n = static_cast<double>(values.size());
    double sum = 0;
    for (double v : values) sum += v;
    const double mean = sum / n;
    double squares = 0;
    for (double v : values) squares += (v - mean) * (v - mean);
    const double sd = std::sqrt(squares / (n - 1));
    EXPECT_EQ(row.at("n"), std::to_string(values.size()));
    EXPECT_EQ(row.at("missing"), std::to_string(12 - values.size()));
    expect_close(number(row.at("mean")), mean, "mean");
    expect_close(number(row.at("sd")), sd, "sd");
    expect_close(number(row.at("min")), *std::min_element(values.begin(), values.end()), "min");
    expect_close(number(row.at("max")), *std::max_element(values.begin(), values.end()), "max");
    expect_close(number(row.at("p5")), type7(values, 0.05), "p5");
    expect_close(number(row.at("p50")), type7(values, 0.5), "p50");
    expect_close(number(row.at("p95")), type7(values, 0.95), "p95");
    expect_close(number(row.at("p99")), type7(values, 0.99), "p99");
    const double t = values.size() == 12 ? kT975With11 : kT975With9;
    EXPECT_NEAR(number(row.at("mean_ci_lower")), mean - t * sd / std::sqrt(n), 1e-9 * std::max(1.0, std::fabs(mean)));
    EXPECT_NEAR(number(row.at("mean_ci_upper")), mean + t * sd / std::sqrt(n), 1e-9 * std::max(1.0, std::fabs(mean)));
    // Order-statistic interval of the median: ranks (3, 10) of 12, (2, 9) of 10 (binomial tables).
    std::sort(values.begin(), values.end());
    if (values.size() == 12) {
      EXPECT_EQ(number(row.at("p50_ci_lower")), values[2]);
      EXPECT_EQ(number(row.at("p50_ci_upper")), values[9]);
      // P95 from 12 runs: lower rank 10, no finite upper bound.
      EXPECT_EQ(number(row.at("p95_ci_lower")), values[9]);
      EXPECT_EQ(row.at("p95_ci_upper"), "inf");
    } else {
      ASSERT_EQ(values.size(), 10u);  // e_zmax_rms_m: NULL for the two failed runs
      EXPECT_EQ(number(row.at("p50_ci_lower")), values[1]);
      EXPECT_EQ(number(row.at("p50_ci_upper")), values[8]);
    }
    EXPECT_EQ(row.at("confidence"), "0.95");  // shortest round-trip digits (reports/csv.h)
  }
  // The further metrics table has the rest, and no flags or level metrics.
  const auto further = keyed_csv(csv_path_for(out("report.html"), "further-metrics"));
  ASSERT_TRUE(further.count("altitude_final_m"));
  expect_close(number(further.at("altitude_final_m").at("mean")), 605.5, "altitude_final_m mean");
  EXPECT_FALSE(further.count("failed_ground_strike"));
  EXPECT_FALSE(further.count("level_1_altitude_mean_m"));
}

TEST_F(ReportHtml, FailureRatesHaveWilsonIntervals) {
  const StoredJob job = make_job(12);
  write_job_report(database_, job.id, out("report.html"));
  const auto failures = keyed_csv(csv_path_for(out("report.html"), "failures"));
  auto wilson = [](double k, double n) {
    const double p = k / n, z2 = kZ975 * kZ975, d = 1 + z2 / n;
    const double centre = (p + z2 / (2 * n)) / d, half = kZ975 / d * std::sqrt(p * (1 - p) / n + z2 / (4 * n * n));
    return std::make_pair(std::max(0.0, centre - half), std::min(1.0, centre + half));
  };
  std::int64_t above = 0;
  for (const auto& [run, metrics] : job.metrics) above += metrics.at("time_above_tension_limit_s") > 0;
  const std::map<std::string, std::int64_t> expected = {
      {"run_failed", 2}, {"failed_ground_strike", 1}, {"failed_mu_out_of_range", 1}, {"failed_solver", 0},
      {"tension_above_limit", above}};
  for (const auto& [event, count] : expected) {
    SCOPED_TRACE(event);
    ASSERT_TRUE(failures.count(event));
    const auto& row = failures.at(event);
    EXPECT_EQ(row.at("count"), std::to_string(count));
    EXPECT_EQ(row.at("trials"), "12");
    const auto [low, high] = wilson(static_cast<double>(count), 12.0);
    EXPECT_NEAR(number(row.at("rate")), count / 12.0, 1e-15);
    EXPECT_NEAR(number(row.at("wilson_lower")), low, 1e-12);
    EXPECT_NEAR(number(row.at("wilson_upper")), high, 1e-12);
  }
  const auto reasons = keyed_csv(csv_path_for(out("report.html"), "failure-reasons"));
  ASSERT_TRUE(reasons.count("ground strike at t = 1234.5 s"));
  EXPECT_EQ(reasons.at("ground strike at t = 1234.5 s").at("runs"), "5");
}

TEST_F(ReportHtml, WorstRunsCarryTheCommandThatReplaysThem) {
  const StoredJob job = make_job(12);
  write_job_report(database_, job.id, out("report.html"));
  const auto rows = parse_csv(read_text(csv_path_for(out("report.html"), "worst-runs")));
  ASSERT_EQ(rows.size(), 1u + 5u + 5u);
  ASSERT_EQ(rows[0], (std::vector<std::string>{"criterion", "rank", "run_index", "seed", "value", "status", "failure_reason",
                                               "parameters_json", "replay_command"}));
  for (const std::string criterion : {"altitude_deficit_mean_m", "tension_max_n"}) {
    std::vector<std::pair<double, std::int64_t>> ranked;
    for (const auto& [run, metrics] : job.metrics) ranked.emplace_back(metrics.at(criterion), run);
    std::stable_sort(ranked.begin(), ranked.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    std::size_t rank = 0;
    for (const auto& row : rows) {
      if (row[0] != criterion) continue;
      SCOPED_TRACE(criterion + " rank " + row[1]);
      EXPECT_EQ(row[1], std::to_string(rank + 1));
      EXPECT_EQ(row[2], std::to_string(ranked[rank].second));
      EXPECT_EQ(row[3], std::to_string(job.seeds.at(ranked[rank].second)));
      EXPECT_EQ(number(row[4]), ranked[rank].first);
      EXPECT_EQ(row[8], "autogyro replay " + std::to_string(job.id) + " " + row[2] + " --db " + database_ + " --out replay-" +
                            std::to_string(job.id) + "-" + row[2]);
      ++rank;
    }
    EXPECT_EQ(rank, 5u);
  }
  // The worst altitude-deficit run is a failed one (+25 m): its status and reason are shown.
  EXPECT_EQ(rows[1][5], "failed");
  const std::string html = read_text(out("report.html"));
  EXPECT_NE(html.find("autogyro replay " + std::to_string(job.id) + " " + rows[1][2] + " --db"), std::string::npos);
}

TEST_F(ReportHtml, LevelsInputsAndSensitivityTables) {
  const StoredJob job = make_job(12);
  write_job_report(database_, job.id, out("report.html"));
  const auto rows = parse_csv(read_text(csv_path_for(out("report.html"), "levels")));
  ASSERT_FALSE(rows.empty());
  int matched = 0;
  for (const auto& row : rows) {
    if (row[0] == "2" && row[2] == "altitude_mean_m") {
      expect_close(number(row[1]), 10.0, "level 2 wind");
      const std::vector<double> values = finite_values(job, "level_2_altitude_mean_m");
      double sum = 0;
      for (double v : values) sum += v;
      expect_close(number(row[5]), sum / static_cast<double>(values.size()), "level 2 mean altitude");
      expect_close(number(row[8]), type7(values, 0.5), "level 2 median altitude");
      ++matched;
    }
  }
  EXPECT_EQ(matched, 1);
  const auto inputs = keyed_csv(csv_path_for(out("report.html"), "inputs"));
  ASSERT_EQ(inputs.size(), 3u);
  EXPECT_EQ(inputs.at("model.tether_length_m").at("distinct_values"), "1");
  expect_close(number(inputs.at("wind.turbulence.intensity").at("max")), 0.05 + 0.11, "max intensity");
  // Sensitivity: one row per (varied parameter, KPI), rho recomputed from ranks here.
  const auto sensitivity = parse_csv(read_text(csv_path_for(out("report.html"), "sensitivity")));
  EXPECT_EQ(sensitivity.size(), 1u + 2u * 11u);
  for (const auto& row : sensitivity) {
    if (row[0] != "wind.turbulence.intensity" || row[1] != "tension_max_n") continue;
    // tension_max_n = 1250 + 2000 I + 15 (i mod 4): strongly increasing in I.
    EXPECT_GT(number(row[3]), 0.9);
    EXPECT_EQ(row[2], "12");
    EXPECT_EQ(row[5], "Edgeworth");  // 12 untied pairs
  }
}

// The verdict block's numbers, recomputed from the metrics that were stored.
TEST_F(ReportHtml, BatchVerdictAnswersWithTheStoredNumbers) {
  const StoredJob job = make_job(12);
  const std::string html = read_text(write_job_report(database_, job.id, out("report.html")).html_path);
  const std::size_t begin = html.find("<section id=\"verdict\"");
  ASSERT_NE(begin, std::string::npos);
  const std::string block = html.substr(begin, html.find("</section>", begin) - begin);
  std::int64_t above = 0;
  double time_above = 0;
  for (const auto& [run, metrics] : job.metrics) {
    above += metrics.at("time_above_tension_limit_s") > 0;
    time_above += metrics.at("time_above_tension_limit_s");
  }
  ASSERT_GT(above, 0);
  for (const std::string& text :
       {std::string("2 of 12 failed; ") + std::to_string(above) + " of 12 flights above the 1500 N tether limit for " +
            page::display(time_above / 12.0) + " s on average.",
        std::string("Failed flights: 2 of 12</b> finished (rate 0.1667"), std::string("ground strike at t = 1234.5 s (1 run)"),
        std::string("mu outside [0.1, 0.5] for 45 s (1 run)"),
        "Tether tension limit 1500 N: " + std::to_string(above) + " of 12 flights above it",
        std::string("Law <code>adaptive</code></b> (12 runs)")}) {
    EXPECT_NE(block.find(text), std::string::npos) << text << "\n" << block;
  }
  // Per level: the true and constrained maxima beside the flown pitch, deficits with t intervals.
  const auto rows = parse_csv(read_text(csv_path_for(out("report.html"), "verdict-levels")));
  ASSERT_EQ(rows.size(), 1u + 3u);
  const auto& header = rows[0];
  auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  for (int level = 1; level <= 3; ++level) {
    SCOPED_TRACE(level);
    const auto& row = rows[static_cast<std::size_t>(level)];
    const std::string prefix = "level_" + std::to_string(level) + "_";
    EXPECT_EQ(row[column("mode")], "adaptive");
    EXPECT_EQ(row[column("runs")], "12");
    const std::vector<double> deficit = finite_values(job, prefix + "altitude_deficit_mean_m");
    double sum = 0;
    for (double v : deficit) sum += v;
    const double mean = sum / 12.0;
    double squares = 0;
    for (double v : deficit) squares += (v - mean) * (v - mean);
    const double half = kT975With11 * std::sqrt(squares / 11.0) / std::sqrt(12.0);
    expect_close(number(row[column("altitude_deficit_mean_m")]), mean, "deficit");
    EXPECT_NEAR(number(row[column("altitude_deficit_ci_lower")]), mean - half, 1e-9);
    EXPECT_NEAR(number(row[column("altitude_deficit_ci_upper")]), mean + half, 1e-9);
    expect_close(number(row[column("beta_max_deg")]), job.metrics.at(0).at(prefix + "beta_max_deg"), "beta_max");
    expect_close(number(row[column("z_max_m")]), job.metrics.at(0).at(prefix + "z_max_m"), "z_max");
    const std::vector<double> constrained = finite_values(job, prefix + "constrained_deficit_mean_m");
    double constrained_sum = 0;
    for (double v : constrained) constrained_sum += v;
    expect_close(number(row[column("constrained_deficit_mean_m")]), constrained_sum / 12.0, "constrained deficit");
  }
}

TEST_F(ReportHtml, LimitsComeFromTheSpec) {
  const StoredJob job = make_job(12, storage::JobKind::kBatch, "sweep",
                                 "[job]\nruns = 12\n[scenario]\nduration_s = 2400.0\n[scenario.metrics]\n"
                                 "tension_limit_n = 1300.0\nmu_min = 0.12\n");
  const std::string html = read_text(write_job_report(database_, job.id, out("report.html")).html_path);
  EXPECT_NE(html.find("Tether tension limit 1300 N"), std::string::npos);
  EXPECT_NE(html.find("limit 1300 N"), std::string::npos);
  EXPECT_NE(html.find("Advance ratio mu &ge; 0.1200"), std::string::npos);
  EXPECT_EQ(html.find("limit 1500 N"), std::string::npos);
}

TEST_F(ReportHtml, SingleRunPageHasTheSeedFigureSet) {
  const StoredJob job = make_job(1, storage::JobKind::kSimulation, "seed flight", "[scenario]\nduration_s = 2400\n");
  const ReportFiles files = write_job_report(database_, job.id, out("flight.html"));
  const std::string html = read_text(files.html_path);
  for (const char* id : {"provenance", "run"}) EXPECT_NE(html.find("<section id=\"" + std::string(id) + "\">"), std::string::npos) << id;
  EXPECT_EQ(html.find("<section id=\"kpi\">"), std::string::npos);
  // 13 of the seed's figure set + the advance ratio against its validity range.
  EXPECT_EQ(files.figure_count, 14);
  EXPECT_EQ(count_of(html, "<svg"), 14u);
  for (const char* text : {"seed Fig. 6(a)", "seed Fig. 6(b)", "seed Fig. 6(c)", "seed Fig. 6(d)", "seed Fig. 6(e)",
                           "seed Fig. 6(f)", "seed Fig. 6(g-i)", "seed Fig. 7(a)", "seed Fig. 7(b)", "seed Fig. 7(c)",
                           "seed Fig. 7(d)", "true maximum (beta|zmax, z_max) per level", "pitch beta [deg]",
                           "braking torque [N m]", "time [s]", "true beta|zmax", "limit 1500 N", "advance ratio mu_1 [-]",
                           "validity range 0.1000 &lt; mu &lt; 0.5000", "1 run: 1 finished (1 done, 0 failed)"}) {
    EXPECT_NE(html.find(text), std::string::npos) << text;
  }
  // Its verdict: run 0 stays below the limit and did not fail; per-level numbers are run 0's.
  const std::size_t verdict = html.find("<section id=\"verdict\" class=\"verdict-block pass\">");
  ASSERT_NE(verdict, std::string::npos);
  EXPECT_LT(verdict, html.find("<section id=\"run\">"));
  EXPECT_NE(html.find("Run 0: finished within the 1500 N tether limit."), std::string::npos);
  const auto levels = parse_csv(read_text(csv_path_for(out("flight.html"), "verdict-levels")));
  ASSERT_EQ(levels.size(), 4u);
  EXPECT_EQ(number(levels[2][9]), job.metrics.at(0).at("level_2_altitude_deficit_mean_m"));
  EXPECT_EQ(number(levels[2][4]), job.metrics.at(0).at("level_2_beta_max_deg"));
  EXPECT_EQ(number(levels[2][12]), job.metrics.at(0).at("level_2_constrained_deficit_mean_m"));
  // The run's metrics as stored.
  const auto metrics = keyed_csv(csv_path_for(out("flight.html"), "metrics"));
  for (const auto& [name, value] : job.metrics.at(0)) {
    SCOPED_TRACE(name);
    ASSERT_TRUE(metrics.count(name));
    if (std::isfinite(value)) EXPECT_EQ(number(metrics.at(name).at("value")), value);
    else EXPECT_EQ(metrics.at(name).at("value"), "");
  }
  const auto solver = keyed_csv(csv_path_for(out("flight.html"), "solver"));
  EXPECT_EQ(solver.at("steps").at("value"), "9000");
}

TEST_F(ReportHtml, ARunOfABatchCanBeShownWithItsFigureSet) {
  const StoredJob job = make_job(12);
  ReportOptions options;
  options.run_index = 3;
  const ReportFiles files = write_job_report(database_, job.id, out("report.html"), options);
  const std::string html = read_text(files.html_path);
  EXPECT_NE(html.find("<section id=\"run\">"), std::string::npos);
  EXPECT_NE(html.find("<section id=\"kpi\">"), std::string::npos);
  EXPECT_EQ(count_of(html, "<svg"), 14u + 14u);
  options.run_index = 12;
  EXPECT_THROW(write_job_report(database_, job.id, out("other.html"), options), ReportError);
}

TEST_F(ReportHtml, EveryTextIsEscaped) {
  const std::string spec = "[job]\nname = \"</pre><script>alert(\"x\")</script>\"\n# a < b && c > d\n";
  const StoredJob job = make_job(12, storage::JobKind::kBatch, "<b>bold</b> & 'quoted'", spec);
  const std::string html = read_text(write_job_report(database_, job.id, out("report.html")).html_path);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(html.find("<b>bold"), std::string::npos);
  EXPECT_NE(html.find("&lt;/pre&gt;&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt;"), std::string::npos);
  EXPECT_NE(html.find("# a &lt; b &amp;&amp; c &gt; d"), std::string::npos);
  EXPECT_NE(html.find("<title>Job " + std::to_string(job.id) + ": &lt;b&gt;bold&lt;/b&gt; &amp; &#39;quoted&#39;"), std::string::npos);
  EXPECT_EQ(html_escape("<a href=\"x\">'&'</a>"), "&lt;a href=&quot;x&quot;&gt;&#39;&amp;&#39;&lt;/a&gt;");
  // The CSV keeps the text as it is, quoted per RFC 4180.
  const auto provenance = keyed_csv(csv_path_for(out("report.html"), "provenance"));
  EXPECT_EQ(provenance.at("job.name").at("value"), "<b>bold</b> & 'quoted'");
}

TEST_F(ReportHtml, CampaignJobsGetANoticeInsteadOfStatistics) {
  const StoredJob job = make_job(4, storage::JobKind::kCampaign, "gain tuning", "[campaign]\n");
  const std::string html = read_text(write_job_report(database_, job.id, out("campaign.html")).html_path);
  EXPECT_NE(html.find("<section id=\"campaign\">"), std::string::npos);
  EXPECT_NE(html.find("This is a tuning campaign: its page"), std::string::npos);  // written by reports/campaign_report.h
  EXPECT_NE(html.find("<section id=\"provenance\">"), std::string::npos);
  EXPECT_EQ(count_of(html, "<svg"), 0u);
}

TEST_F(ReportHtml, UnknownJobsAndBadDatabasesAreClearErrors) {
  const StoredJob job = make_job(2);
  try {
    write_job_report(database_, job.id + 41, out("x.html"));
    FAIL() << "no error for an unknown job";
  } catch (const ReportError& error) {
    EXPECT_NE(std::string(error.what()).find("job " + std::to_string(job.id + 41) + " is not in"), std::string::npos) << error.what();
  }
  EXPECT_THROW(write_job_report(out("missing.db"), 1, out("x.html")), ReportError);
  const std::string text_file = out("not-a-database.db");
  std::ofstream(text_file) << "this is not an SQLite file, just text that is long enough to be read as a header....\n";
  EXPECT_THROW(write_job_report(text_file, 1, out("x.html")), storage::StorageError);
  EXPECT_FALSE(fs::exists(out("x.html")));
  ReportOptions bad;
  bad.confidence = 1.0;
  EXPECT_THROW(write_job_report(database_, job.id, out("x.html"), bad), std::invalid_argument);
}

TEST_F(ReportHtml, ASixteenRunReportTakesLessThanAFewSeconds) {
  const StoredJob job = make_job(16);
  const auto start = std::chrono::steady_clock::now();
  const ReportFiles files = write_job_report(database_, job.id, out("report.html"));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  RecordProperty("report_seconds_16_runs", std::to_string(seconds));
  std::printf("16-run report: %.3f s, %d figures, %zu CSV files, %zu bytes of HTML\n", seconds, files.figure_count,
              files.csv_paths.size(), static_cast<std::size_t>(fs::file_size(files.html_path)));
  EXPECT_EQ(files.figure_count, 14);
  EXPECT_LT(seconds, 20.0);
}

}  // namespace
}  // namespace autogyro::reports
