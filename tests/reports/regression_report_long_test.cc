// The regression report page in headless Debian chromium: it loads offline with no console
// error and both figures are in the rendered DOM.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "reports/regression_report.h"
#include "tests/reports/regression_report_sample.h"

namespace autogyro::reports {
namespace {

namespace fs = std::filesystem;

constexpr const char* kChromium = "/usr/bin/chromium";

std::string slurp(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::size_t occurrences(const std::string& text, const std::string& needle) {
  std::size_t count = 0;
  for (std::size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) ++count;
  return count;
}

TEST(RegressionReportBrowser, PageRendersOfflineWithBothFigures) {
  if (!fs::exists(kChromium)) GTEST_SKIP() << kChromium << " is not installed";
  const fs::path dir = fs::temp_directory_path() / ("autogyro-regression-browser-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "profile");
  storage::RegressionRecord stored;
  {
    storage::ResultsStore store((dir / "r.db").string());
    stored = *storage::find_regression(store.database(), storage::store_regression(store, testing::sample_regression()));
  }
  const RegressionReportFiles files = write_regression_report(stored, (dir / "regress.html").string());
  ASSERT_TRUE(files.warnings.empty()) << files.warnings.front();
  ASSERT_EQ(files.figure_count, 2);
  const std::string command = std::string("timeout 180 ") + kChromium +
                              " --headless --no-sandbox --disable-gpu --no-first-run --disable-background-networking"
                              " --disable-component-update --disable-sync --disable-dev-shm-usage --user-data-dir='" +
                              (dir / "profile").string() + "' --enable-logging=stderr --v=0 --dump-dom 'file://" +
                              files.html_path + "' >'" + (dir / "dom.html").string() + "' 2>'" + (dir / "log.txt").string() + "'";
  const int status = std::system(command.c_str());
  const std::string dom = slurp(dir / "dom.html");
  const std::string log = slurp(dir / "log.txt");
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << log;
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
