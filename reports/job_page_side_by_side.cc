// The job page's side-by-side section: the columns of a paired ("each") job.
#include "reports/job_page.h"

namespace autogyro::reports::job_page {

// ---- Side by side: the columns of a paired ("each") job ------------------------------------------

// What a side-by-side metric measures, for the table's first column.
std::string comparison_metric_label(const std::string& name, const JobData& data) {
  static const std::map<std::string, std::string> kMeanings = {
      {"altitude_deficit_mean_m", "settled altitude deficit below the true maximum"},
      {"constrained_deficit_mean_m", "settled altitude deficit below the constrained maximum"},
      {"pitch_error_mean_deg", "settled pitch error against beta|zmax"},
      {"time_above_tension_limit_s", "time above the tension limit"},
      {"settled_time_above_tension_limit_s", "settled time above the tension limit"},
      {"settled_deficit_mean_m", "settled deficit below the true maximum, mean over levels"},
      {"settled_constrained_deficit_mean_m", "settled deficit below the constrained maximum, mean over levels"},
      {"tension_p99_n", "P99 tether tension"},
      {"tension_max_n", "maximum tether tension"},
      {"mu_min", "minimum advance ratio mu"},
  };
  std::string quantity = name, prefix;
  if (name.starts_with("level_")) {
    const std::size_t end = name.find('_', 6);
    const std::string level = name.substr(6, end - 6);
    quantity = name.substr(end + 1);
    const double wind = mean(data.plain_values("level_" + level + "_mean_wind_m_s"));
    prefix = "level " + level + (std::isfinite(wind) ? fmt::format(" ({:.4g} m/s)", wind) : "") + ": ";
  }
  const auto found = kMeanings.find(quantity);
  if (name.starts_with("level_") && quantity == "time_above_tension_limit_s") return prefix + "settled time above the tension limit";
  return prefix + (found != kMeanings.end() ? found->second : quantity);
}

void ReportBuilder::side_by_side_section(const ComparisonDesign& design) {
  begin_section("side-by-side", "Side by side");
  const std::size_t columns = design.labels.size();
  std::string keys;
  for (const std::string& key : design.keys) keys += (keys.empty() ? "" : ", ") + key;
  page_.raw_html("<p>" +
           html_escape(fmt::format(
               "This job flies each of its {} design points once per value of {} (distribution = \"each\"): {} columns. "
               "The runs of one design point share their wind seed and every other sampled value, so the columns differ "
               "only in {}. Means over the finished runs of each column (done or failed, with a finite value) with "
               "{:g} % Student-t intervals; failure rates with Wilson intervals; the differences below are paired per "
               "design point against the first column, '{}'.",
               design.design_points, keys, columns, keys, 100 * options_.confidence, design.labels.front())) +
           "</p>\n");

  // Runs, finished runs and failed runs per column.
  std::vector<std::int64_t> runs(columns, 0), finished(columns, 0), failed(columns, 0);
  for (const RunRecord& run : data_.runs) {
    const auto column = design.column_of_run.find(run.run_index);
    if (column == design.column_of_run.end()) continue;
    ++runs[column->second];
    if (JobData::is_finished(run)) ++finished[column->second];
    if (run.status == RunStatus::kFailed) ++failed[column->second];
  }
  // A metric's finite values of the finished runs, by run index.
  auto values_of = [&](const std::string& metric) {
    std::map<std::int64_t, double> values;
    for (const auto& [run, value] : data_.values(metric)) values[run] = value;
    return values;
  };
  auto column_values = [&](const std::map<std::int64_t, double>& values, std::size_t column) {
    std::vector<double> out;
    for (const auto& [run, value] : values) {
      const auto found = design.column_of_run.find(run);
      if (found != design.column_of_run.end() && found->second == column) out.push_back(value);
    }
    return out;
  };
  const std::string confidence = csv_number(options_.confidence);
  // A metric's first cell: its label with the unit, then its stored name.
  auto metric_cell = [&](const std::string& metric, const std::string& unit) {
    return "<span class=\"name\">" + html_escape(with_unit(comparison_metric_label(metric, data_), unit)) + "</span><code>" +
           html_escape(metric) + "</code>";
  };

  CsvTable table{"side-by-side", {"quantity", "unit", "column", "count", "n", "value", "ci_lower", "ci_upper", "confidence"}, {}};
  std::vector<std::string> header = {"quantity"};
  for (const std::string& label : design.labels) header.push_back(html_escape(label));
  std::vector<std::vector<std::string>> html;
  {
    std::vector<std::string> row = {"runs (finished)"};
    for (std::size_t c = 0; c < columns; ++c) {
      table.rows.push_back({"runs", "", design.labels[c], std::to_string(runs[c]), std::to_string(finished[c]), "", "", "", ""});
      row.push_back(std::to_string(runs[c]) + " (" + std::to_string(finished[c]) + ")");
    }
    html.push_back(std::move(row));
  }
  {
    std::vector<std::string> row = {"failed runs: count, rate"};
    for (std::size_t c = 0; c < columns; ++c) {
      const Interval interval = wilson_interval(failed[c], finished[c], options_.confidence);
      const double rate = finished[c] > 0 ? static_cast<double>(failed[c]) / static_cast<double>(finished[c]) : kNaN;
      table.rows.push_back({"failed_runs", "", design.labels[c], std::to_string(failed[c]), std::to_string(finished[c]),
                            csv_number(rate), csv_number(interval.lower), csv_number(interval.upper), confidence});
      row.push_back(std::to_string(failed[c]) + ", " + value_with_interval(rate, interval));
    }
    html.push_back(std::move(row));
  }
  const std::vector<std::string> metrics = comparison_metrics(data_.metric_names);
  for (const std::string& metric : metrics) {
    const std::map<std::int64_t, double> values = values_of(metric);
    const std::string unit = metric_unit(metric);
    std::vector<std::string> row = {metric_cell(metric, unit)};
    for (std::size_t c = 0; c < columns; ++c) {
      const std::vector<double> sample = column_values(values, c);
      const Interval interval = mean_interval(sample, options_.confidence);
      table.rows.push_back({metric, unit, design.labels[c], "", std::to_string(sample.size()), csv_number(mean(sample)),
                            csv_number(interval.lower), csv_number(interval.upper), confidence});
      row.push_back(value_with_interval(mean(sample), interval) + "<span class=\"ci\">n = " + std::to_string(sample.size()) + "</span>");
    }
    html.push_back(std::move(row));
  }
  add_table(table, html, header, {"text"},
            fmt::format("One column per value of {}: runs, failed runs (rate with its Wilson {:g} % interval) and the mean "
                        "of each metric with its {:g} % t interval over the column's finished runs.",
                        keys, 100 * options_.confidence, 100 * options_.confidence));
  if (metrics.empty()) note("None of the side-by-side metrics (settled deficits, pitch errors, tension) is stored for this job.");

  // Paired differences against the first column.
  if (!metrics.empty()) {
    CsvTable differences{"side-by-side-differences",
                         {"metric", "unit", "column", "baseline", "n_pairs", "mean_difference", "ci_lower", "ci_upper", "confidence"},
                         {}};
    std::vector<std::string> difference_header = {"quantity"};
    for (std::size_t c = 1; c < columns; ++c) difference_header.push_back(html_escape(design.labels[c] + " - " + design.labels[0]));
    std::vector<std::vector<std::string>> difference_html;
    for (const std::string& metric : metrics) {
      const std::map<std::int64_t, double> values = values_of(metric);
      const std::string unit = metric_unit(metric);
      std::vector<std::string> row = {metric_cell(metric, unit)};
      for (std::size_t c = 1; c < columns; ++c) {
        const std::vector<double> paired = paired_differences(design, c, 0, values);
        const Interval interval = mean_interval(paired, options_.confidence);
        differences.rows.push_back({metric, unit, design.labels[c], design.labels[0], std::to_string(paired.size()),
                                    csv_number(mean(paired)), csv_number(interval.lower), csv_number(interval.upper), confidence});
        row.push_back(value_with_interval(mean(paired), interval) + "<span class=\"ci\">" + std::to_string(paired.size()) + " pairs</span>");
      }
      difference_html.push_back(std::move(row));
    }
    add_table(differences, difference_html, difference_header, {"text"},
              fmt::format("Paired differences against '{}': per design point, the column's value minus the baseline's "
                          "(both runs finished with a finite value); mean over the pairs with its {:g} % t interval.",
                          design.labels[0], 100 * options_.confidence));
  }

  // The per-level settled deficit of each column, with interval bars.
  std::vector<int> levels;
  for (const std::string& metric : metrics) {
    if (metric.starts_with("level_") && metric.ends_with("_altitude_deficit_mean_m")) {
      levels.push_back(std::stoi(metric.substr(6, metric.find('_', 6) - 6)));
    }
  }
  if (!levels.empty()) {
    PlotRequest plot;
    std::vector<Line> lines;
    const double width = std::min(0.5, 0.15 * static_cast<double>(columns - 1));  // spread of a level's points
    for (std::size_t c = 0; c < columns; ++c) {
      Datablock block{"column" + std::to_string(c), {}};
      const double offset = columns > 1 ? -width / 2 + width * static_cast<double>(c) / static_cast<double>(columns - 1) : 0.0;
      for (int level : levels) {
        const std::vector<double> sample =
            column_values(values_of("level_" + std::to_string(level) + "_altitude_deficit_mean_m"), c);
        if (sample.empty()) continue;
        const Interval interval = mean_interval(sample, options_.confidence);
        const double m = mean(sample);
        block.rows.push_back({level + offset, m, std::isfinite(interval.lower) ? interval.lower : m,
                              std::isfinite(interval.upper) ? interval.upper : m});
      }
      if (block.rows.empty()) continue;
      plot.data.push_back(block);
      lines.push_back({block.name, design.labels[c],
                       fmt::format("with yerrorlines lw 1.5 pt 7 ps 0.8 lc rgb '{}'", page::colour(c))});
    }
    std::string tics = "set xtics (";
    for (std::size_t k = 0; k < levels.size(); ++k) {
      const double wind = mean(data_.plain_values("level_" + std::to_string(levels[k]) + "_mean_wind_m_s"));
      const std::string text = std::isfinite(wind) ? fmt::format("level {} ({:.4g} m/s)", levels[k], wind)
                                                   : fmt::format("level {}", levels[k]);
      tics += (k ? ", " : "") + page::gnuplot_quote(text) + " " + std::to_string(levels[k]);
    }
    tics += ")\n";
    const std::string settings = axis_settings("wind level", "settled altitude deficit [m]") + tics +
                                 fmt::format("set xrange [{}:{}]\n", levels.front() - 0.5, levels.back() + 0.5);
    // plot_lines() writes "using 1:2"; error lines need the interval columns too.
    std::string commands = plot_lines(settings, lines);
    for (std::size_t at = commands.find("using 1:2 "); at != std::string::npos; at = commands.find("using 1:2 ", at)) {
      commands.replace(at, 10, "using 1:2:3:4 ");
    }
    plot.commands = commands;
    if (!lines.empty()) {
      begin_figures();
      figure(std::move(plot),
             fmt::format("Settled altitude deficit below the true maximum altitude (the free-rotor trim's maximum at the "
                         "level's mean wind; metric level_K_altitude_deficit_mean_m) per wind level and value of {}: mean "
                         "over the finished runs with its {:g} % t interval.",
                         keys, 100 * options_.confidence));
      end_figures();
    }
  }
  end_section();
}

}  // namespace autogyro::reports::job_page
