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

using page::csv_field;
using page::csv_number;
using page::utc_time;

struct Csv {
  std::string name;
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
};

void write_csv(const std::string& out_html, const Csv& table, RegressionReportFiles& files) {
  const std::string path = csv_path_for(out_html, table.name);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw ReportError("cannot write " + path);
  for (std::size_t k = 0; k < table.columns.size(); ++k) out << (k ? "," : "") << csv_field(table.columns[k]);
  out << "\r\n";
  for (const auto& row : table.rows) {
    for (std::size_t k = 0; k < row.size(); ++k) out << (k ? "," : "") << csv_field(row[k]);
    out << "\r\n";
  }
  if (!out.flush()) throw ReportError("cannot write " + path + " (disk full?)");
  files.csv_paths.push_back(path);
}

std::string html_table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows,
                       const std::string& csv_name, const std::string& out_html) {
  std::string html = "<div class=\"table-wrap\"><table>\n<thead><tr>";
  for (const std::string& column : header) html += "<th>" + html_escape(column) + "</th>";
  html += "</tr></thead>\n<tbody>\n";
  for (const auto& row : rows) {
    html += "<tr>";
    for (const std::string& cell : row) html += cell;
    html += "</tr>\n";
  }
  const std::string csv_file = std::filesystem::path(csv_path_for(out_html, csv_name)).filename().string();
  html += "</tbody></table></div>\n<p class=\"csv\">Table as CSV: <a href=\"" + html_escape(csv_file) + "\">" +
          html_escape(csv_file) + "</a></p>\n";
  return html;
}

std::string cell(const std::string& text, bool is_text = false) {
  return std::string(is_text ? "<td class=\"text\">" : "<td>").append(html_escape(text)).append("</td>");
}
std::string verdict_cell(const std::string& verdict) {
  return fmt::format("<td class=\"text verdict {}\">{}</td>", verdict == "PASS" ? "pass" : verdict == "DIFF" ? "diff" : "fail",
                     html_escape(verdict));
}

constexpr const char* kStyle = R"css(
body { margin: 0; background: #f4f5f7; color: #1d232b; line-height: 1.45;
  font-family: "DejaVu Sans", "Liberation Sans", Arial, Helvetica, sans-serif; font-size: 15px; }
