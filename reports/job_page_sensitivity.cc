// The job page's sensitivity section: rank correlations of the KPIs with the sampled inputs, as one
// tornado chart (ranked horizontal bars of Spearman's rho per input, p-values beside them), a
// narrow table, and scatter plots of the few strongest pairs.
#include "reports/job_page.h"

namespace autogyro::reports::job_page {

namespace {

constexpr std::size_t kTornadoMetrics = 3;  // KPIs per input in the chart
constexpr std::size_t kTableMetrics = 5;    // KPI columns of the HTML table (the CSV has every KPI)
constexpr std::size_t kScatterPlots = 4;    // the strongest pairs

// The KPIs the sensitivity is judged on, most important first; only those stored.
std::vector<std::string> sensitivity_metrics(const JobData& data) {
  std::vector<std::string> out;
  for (const char* name : {"settled_deficit_mean_m", "time_above_tension_limit_s", "tension_max_n", "settled_constrained_deficit_mean_m",
                           "mu_min", "altitude_deficit_mean_m", "e_zmax_rms_m", "pitch_tracking_rms_deg", "tension_p99_n",
                           "brake_saturation_fraction", "energy_harvested_j"}) {
    if (data.has_metric(name)) out.emplace_back(name);
  }
  // altitude_deficit_mean_m stands in for the settled deficit in jobs stored without it.
  if (!data.has_metric("settled_deficit_mean_m")) {
    std::erase(out, std::string("altitude_deficit_mean_m"));
    if (data.has_metric("altitude_deficit_mean_m")) out.insert(out.begin(), "altitude_deficit_mean_m");
  }
  return out;
}

// A KPI's short name for a column or legend, with its unit.
std::string short_label(const std::string& metric) {
  static const std::map<std::string, std::string> kShort = {
      {"settled_deficit_mean_m", "settled deficit"},       {"settled_constrained_deficit_mean_m", "deficit below z_c"},
      {"time_above_tension_limit_s", "time above T limit"}, {"tension_max_n", "peak tension"},
      {"tension_p99_n", "P99 tension"},                    {"mu_min", "lowest mu"},
      {"altitude_deficit_mean_m", "mean deficit"},         {"e_zmax_rms_m", "e_zmax RMS"},
      {"pitch_tracking_rms_deg", "pitch error RMS"},       {"brake_saturation_fraction", "brake saturation"},
      {"energy_harvested_j", "energy"}};
  const auto found = kShort.find(metric);
  return with_unit(found != kShort.end() ? found->second : metric, metric_unit(metric));
}

std::string p_text(const RankCorrelation& r) {
  if (!std::isfinite(r.p_value)) return "p \u2013";
  return fmt::format("p = {} ({})", r.p_value < 1e-4 ? std::string("< 0.0001") : display(r.p_value), to_string(r.p_method));
}

}  // namespace

void ReportBuilder::sensitivity_section() {
  // A job that compares values (laws, or another each key's values): the sensitivity within each
  // value, never across them (the value's own effect would pass for an input's).
  const auto [groups, noun] = compared_groups();
  if (groups.size() <= 1) {
    sensitivity_of(nullptr, "", "");
    return;
  }
  for (std::size_t k = 0; k < groups.size(); ++k) sensitivity_of(&groups[k], noun, fmt::format("-{}", k + 1));
}

void ReportBuilder::sensitivity_of(const FlownLaw* group, const std::string& noun, const std::string& suffix) {
  begin_section("sensitivity" + suffix,
                group == nullptr ? std::string("Sensitivity to the sampled inputs")
                                 : fmt::format("Sensitivity to the sampled inputs, {} {}", noun, group->mode));
  const std::set<std::int64_t> members = group == nullptr ? std::set<std::int64_t>() : std::set<std::int64_t>(group->runs.begin(), group->runs.end());
  const auto in_group = [&](std::int64_t run) { return group == nullptr || members.count(run) > 0; };
  std::vector<std::string> varied;
  for (const std::string& name : varied_parameters()) {  // those that vary within the group
    std::set<double> distinct;
    for (const auto& [run, values] : data_.parameters) {
      if (!in_group(run)) continue;
      if (const auto found = values.find(name); found != values.end()) distinct.insert(found->second);
    }
    if (distinct.size() > 1) varied.push_back(name);
  }
  if (varied.empty()) {
    note("No sampled parameter varies across the runs, so there is nothing to correlate with (the runs differ by "
         "their wind seed only).");
    end_section();
    return;
  }
  const std::vector<std::string> metrics = sensitivity_metrics(data_);
  auto pairs = [&](const std::string& parameter, const std::string& metric) {
    std::vector<double> x, y;
    std::vector<bool> failed;
    for (const RunRecord& run : data_.runs) {
      if (!JobData::is_finished(run) || !in_group(run.run_index)) continue;
      const auto p = data_.parameters.find(run.run_index);
      if (p == data_.parameters.end()) continue;
      const auto value = p->second.find(parameter);
      const auto m = data_.metric(run.run_index, metric);
      if (value == p->second.end() || !std::isfinite(value->second) || !m) continue;
      x.push_back(value->second);
      y.push_back(*m);
      failed.push_back(run.status == RunStatus::kFailed);
    }
    return std::make_tuple(x, y, failed);
  };

  std::map<std::pair<std::string, std::string>, RankCorrelation> correlations;
  CsvTable table{"sensitivity" + suffix, {"parameter", "metric", "n", "spearman_rho", "p_value", "p_method"}, {}};
  for (const std::string& parameter : varied) {
    for (const std::string& metric : metrics) {
      const auto [x, y, failed] = pairs(parameter, metric);
      const RankCorrelation r = spearman(x, y);
      correlations[{parameter, metric}] = r;
      table.rows.push_back({parameter, metric, std::to_string(r.n), csv_number(r.rho), csv_number(r.p_value), to_string(r.p_method)});
    }
  }
  auto strength = [&](const std::string& parameter, std::size_t metric_count) {
    double best = -1;
    for (std::size_t m = 0; m < std::min(metric_count, metrics.size()); ++m) {
      const double rho = correlations[{parameter, metrics[m]}].rho;
      if (std::isfinite(rho)) best = std::max(best, std::fabs(rho));
    }
    return best;
  };
  std::vector<std::string> ranked = varied;
  std::stable_sort(ranked.begin(), ranked.end(),
                   [&](const std::string& a, const std::string& b) { return strength(a, kTornadoMetrics) > strength(b, kTornadoMetrics); });

  // The tornado chart: one row per input (strongest at the top), one bar per KPI.
  if (!metrics.empty()) {
    const std::size_t shown = std::min(kTornadoMetrics, metrics.size());
    PlotRequest plot;
    plot.id = "tornado" + suffix;
    const double bar = 0.8 / static_cast<double>(shown);
    std::string tics = "set ytics (";
    std::vector<std::string> items;
    std::string labels;
    for (std::size_t m = 0; m < shown; ++m) {
      Datablock block{fmt::format("m{}", m), {}};
      for (std::size_t i = 0; i < ranked.size(); ++i) {
        const RankCorrelation& r = correlations[{ranked[i], metrics[m]}];
        const double centre = static_cast<double>(ranked.size() - 1 - i) + 0.4 - bar * (static_cast<double>(m) + 0.5);
        if (!std::isfinite(r.rho)) continue;
        block.rows.push_back({r.rho / 2, centre, std::fabs(r.rho) / 2, bar * 0.45});
        labels += fmt::format("set label {} at first {}, first {} {} font ',8' tc rgb '#333333'\n",
                              page::gnuplot_quote(fmt::format(" {} ", std::isfinite(r.p_value) ? (r.p_value < 1e-4 ? "p<0.0001" : "p=" + display(r.p_value)) : "")),
                              r.rho, centre, r.rho >= 0 ? "left" : "right");
      }
      if (block.rows.empty()) continue;
      plot.data.push_back(block);
      items.push_back(fmt::format("${} using 1:2:3:4 with boxxyerror fs solid 0.75 noborder lc rgb '{}' title {}", block.name,
                                  page::colour(m), page::gnuplot_quote(short_label(metrics[m]))));
    }
    for (std::size_t i = 0; i < ranked.size(); ++i) {
      tics += (i ? ", " : "") + page::gnuplot_quote(input_label(ranked[i])) + fmt::format(" {}", ranked.size() - 1 - i);
    }
    tics += ")\n";
    if (!items.empty()) {
      plot.width_px = 900;
      plot.height_px = std::max(300, 120 + 70 * static_cast<int>(ranked.size()));
      std::string commands = page::plot_preamble() + "set xlabel 'Spearman rank correlation rho with the input [-]'\nunset ylabel\n" +
                             tics + labels +
                             fmt::format("set xrange [-1.3:1.3]\nset yrange [-0.6:{}]\nset lmargin 44\nset grid noytics\n"
                                         "set xzeroaxis lt 1 lc rgb '#444444'\nset arrow from 0, graph 0 to 0, graph 1 nohead lc rgb '#444444'\n",
                                         static_cast<double>(ranked.size()) - 0.4);
      commands += "plot ";
      for (std::size_t k = 0; k < items.size(); ++k) commands += (k ? ", \\\n     " : "") + items[k];
      plot.commands = commands + "\n";
      figure(std::move(plot),
             fmt::format("Tornado chart: Spearman's rho of the {} against each sampled input, strongest input at the top; "
                         "two-sided p beside each bar (exact by enumeration for n <= 9 untied, the Edgeworth series of AS 89 "
                         "for larger untied samples, else Student's t); n = {} finished runs. Bars to the right: the KPI "
                         "grows with the input{}.",
                         shown == 1 ? short_label(metrics[0]) : "key KPIs", group == nullptr ? data_.finished : data_.finished_count(group->runs),
                         group == nullptr ? std::string() : fmt::format("; the runs of {} {} only", noun, group->mode)));
    }
  }

  // A narrow table: one row per input, one column per key KPI (rho, p under it).
  const std::size_t columns = std::min(kTableMetrics, metrics.size());
  std::vector<std::vector<std::string>> html;
  for (const std::string& parameter : ranked) {
    std::vector<std::string> row = {html_escape(input_label(parameter))};
    for (std::size_t m = 0; m < columns; ++m) {
      const RankCorrelation& r = correlations[{parameter, metrics[m]}];
      std::string cell = html_escape(display(r.rho));
      if (std::isfinite(r.rho)) {
        const double alpha = std::min(0.85, std::fabs(r.rho)) * 0.6;
        const char* colour = r.rho >= 0 ? "31,119,180" : "214,39,40";
        cell = fmt::format("<span class=\"rho\" style=\"background: rgba({},{:.2f})\">{}</span>", colour, alpha, cell);
      }
      row.push_back(cell + "<span class=\"ci\">" + html_escape(p_text(r)) + "</span>");
    }
    html.push_back(std::move(row));
  }
  std::vector<std::string> header = {"input"};
  for (std::size_t m = 0; m < columns; ++m) header.push_back(html_escape(short_label(metrics[m])));
  add_table(table, html, header, {"text"},
            "Spearman's rho of each key KPI with each sampled input that varies, p-value and its method under it; the "
            "CSV has every KPI. Blue: the KPI grows with the input; red: it falls.");

  // Scatter plots of the strongest pairs.
  struct Scatter {
    std::string parameter, metric;
    RankCorrelation r;
  };
  std::vector<Scatter> scatters;
  for (const auto& [key, r] : correlations) {
    if (std::isfinite(r.rho)) scatters.push_back({key.first, key.second, r});
  }
  std::stable_sort(scatters.begin(), scatters.end(), [](const Scatter& a, const Scatter& b) { return std::fabs(a.r.rho) > std::fabs(b.r.rho); });
  if (scatters.size() > kScatterPlots) scatters.resize(kScatterPlots);
  if (!scatters.empty()) page_.raw_html(fmt::format("<h3>The {} strongest pairs</h3>\n", scatters.size()));
  begin_figures(true);
  for (const Scatter& s : scatters) {
    const auto [x, y, failed] = pairs(s.parameter, s.metric);
    Datablock done{"done", {}}, bad{"bad", {}};
    const std::size_t stride = (x.size() + kMaximumPlotPoints - 1) / kMaximumPlotPoints;
    for (std::size_t k = 0; k < x.size(); ++k) {
      if (!failed[k] && k % stride != 0) continue;
      (failed[k] ? bad : done).rows.push_back({x[k], y[k]});
    }
    PlotRequest plot;
    plot.width_px = 520;
    plot.height_px = 360;
    std::vector<Line> lines;
    if (!done.rows.empty()) {
      plot.data.push_back(done);
      lines.push_back({"done", "done", "with points pt 7 ps 0.8 lc rgb '#1f77b4'"});
    }
    if (!bad.rows.empty()) {
      plot.data.push_back(bad);
      lines.push_back({"bad", "failed", "with points pt 2 ps 1.1 lw 1.5 lc rgb '#d62728'"});
    }
    const bool tension = s.metric == "tension_max_n";
    std::string settings = axis_settings(input_label(s.parameter), short_label(s.metric)) +
                           "set xtics rotate by -30 font ',9'\nset format x '%.3g'\nset bmargin 5\n";
    if (tension && !x.empty()) {
      const auto [low, high] = std::minmax_element(x.begin(), x.end());
      plot.data.push_back(Datablock{"limit", {{*low, limits_.tension_limit_n}, {*high, limits_.tension_limit_n}}});
      lines.push_back({"limit", fmt::format("limit {} N", display(limits_.tension_limit_n)), "with lines lw 2 dt 2 lc rgb '#b3261e'"});
    }
    plot.commands = plot_lines(settings, lines);
    figure(std::move(plot), fmt::format("{} against {}: rho = {}, {}, n = {}{}.", short_label(s.metric), input_label(s.parameter),
                                        display(s.r.rho), p_text(s.r), s.r.n,
                                        tension ? fmt::format("; dashed: the limit {} N", display(limits_.tension_limit_n)) : ""));
  }
  end_figures();
  end_section();
}

}  // namespace autogyro::reports::job_page
