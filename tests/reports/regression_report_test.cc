// The regression report page: its CSV tables are the database's rows, every figure is drawn,
// and the page is self-contained. The stored regression is made by hand (no flights).
#include "reports/regression_report.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "reports/html_report.h"
#include "tests/reports/regression_report_sample.h"

namespace autogyro::reports {
namespace {

namespace fs = std::filesystem;

std::vector<std::vector<std::string>> read_csv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::vector<std::string> cells;
    std::string cell;
    bool quoted = false;
    for (std::size_t k = 0; k < line.size(); ++k) {
      const char c = line[k];
      if (quoted) {
        if (c == '"' && k + 1 < line.size() && line[k + 1] == '"') {
          cell += '"';
          ++k;
        } else if (c == '"') {
          quoted = false;
        } else {
          cell += c;
        }
      } else if (c == '"') {
        quoted = true;
      } else if (c == ',') {
        cells.push_back(cell);
        cell.clear();
      } else {
        cell += c;
      }
    }
    cells.push_back(cell);
    rows.push_back(cells);
  }
  return rows;
}

double number(const std::string& text) { return text.empty() ? std::nan("") : std::stod(text); }

bool same(double a, double b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

TEST(RegressionReport, CsvTablesAreTheDatabaseRowsAndEveryFigureIsDrawn) {
  const fs::path dir = fs::temp_directory_path() / ("autogyro-regression-report-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  storage::RegressionRecord stored;
  {
    storage::ResultsStore store((dir / "r.db").string());
    const std::int64_t id = storage::store_regression(store, testing::sample_regression());
    stored = *storage::find_regression(store.database(), id);
  }
  const std::string html = (dir / "regress.html").string();
  const RegressionReportFiles files = write_regression_report(stored, html);
  EXPECT_TRUE(files.warnings.empty()) << files.warnings.front();
  EXPECT_EQ(files.figure_count, 2);
  ASSERT_EQ(files.csv_paths.size(), 4u);

  // Every compared quantity, in order, with every digit.
  const auto quantities = read_csv(csv_path_for(html, "quantities"));
  const auto cost = read_csv(csv_path_for(html, "cost"));
  ASSERT_FALSE(quantities.empty());
  EXPECT_EQ(quantities[0][0], "case");
  std::size_t q = 1, c = 1;
  for (const storage::CaseVerdict& verdict : stored.cases) {
    for (const storage::ComparedQuantity& quantity : verdict.quantities) {
      const auto& row = quantity.category == "cost" ? cost.at(c++) : quantities.at(q++);
      ASSERT_EQ(row.size(), 9u);
      EXPECT_EQ(row[0], verdict.name);
      EXPECT_EQ(row[1], quantity.name);
      EXPECT_EQ(row[2], quantity.category);
      EXPECT_TRUE(same(number(row[3]), quantity.baseline)) << row[3];
      EXPECT_TRUE(same(number(row[4]), quantity.current)) << row[4];
      EXPECT_TRUE(same(number(row[5]), quantity.difference)) << row[5];
      EXPECT_TRUE(same(number(row[6]), quantity.tolerance)) << row[6];
      EXPECT_EQ(row[7], quantity.verdict);
      EXPECT_EQ(row[8], quantity.note);
    }
  }
  EXPECT_EQ(q, quantities.size());
  EXPECT_EQ(c, cost.size());
  const auto cases = read_csv(csv_path_for(html, "cases"));
  ASSERT_EQ(cases.size(), stored.cases.size() + 1);
  EXPECT_EQ(cases[2][2], "DIFF");
  EXPECT_EQ(cases[0][8], "fails_as_baseline");

  std::ifstream in(html);
  std::stringstream text;
  text << in.rdbuf();
  const std::string page = text.str();
  for (const char* section : {"id=\"verdict\"", "id=\"provenance\"", "id=\"cases\"", "id=\"quantities\"", "id=\"cost\"",
                              "id=\"figure-relative-differences\"", "id=\"figure-cost-ratios\""}) {
    EXPECT_NE(page.find(section), std::string::npos) << section;
  }
  EXPECT_EQ(page.find("<script"), std::string::npos);
  EXPECT_EQ(page.find("src=\"http"), std::string::npos);
  EXPECT_EQ(page.find("<link"), std::string::npos);
  fs::remove_all(dir);
}

// The section of the figure with this id (its <figure> element).
std::string figure_of(const std::string& page, const std::string& id) {
  const std::size_t begin = page.find("id=\"figure-" + id + "\"");
  if (begin == std::string::npos) return "";
  return page.substr(begin, page.find("</figure>", begin) - begin);
}

// A PASS whose runs failed as they did in the baseline is marked, in the verdict (which warns)
// and in the cases table; exact zeros are drawn as "identical" on a floor line with the
// tolerance; the cost figure names its cases.
TEST(RegressionReport, APassThatFailsAsItsBaselineIsFlaggedAndExactZerosAreDrawnApart) {
  const fs::path dir = fs::temp_directory_path() / ("autogyro-regression-flag-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  storage::RegressionRecord regression = testing::sample_regression();
  regression.cases.resize(1);  // the passing flight
  storage::CaseVerdict crashing{"crashing-flight", "scenario", "PASS",
                                "fails as baseline (1 of 1 run(s) failed now and in the baseline (run 0): ground strike at 12 s)",
                                3, "altitude_final_m", 0.0, true, {}, {}, {}};
  crashing.quantities = {{"altitude_final_m", "result", 0.0, 0.0, 0.0, 1e-12, "PASS", ""},
                         {"steps", "cost", 100, 100, 0, 2, "PASS", "ratio 1"},
                         {"wall_time_s", "cost", 0.1, 0.1, 0, 1.3, "PASS", "ratio 1"}};
  regression.cases.push_back(crashing);
  regression.verdict = "PASS";
  regression.pass_count = 2;
  regression.diff_count = regression.fail_count = 0;
  storage::RegressionRecord stored;
  {
    storage::ResultsStore store((dir / "r.db").string());
    stored = *storage::find_regression(store.database(), storage::store_regression(store, regression));
  }
  EXPECT_FALSE(fails_as_baseline(stored.cases[0]));
  EXPECT_TRUE(fails_as_baseline(stored.cases[1]));
  const std::string html = (dir / "flag.html").string();
  const RegressionReportFiles files = write_regression_report(stored, html);
  EXPECT_TRUE(files.warnings.empty()) << files.warnings.front();
  std::ifstream in(html);
  std::stringstream text;
  text << in.rdbuf();
  const std::string page = text.str();
  const std::size_t verdict = page.find("<section id=\"verdict\" class=\"verdict-block warn\"");
  ASSERT_NE(verdict, std::string::npos) << "a PASS with a flagged case warns";
  const std::size_t verdict_end = page.find("</section>", verdict);
  const std::string block = page.substr(verdict, verdict_end - verdict);
  EXPECT_NE(block.find("1 PASS fails as its baseline"), std::string::npos) << block;
  EXPECT_NE(block.find("crashing-flight"), std::string::npos) << block;
  EXPECT_LT(verdict, page.find("id=\"cases\""));
  const auto cases = read_csv(csv_path_for(html, "cases"));
  ASSERT_EQ(cases.size(), 3u);
  EXPECT_EQ(cases[1][8], "0");
  EXPECT_EQ(cases[2][8], "1");
  EXPECT_EQ(cases[2][2], "PASS");

  // Exact zeros (energy_harvested_j, altitude_final_m) on the labelled floor; the tolerance drawn.
  const std::string relative = figure_of(page, "relative-differences");
  ASSERT_FALSE(relative.empty());
  EXPECT_NE(relative.find("identical (2)"), std::string::npos);
  EXPECT_NE(relative.find("floor: difference exactly 0"), std::string::npos);
  EXPECT_NE(relative.find("tolerance"), std::string::npos);
  EXPECT_NE(relative.find("crashing-flight"), std::string::npos);  // case names on the axis
  const std::string cost = figure_of(page, "cost-ratios");
  EXPECT_NE(cost.find("crashing-flight"), std::string::npos);
  EXPECT_NE(cost.find("allowed increase"), std::string::npos);
  EXPECT_NE(cost.find("current / baseline [-]"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace autogyro::reports