header { background: #1f3b57; color: #fff; padding: 1.2rem 2rem; }
header h1 { margin: 0 0 0.25rem; font-size: 1.5rem; font-weight: 600; }
header p { margin: 0; opacity: 0.9; }
main { max-width: 1400px; margin: 0 auto; padding: 0.5rem 2rem 3rem; }
section { background: #fff; border: 1px solid #d5d9df; border-radius: 8px; padding: 0.8rem 1.4rem 1.1rem; margin: 1.1rem 0; }
h2 { font-size: 1.25rem; margin: 0.3rem 0 0.8rem; color: #1f3b57; border-bottom: 2px solid #e4e8ee; }
.table-wrap { overflow-x: auto; }
table { border-collapse: collapse; font-size: 0.86rem; font-variant-numeric: tabular-nums; }
th, td { padding: 0.28rem 0.6rem; border-bottom: 1px solid #e6e9ed; text-align: right; vertical-align: top; }
th { background: #eef1f5; font-weight: 600; white-space: nowrap; }
.text { text-align: left; }
.verdict { font-weight: 700; }
.pass { color: #1b7a35; } .diff { color: #b35c00; } .fail { color: #b3261e; }
.big { font-size: 1.6rem; font-weight: 700; }
figure { margin: 0.8rem 0; } figcaption { font-size: 0.85rem; color: #4a5562; }
.csv { font-size: 0.8rem; color: #4a5562; }
.warning { color: #b3261e; }
)css";

struct Figure {
  std::string id;
  std::vector<Datablock> data;
  std::string commands;
  std::string caption;
};

}  // namespace

RegressionReportFiles write_regression_report(const storage::RegressionRecord& regression, const std::string& out_html) {
  RegressionReportFiles files;
  files.html_path = out_html;
  std::string body;

  // Summary.
  body += fmt::format(
      "<section id=\"summary\"><h2>Summary</h2><p class=\"big verdict {}\">{}</p><p>{}</p></section>\n",
      regression.verdict == "PASS" ? "pass" : regression.verdict == "DIFF" ? "diff" : "fail", html_escape(regression.verdict),
      html_escape(fmt::format("Suite '{}' against baseline '{}': {} PASS, {} DIFF, {} FAIL of {} cases; regression run {} at {}; "
                              "suite hash {}",
                              regression.suite_name, regression.baseline_name, regression.pass_count, regression.diff_count,
                              regression.fail_count, regression.cases.size(), regression.id, utc_time(regression.created_at),
                              regression.suite_hash)));

  // Provenance side by side.
  {
    Csv csv{"provenance", {"source", "field", "value"}, {}};
    const auto base = page::flatten_json_fields(regression.baseline_provenance_json);
    const auto now = page::flatten_json_fields(regression.provenance_json);
    std::map<std::string, std::pair<std::string, std::string>> joined;
    for (const auto& [key, value] : base) joined[key].first = value;
    for (const auto& [key, value] : now) joined[key].second = value;
    for (const auto& [key, value] : base) csv.rows.push_back({"baseline", key, value});
    for (const auto& [key, value] : now) csv.rows.push_back({"current", key, value});
    std::vector<std::vector<std::string>> rows;
    for (const auto& [key, values] : joined) {
      rows.push_back({cell(key, true), cell(values.first, true), cell(values.second, true),
                      cell(values.first == values.second ? "" : "differs", true)});
    }
    write_csv(out_html, csv, files);
    body += "<section id=\"provenance\"><h2>Provenance</h2>\n" +
            html_table({"field", "baseline", "current", ""}, rows, "provenance", out_html) + "</section>\n";
  }

  // Cases.
  {
    Csv csv{"cases", {"case", "kind", "verdict", "job_id", "quantities", "worst_name", "worst_relative", "bitwise_identical", "message"}, {}};
    std::vector<std::vector<std::string>> rows;
    for (const storage::CaseVerdict& verdict : regression.cases) {
      std::size_t count = 0;
      for (const auto& quantity : verdict.quantities) count += quantity.category != "cost";
      csv.rows.push_back({verdict.name, verdict.kind, verdict.verdict, std::to_string(verdict.job_id), std::to_string(count),
                          verdict.worst_name, csv_number(verdict.worst_relative), verdict.bitwise_identical ? "1" : "0",
                          verdict.message});
      rows.push_back({cell(verdict.name, true), cell(verdict.kind, true), verdict_cell(verdict.verdict),
                      cell(verdict.job_id > 0 ? std::to_string(verdict.job_id) : ""), cell(std::to_string(count)),
                      cell(verdict.worst_name, true), cell(display(verdict.worst_relative)),
                      cell(verdict.bitwise_identical ? "yes" : "no", true), cell(verdict.message, true)});
    }
    write_csv(out_html, csv, files);
    body += "<section id=\"cases\"><h2>Cases</h2>\n" +
            html_table({"case", "kind", "verdict", "job", "quantities", "worst", "worst rel. difference", "bitwise identical",
                        "message"},
                       rows, "cases", out_html) +
            "</section>\n";
  }

  // Quantities and cost.
  const std::vector<std::string> columns = {"case", "name", "category", "baseline", "current", "difference", "tolerance", "verdict", "note"};
  Csv quantities{"quantities", columns, {}};
  Csv cost{"cost", columns, {}};
  std::vector<std::vector<std::string>> quantity_rows, cost_rows;
  for (const storage::CaseVerdict& verdict : regression.cases) {
    for (const storage::ComparedQuantity& q : verdict.quantities) {
      std::vector<std::string> row = {verdict.name, q.name, q.category, csv_number(q.baseline), csv_number(q.current),
                                      csv_number(q.difference), csv_number(q.tolerance), q.verdict, q.note};
      std::vector<std::string> html = {cell(verdict.name, true), cell(q.name, true), cell(q.category, true),
                                       cell(display(q.baseline)), cell(display(q.current)), cell(display(q.difference)),
                                       cell(display(q.tolerance)), verdict_cell(q.verdict), cell(q.note, true)};
      if (q.category == "cost") {
        html.insert(html.begin() + 6, cell(q.baseline > 0 ? display(q.current / q.baseline) : display(NAN)));
        cost.rows.push_back(std::move(row));
        cost_rows.push_back(std::move(html));
      } else {
        quantities.rows.push_back(std::move(row));
        quantity_rows.push_back(std::move(html));
      }
    }
  }
  write_csv(out_html, quantities, files);
  write_csv(out_html, cost, files);
  body += "<section id=\"quantities\"><h2>Compared quantities</h2>\n<p>A result passes when |current - baseline| &le; "
          "abs + rel |baseline| (the tolerance column), or, for the means of a batch, when the Welch interval of the "
          "difference contains 0.</p>\n" +
          html_table({"case", "quantity", "category", "baseline", "current", "difference", "tolerance", "verdict", "note"},
                     quantity_rows, "quantities", out_html) +
          "</section>\n";
  body += "<section id=\"cost\"><h2>Cost</h2>\n<p>Only more cost is a regression: the tolerance is the allowed "
          "increase.</p>\n" +
          html_table({"case", "quantity", "category", "baseline", "current", "difference", "ratio", "allowed increase", "verdict", "note"},
                     cost_rows, "cost", out_html) +
          "</section>\n";

  // Figures.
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
  body += "<section id=\"plots\"><h2>Plots</h2>\n";
  if (figures.empty()) body += "<p>Nothing to plot.</p>\n";
  for (const Figure& figure : figures) {
    body += "<figure id=\"figure-" + figure.id + "\">";
    try {
      body += prefix_svg_ids(render_svg(figure.data, figure.commands, 860, 400), figure.id);
      ++files.figure_count;
    } catch (const PlotError& error) {
      files.warnings.push_back(figure.id + ": " + error.what());
      body += "<p class=\"warning\">" + html_escape(std::string("figure not drawn: ") + error.what()) + "</p>";
    }
    body += "<figcaption>" + html_escape(figure.caption) + "</figcaption></figure>\n";
  }
  body += "</section>\n";

  const std::string title = fmt::format("Regression {}: suite {} against baseline {}", regression.verdict,
                                        regression.suite_name, regression.baseline_name);
  std::string page = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>";
  page.append(html_escape(title)).append("</title>\n<style>").append(kStyle).append("</style>\n</head>\n<body>\n<header><h1>");
  page.append(html_escape(title)).append("</h1><p>");
  page.append(html_escape(fmt::format("generated {} with {}", utc_time(storage::wall_clock_seconds()), gnuplot_version())));
  page.append("</p></header>\n<main>\n").append(body).append("</main>\n</body>\n</html>\n");
  std::ofstream out(out_html, std::ios::binary | std::ios::trunc);
  if (!out) throw ReportError("cannot write " + out_html);
  out << page;
  if (!out.flush()) throw ReportError("cannot write " + out_html + " (disk full?)");
  return files;
}

}  // namespace autogyro::reports
