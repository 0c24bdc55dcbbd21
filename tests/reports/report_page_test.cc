// The shared page builder's verdict block: it opens the page whatever the order of the calls,
// carries its state as a class, escapes its headline, and holds the tables given to it.
#include "reports/report_page.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace autogyro::reports::page {
namespace {

namespace fs = std::filesystem;

std::string read_file(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(ReportPageVerdict, OpensThePageAheadOfEarlierSections) {
  const fs::path directory = fs::temp_directory_path() / ("autogyro-report-page-" + std::to_string(::getpid()));
  fs::create_directories(directory);
  ReportPage page((directory / "page.html").string(), 1);
  page.begin_section("provenance", "Provenance");
  page.note("built by a test");
  page.end_section();
  page.verdict({Verdict::State::kFail, "3 of 16 flights <failed>", {"time above 1500 N: 12 %"}});
  page.verdict_table({"levels", {"level", "deficit_m"}, {{"1", "2.5"}}}, {{"1", "2.5"}}, {"level", "deficit [m]"}, {}, "per level");
  const ReportFiles files = page.write("title", "subtitle", "footer");
  const std::string html = read_file(files.html_path);
  const auto verdict = html.find("<section id=\"verdict\" class=\"verdict-block fail\">");
  ASSERT_NE(verdict, std::string::npos) << html;
  EXPECT_LT(verdict, html.find("<section id=\"provenance\""));
  EXPECT_NE(html.find("3 of 16 flights &lt;failed&gt;"), std::string::npos);
  EXPECT_LT(html.find("data-table=\"levels\""), html.find("<section id=\"provenance\""));
  EXPECT_TRUE(fs::exists(directory / "page-levels.csv"));
  fs::remove_all(directory);
}

TEST(ReportPageVerdict, StatesAreNamed) {
  EXPECT_STREQ(to_string(Verdict::State::kPass), "pass");
  EXPECT_STREQ(to_string(Verdict::State::kWarn), "warn");
  EXPECT_STREQ(to_string(Verdict::State::kFail), "fail");
  EXPECT_STREQ(to_string(Verdict::State::kInfo), "info");
}

}  // namespace
}  // namespace autogyro::reports::page
