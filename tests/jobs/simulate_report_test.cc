// `autogyro simulate SCENARIO --out DIR --report FILE.html`: the flight's page, with its verdict
// checked against the flight's own metrics.json, and no temporary results file left behind.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "jobs/cli.h"
#include "reports/html_report.h"
#include "reports/report_page.h"

namespace autogyro::jobs {
namespace {

namespace fs = std::filesystem;

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::size_t temporary_flight_files() {
  std::size_t count = 0;
  for (const auto& entry : fs::directory_iterator(fs::temp_directory_path())) {
    count += entry.path().filename().string().starts_with("autogyro-simulate-");
  }
  return count;
}

TEST(SimulateReport, WritesTheFlightPageWithItsVerdict) {
  const fs::path work = fs::path(::testing::TempDir()) / "simulate-report";
  fs::remove_all(work);
  fs::create_directories(work);
  const fs::path scenario = work / "short.toml";
  std::ofstream(scenario) << "name = \"short\"\nduration_s = 60\n[wind]\nspeeds_m_s = [10]\nchange_times_s = []\n"
                             "[wind.turbulence]\nintensity = 0.05\nseed = 7\n[controller]\nhold_pitch_deg = 10\n"
                             "hold_until_s = 30\n[metrics]\ntension_limit_n = 1400\n";
  const std::size_t before = temporary_flight_files();
  std::ostringstream out, err;
  const fs::path page = work / "pages" / "flight.html";
  const int code = run_cli({"simulate", scenario.string(), "--out", (work / "out").string(), "--report", page.string()}, out, err);
  ASSERT_EQ(code, 0) << err.str() << out.str();
  EXPECT_NE(out.str().find("wrote " + page.string()), std::string::npos) << out.str();
  ASSERT_TRUE(fs::exists(page));
  EXPECT_EQ(temporary_flight_files(), before) << "the temporary results file was left behind";

  const nlohmann::json metrics = nlohmann::json::parse(read_text(work / "out" / "metrics.json"))["metrics"];
  const std::string html = read_text(page);
  const std::size_t verdict = html.find("<section id=\"verdict\" class=\"verdict-block ");
  ASSERT_NE(verdict, std::string::npos);
  EXPECT_LT(verdict, html.find("<section id=\"run\">"));
  EXPECT_LT(html.find("<section id=\"run\">"), html.find("<section id=\"provenance\">"));
  // The verdict's numbers are the flight's: the spec's limit, its peak tension and lowest mu.
  const std::string block = html.substr(verdict, html.find("</section>", verdict) - verdict);
  for (const std::string& text :
       {std::string("Tether tension limit 1400 N:"),
        "peak " + reports::page::display(metrics["tension_max_n"].get<double>()) + " N",
        "lowest mu " + reports::page::display(metrics["mu_min"].get<double>())}) {
    EXPECT_NE(block.find(text), std::string::npos) << text << "\n" << block;
  }
  EXPECT_EQ(html.find("autogyro replay"), std::string::npos) << "no replay command for a removed results file";
  EXPECT_NE(html.find("figure-z-beta"), std::string::npos);
  EXPECT_NE(html.find("equilibria z(beta), level 1 (10.00 m/s)"), std::string::npos);
  EXPECT_NE(html.find("limit 1400 N"), std::string::npos);
  EXPECT_TRUE(fs::exists(reports::csv_path_for(page.string(), "verdict-levels")));
  // The page is the scenario's flight, not a temporary job; the terminal says what the page says.
  EXPECT_NE(html.find("<title>Flight: short - autogyro report</title>"), std::string::npos);
  EXPECT_EQ(html.find("Job 1"), std::string::npos);
  EXPECT_EQ(html.find("flight.db"), std::string::npos) << "the temporary results file is not named";
  const std::string first = out.str().substr(0, out.str().find('\n'));
  EXPECT_NE(first.find("short: completed after 60 s simulated"), std::string::npos) << first;
  EXPECT_NE(out.str().find("settled deficit"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("limit 1400 N"), std::string::npos) << out.str();
  EXPECT_EQ(out.str().find("nan"), std::string::npos) << out.str();
  fs::remove_all(work);
}

TEST(SimulateReport, ATrackingLawsFlightPrintsNoNanAndNamesTheTensionLimit) {
  const fs::path work = fs::path(::testing::TempDir()) / "simulate-map-schedule";
  fs::remove_all(work);
  fs::create_directories(work);
  const fs::path scenario = work / "map.toml";
  std::ofstream(scenario) << "name = \"map\"\nduration_s = 200\n[wind]\nspeeds_m_s = [10]\nchange_times_s = []\n"
                             "[controller]\nmode = \"map_schedule\"\nhold_until_s = 50\n[metrics]\ntension_limit_n = 600\n";
  std::ostringstream out, err;
  run_cli({"--quiet", "simulate", scenario.string(), "--out", (work / "out").string()}, out, err);
  EXPECT_EQ(out.str().find("nan"), std::string::npos) << out.str();
  EXPECT_EQ(out.str().find("e_zmax"), std::string::npos) << "map_schedule estimates no e_zmax: " << out.str();
  EXPECT_NE(out.str().find("WARNING: above the 600 N tether limit for"), std::string::npos) << out.str();
  fs::remove_all(work);
}

TEST(SimulateReport, AnUnwritablePageIsRefusedBeforeTheFlight) {
  const fs::path work = fs::path(::testing::TempDir()) / "simulate-report-bad";
  fs::remove_all(work);
  fs::create_directories(work / "page.html");  // a directory where the page should go
  const fs::path scenario = work / "short.toml";
  std::ofstream(scenario) << "name = \"short\"\nduration_s = 5\n";
  std::ostringstream out, err;
  const int code =
      run_cli({"simulate", scenario.string(), "--out", (work / "out").string(), "--report", (work / "page.html").string()}, out, err);
  EXPECT_EQ(code, 2);
  EXPECT_NE(err.str().find("--report"), std::string::npos) << err.str();
  EXPECT_FALSE(fs::exists(work / "out" / "metrics.json"));
  fs::remove_all(work);
}

}  // namespace
}  // namespace autogyro::jobs
