// Opens report pages in headless Debian chromium: the page must load offline with no console
// error, and every figure must be in the rendered DOM. Screenshots are written next to the pages
// (kept when AUTOGYRO_KEEP_REPORTS is set, or when a test fails) for a person to look at.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "reports/html_report.h"
#include "tests/reports/report_test_database.h"

namespace autogyro::reports {
namespace {

namespace fs = std::filesystem;
using testing::count_of;
using testing::read_text;

constexpr const char* kChromium = "/usr/bin/chromium";

std::string quote(const std::string& word) {
  std::string quoted = "'";
  for (char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

struct BrowserRun {
  int exit_status = -1;
  std::string dom;
  std::string log;
};

// chromium --headless with a fresh profile, no network services, logging to stderr.
BrowserRun open_in_chromium(const fs::path& page, const fs::path& work, const std::string& mode) {
  const fs::path profile = work / ("profile-" + mode);
  fs::remove_all(profile);
  fs::create_directories(profile);
  const fs::path dom = work / (page.stem().string() + "-" + mode + ".dom");
  const fs::path log = work / (page.stem().string() + "-" + mode + ".log");
  std::string command = std::string("timeout 180 ") + kChromium +
                        " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking"
                        " --disable-component-update --disable-sync --disable-dev-shm-usage --user-data-dir=" +
                        quote(profile.string()) + " --enable-logging=stderr --v=0 ";
  if (mode == "dom") {
    command += "--dump-dom ";
  } else {
    command += "--hide-scrollbars --window-size=1400,2400 --screenshot=" +
               quote((work / (page.stem().string() + ".png")).string()) + " ";
  }
  command += quote("file://" + fs::absolute(page).string()) + " >" + quote(dom.string()) + " 2>" + quote(log.string());
  BrowserRun run;
  const int status = std::system(command.c_str());
  run.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.dom = read_text(dom.string());
  run.log = read_text(log.string());
  return run;
}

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
    const BrowserRun dom = open_in_chromium(files.html_path, work_, "dom");
    EXPECT_EQ(dom.exit_status, 0) << dom.log;
    EXPECT_NE(dom.dom.find("</html>"), std::string::npos) << "no DOM dumped:\n" << dom.log;
    EXPECT_EQ(count_of(dom.dom, "<svg"), static_cast<std::size_t>(files.figure_count)) << "figures missing from the DOM";
    EXPECT_EQ(count_of(dom.dom, "<figure"), static_cast<std::size_t>(files.figure_count));
    EXPECT_EQ(count_of(dom.dom, "<section id=\"verdict\" class=\"verdict-block"), 1u) << "no verdict block";
    EXPECT_LT(dom.dom.find("id=\"verdict\""), dom.dom.find("<figure")) << "the verdict must come before the figures";
    EXPECT_EQ(dom.log.find("CONSOLE"), std::string::npos) << dom.log;
    EXPECT_EQ(dom.log.find("Uncaught"), std::string::npos) << dom.log;
    EXPECT_EQ(dom.log.find("ERR_"), std::string::npos) << "a resource failed to load:\n" << dom.log;

    const BrowserRun shot = open_in_chromium(files.html_path, work_, "screenshot");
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
  const BrowserRun run = open_in_chromium(page, work_, "dom");
  EXPECT_EQ(count_of(run.dom, "<svg"), 1u);
  EXPECT_NE(run.log.find("CONSOLE"), std::string::npos) << run.log;
  EXPECT_NE(run.log.find("Uncaught"), std::string::npos) << run.log;
}

}  // namespace
}  // namespace autogyro::reports
