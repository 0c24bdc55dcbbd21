// `autogyro report` on a tuning campaign: a small campaign flown on a cheap analytic simulator,
// then the page and its CSV tables checked against the database and against what run_campaign()
// returned (the best point, the in-sample and out-of-sample comparison).
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "core/turbulent_wind.h"
#include "reports/campaign_report.h"
#include "reports/report_page.h"
#include "jobs/campaign_spec.h"
#include "jobs/cli.h"
#include "jobs/tune_campaign.h"
#include "storage/results_store.h"

namespace autogyro::jobs {
namespace {

using batch::FlightOutcome;

namespace fs = std::filesystem;

// k1 in [-0.003, 0.001], k2 in [-0.01, 0], k3 in [0.005, 0.05] (log); the deficit is a bowl with
// its minimum at (-0.001, -0.004, 0.03) plus seed noise, the tension grows with k3 and is limited.
const char* const kSpec = R"toml([campaign]
name = "report fake"
seed = 5
algorithm = "LN_COBYLA"
max_evaluations = [18, 8]
stages = [3, 5]
validation_seeds = 7
initial_step = 0.2

[scenario]
name = "never flown"

[[variable]]
key = "k1"
lower = -0.003
upper = 0.001

[[variable]]
key = "k2"
lower = -0.01
upper = 0.0

[[variable]]
key = "k3"
lower = 0.005
upper = 0.05
scale = "log"

[[constraint]]
metric = "tension_max_n"
statistic = "p95"
limit = 1400.0
in_sample_margin = 0.02

[[constraint]]
metric = "failure_rate"
limit = 0.34
)toml";

FlightOutcome bowl_flight(const core::ClosedLoopScenario& scenario) {
  const core::AdaptiveGains& k = scenario.supervisor.adaptive;
  core::PortableRandom random(scenario.wind.turbulence.seed);
  const double u = random.uniform();
  FlightOutcome flight;
  flight.completed = true;
  flight.metrics["altitude_deficit_mean_m"] = 3 + std::pow((k.k1 + 0.001) / 0.001, 2) + std::pow((k.k2 + 0.004) / 0.004, 2) +
                                              std::pow((k.k3 - 0.03) / 0.01, 2) + 0.8 * u;
  flight.metrics["tension_max_n"] = 1000 + 8000 * k.k3 + 40 * u;
  flight.wall_time_s = 1e-3;
  return flight;
}

using CsvRows = std::vector<std::map<std::string, std::string>>;

// A CSV file of plain fields (no quoted commas in the tables read here) as rows by column name.
CsvRows read_csv(const fs::path& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  auto split = [](const std::string& line) {
    std::vector<std::string> cells;
    std::stringstream stream(line);
    std::string cell;
    while (std::getline(stream, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    return cells;
  };
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = split(line);
  CsvRows rows;
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = split(line);
    EXPECT_EQ(cells.size(), header.size()) << line;
    std::map<std::string, std::string> row;
    for (std::size_t k = 0; k < header.size() && k < cells.size(); ++k) row[header[k]] = cells[k];
    rows.push_back(std::move(row));
  }
  return rows;
}

double number(const std::string& cell) { return cell.empty() ? std::nan("") : std::stod(cell); }

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t count = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size())) ++count;
  return count;
}

