#include "reports/regression_report.h"

#include <fmt/format.h>

#include <cmath>
#include <ctime>
#include <filesystem>
#include <map>
#include <fstream>
#include <set>

#include "reports/gnuplot.h"
#include "reports/html_report.h"
#include "reports/report_page.h"

namespace autogyro::reports {
namespace {

// 6 significant digits (not page::display's 4): this page sets near-equal numbers side by side.
std::string display(double value) {
  if (std::isnan(value)) return "\u2013";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return fmt::format("{:.6g}", value);
}

using page::utc_time;

std::string text(const std::string& value) { return html_escape(value); }
std::string verdict_text(const std::string& verdict) {
  return fmt::format("<span class=\"verdict {}\">{}</span>", verdict == "PASS" ? "pass" : verdict == "DIFF" ? "diff" : "fail",
                     html_escape(verdict));
}

}  // namespace

RegressionReportFiles write_regression_report(const storage::RegressionRecord& regression, const std::string& out_html) {
  page::ReportPage page(out_html);

  // Summary.
  page.begin_section("summary", "Summary");
  page.raw_html(fmt::format(
      "<p class=\"big verdict {}\">{}</p><p>{}</p>\n",
      regression.verdict == "PASS" ? "pass" : regression.verdict == "DIFF" ? "diff" : "fail", html_escape(regression.verdict),
      html_escape(fmt::format("Suite '{}' against baseline '{}': {} PASS, {} DIFF, {} FAIL of {} cases; regression run {} at {}; "
                              "suite hash {}",
                              regression.suite_name, regression.baseline_name, regression.pass_count, regression.diff_count,
                              regression.fail_count, regression.cases.size(), regression.id, utc_time(regression.created_at),
                              regression.suite_hash))));
  page.end_section();

  // Provenance side by side.
  {
    page::Table csv{"provenance", {"source", "field", "value"}, {}};
    const auto base = page::flatten_json_fields(regression.baseline_provenance_json);
    const auto now = page::flatten_json_fields(regression.provenance_json);
    std::map<std::string, std::pair<std::string, std::string>> joined;
    for (const auto& [key, value] : base) joined[key].first = value;
    for (const auto& [key, value] : now) joined[key].second = value;
    for (const auto& [key, value] : base) csv.rows.push_back({"baseline", key, value});
    for (const auto& [key, value] : now) csv.rows.push_back({"current", key, value});
    std::vector<std::vector<std::string>> rows;
    for (const auto& [key, values] : joined) {
      rows.push_back({text(key), text(values.first), text(values.second), text(values.first == values.second ? "" : "differs")});
    }
    page.begin_section("provenance", "Provenance");
    page.table(csv, rows, {"field", "baseline", "current", ""}, {"text", "text", "text", "text"},
               "The baseline's and the current run's provenance side by side.");
    page.end_section();
  }

  // Cases.
  {
    page::Table csv{"cases", {"case", "kind", "verdict", "job_id", "quantities", "worst_name", "worst_relative", "bitwise_identical", "message"}, {}};
    std::vector<std::vector<std::string>> rows;
    for (const storage::CaseVerdict& verdict : regression.cases) {
      std::size_t count = 0;
      for (const auto& quantity : verdict.quantities) count += quantity.category != "cost";
      csv.rows.push_back({verdict.name, verdict.kind, verdict.verdict, std::to_string(verdict.job_id), std::to_string(count),
                          verdict.worst_name, csv_number(verdict.worst_relative), verdict.bitwise_identical ? "1" : "0",
                          verdict.message});
      rows.push_back({text(verdict.name), text(verdict.kind), verdict_text(verdict.verdict),
                      text(verdict.job_id > 0 ? std::to_string(verdict.job_id) : ""), text(std::to_string(count)),
                      text(verdict.worst_name), text(display(verdict.worst_relative)),
                      text(verdict.bitwise_identical ? "yes" : "no"), text(verdict.message)});
    }
    page.begin_section("cases", "Cases");
    page.table(csv, rows,
               {"case", "kind", "verdict", "job", "quantities", "worst", "worst rel. difference", "bitwise identical", "message"},
               {"text", "text", "text", "", "", "text", "", "text", "text"}, "One row per case of the suite.");
    page.end_section();
  }

  // Quantities and cost.
  const std::vector<std::string> columns = {"case", "name", "category", "baseline", "current", "difference", "tolerance", "verdict", "note"};
  page::Table quantities{"quantities", columns, {}};
  page::Table cost{"cost", columns, {}};
  std::vector<std::vector<std::string>> quantity_rows, cost_rows;
  for (const storage::CaseVerdict& verdict : regression.cases) {
    for (const storage::ComparedQuantity& q : verdict.quantities) {
      std::vector<std::string> row = {verdict.name, q.name, q.category, csv_number(q.baseline), csv_number(q.current),
                                      csv_number(q.difference), csv_number(q.tolerance), q.verdict, q.note};
      std::vector<std::string> html = {text(verdict.name), text(q.name), text(q.category),
                                       text(display(q.baseline)), text(display(q.current)), text(display(q.difference)),
                                       text(display(q.tolerance)), verdict_text(q.verdict), text(q.note)};
      if (q.category == "cost") {
        html.insert(html.begin() + 6, text(q.baseline > 0 ? display(q.current / q.baseline) : display(NAN)));
        cost.rows.push_back(std::move(row));
        cost_rows.push_back(std::move(html));
      } else {
        quantities.rows.push_back(std::move(row));
        quantity_rows.push_back(std::move(html));
      }
    }
  }
  page.begin_section("quantities", "Compared quantities");
  page.raw_html("<p>A result passes when |current - baseline| &le; abs + rel |baseline| (the tolerance column), or, for "
                "the means of a batch, when the Welch interval of the difference contains 0.</p>\n");
  page.table(quantities, quantity_rows,
             {"case", "quantity", "category", "baseline", "current", "difference", "tolerance", "verdict", "note"},
             {"text", "text", "text", "", "", "", "", "text", "text"}, "Every compared result quantity.");
  page.end_section();
  page.begin_section("cost", "Cost");
  page.raw_html("<p>Only more cost is a regression: the tolerance is the allowed increase.</p>\n");
  page.table(cost, cost_rows,
             {"case", "quantity", "category", "baseline", "current", "difference", "ratio", "allowed increase", "verdict", "note"},
             {"text", "text", "text", "", "", "", "", "", "text", "text"}, "Steps, RHS evaluations and compute time per case.");
  page.end_section();

  // Figures.
  struct Figure {
    std::string id;
    std::vector<Datablock> data;
    std::string commands;
    std::string caption;
  };
  std::vector<Figure> figures;
  {
    Datablock pass{"pass", {}}, diff{"diff", {}};
    double index = 0;
    for (const storage::CaseVerdict& verdict : regression.cases) {
      for (const storage::ComparedQuantity& q : verdict.quantities) {
        if (q.category == "cost" || std::isnan(q.baseline)) continue;
        double relative = std::fabs(q.difference) / (q.baseline != 0 ? std::fabs(q.baseline) : 1.0);
        if (std::isnan(q.baseline) && std::isnan(q.current)) relative = 0;
        if (!std::isfinite(relative)) relative = 1e3;
        (q.verdict == "PASS" ? pass : diff).rows.push_back({++index, std::max(relative, 1e-17)});
      }
    }
    std::string plot;
    if (!pass.rows.empty()) plot += "$pass using 1:2 with points pt 7 ps 0.5 lc rgb '#1b7a35' title 'PASS'";
    if (!diff.rows.empty()) plot.append(plot.empty() ? "" : ", ").append("$diff using 1:2 with points pt 7 ps 0.8 lc rgb '#b3261e' title 'DIFF/FAIL'");
    if (!plot.empty()) {
      Figure figure{"relative-differences", {}, {}, "Relative difference |current - baseline| / |baseline| of every compared "
                                                      "result, in case order (exact matches at 1e-17)."};
      if (!pass.rows.empty()) figure.data.push_back(pass);
      if (!diff.rows.empty()) figure.data.push_back(diff);
      figure.commands = "set logscale y\nset format y '%.0e'\nset yrange [1e-18:*]\nset grid\nset key top left\n"
                        "set xlabel 'quantity'\nset ylabel 'relative difference'\nplot " + plot;
      figures.push_back(std::move(figure));
    }
  }
  {
    Datablock ratios{"ratios", {}};
    std::string tics;
    bool any = false;
    for (std::size_t k = 0; k < regression.cases.size(); ++k) {
      std::vector<double> row = {static_cast<double>(k + 1), NAN, NAN, NAN};
      for (const storage::ComparedQuantity& q : regression.cases[k].quantities) {
        if (q.category != "cost" || !(q.baseline > 0)) continue;
        const int column = q.name == "steps" ? 1 : q.name == "rhs_evaluations" ? 2 : 3;
        row[column] = q.current / q.baseline;
        any = true;
      }
      ratios.rows.push_back(row);
      tics.append(k ? ", " : "").append(fmt::format("{} {}", page::gnuplot_quote(regression.cases[k].name), k + 1));
    }
    if (any) {
      Figure figure{"cost-ratios", {ratios}, {}, "Cost of the current run over the baseline's, per case (1 = unchanged)."};
      figure.commands = fmt::format(
          "set grid\nset key top left\nset xrange [0.5:{}]\nset xtics ({}) rotate by -25\nset ylabel 'current / baseline'\n"
          "set arrow from graph 0, first 1 to graph 1, first 1 nohead lc rgb '#888888'\n"
          "plot $ratios using ($1-0.15):2 with points pt 5 ps 1 title 'steps', "
          "$ratios using 1:3 with points pt 7 ps 1 title 'RHS evaluations', "
          "$ratios using ($1+0.15):4 with points pt 9 ps 1 title 'compute time'",
          regression.cases.size() + 0.5, tics);
      figures.push_back(std::move(figure));
    }
  }
  page.begin_section("plots", "Plots");
  if (figures.empty()) page.note("Nothing to plot.");
  page.begin_figures();
  for (Figure& figure : figures) {
    page::Plot plot{std::move(figure.data), page::plot_preamble() + figure.commands, 860, 400, figure.id};
    page.figure(std::move(plot), figure.caption);
  }
  page.end_figures();
  page.end_section();

  const std::string title = fmt::format("Regression {}: suite {} against baseline {}", regression.verdict,
                                        regression.suite_name, regression.baseline_name);
  const ReportFiles written = page.write(
      title, fmt::format("generated {} with {}", utc_time(storage::wall_clock_seconds()), gnuplot_version()),
      "Written by autogyro regress. Self-contained: no script, no external resource.");
  RegressionReportFiles files;
  files.html_path = written.html_path;
  files.csv_paths = written.csv_paths;
  files.figure_count = written.figure_count;
  files.warnings = written.warnings;
  return files;
}

}  // namespace autogyro::reports
