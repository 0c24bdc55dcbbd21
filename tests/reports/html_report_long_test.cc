// Opens report pages in headless Debian chromium: the page must load offline with no console
// error, and every figure must be in the rendered DOM. Screenshots are written next to the pages
// (kept when AUTOGYRO_KEEP_REPORTS is set, or when a test fails) for a person to look at.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

#include "reports/html_report.h"
#include "tests/reports/report_test_database.h"
#include "tests/support/browser.h"

namespace autogyro::reports {
namespace {

namespace fs = std::filesystem;
using testing::count_of;

using test_support::BrowserMode;
using test_support::BrowserRun;
using test_support::kChromium;
using test_support::open_in_chromium;

class ReportBrowser : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(kChromium)) GTEST_SKIP() << kChromium << " is not installed";
    work_ = fs::temp_directory_path() /
            ("autogyro-report-browser-" + std::to_string(::getpid()) + "-" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(work_);
    fs::create_directories(work_);
    database_ = (work_ / "results.db").string();
  }
  void TearDown() override {
    if (work_.empty()) return;
    if (HasFailure() || std::getenv("AUTOGYRO_KEEP_REPORTS") != nullptr) {
      std::printf("report pages and screenshots kept in %s\n", work_.string().c_str());
      return;
    }
    std::error_code ignored;
    fs::remove_all(work_, ignored);
  }

  void check_page(const ReportFiles& files) {
    ASSERT_TRUE(files.warnings.empty()) << files.warnings.front();
    const BrowserRun dom = open_in_chromium(files.html_path, work_, BrowserMode::kDom);
    EXPECT_EQ(dom.exit_status, 0) << dom.log;
    EXPECT_NE(dom.output.find("</html>"), std::string::npos) << "no DOM dumped:\n" << dom.log;
    EXPECT_EQ(count_of(dom.output, "<svg"), static_cast<std::size_t>(files.figure_count)) << "figures missing from the DOM";
    EXPECT_EQ(count_of(dom.output, "<figure"), static_cast<std::size_t>(files.figure_count));
    EXPECT_EQ(count_of(dom.output, "<section id=\"verdict\" class=\"verdict-block"), 1u) << "no verdict block";
    EXPECT_LT(dom.output.find("id=\"verdict\""), dom.output.find("<figure")) << "the verdict must come before the figures";
    EXPECT_EQ(dom.log.find("CONSOLE"), std::string::npos) << dom.log;
    EXPECT_EQ(dom.log.find("Uncaught"), std::string::npos) << dom.log;
    EXPECT_EQ(dom.log.find("ERR_"), std::string::npos) << "a resource failed to load:\n" << dom.log;

    const BrowserRun shot = open_in_chromium(files.html_path, work_, BrowserMode::kScreenshot);
    EXPECT_EQ(shot.exit_status, 0) << shot.log;
    EXPECT_EQ(shot.log.find("CONSOLE"), std::string::npos) << shot.log;
    const fs::path png = work_ / (fs::path(files.html_path).stem().string() + ".png");
    ASSERT_TRUE(fs::exists(png)) << shot.log;
    EXPECT_GT(fs::file_size(png), 50000u) << "the screenshot looks empty";
  }

  fs::path work_;
  std::string database_;
};

TEST_F(ReportBrowser, BatchPageRendersOfflineWithEveryFigure) {
  std::int64_t job = 0;
  {
    storage::ResultsStore store(database_);
    job = testing::add_job(store, 16, storage::JobKind::kBatch, "turbulence sweep", "[job]\nruns = 16\n").id;
  }
  const ReportFiles files = write_job_report(database_, job, (work_ / "batch.html").string());
  EXPECT_EQ(files.figure_count, 14);
  check_page(files);
}

TEST_F(ReportBrowser, SingleRunPageRendersOfflineWithEveryFigure) {
  std::int64_t job = 0;
  {
    storage::ResultsStore store(database_);
    job = testing::add_job(store, 1, storage::JobKind::kSimulation, "seed flight", "[scenario]\n").id;
  }
  const ReportFiles files = write_job_report(database_, job, (work_ / "flight.html").string());
  EXPECT_EQ(files.figure_count, 14);
  check_page(files);
}

// The harness itself: a page with a console error and an exception must be caught by the checks.
TEST_F(ReportBrowser, TheHarnessSeesConsoleErrors) {
  const fs::path page = work_ / "broken.html";
  std::ofstream(page) << "<!DOCTYPE html><html><body><svg></svg><script>console.error('boom'); missing();</script></body></html>";
  const BrowserRun run = open_in_chromium(page, work_, BrowserMode::kDom);
  EXPECT_EQ(count_of(run.output, "<svg"), 1u);
  EXPECT_NE(run.log.find("CONSOLE"), std::string::npos) << run.log;
  EXPECT_NE(run.log.find("Uncaught"), std::string::npos) << run.log;
}

}  // namespace
}  // namespace autogyro::reports