class CampaignReport : public ::testing::Test {
 protected:
  void SetUp() override {
    directory_ = fs::temp_directory_path() / ("autogyro-campaign-report-" + std::to_string(::getpid()) + "-" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(directory_);
    fs::create_directories(directory_);
    database_ = (directory_ / "tuning.db").string();
  }
  void TearDown() override {
    std::error_code ignored;
    if (!HasFailure()) fs::remove_all(directory_, ignored);
  }

  optimize::CampaignSummary fly(std::int64_t stop_after = -1) {
    storage::ResultsStore store(database_);
    optimize::CampaignOptions options;
    options.threads = 2;
    options.simulator = bowl_flight;
    options.stop_after_new_evaluations = stop_after;
    return run_campaign(spec_, store, options);
  }

  int report(std::int64_t job, const fs::path& page, std::string* err = nullptr, std::vector<std::string> extra = {}) {
    std::ostringstream out, errors;
    std::vector<std::string> arguments = {"report", std::to_string(job), "--db", database_, "--out", page.string()};
    arguments.insert(arguments.end(), extra.begin(), extra.end());
    const int code = run_cli(arguments, out, errors);
    if (err != nullptr) *err = errors.str();
    return code;
  }

  fs::path csv(const fs::path& page, const std::string& table) const {
    return page.parent_path() / (page.stem().string() + "-" + table + ".csv");
  }

  const CampaignSpec spec_ = parse_campaign_spec(kSpec, "report-fake.toml");
  fs::path directory_;
  std::string database_;
};

TEST_F(CampaignReport, TablesMatchTheDatabaseAndTheCampaignResult) {
  const optimize::CampaignSummary result = fly();
  ASSERT_EQ(result.status, optimize::CampaignStatus::kCompleted) << result.message;
  ASSERT_TRUE(result.validated);
  ASSERT_TRUE(result.feasible_found) << result.message;
  const fs::path page = directory_ / "out" / "campaign.html";
  std::string err;
  ASSERT_EQ(report(result.campaign_id, page, &err), 0) << err;

  // Every evaluation, exactly as stored.
  std::vector<storage::CampaignEvaluationRecord> stored;
  {
    storage::ResultsReader reader(database_);
    stored = reader.campaign_evaluations(result.campaign_id, true);
  }
  const CsvRows evaluations = read_csv(csv(page, "evaluations"));
  ASSERT_EQ(evaluations.size(), stored.size());
  for (std::size_t k = 0; k < stored.size(); ++k) {
    const auto& row = evaluations[k];
    EXPECT_EQ(std::stoll(row.at("evaluation_index")), stored[k].evaluation_index);
    EXPECT_EQ(number(row.at("objective")), stored[k].objective) << k;
    EXPECT_EQ(number(row.at("tension_max_n_p95")), stored[k].constraints[0].value) << k;
    EXPECT_EQ(number(row.at("failure_rate")), stored[k].constraints[1].value) << k;
    EXPECT_EQ(row.at("feasible"), stored[k].feasible ? "1" : "0") << k;
    EXPECT_EQ(row.at("status"), stored[k].status);
    EXPECT_EQ(row.at("seed_set"), stored[k].seed_set);
    EXPECT_EQ(std::stoll(row.at("failures")), stored[k].failure_count);
  }
  EXPECT_EQ(evaluations.front().at("stage"), "stage 1");
  EXPECT_EQ(evaluations.back().at("stage"), "validation");

  // The best gains are the campaign's.
  const CsvRows gains = read_csv(csv(page, "best-gains"));
  ASSERT_EQ(gains.size(), 3u);
  const std::vector<double> reference = reference_point(spec_);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(gains[k].at("variable"), spec_.variables[k].name);
    EXPECT_EQ(number(gains[k].at("best")), result.best_in_sample.point[k]) << k;
    EXPECT_EQ(number(gains[k].at("reference")), reference[k]) << k;
    EXPECT_EQ(number(gains[k].at("lower")), spec_.variables[k].lower);
  }

  // In and out of sample: the statistics exactly, the intervals as tune computes them (its own
  // Student t quantile, so to rounding).
  const CsvRows comparison = read_csv(csv(page, "comparison"));
  auto find = [&](const std::string& set, const std::string& quantity) -> const std::map<std::string, std::string>& {
    for (const auto& row : comparison) {
      if (row.at("set") == set && row.at("quantity") == quantity) return row;
    }
    ADD_FAILURE() << "no row " << set << " / " << quantity;
    return comparison.front();
  };
  const auto& in_objective = find("in sample", "mean of altitude_deficit_mean_m");
  EXPECT_EQ(number(in_objective.at("best")), result.best_in_sample.objective);
  EXPECT_EQ(number(in_objective.at("reference")), result.reference_in_sample.objective);
  const auto& in_tension = find("in sample", "tension_max_n p95");
  EXPECT_EQ(number(in_tension.at("best")), result.best_in_sample.constraint_values[0]);
  EXPECT_EQ(number(in_tension.at("limit")), 1400.0 * 0.98);
  EXPECT_EQ(in_tension.at("best_met"), "yes");
  const auto& out_objective = find("out of sample", "mean of altitude_deficit_mean_m");
  EXPECT_EQ(number(out_objective.at("best")), result.best_validation.objective);
  EXPECT_EQ(number(out_objective.at("reference")), result.reference_validation.objective);
  const optimize::ValidationSummary& v = result.validation;
  const auto& out_mean = find("out of sample", "mean altitude_deficit_mean_m");
  // tune's intervals (optimize::student_t_975) and the page's (reports/statistics.h) both take the
  // Student t quantile from core/statistics.h: they agree to rounding.
  auto near = [](double expected) { return 1e-9 * std::max(1.0, std::fabs(expected)); };
  auto near_bound = [](const optimize::ConfidenceInterval& ci) { return 1e-12 * ci.half_width(); };
  EXPECT_NEAR(number(out_mean.at("best")), v.best_objective.mean, near(v.best_objective.mean));
  EXPECT_NEAR(number(out_mean.at("best_ci_lower")), v.best_objective.lower, near_bound(v.best_objective));
  EXPECT_NEAR(number(out_mean.at("best_ci_upper")), v.best_objective.upper, near_bound(v.best_objective));
  EXPECT_NEAR(number(out_mean.at("reference_ci_lower")), v.reference_objective.lower, near_bound(v.reference_objective));
  EXPECT_NEAR(number(out_mean.at("difference")), v.difference.mean, near(v.difference.mean));
  EXPECT_NEAR(number(out_mean.at("difference_ci_lower")), v.difference.lower, near_bound(v.difference));
  EXPECT_NEAR(number(out_mean.at("difference_ci_upper")), v.difference.upper, near_bound(v.difference));
  EXPECT_LT(number(out_mean.at("difference_ci_upper")), 0.0);  // the best gains are better out of sample
  const auto& out_tension_mean = find("out of sample", "mean tension_max_n");
  EXPECT_NEAR(number(out_tension_mean.at("best_ci_upper")), v.best_constraint_means[0].upper, near_bound(v.best_constraint_means[0]));
  EXPECT_EQ(number(find("out of sample", "tension_max_n p95").at("limit")), 1400.0);

