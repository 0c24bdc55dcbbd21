// The two-job comparison page in headless Debian chromium: it loads offline with no console
// error, the verdict block opens it and every figure is in the rendered DOM. The page and a
// screenshot are kept when the test fails or AUTOGYRO_KEEP_REPORTS is set.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "reports/job_comparison.h"
#include "storage/results_store.h"
#include "tests/jobs/compare_test_database.h"
#include "tests/support/browser.h"

namespace autogyro::jobs {
namespace {

namespace fs = std::filesystem;

using test_support::BrowserMode;
using test_support::BrowserRun;
using test_support::kChromium;
using test_support::open_in_chromium;
using test_support::occurrences;

TEST(CompareBrowser, ThePageRendersOfflineWithTheVerdictAndEveryFigure) {
  if (!fs::exists(kChromium)) GTEST_SKIP() << kChromium << " is not installed";
  const fs::path work = fs::temp_directory_path() / ("autogyro-compare-browser-" + std::to_string(::getpid()));
  fs::remove_all(work);
  fs::create_directories(work);
  const std::string database = (work / "jobs.db").string();
  std::int64_t a = 0, b = 0;
  {
    storage::ResultsStore store(database);
    a = testing::add_job(store, "seed", 12, [](std::int64_t, std::map<std::string, double>&) {});
    b = testing::add_job(store, "tracking", 12, testing::tracking_metrics);
  }
  reports::JobComparisonOptions options;
  options.limits = {{"tension_max_n", 1350.0, "tension limit"}};
  const reports::JobComparisonResult result = reports::write_job_comparison(database, a, b, (work / "compare.html").string(), options);
  ASSERT_TRUE(result.files.warnings.empty()) << result.files.warnings.front();
  EXPECT_EQ(result.files.figure_count, static_cast<int>(result.kpis.size()) + 1);

  const BrowserRun dom = open_in_chromium(result.files.html_path, work, BrowserMode::kDom);
  EXPECT_EQ(dom.exit_status, 0) << dom.log;
  EXPECT_NE(dom.output.find("</html>"), std::string::npos) << "no DOM dumped:\n" << dom.log;
  EXPECT_EQ(occurrences(dom.output, "<svg"), static_cast<std::size_t>(result.files.figure_count)) << "figures missing from the DOM";
  EXPECT_NE(dom.output.find("id=\"figure-forest\""), std::string::npos);
  EXPECT_NE(dom.output.find("id=\"figure-ecdf-tension_max_n\""), std::string::npos);
  const std::size_t verdict = dom.output.find("<section id=\"verdict\"");
  EXPECT_NE(verdict, std::string::npos) << "no verdict block";
  EXPECT_LT(verdict, dom.output.find("<section id=\"differences\""));
  EXPECT_EQ(dom.log.find("CONSOLE"), std::string::npos) << dom.log;
  EXPECT_EQ(dom.log.find("Uncaught"), std::string::npos) << dom.log;
  EXPECT_EQ(dom.log.find("ERR_"), std::string::npos) << "a resource failed to load:\n" << dom.log;

  const BrowserRun shot = open_in_chromium(result.files.html_path, work, BrowserMode::kScreenshot);
  EXPECT_EQ(shot.exit_status, 0) << shot.log;
  const fs::path png = work / "compare.png";
  ASSERT_TRUE(fs::exists(png)) << shot.log;
  EXPECT_GT(fs::file_size(png), 50000u) << "the screenshot looks empty";
  if (HasFailure() || std::getenv("AUTOGYRO_KEEP_REPORTS") != nullptr) {
    std::printf("comparison page and screenshot kept in %s\n", work.string().c_str());
  } else {
    std::error_code ignored;
    fs::remove_all(work, ignored);
  }
}

}  // namespace
}  // namespace autogyro::jobs
