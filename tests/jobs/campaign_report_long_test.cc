// The campaign report page in headless Debian chromium: it loads offline with no console error
// and every figure is in the rendered DOM (the page of a small campaign flown on an analytic
// simulator). A screenshot is kept beside the page when the test fails or AUTOGYRO_KEEP_REPORTS
// is set.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "core/turbulent_wind.h"
#include "reports/campaign_report.h"
#include "jobs/campaign_spec.h"
#include "jobs/tune_campaign.h"
#include "storage/results_store.h"
#include "tests/support/browser.h"

namespace autogyro::jobs {
namespace {

using batch::FlightOutcome;

namespace fs = std::filesystem;

using test_support::BrowserMode;
using test_support::BrowserRun;
using test_support::kChromium;
using test_support::open_in_chromium;
using test_support::occurrences;

FlightOutcome bowl_flight(const core::ClosedLoopScenario& scenario) {
  const core::AdaptiveGains& k = scenario.supervisor.adaptive;
  core::PortableRandom random(scenario.wind.turbulence.seed);
  const double u = random.uniform();
  FlightOutcome flight;
  flight.completed = true;
  flight.metrics["altitude_deficit_mean_m"] = 3 + std::pow((k.k1 + 0.001) / 0.001, 2) + std::pow((k.k3 - 0.03) / 0.01, 2) + 0.8 * u;
  flight.metrics["tension_max_n"] = 1000 + 8000 * k.k3 + 40 * u;
  return flight;
}

TEST(CampaignReportBrowser, ThePageRendersOfflineWithEveryFigure) {
  if (!fs::exists(kChromium)) GTEST_SKIP() << kChromium << " is not installed";
  const fs::path work = fs::temp_directory_path() / ("autogyro-campaign-browser-" + std::to_string(::getpid()));
  fs::remove_all(work);
  fs::create_directories(work);
  const std::string database = (work / "tuning.db").string();
  const CampaignSpec spec = parse_campaign_spec(R"toml([campaign]
name = "browser"
seed = 3
max_evaluations = [20, 8]
stages = [3, 6]
validation_seeds = 8
initial_step = 0.2
[scenario]
name = "never flown"
[[variable]]
key = "k1"
lower = -0.003
upper = 0.001
[[variable]]
key = "k3"
lower = 0.005
upper = 0.05
scale = "log"
[[constraint]]
metric = "tension_max_n"
statistic = "p95"
limit = 1200.0
in_sample_margin = 0.02
)toml",
                                                "browser.toml");
  std::int64_t id = 0;
  {
    storage::ResultsStore store(database);
    optimize::CampaignOptions options;
    options.threads = 2;
    options.simulator = bowl_flight;
    const optimize::CampaignSummary result = run_campaign(spec, store, options);
    ASSERT_EQ(result.status, optimize::CampaignStatus::kCompleted) << result.message;
    id = result.campaign_id;
  }
  const reports::ReportFiles files = reports::write_campaign_report(database, id, (work / "campaign.html").string(), campaign_definition_reader());
  ASSERT_TRUE(files.warnings.empty()) << files.warnings.front();
  EXPECT_EQ(files.figure_count, 4);  // objective, one constraint, variables, validation scatter
  EXPECT_EQ(files.csv_paths.size(), 5u);

  const BrowserRun dom = open_in_chromium(files.html_path, work, BrowserMode::kDom);
  EXPECT_EQ(dom.exit_status, 0) << dom.log;
  EXPECT_NE(dom.output.find("</html>"), std::string::npos) << "no DOM dumped:\n" << dom.log;
  EXPECT_EQ(occurrences(dom.output, "<svg"), static_cast<std::size_t>(files.figure_count)) << "figures missing from the DOM";
  EXPECT_EQ(occurrences(dom.output, "<figure"), static_cast<std::size_t>(files.figure_count));
  EXPECT_NE(dom.output.find("<section id=\"verdict\""), std::string::npos) << "no verdict block";
  EXPECT_LT(dom.output.find("<section id=\"verdict\""), dom.output.find("<section id=\"best\""));
  EXPECT_EQ(dom.log.find("CONSOLE"), std::string::npos) << dom.log;
  EXPECT_EQ(dom.log.find("Uncaught"), std::string::npos) << dom.log;
  EXPECT_EQ(dom.log.find("ERR_"), std::string::npos) << "a resource failed to load:\n" << dom.log;

  const BrowserRun shot = open_in_chromium(files.html_path, work, BrowserMode::kScreenshot);
  EXPECT_EQ(shot.exit_status, 0) << shot.log;
  EXPECT_EQ(shot.log.find("CONSOLE"), std::string::npos) << shot.log;
  const fs::path png = work / "campaign.png";
  ASSERT_TRUE(fs::exists(png)) << shot.log;
  EXPECT_GT(fs::file_size(png), 50000u) << "the screenshot looks empty";

  if (HasFailure() || std::getenv("AUTOGYRO_KEEP_REPORTS") != nullptr) {
    std::printf("campaign page and screenshot kept in %s\n", work.string().c_str());
  } else {
    std::error_code ignored;
    fs::remove_all(work, ignored);
  }
}

}  // namespace
}  // namespace autogyro::jobs
