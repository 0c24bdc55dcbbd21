// The job page's run sections: the worst runs, their overlays, the run list, and the campaign notice.
#include "reports/job_page.h"

namespace autogyro::reports::job_page {

// ---- Batch: worst runs and overlays ------------------------------------------------------------

std::vector<std::pair<std::int64_t, double>> worst(const JobData& data, const std::string& metric, std::size_t count) {
  std::vector<std::pair<std::int64_t, double>> values = data.values(metric);
  std::stable_sort(values.begin(), values.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  if (values.size() > count) values.resize(count);
  return values;
}

void ReportBuilder::worst_runs_section() {
  begin_section("worst-runs", "Worst runs");
  CsvTable table{"worst-runs",
                 {"criterion", "rank", "run_index", "seed", "value", "status", "failure_reason", "parameters_json", "replay_command"},
                 {}};
  std::vector<std::vector<std::string>> html;
  for (const std::string criterion : {"altitude_deficit_mean_m", "tension_max_n"}) {
    const auto ranked = worst(data_, criterion, static_cast<std::size_t>(options_.worst_run_count));
    for (std::size_t k = 0; k < ranked.size(); ++k) {
      const RunRecord* run = data_.run(ranked[k].first);
      const std::string command = replay_command(ranked[k].first);
      const std::string status(storage::to_string(run->status));
      table.rows.push_back({criterion, std::to_string(k + 1), std::to_string(run->run_index), std::to_string(run->seed),
                            csv_number(ranked[k].second), status, run->failure_reason, run->parameters_json, command});
      html.push_back({k == 0 ? "<code>" + html_escape(criterion) + "</code>" : "", std::to_string(k + 1),
                      std::to_string(run->run_index), "<code>" + std::to_string(run->seed) + "</code>",
                      html_escape(display(ranked[k].second) + " " + metric_unit(criterion)),
                      html_escape(status) + (run->failure_reason.empty() ? "" : "<span class=\"ci\">" + html_escape(run->failure_reason) + "</span>"),
                      parameter_lines(run->run_index),
                      "<code class=\"command\">" + html_escape(command) + "</code>"});
    }
  }
  if (table.rows.empty()) {
    note("No run has altitude_deficit_mean_m or tension_max_n yet.");
  } else {
    add_table(table, html, {"criterion", "rank", "run", "seed", "value", "status", "sampled parameters", "replay"},
              {"text", "", "", "", "", "text", "text params", "text command"},
              fmt::format("The {} runs with the largest mean altitude deficit and the largest tether tension; each "
                          "replay command reruns the run alone and checks it reproduces its stored metrics.",
                          options_.worst_run_count));
  }
  end_section();
}

void ReportBuilder::overlay_section() {
  begin_section("overlays", "Worst and median runs over time");
  struct Chosen {
    std::int64_t run;
    std::string role;   // for the text
    std::string label;  // short, for the legend
  };
  std::vector<Chosen> chosen;
  auto choose = [&](std::int64_t run, const std::string& role, const std::string& label) {
    for (Chosen& c : chosen) {
      if (c.run == run) {
        c.role += ", " + role;
        c.label += ", " + label;
        return;
      }
    }
    chosen.push_back({run, role, label});
  };
  if (const auto w = worst(data_, "altitude_deficit_mean_m", 1); !w.empty()) choose(w[0].first, "worst altitude deficit", "worst deficit");
  if (const auto w = worst(data_, "tension_max_n", 1); !w.empty()) choose(w[0].first, "highest tension", "max tension");
  {
    const std::string median_metric = data_.has_metric("altitude_deficit_mean_m") ? "altitude_deficit_mean_m" : "tension_max_n";
    auto values = data_.values(median_metric);
    std::stable_sort(values.begin(), values.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
    if (!values.empty()) choose(values[(values.size() - 1) / 2].first, "median " + median_metric, "median");
  }
  if (chosen.empty()) {
    note("No run has the metrics to choose worst and median runs by.");
    end_section();
    return;
  }
  struct Overlay {
    std::string channel, ylabel, caption;
  };
  const Overlay overlays[] = {
      {"z_m", "altitude z [m]", "Altitude of the worst and median runs."},
      {"tension_n", "tether tension [N]", "Tether tension of the worst and median runs."},
      {"wind_m_s", "wind speed [m/s]", "Wind at the vehicle in the worst and median runs."},
  };
  std::string legend;
  for (const Chosen& c : chosen) legend += fmt::format("{}run {}: {}", legend.empty() ? "" : "; ", c.run, c.role);
  page_.raw_html("<p>Runs shown: " + html_escape(legend) + ".</p>\n");
  begin_figures();
  for (const Overlay& overlay : overlays) {
    PlotRequest plot;
    std::vector<Line> lines;
    std::vector<std::int64_t> without;
    for (std::size_t k = 0; k < chosen.size(); ++k) {
      const std::optional<SeriesRecord> series = reader_.series(data_.job.id, chosen[k].run, overlay.channel);
      if (!series || !has_finite(series->samples)) {
        without.push_back(chosen[k].run);
        continue;
      }
      const std::string block = fmt::format("r{}", k);
      plot.data.push_back(trace_block(block, trace_of(*series)));
      lines.push_back({block, fmt::format("run {} ({})", chosen[k].run, chosen[k].label), line_style(k, 1.3)});
    }
    if (lines.empty()) {
      note(overlay.caption + " Not drawn: no stored " + overlay.channel + " series for these runs.");
      continue;
    }
    plot.commands = plot_lines(axis_settings("time [s]", overlay.ylabel), lines);
    std::string caption = overlay.caption;
    for (std::int64_t run : without) caption += fmt::format(" (run {} has no stored {}.)", run, overlay.channel);
    figure(std::move(plot), caption);
  }
  end_figures();
  end_section();
}

// ---- Runs, campaign ----------------------------------------------------------------------------

void ReportBuilder::runs_section() {
  begin_section("runs", "All runs");
  CsvTable table{"runs", {"run_index", "seed", "status", "attempts", "wall_time_s", "failure_reason", "parameters_json"}, {}};
  for (const std::string& name : data_.parameter_names) table.columns.push_back("parameter:" + name);
  for (const std::string& name : data_.metric_names) table.columns.push_back(name);
  std::vector<std::vector<std::string>> html;
  for (const RunRecord& run : data_.runs) {
    std::vector<std::string> row = {std::to_string(run.run_index), std::to_string(run.seed), std::string(storage::to_string(run.status)),
                                    std::to_string(run.attempts), run.wall_time_s ? csv_number(*run.wall_time_s) : "",
                                    run.failure_reason, run.parameters_json};
    const auto parameters = data_.parameters.find(run.run_index);
    for (const std::string& name : data_.parameter_names) {
      double value = kNaN;
      if (parameters != data_.parameters.end()) {
        if (const auto found = parameters->second.find(name); found != parameters->second.end()) value = found->second;
      }
      row.push_back(csv_number(value));
    }
    const auto metrics = data_.metrics.find(run.run_index);
    for (const std::string& name : data_.metric_names) {
      std::string cell;
      if (metrics != data_.metrics.end()) {
        if (const auto found = metrics->second.find(name); found != metrics->second.end() && found->second) cell = csv_number(*found->second);
      }
      row.push_back(cell);
    }
    table.rows.push_back(std::move(row));
    if (html.size() < kMaximumHtmlRunRows) {
      html.push_back({std::to_string(run.run_index), "<code>" + std::to_string(run.seed) + "</code>",
                      html_escape(std::string(storage::to_string(run.status))), std::to_string(run.attempts),
                      html_escape(run.wall_time_s ? display(*run.wall_time_s) : display(kNaN)), html_escape(run.failure_reason),
                      parameter_lines(run.run_index)});
    }
  }
  if (data_.runs.size() > kMaximumHtmlRunRows) {
    note(fmt::format("The first {} of {} runs are listed; the CSV has them all, with every parameter and metric.",
                     kMaximumHtmlRunRows, data_.runs.size()));
  }
  add_table(table, html, {"run", "seed", "status", "attempts", "wall time [s]", "failure reason", "sampled parameters"},
            {"", "", "text", "", "", "text", "text params"}, "Every run of the job (the CSV adds every parameter and metric).");
  end_section();
}

void ReportBuilder::campaign_section() {
  begin_section("campaign", "Campaign");
  page_.raw_html("<p class=\"warning\">This is a tuning campaign: its page (evaluations, best gains against the reference, "
           "validation) is written by <code>autogyro report</code> (reports/campaign_report.h); this page shows its provenance only.</p>\n");
  end_section();
}

}  // namespace autogyro::reports::job_page