  // The per-seed validation samples of the figure.
  const CsvRows samples = read_csv(csv(page, "validation-samples"));
  ASSERT_EQ(samples.size(), 7u);
  double sum = 0, squares = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    EXPECT_EQ(number(samples[i].at("best")), result.best_validation.objective_samples[i]);
    EXPECT_EQ(number(samples[i].at("reference")), result.reference_validation.objective_samples[i]);
    EXPECT_EQ(std::stoull(samples[i].at("seed")), result.best_validation.seeds[i]);
    sum += number(samples[i].at("best"));
  }
  const double mean = sum / 7;
  for (const auto& row : samples) squares += std::pow(number(row.at("best")) - mean, 2);
  // The page's interval by hand: mean +- t_{0.975, 6} s / sqrt(7), t_{0.975, 6} = 2.446911851.
  const double half_width = 2.446911851 * std::sqrt(squares / 6) / std::sqrt(7.0);
  EXPECT_NEAR(number(out_mean.at("best_ci_upper")), mean + half_width, 1e-8);
  EXPECT_NEAR(number(out_mean.at("best_ci_lower")), mean - half_width, 1e-8);

  // The page opens with its answer: the verdict block, ahead of every section, with the paired
  // out-of-sample difference of the validation samples (recomputed above) and the constraints.
  const std::string html = read_text(page);
  const std::size_t verdict = html.find("<section id=\"verdict\" class=\"verdict-block pass\"");
  ASSERT_NE(verdict, std::string::npos) << "better out of sample, significantly, constraints met: pass";
  const std::string block = html.substr(verdict, html.find("</section>", verdict) - verdict);
  for (const char* section : {"best", "progress", "evaluations", "provenance"}) {
    EXPECT_LT(verdict, html.find(std::string("<section id=\"") + section + "\">")) << section;
  }
  EXPECT_LT(html.find("<section id=\"evaluations\">"), html.find("<section id=\"provenance\">"));  // provenance last
  EXPECT_NE(block.find("Best gains out of sample: significantly better than the seed paper gains"), std::string::npos) << block;
  EXPECT_NE(block.find(fmt::format("n = {}", result.best_validation.seeds.size())), std::string::npos) << block;
  EXPECT_NE(block.find("constraints met out of sample"), std::string::npos) << block;
  EXPECT_NE(block.find(reports::page::display(v.difference.mean)), std::string::npos) << block;
  // In sample the tension is judged against the limit less its margin, said so.
  EXPECT_NE(block.find("&le; 1372 N (the limit 1400 less the 2 % in-sample margin)"), std::string::npos) << block;
  // Gains in shortest round-trip form (the reference k1 = -0.0003 exactly).
  EXPECT_NE(block.find("seed paper -0.0003)"), std::string::npos) << block;
  EXPECT_EQ(html.find("-0.00029999999999999992"), std::string::npos);
  // Units on the axes.
  EXPECT_NE(html.find("mean of altitude_deficit_mean_m [m]"), std::string::npos);
  EXPECT_NE(html.find("tension_max_n p95 [N]"), std::string::npos);

  // The page: every section, and figures: objective, two constraints, variables, the scatter.
  for (const char* section : {"provenance", "progress", "best", "evaluations"}) {
    EXPECT_NE(html.find(std::string("<section id=\"") + section + "\">"), std::string::npos) << section;
  }
  EXPECT_EQ(count_of(html, "<svg"), 5u);
  EXPECT_EQ(html.find("could not be drawn"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_NE(html.find("provenance.git_commit"), std::string::npos);
  EXPECT_NE(html.find("best feasible so far"), std::string::npos);
}

// Failed evaluations carry stand-in values (every flight of the reference gains fails here: the
// objective is the failure value 1000 m, the P95 tension 10 x 1400 N): they are drawn as
// off-scale markers, and the axes are set by the real points and the limits, not stretched to the
// stand-ins.
TEST_F(CampaignReport, StandInValuesAreDrawnOffScaleNotAtTheirValue) {
  optimize::CampaignSummary result;
  {
    storage::ResultsStore store(database_);
    optimize::CampaignOptions options;
    options.threads = 2;
    options.simulator = [](const core::ClosedLoopScenario& scenario) {
      if (scenario.supervisor.adaptive.k1 == -0.0003) throw std::runtime_error("blow-up at the reference gains");
      return bowl_flight(scenario);
    };
    result = run_campaign(spec_, store, options);
  }
  ASSERT_EQ(result.status, optimize::CampaignStatus::kCompleted) << result.message;
  ASSERT_EQ(result.reference_validation.objective, 1000.0);
  ASSERT_EQ(result.reference_validation.constraint_values[0], 14000.0);
  const fs::path page = directory_ / "stand-ins.html";
  std::string err;
  ASSERT_EQ(report(result.campaign_id, page, &err), 0) << err;
  const std::string html = read_text(page);
  auto figure = [&](const std::string& id) {
    const std::size_t begin = html.find("id=\"figure-" + id + "\"");
    EXPECT_NE(begin, std::string::npos) << id;
    return begin == std::string::npos ? std::string() : html.substr(begin, html.find("</figure>", begin) - begin);
  };
  const std::string objective = figure("objective");
  EXPECT_NE(objective.find("off scale: invalid point or failure stand-in ("), std::string::npos);
  EXPECT_EQ(objective.find(">1000<"), std::string::npos) << "the axis reaches the stand-in";
  EXPECT_EQ(objective.find(">1000</tspan>"), std::string::npos) << "the axis reaches the stand-in";
  const std::string tension = figure("constraint-tension_max_n_p95");
  EXPECT_NE(tension.find("off scale: invalid point or failure stand-in ("), std::string::npos);
  EXPECT_NE(tension.find("limit 1400 N"), std::string::npos);
  EXPECT_NE(tension.find("in-sample limit 1372 N (2 % margin)"), std::string::npos);
  for (const char* tick : {">14000<", ">12000<", ">10000<", ">14000</tspan>", ">12000</tspan>", ">10000</tspan>"}) {
    EXPECT_EQ(tension.find(tick), std::string::npos) << tick;
  }
  // The verdict: best significantly better than a reference whose every flight failed.
  EXPECT_NE(html.find("Constraints, seed paper gains, out of sample</b>: <code>tension_max_n p95</code> = 14000 N &le; 1400 N <b>NOT MET</b>"),
            std::string::npos);
}

TEST_F(CampaignReport, AnInterruptedCampaignShowsWhatIsStored) {
  const optimize::CampaignSummary result = fly(6);
  ASSERT_EQ(result.status, optimize::CampaignStatus::kInterrupted);
  const fs::path page = directory_ / "interrupted.html";
  std::string err;
  ASSERT_EQ(report(result.campaign_id, page, &err), 0) << err;
  EXPECT_EQ(read_csv(csv(page, "evaluations")).size(), 6u);
  const std::string html = read_text(page);
  EXPECT_NE(html.find("has not finished"), std::string::npos);
  EXPECT_NE(html.find("not evaluated yet"), std::string::npos);
  EXPECT_FALSE(fs::exists(csv(page, "validation-samples")));
}

TEST_F(CampaignReport, RunOptionIsRefusedForACampaign) {
  const optimize::CampaignSummary result = fly(2);
  const fs::path page = directory_ / "run.html";
  std::string err;
  EXPECT_EQ(report(result.campaign_id, page, &err, {"--run", "0"}), 2);
  EXPECT_NE(err.find("is a tuning campaign"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(page));
}

}  // namespace
}  // namespace autogyro::jobs
