#include "reports/regression_report.h"

#include <fmt/format.h>

#include <cmath>
#include <ctime>
#include <filesystem>
#include <map>
#include <fstream>
#include <limits>
#include <set>
#include <tuple>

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

const char* const kFailsAsBaselineText = "fails as baseline";

std::string case_verdict_html(const storage::CaseVerdict& verdict) {
  std::string cell = verdict_text(verdict.verdict);
  if (fails_as_baseline(verdict)) cell += " <span class=\"verdict diff\">fails as baseline</span>";
  return cell;
}

// The relative difference of a compared result: |cur - base| / |base| (|cur - base| for a zero
// baseline); 0 for an exact match or two non-finite values; +inf when only one side is finite.
double relative_of(const storage::ComparedQuantity& q) {
  if (std::isnan(q.baseline) && std::isnan(q.current)) return 0.0;
  if (q.difference == 0.0) return 0.0;
  const double relative = std::fabs(q.difference) / (q.baseline != 0 ? std::fabs(q.baseline) : 1.0);
  return std::isnan(relative) ? std::numeric_limits<double>::infinity() : relative;
}

}  // namespace

bool fails_as_baseline(const storage::CaseVerdict& verdict) {
  if (verdict.verdict != "PASS") return false;
  return verdict.current.failed_count > 0 || verdict.message.rfind(kFailsAsBaselineText, 0) == 0;
}

