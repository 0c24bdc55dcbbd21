// The job page's sensitivity section: rank correlations of the KPIs with the sampled inputs.
#include "reports/job_page.h"

namespace autogyro::reports::job_page {

// ---- Batch: sensitivity ------------------------------------------------------------------------

void ReportBuilder::sensitivity_section() {
  begin_section("sensitivity", "Sensitivity to the sampled inputs");
  const std::vector<std::string> varied = varied_parameters();
  if (varied.empty()) {
    note("No sampled parameter varies across the runs, so there is nothing to correlate with (the runs differ by "
         "their wind seed only).");
    end_section();
    return;
  }
  std::vector<std::string> metrics;
  for (const Quantity& q : kMainMetrics) {
    if (data_.has_metric(std::string(q.name))) metrics.emplace_back(q.name);
  }
  auto pairs = [&](const std::string& parameter, const std::string& metric) {
    std::vector<double> x, y;
    std::vector<bool> failed;
    for (const RunRecord& run : data_.runs) {
      if (!JobData::is_finished(run)) continue;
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

  CsvTable table{"sensitivity", {"parameter", "metric", "n", "spearman_rho", "p_value"}, {}};
  std::vector<std::vector<std::string>> html;
  std::map<std::pair<std::string, std::string>, RankCorrelation> correlations;
  for (const std::string& parameter : varied) {
    std::vector<std::string> row = {"<code>" + html_escape(parameter) + "</code>"};
    for (const std::string& metric : metrics) {
      const auto [x, y, failed] = pairs(parameter, metric);
      const RankCorrelation r = spearman(x, y);
      correlations[{parameter, metric}] = r;
      table.rows.push_back({parameter, metric, std::to_string(r.n), csv_number(r.rho), csv_number(r.p_value)});
      std::string cell = html_escape(display(r.rho));
      if (std::isfinite(r.rho)) {
        const double alpha = std::min(0.85, std::fabs(r.rho)) * 0.6;
        const char* colour = r.rho >= 0 ? "31,119,180" : "214,39,40";
        cell = fmt::format("<span class=\"rho\" style=\"background: rgba({},{:.2f})\">{}</span>", colour, alpha, cell);
        if (std::isfinite(r.p_value) && r.p_value < 0.05) cell += "<span class=\"ci\">p = " + html_escape(display(r.p_value)) + "</span>";
      }
      row.push_back(cell);
    }
    html.push_back(std::move(row));
  }
  std::vector<std::string> header = {"parameter"};
  for (const std::string& metric : metrics) header.push_back("<code>" + html_escape(metric) + "</code>");
  add_table(table, html, header, {"text"},
            "Spearman rank correlation of each KPI with each sampled parameter that varies (p < 0.05 shown under rho; "
            "p from the t approximation). Blue: the KPI grows with the parameter; red: it falls.");

  // Scatter plots, strongest |rho| first when there are too many.
  struct Scatter {
    std::string parameter, metric;
    RankCorrelation r;
  };
  std::vector<Scatter> scatters;
  for (const std::string_view metric_view : kScatterMetrics) {
    const std::string metric(metric_view);
    if (!data_.has_metric(metric)) continue;
    for (const std::string& parameter : varied) scatters.push_back({parameter, metric, correlations[{parameter, metric}]});
  }
  if (static_cast<int>(scatters.size()) > kMaximumScatterPlots) {
    std::stable_sort(scatters.begin(), scatters.end(), [](const Scatter& a, const Scatter& b) {
      const double ra = std::isfinite(a.r.rho) ? std::fabs(a.r.rho) : -1, rb = std::isfinite(b.r.rho) ? std::fabs(b.r.rho) : -1;
      return ra > rb;
    });
    note(fmt::format("{} scatter plots would be drawn; the {} with the strongest |rho| are shown.", scatters.size(),
                     kMaximumScatterPlots));
    scatters.resize(kMaximumScatterPlots);
  }
  begin_figures(true);
  for (const Scatter& s : scatters) {
    const auto [x, y, failed] = pairs(s.parameter, s.metric);
    if (x.empty()) continue;
    Datablock done{"done", {}}, bad{"bad", {}};
    // At most kMaximumPlotPoints points per plot (every k-th run, every failed run).
    const std::size_t stride = (x.size() + kMaximumPlotPoints - 1) / kMaximumPlotPoints;
    std::size_t shown = 0;
    for (std::size_t k = 0; k < x.size(); ++k) {
      if (!failed[k] && k % stride != 0) continue;
      (failed[k] ? bad : done).rows.push_back({x[k], y[k]});
      ++shown;
    }
    PlotRequest plot;
    plot.width_px = 460;
    plot.height_px = 320;
    std::vector<Line> lines;
    if (!done.rows.empty()) {
      plot.data.push_back(done);
      lines.push_back({"done", "done", "with points pt 7 ps 0.7 lc rgb '#1f77b4'"});
    }
    if (!bad.rows.empty()) {
      plot.data.push_back(bad);
      lines.push_back({"bad", "failed", "with points pt 2 ps 1.0 lw 1.5 lc rgb '#d62728'"});
    }
    plot.commands = plot_lines(axis_settings(s.parameter, with_unit(metric_label(s.metric), metric_unit(s.metric))) +
                                   "set xtics rotate by -30\n",
                               lines);
    std::string caption = fmt::format("{} against {}: Spearman rho = {}", s.metric, s.parameter, display(s.r.rho));
    if (std::isfinite(s.r.p_value)) caption += fmt::format(" (p = {})", display(s.r.p_value));
    caption += fmt::format(", n = {}.", s.r.n);
    if (shown < x.size()) caption += fmt::format(" One run in {} and every failed run drawn ({} points).", stride, shown);
    figure(std::move(plot), caption);
  }
  end_figures();
  end_section();
}

}  // namespace autogyro::reports::job_page
