// The two-job comparison page in headless Debian chromium: it loads offline with no console
// error, the verdict block opens it and every figure is in the rendered DOM. The page and a
// screenshot are kept when the test fails or AUTOGYRO_KEEP_REPORTS is set.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "reports/job_comparison.h"
#include "storage/results_store.h"
#include "tests/jobs/compare_test_database.h"

namespace autogyro::jobs {
namespace {

namespace fs = std::filesystem;

constexpr const char* kChromium = "/usr/bin/chromium";

std::string quote(const std::string& word) {
  std::string quoted = "'";
  for (char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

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

// chromium --headless with a fresh profile and no network services; returns (exit status, output
// file, log).
struct BrowserRun {
  int exit_status = -1;
  std::string output;
  std::string log;
};
BrowserRun open_in_chromium(const fs::path& page, const fs::path& work, bool screenshot) {
  const std::string mode = screenshot ? "screenshot" : "dom";
  const fs::path profile = work / ("profile-" + mode);
  fs::remove_all(profile);
  fs::create_directories(profile);
  const fs::path output = work / (page.stem().string() + "-" + mode + ".out");
  const fs::path log = work / (page.stem().string() + "-" + mode + ".log");
  std::string command = std::string("timeout 180 ") + kChromium +
                        " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking"
                        " --disable-component-update --disable-sync --disable-dev-shm-usage --user-data-dir=" +
                        quote(profile.string()) + " --enable-logging=stderr --v=0 ";
  command += screenshot ? "--hide-scrollbars --window-size=1400,2400 --screenshot=" + quote((work / (page.stem().string() + ".png")).string()) + " "
                        : std::string("--dump-dom ");
  command += quote("file://" + fs::absolute(page).string()) + " >" + quote(output.string()) + " 2>" + quote(log.string());
  BrowserRun run;
  const int status = std::system(command.c_str());
  run.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  run.output = read_text(output);
  run.log = read_text(log);
  return run;
}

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

  const BrowserRun dom = open_in_chromium(result.files.html_path, work, false);
  EXPECT_EQ(dom.exit_status, 0) << dom.log;
  EXPECT_NE(dom.output.find("</html>"), std::string::npos) << "no DOM dumped:\n" << dom.log;
  EXPECT_EQ(count_of(dom.output, "<svg"), static_cast<std::size_t>(result.files.figure_count)) << "figures missing from the DOM";
  EXPECT_NE(dom.output.find("id=\"figure-forest\""), std::string::npos);
  EXPECT_NE(dom.output.find("id=\"figure-ecdf-tension_max_n\""), std::string::npos);
  const std::size_t verdict = dom.output.find("<section id=\"verdict\"");
  EXPECT_NE(verdict, std::string::npos) << "no verdict block";
  EXPECT_LT(verdict, dom.output.find("<section id=\"differences\""));
  EXPECT_EQ(dom.log.find("CONSOLE"), std::string::npos) << dom.log;
  EXPECT_EQ(dom.log.find("Uncaught"), std::string::npos) << dom.log;
  EXPECT_EQ(dom.log.find("ERR_"), std::string::npos) << "a resource failed to load:\n" << dom.log;

  const BrowserRun shot = open_in_chromium(result.files.html_path, work, true);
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