RegressionReportFiles write_regression_report(const storage::RegressionRecord& regression, const std::string& out_html) {
  page::ReportPage page(out_html);

  // The verdict first: the suite's answer, the cases that did not pass, the PASSes that fail as
  // their baseline did, the worst result difference.
  {
    std::vector<const storage::CaseVerdict*> flagged, offenders;
    std::size_t identical = 0;
    const storage::CaseVerdict* worst = nullptr;
    for (const storage::CaseVerdict& verdict : regression.cases) {
      if (fails_as_baseline(verdict)) flagged.push_back(&verdict);
      if (verdict.verdict != "PASS") offenders.push_back(&verdict);
      identical += verdict.bitwise_identical;
      if (!verdict.worst_name.empty() && (worst == nullptr || verdict.worst_relative > worst->worst_relative)) worst = &verdict;
    }
    page::Verdict v;
    v.state = regression.verdict == "PASS" ? (flagged.empty() ? page::Verdict::State::kPass : page::Verdict::State::kWarn)
              : regression.verdict == "DIFF" ? page::Verdict::State::kWarn
                                             : page::Verdict::State::kFail;
    v.headline = fmt::format("{}: {} PASS, {} DIFF, {} FAIL of {} cases{} (suite '{}' against baseline '{}')", regression.verdict,
                             regression.pass_count, regression.diff_count, regression.fail_count, regression.cases.size(),
                             flagged.empty() ? "" : fmt::format("; {} PASS{} {} as {} baseline", flagged.size(), flagged.size() == 1 ? "" : "es",
                                                                flagged.size() == 1 ? "fails" : "fail", flagged.size() == 1 ? "its" : "their"),
                             regression.suite_name, regression.baseline_name);
    for (const storage::CaseVerdict* verdict : offenders) {
      v.points.push_back(fmt::format("{} <b>{}</b>: {}", verdict_text(verdict->verdict), text(verdict->name), text(verdict->message)));
    }
    for (const storage::CaseVerdict* verdict : flagged) {
      v.points.push_back(fmt::format("{} <b>{}</b>: its runs failed now and in the baseline, so it passes without flying: {}",
                                     case_verdict_html(*verdict), text(verdict->name), text(verdict->message)));
    }
    if (worst != nullptr) {
      v.points.push_back(fmt::format("Worst result difference: <code>{}</code> of <b>{}</b>, relative {}; {} of {} cases bitwise "
                                     "identical to the baseline.",
                                     text(worst->worst_name), text(worst->name),
                                     text(worst->worst_relative == 0 ? std::string("0 (identical)") : display(worst->worst_relative)),
                                     identical, regression.cases.size()));
    }
    v.points.push_back(text(fmt::format("Regression run {} at {}; suite hash {}.", regression.id, utc_time(regression.created_at),
                                        regression.suite_hash)));
    page.verdict(v);
  }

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
    page::Table csv{"cases",
                    {"case", "kind", "verdict", "job_id", "quantities", "worst_name", "worst_relative", "bitwise_identical",
                     "fails_as_baseline", "message"},
                    {}};
    std::vector<std::vector<std::string>> rows;
    for (const storage::CaseVerdict& verdict : regression.cases) {
      std::size_t count = 0;
      for (const auto& quantity : verdict.quantities) count += quantity.category != "cost";
      csv.rows.push_back({verdict.name, verdict.kind, verdict.verdict, std::to_string(verdict.job_id), std::to_string(count),
                          verdict.worst_name, csv_number(verdict.worst_relative), verdict.bitwise_identical ? "1" : "0",
                          fails_as_baseline(verdict) ? "1" : "0", verdict.message});
      rows.push_back({text(verdict.name), text(verdict.kind), case_verdict_html(verdict),
                      text(verdict.job_id > 0 ? std::to_string(verdict.job_id) : ""), text(std::to_string(count)),
                      text(verdict.worst_name), text(display(verdict.worst_relative)),
                      text(verdict.bitwise_identical ? "yes" : "no"), text(verdict.message)});
    }
    page.begin_section("cases", "Cases");
    page.table(csv, rows,
               {"case", "kind", "verdict", "job", "quantities", "worst", "worst rel. difference", "bitwise identical", "message"},
               {"text", "text", "text", "", "", "text", "", "text", "text"},
               "One row per case of the suite. A PASS marked 'fails as baseline' passes because its runs failed now exactly as "
               "they failed in the baseline: nothing was flown to compare.");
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
    // Relative differences on a log axis with each quantity's tolerance (relative to its baseline)
    // as a dash; exact zeros cannot sit on a log axis, so they go on a floor line of their own,
    // below every other value, labelled "identical".
    Datablock pass{"pass", {}}, diff{"diff", {}}, zero{"identical", {}}, tolerance{"tolerance", {}}, infinite{"unbounded", {}};
    std::vector<std::pair<double, double>> case_spans;  // first and last index of each case's quantities
    std::vector<std::string> case_names;
    double index = 0, smallest = std::numeric_limits<double>::infinity(), largest = 0;
    std::vector<std::tuple<double, double, bool>> nonzero;  // (index, relative, passed)
    for (const storage::CaseVerdict& verdict : regression.cases) {
      const double first = index + 1;
      for (const storage::ComparedQuantity& q : verdict.quantities) {
        if (q.category == "cost" || std::isnan(q.baseline)) continue;
        ++index;
        const double relative = relative_of(q);
        const double scale = q.baseline != 0 ? std::fabs(q.baseline) : 1.0;
        const double relative_tolerance = q.tolerance / scale;
        if (std::isfinite(relative_tolerance) && relative_tolerance > 0) {
          tolerance.rows.push_back({index - 0.4, relative_tolerance});
          tolerance.rows.push_back({index + 0.4, relative_tolerance});
          tolerance.rows.push_back({});
          smallest = std::min(smallest, relative_tolerance);
          largest = std::max(largest, relative_tolerance);
        }
        if (relative == 0.0) {
          zero.rows.push_back({index, 0.0});
        } else if (!std::isfinite(relative)) {
          infinite.rows.push_back({index, 0.0});
        } else {
          nonzero.emplace_back(index, relative, q.verdict == "PASS");
          smallest = std::min(smallest, relative);
          largest = std::max(largest, relative);
        }
      }
      if (index >= first) {
        case_spans.emplace_back(first, index);
        case_names.push_back(verdict.name);
      }
    }
    if (index > 0) {
      if (!std::isfinite(smallest)) smallest = largest = 1e-9;
      const double floor_y = std::pow(10.0, std::floor(std::log10(smallest)) - 2);  // two decades below everything
      const double top_y = std::pow(10.0, std::ceil(std::log10(std::max(largest, smallest))) + 1);
      for (auto& row : zero.rows) row[1] = floor_y;
      for (auto& row : infinite.rows) row[1] = top_y / 2;
      for (const auto& [x, relative, passed] : nonzero) (passed ? pass : diff).rows.push_back({x, relative});
      std::string tics, arrows;
      for (std::size_t k = 0; k < case_spans.size(); ++k) {
        tics.append(k ? ", " : "").append(fmt::format("{} {}", page::gnuplot_quote(case_names[k]), 0.5 * (case_spans[k].first + case_spans[k].second)));
        if (k > 0) arrows += fmt::format("set arrow from {0}, graph 0 to {0}, graph 1 nohead lc rgb '#bbbbbb' dt 3\n", case_spans[k].first - 0.5);
      }
      std::vector<std::string> parts;
      Figure figure{"relative-differences", {}, {}, {}};
      figure.data.push_back({"floor", {{0.5, floor_y}, {index + 0.5, floor_y}}});
      parts.push_back("$floor using 1:2 with lines lw 1 dt 2 lc rgb '#1b7a35' title 'floor: difference exactly 0 (not to scale)'");
      if (!tolerance.rows.empty()) {
        parts.push_back("$tolerance using 1:2 with lines lw 2 lc rgb '#c62828' title 'tolerance (abs + rel |baseline|) / |baseline|'");
        figure.data.push_back(tolerance);
      }
      if (!zero.rows.empty()) {
        parts.push_back(fmt::format("$identical using 1:2 with points pt 6 ps 1.0 lc rgb '#1b7a35' title {}",
                                    page::gnuplot_quote(fmt::format("identical ({})", zero.rows.size()))));
        figure.data.push_back(zero);
      }
      if (!pass.rows.empty()) {
        parts.push_back(fmt::format("$pass using 1:2 with points pt 7 ps 0.7 lc rgb '#1b7a35' title {}",
                                    page::gnuplot_quote(fmt::format("PASS, nonzero ({})", pass.rows.size()))));
        figure.data.push_back(pass);
      }
      if (!diff.rows.empty()) {
        parts.push_back(fmt::format("$diff using 1:2 with points pt 7 ps 0.9 lc rgb '#b3261e' title {}",
                                    page::gnuplot_quote(fmt::format("DIFF/FAIL ({})", diff.rows.size()))));
        figure.data.push_back(diff);
      }
      if (!infinite.rows.empty()) {
        parts.push_back(fmt::format("$unbounded using 1:2 with points pt 9 ps 1.1 lc rgb '#b3261e' title {}",
                                    page::gnuplot_quote(fmt::format("off scale: one side not finite ({})", infinite.rows.size()))));
        figure.data.push_back(infinite);
      }
      std::string plot;
      for (std::size_t k = 0; k < parts.size(); ++k) plot.append(k ? ", \\\n     " : "").append(parts[k]);
      figure.caption = fmt::format("Relative difference |current - baseline| / |baseline| of every compared result (log scale), "
                                   "grouped by case, with each quantity's tolerance as a red dash: a point below its dash passes. "
                                   "{} of {} results are exactly equal to the baseline: they are drawn on the floor line at {:g}, "
                                   "which stands for 0, not for that value.",
                                   zero.rows.size(), static_cast<std::size_t>(index), floor_y);
      figure.commands = fmt::format("set logscale y\nset format y '%.0e'\nset yrange [{}:{}]\nset xrange [0.5:{}]\n"
                                    "set xtics ({}) rotate by -20 font ',9'\nset bmargin 6\nset key top left\n{}"
                                    "set xlabel 'compared result, by case'\nset ylabel 'relative difference [-]'\nplot {}",
                                    floor_y / 3, top_y, index + 0.5, tics, arrows, plot);
      figures.push_back(std::move(figure));
    }
  }
  {
    // Cost ratios with the allowed increase of each case and quantity (1 + tolerance / baseline).
    Datablock ratios{"ratios", {}}, allowed{"allowed", {}};
    std::string tics;
    bool any = false;
    for (std::size_t k = 0; k < regression.cases.size(); ++k) {
      std::vector<double> row = {static_cast<double>(k + 1), NAN, NAN, NAN};
      for (const storage::ComparedQuantity& q : regression.cases[k].quantities) {
        if (q.category != "cost" || !(q.baseline > 0)) continue;
        const int column = q.name == "steps" ? 1 : q.name == "rhs_evaluations" ? 2 : 3;
        row[column] = q.current / q.baseline;
        const double offset = column == 1 ? -0.15 : column == 2 ? 0.0 : 0.15;
        if (std::isfinite(q.tolerance)) {
          allowed.rows.push_back({k + 1 + offset - 0.07, 1 + q.tolerance / q.baseline});
          allowed.rows.push_back({k + 1 + offset + 0.07, 1 + q.tolerance / q.baseline});
          allowed.rows.push_back({});
        }
        any = true;
      }
      ratios.rows.push_back(row);
      tics.append(k ? ", " : "").append(fmt::format("{} {}", page::gnuplot_quote(regression.cases[k].name), k + 1));
    }
    if (any) {
      Figure figure{"cost-ratios", {ratios}, {}, "Cost of the current run over the baseline's, per case (1 = unchanged), with "
                                                  "each quantity's allowed increase as a red dash (only more cost is a regression)."};
      std::string allowed_plot;
      if (!allowed.rows.empty()) {
        figure.data.push_back(allowed);
        allowed_plot = ", \\\n     $allowed using 1:2 with lines lw 2 lc rgb '#c62828' title 'allowed increase'";
      }
      figure.commands = fmt::format(
          "set grid\nset key top left\nset xrange [0.5:{}]\nset xtics ({}) rotate by -20 font ',9'\nset bmargin 6\n"
          "set xlabel 'case'\nset ylabel 'current / baseline [-]'\n"
          "set arrow from graph 0, first 1 to graph 1, first 1 nohead lc rgb '#888888'\n"
          "plot $ratios using ($1-0.15):2 with points pt 5 ps 1 title 'steps', \\\n"
          "     $ratios using 1:3 with points pt 7 ps 1 title 'RHS evaluations', \\\n"
          "     $ratios using ($1+0.15):4 with points pt 9 ps 1 title 'compute time'{}",
          regression.cases.size() + 0.5, tics, allowed_plot);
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
