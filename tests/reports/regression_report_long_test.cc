// The regression report page in headless Debian chromium: it loads offline with no console
// error and both figures are in the rendered DOM.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "reports/regression_report.h"
#include "tests/reports/regression_report_sample.h"
#include "tests/support/browser.h"

namespace autogyro::reports {
namespace {

namespace fs = std::filesystem;

using test_support::BrowserMode;
using test_support::kChromium;
using test_support::occurrences;

TEST(RegressionReportBrowser, PageRendersOfflineWithBothFigures) {
  if (!fs::exists(kChromium)) GTEST_SKIP() << kChromium << " is not installed";
  const fs::path dir = fs::temp_directory_path() / ("autogyro-regression-browser-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  storage::RegressionRecord stored;
  {
    storage::ResultsStore store((dir / "r.db").string());
    stored = *storage::find_regression(store.database(), storage::store_regression(store, testing::sample_regression()));
  }
  const RegressionReportFiles files = write_regression_report(stored, (dir / "regress.html").string());
  ASSERT_TRUE(files.warnings.empty()) << files.warnings.front();
  ASSERT_EQ(files.figure_count, 2);
  const test_support::BrowserRun run = test_support::open_in_chromium(files.html_path, dir, BrowserMode::kDom);
  const std::string& dom = run.output;
  const std::string& log = run.log;
  EXPECT_EQ(run.exit_status, 0) << log;
  EXPECT_NE(dom.find("</html>"), std::string::npos) << log;
  EXPECT_EQ(occurrences(dom, "<svg"), 2u);
  EXPECT_NE(dom.find("id=\"figure-relative-differences\""), std::string::npos);
  EXPECT_NE(dom.find("id=\"figure-cost-ratios\""), std::string::npos);
  EXPECT_NE(dom.find("<section id=\"verdict\" class=\"verdict-block fail\""), std::string::npos) << "no verdict block";
  EXPECT_EQ(log.find("CONSOLE"), std::string::npos) << log;
  EXPECT_EQ(log.find("Uncaught"), std::string::npos) << log;
  EXPECT_EQ(log.find("ERR_"), std::string::npos) << log;
  if (!HasFailure()) fs::remove_all(dir);
}

}  // namespace
}  // namespace autogyro::reports
