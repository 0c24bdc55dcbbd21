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

  std::ifstream in(html);
  std::stringstream text;
  text << in.rdbuf();
  const std::string page = text.str();
  for (const char* section : {"id=\"summary\"", "id=\"provenance\"", "id=\"cases\"", "id=\"quantities\"", "id=\"cost\"",
                              "id=\"figure-relative-differences\"", "id=\"figure-cost-ratios\""}) {
    EXPECT_NE(page.find(section), std::string::npos) << section;
  }
  EXPECT_EQ(page.find("<script"), std::string::npos);
  EXPECT_EQ(page.find("src=\"http"), std::string::npos);
  EXPECT_EQ(page.find("<link"), std::string::npos);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace autogyro::reports
