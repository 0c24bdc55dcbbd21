// The job page's batch statistics: KPI tables, failures, inputs, distributions and the per-level table.
#include "reports/job_page.h"
#include "reports/failure_reasons.h"

namespace autogyro::reports::job_page {

// ---- Batch: KPI tables -------------------------------------------------------------------------

void ReportBuilder::kpi_table(const std::string& id, const std::string& title, const std::vector<std::string>& metrics,
                              const std::string& explanation) {
  begin_section(id, title);
  page_.raw_html("<p>" + html_escape(explanation) + "</p>\n");
  CsvTable table{id, {"metric", "unit", "n", "missing", "mean", "mean_ci_lower", "mean_ci_upper", "sd", "min"}, {}};
  for (const char* key : kProbabilityKeys) {
    for (const char* suffix : {"", "_ci_lower", "_ci_upper", "_ci_coverage"}) table.columns.push_back(std::string(key) + suffix);
  }
  table.columns.push_back("max");
  table.columns.push_back("confidence");
  std::vector<std::string> header = {"metric", "n", "mean", "sd", "min"};
  for (const char* label : kProbabilityLabels) header.push_back(label);
  header.push_back("max");
  // A job that flies several laws: one row per law and metric (never pooled), the laws adjacent.
  const auto [laws, noun] = compared_groups();  // per "each" value (the laws flown, or another key's values)
  const bool per_law = laws.size() > 1;
  if (per_law) {
    table.columns.insert(table.columns.begin(), noun);
    header.insert(header.begin(), noun);
  }
  std::vector<std::vector<std::string>> html;
  for (const std::string& name : metrics) {
    for (std::size_t group = 0; group < (per_law ? laws.size() : 1); ++group) {
      const std::vector<double> values = per_law ? data_.plain_values(name, laws[group].runs) : data_.plain_values(name);
      const Summary s = summarize(values, kProbabilities, options_.confidence);
      const std::string unit = metric_unit(name);
      const std::int64_t finished = per_law ? data_.finished_count(laws[group].runs) : data_.finished;
      std::vector<std::string> row = {name,
                                      unit,
                                      std::to_string(s.n),
                                      std::to_string(finished - static_cast<std::int64_t>(s.n)),
                                      csv_number(s.mean),
                                      csv_number(s.mean_interval.lower),
                                      csv_number(s.mean_interval.upper),
                                      csv_number(s.standard_deviation),
                                      csv_number(s.minimum)};
      const std::string label = metric_label(name) == name ? "" : "<span class=\"name\">" + html_escape(with_unit(metric_label(name), unit)) + "</span>";
      std::vector<std::string> shown = {
          label + "<code>" + html_escape(name) + "</code>" + (label.empty() && !unit.empty() ? html_escape(" [" + unit + "]") : ""),
          std::to_string(s.n), value_with_interval(s.mean, s.mean_interval), html_escape(display(s.standard_deviation)),
          html_escape(display(s.minimum))};
      for (const QuantileEstimate& q : s.quantiles) {
        row.push_back(csv_number(q.value));
        row.push_back(csv_number(q.interval.lower));
        row.push_back(csv_number(q.interval.upper));
        row.push_back(csv_number(q.interval.confidence));
        shown.push_back(value_with_interval(q.value, q.interval));
      }
      row.push_back(csv_number(s.maximum));
      row.push_back(csv_number(options_.confidence));
      shown.push_back(html_escape(display(s.maximum)));
      if (per_law) {
        row.insert(row.begin(), laws[group].mode);
        shown.insert(shown.begin(), "<code>" + html_escape(laws[group].mode) + "</code>");
      }
      table.rows.push_back(std::move(row));
      html.push_back(std::move(shown));
    }
  }
  add_table(table, html, header, per_law ? std::vector<std::string>{"text", "text"} : std::vector<std::string>{"text"},
            per_law ? fmt::format("{} per {} (never pooled) over {} finished runs; {:g} % confidence intervals in brackets.", title,
                                  noun, data_.finished, 100 * options_.confidence)
                    : fmt::format("{} over {} finished runs; {:g} % confidence intervals in brackets.", title, data_.finished,
                                  100 * options_.confidence));
  end_section();
}

void ReportBuilder::kpi_sections() {
  std::vector<std::string> main, further;
  for (const Quantity& q : main_metrics()) {
    if (data_.has_metric(std::string(q.name))) main.emplace_back(q.name);
  }
  for (const std::string& name : data_.metric_names) {
    if (!is_main_metric(name) && !is_flag_or_level(name)) further.push_back(name);
  }
  const std::string how = fmt::format(
      "Statistics over every finished run (done or failed) with a finite value; 'missing' counts finished runs "
      "without one. The mean's interval is Student's t; quantiles are type 7 with distribution-free "
      "order-statistic intervals (binomial), whose exact coverage is in the CSV. A bound shown as "
      "\u221e cannot be given by {} runs at this level: more runs are needed.",
      data_.finished);
  if (main.empty()) {
    begin_section("kpi", "Key performance indicators");
    note("No KPI metrics are stored for this job yet.");
    end_section();
  } else {
    kpi_table("kpi", "Key performance indicators", main, how);
  }
  if (!further.empty()) kpi_table("further-metrics", "Further metrics", further, "The same statistics for every other metric.");
}

// ---- Batch: failures ----------------------------------------------------------------------------

void ReportBuilder::failure_section() {
  begin_section("failures", "Failure rates");
  // Per value compared (laws, or another each key's values), never pooled.
  const auto [groups, noun] = compared_groups();
  const bool per_value = groups.size() > 1;
  CsvTable table{"failures", {"event", "count", "trials", "rate", "wilson_lower", "wilson_upper", "confidence"}, {}};
  if (per_value) table.columns.insert(table.columns.begin(), noun);
  std::vector<std::vector<std::string>> html;
  std::string label;
  auto add = [&](const std::string& event, const std::string& meaning, std::int64_t count, std::int64_t trials) {
    const Interval interval = wilson_interval(count, trials, options_.confidence);
    const double rate = trials > 0 ? static_cast<double>(count) / static_cast<double>(trials) : kNaN;
    std::vector<std::string> row = {event, std::to_string(count), std::to_string(trials), csv_number(rate), csv_number(interval.lower),
                                    csv_number(interval.upper), csv_number(options_.confidence)};
    std::vector<std::string> shown = {"<code>" + html_escape(event) + "</code>", html_escape(meaning), std::to_string(count),
                                      std::to_string(trials), html_escape(display(rate)),
                                      html_escape("[" + display(interval.lower) + ", " + display(interval.upper) + "]")};
    if (per_value) {
      row.insert(row.begin(), label);
      shown.insert(shown.begin(), "<code>" + html_escape(label) + "</code>");
    }
    table.rows.push_back(std::move(row));
    html.push_back(std::move(shown));
  };
  for (std::size_t g = 0; g < (per_value ? groups.size() : 1); ++g) {
    std::set<std::int64_t> members;
    if (per_value) {
      label = groups[g].mode;
      members.insert(groups[g].runs.begin(), groups[g].runs.end());
    }
    const auto in_group = [&](std::int64_t run) { return !per_value || members.count(run) > 0; };
    std::int64_t failed = 0;
    for (const RunRecord& run : data_.runs) failed += in_group(run.run_index) && run.status == RunStatus::kFailed;
    add("run_failed", "run status 'failed' (any reason)", failed, per_value ? data_.finished_count(groups[g].runs) : data_.finished);
    for (const std::string& name : data_.metric_names) {
      if (!name.starts_with("failed_")) continue;
      std::int64_t count = 0, trials = 0;
      for (const auto& [index, value] : data_.values(name)) {
        if (!in_group(index)) continue;
        count += value > 0.5;
        ++trials;
      }
      add(name, "flag " + name.substr(7) + " set", count, trials);
    }
    if (data_.has_metric("time_above_tension_limit_s")) {
      std::int64_t count = 0, trials = 0;
      for (const auto& [index, value] : data_.values("time_above_tension_limit_s")) {
        if (!in_group(index)) continue;
        count += value > 0.0;
        ++trials;
      }
      add("tension_above_limit", "P(max tension > limit): time_above_tension_limit_s > 0", count, trials);
    }
  }
  std::vector<std::string> header = {"event", "meaning", "runs", "of", "rate", fmt::format("Wilson {:g} % CI", 100 * options_.confidence)};
  std::vector<std::string> classes = {"text", "text"};
  if (per_value) {
    header.insert(header.begin(), noun);
    classes.insert(classes.begin(), "text");
  }
  add_table(table, html, header, classes,
            std::string("Failure and constraint-violation rates with Wilson score intervals") +
                (per_value ? ", per " + noun + " (never pooled)." : "."));

  std::vector<std::pair<std::string, std::int64_t>> failed_runs;
  for (const RunRecord& run : data_.runs) {
    if (run.status == RunStatus::kFailed) {
      failed_runs.emplace_back(run.failure_reason.empty() ? "(no reason stored)" : run.failure_reason, run.run_index);
    }
  }
  if (!failed_runs.empty()) {
    // Grouped by kind (reports/failure_reasons.h): each run's own reason is in the runs table.
    CsvTable reason_table{"failure-reasons", {"reason", "count", "runs"}, {}};
    std::vector<std::vector<std::string>> rows;
    for (const FailureReasonGroup& group : group_failure_reasons(failed_runs)) {
      const std::string& reason = group.text;
      const std::vector<std::int64_t>& indices = group.runs;
      std::string list;
      for (std::size_t k = 0; k < indices.size(); ++k) {
        if (k) list += ' ';
        list += std::to_string(indices[k]);
      }
      std::string shown = list;
      if (indices.size() > 30) {
        shown.clear();
        for (std::size_t k = 0; k < 30; ++k) {
          if (k) shown += ' ';
          shown += std::to_string(indices[k]);
        }
        shown += " ...";
      }
      reason_table.rows.push_back({reason, std::to_string(indices.size()), list});
      rows.push_back({html_escape(reason), std::to_string(indices.size()), html_escape(shown)});
    }
    add_table(reason_table, rows, {"reason", "runs", "run indices"}, {"text", "", "text"},
              "Why runs failed, by kind: reasons that differ only in their numbers form one row, with those numbers' "
              "ranges.");
  }
  end_section();
}

// ---- Batch: inputs -----------------------------------------------------------------------------

void ReportBuilder::inputs_section() {
  begin_section("inputs", "Sampled inputs");
  if (data_.parameter_names.empty()) {
    note("No sampled parameters are stored for the runs of this job (every run has the same scenario apart from its "
         "wind seed).");
    end_section();
    return;
  }
  CsvTable table{"inputs", {"parameter", "n", "min", "mean", "max", "sd", "distinct_values"}, {}};
  std::vector<std::vector<std::string>> html;
  for (const std::string& name : data_.parameter_names) {
    std::vector<double> values;
    for (const auto& [run, parameters] : data_.parameters) {
      if (const auto found = parameters.find(name); found != parameters.end() && std::isfinite(found->second)) values.push_back(found->second);
    }
    const std::set<double> distinct(values.begin(), values.end());
    const double low = values.empty() ? kNaN : *std::min_element(values.begin(), values.end());
    const double high = values.empty() ? kNaN : *std::max_element(values.begin(), values.end());
    table.rows.push_back({name, std::to_string(values.size()), csv_number(low), csv_number(mean(values)), csv_number(high),
                          csv_number(standard_deviation(values)), std::to_string(distinct.size())});
    html.push_back({"<code>" + html_escape(name) + "</code>", std::to_string(values.size()), html_escape(display(low)),
                    html_escape(display(mean(values))), html_escape(display(high)),
                    html_escape(display(standard_deviation(values))), std::to_string(distinct.size())});
  }
  add_table(table, html, {"parameter", "n", "min", "mean", "max", "sd", "distinct"}, {"text"},
            "The design actually used: the sampled values stored with the runs.");
  end_section();
}

// ---- Batch: distributions ----------------------------------------------------------------------

void ReportBuilder::distribution_section() {
  begin_section("distributions", "Distributions");
  begin_figures();
  const std::string deficit = data_.has_metric("settled_deficit_mean_m") ? "settled_deficit_mean_m" : "altitude_deficit_mean_m";
  // A job that flies several laws draws each law's histogram in its own colour over common bins.
  const auto [laws, noun] = compared_groups();  // per "each" value (the laws flown, or another key's values)
  const auto law_values = [&](const FlownLaw& law, const std::string& name) { return data_.plain_values(name, law.runs); };
  for (const std::string& name : {std::string("tension_max_n"), std::string("time_above_tension_limit_s"), deficit}) {
    const std::vector<double> values = data_.plain_values(name);
    const std::string axis = with_unit(metric_label(name), metric_unit(name));
    if (values.size() < 2) {
      note(fmt::format("{}: {} finite value(s); no distribution to draw.", name, values.size()));
      continue;
    }
    const Histogram bins = histogram(values, default_bin_count(values.size()));
    PlotRequest hist;
    double highest = 0;
    std::vector<Line> hist_lines;
    if (laws.size() > 1) {
      for (std::size_t l = 0; l < laws.size(); ++l) {
        const std::vector<double> mine = law_values(laws[l], name);
        std::vector<std::size_t> counts(bins.counts.size(), 0);
        for (const double v : mine) {
          const auto k = static_cast<std::size_t>(std::clamp((v - bins.lower) / bins.bin_width, 0.0, static_cast<double>(counts.size() - 1)));
          ++counts[k];
        }
        Datablock block{fmt::format("h{}", l), {}};
        for (std::size_t k = 0; k < counts.size(); ++k) {
          block.rows.push_back({bins.bin_center(k), static_cast<double>(counts[k])});
          highest = std::max(highest, static_cast<double>(counts[k]));
        }
        hist.data.push_back(block);
        const std::string colour = page::colour(l);
        hist_lines.push_back({block.name, fmt::format("{} (n = {})", laws[l].mode, mine.size()),
                              fmt::format("with boxes fs transparent solid 0.35 lc rgb '{}'", colour)});
        if (!mine.empty()) {
          const double p50 = quantile(mine, 0.5);
          hist.data.push_back(Datablock{fmt::format("m{}", l), {{p50, 0}, {p50, 0}}});  // heights set below
          hist_lines.push_back({fmt::format("m{}", l), fmt::format("{} P50 = {}", laws[l].mode, display(p50)),
                                fmt::format("with lines dt 2 lw 2 lc rgb '{}'", colour)});
        }
      }
      for (Datablock& block : hist.data) {
        if (block.name.rfind("m", 0) == 0) block.rows.back()[1] = highest * 1.05;
      }
    } else {
      Datablock block{"h", {}};
      for (std::size_t k = 0; k < bins.counts.size(); ++k) {
        block.rows.push_back({bins.bin_center(k), static_cast<double>(bins.counts[k])});
        highest = std::max(highest, static_cast<double>(bins.counts[k]));
      }
      const double p50 = quantile(values, 0.5), p95 = quantile(values, 0.95);
      hist.data = {block, Datablock{"p50", {{p50, 0}, {p50, highest * 1.05}}}, Datablock{"p95", {{p95, 0}, {p95, highest * 1.05}}}};
      hist_lines = {{"h", fmt::format("runs (n = {})", values.size()), "with boxes lc rgb '#1f77b4'"},
                    {"p50", "P50 = " + display(p50), "with lines dt 2 lw 2 lc rgb '#2ca02c'"},
                    {"p95", "P95 = " + display(p95), "with lines dt 2 lw 2 lc rgb '#ff7f0e'"}};
    }
    // The tension limit the peaks are judged against, inside the x range.
    const bool tension = name == "tension_max_n";
    const double limit = limits_.tension_limit_n;
    std::string x_range;
    if (tension) {
      const double low = std::min(bins.lower, limit), high = std::max(bins.lower + bins.bin_width * static_cast<double>(bins.counts.size()), limit);
      x_range = fmt::format("set xrange [{}:{}]\n", low - 0.05 * (high - low), high + 0.05 * (high - low));
      hist.data.push_back(Datablock{"limit", {{limit, 0}, {limit, highest * 1.05}}});
      hist_lines.push_back({"limit", fmt::format("limit {} N", display(limit)), "with lines lw 2.5 lc rgb '#b3261e'"});
    }
    hist.commands = plot_lines(axis_settings(axis, "runs") + x_range + fmt::format("set boxwidth {} absolute\nset style fill solid 0.55 border "
                                                                         "lc rgb '#1f4e79'\nset yrange [0:{}]\n"
                                                                         "set key inside top right opaque box lc rgb '#bbbbbb'\n",
                                                                         bins.bin_width * 0.92, highest * 1.4 + 0.5),
                               hist_lines);
    figure(std::move(hist), fmt::format("Histogram of {} ({}) over {} runs{}{}.", metric_label(name), name, values.size(),
                                        laws.size() > 1 ? fmt::format(", one colour per {0} (common bins), each {0}'s median dashed", noun) : "",
                                        tension ? fmt::format(", with the tension limit {} N", display(limit)) : ""));

    // The exceedance curve: one per value compared (colour as in the histogram), else of all runs.
    PlotRequest exceed;
    std::vector<Line> exceed_lines;
    std::size_t smallest_sample = values.size();
    for (std::size_t l = 0; l < (laws.size() > 1 ? laws.size() : 1); ++l) {
      const std::vector<double> mine = laws.size() > 1 ? law_values(laws[l], name) : values;
      if (mine.empty()) continue;
      smallest_sample = std::min(smallest_sample, mine.size());
      const std::vector<ExceedancePoint> curve = exceedance_curve(mine);
      Datablock points{fmt::format("e{}", l), {}};
      // Every point of the upper tail (the last kMaximumPlotPoints / 2), every k-th point below it.
      const std::size_t tail_from = curve.size() > kMaximumPlotPoints ? curve.size() - kMaximumPlotPoints / 2 : 0;
      const std::size_t stride = tail_from > 0 ? (tail_from + kMaximumPlotPoints / 2 - 1) / (kMaximumPlotPoints / 2) : 1;
      for (std::size_t k = 0; k < curve.size(); ++k) {
        if (k < tail_from && k % stride != 0) continue;
        points.rows.push_back({curve[k].value, curve[k].probability});
      }
      exceed.data.push_back(points);
      const std::string colour = laws.size() > 1 ? page::colour(l) : "#1f77b4";
      exceed_lines.push_back({points.name, laws.size() > 1 ? fmt::format("{} (n = {})", laws[l].mode, mine.size()) : "empirical P(X >= x)",
                              fmt::format("with fsteps lw 1.8 lc rgb '{}'", colour)});
      exceed_lines.push_back({points.name, "", fmt::format("with points pt 7 ps 0.55 lc rgb '{}'", colour)});
    }
    const double floor_probability = 1.0 / static_cast<double>(std::max<std::size_t>(smallest_sample, 1));
    if (tension) {
      exceed.data.push_back(Datablock{"limit", {{limit, floor_probability * 0.7}, {limit, 1.15}}});
      exceed_lines.push_back({"limit", fmt::format("limit {} N", display(limit)), "with lines lw 2.5 lc rgb '#b3261e'"});
    }
    exceed.commands = plot_lines(axis_settings(axis, "fraction of runs >= x") + x_range +
                                     fmt::format("set logscale y\nset yrange [{}:1.15]\nset format y '%g'\nset ytics ("
                                                 "1, 0.5, 0.2, 0.1, 0.05, 0.02, 0.01, 0.005, 0.002, 0.001, 0.0005, 0.0002, "
                                                 "0.0001, 0.00005, 0.00002, 0.00001)\n",
                                                 floor_probability * 0.7),
                                 exceed_lines);
    figure(std::move(exceed), fmt::format("Exceedance curve of {} ({}), log scale{}: the fraction of runs at or above each value; "
                                          "the smallest fraction {} runs can show is 1/{} = {}.",
                                          metric_label(name), name, laws.size() > 1 ? fmt::format(", one per {}", noun) : "",
                                          smallest_sample, smallest_sample, display(floor_probability)));
  }
  end_figures();
  end_section();
}

// ---- Batch: per level --------------------------------------------------------------------------

void ReportBuilder::levels_section() {
  std::map<int, std::set<std::string>> levels;  // level -> quantities
  for (const std::string& name : data_.metric_names) {
    if (!name.starts_with("level_")) continue;
    const std::size_t end = name.find('_', 6);
    if (end == std::string::npos || end == 6) continue;
    const std::string digits = name.substr(6, end - 6);
    if (digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 6) continue;
    levels[std::stoi(digits)].insert(name.substr(end + 1));
  }
  begin_section("levels", "Per wind level");
  if (levels.empty()) {
    note("No per-level metrics (level_K_*) are stored for this job.");
    end_section();
    return;
  }
  CsvTable table{"levels", {"level", "mean_wind_m_s", "metric", "unit", "n", "mean", "sd", "p5", "p50", "p95", "max"}, {}};
  std::vector<std::vector<std::string>> html;
  // A job of several laws: one row per law and quantity (never pooled).
  const auto [laws, noun] = compared_groups();  // per "each" value (the laws flown, or another key's values)
  const bool per_law = laws.size() > 1;
  if (per_law) table.columns.insert(table.columns.begin() + 3, noun);
  const auto values_of = [&](const std::string& name, const FlownLaw* law) {
    return law == nullptr ? data_.plain_values(name) : data_.plain_values(name, law->runs);
  };
  for (const auto& [level, quantities] : levels) {
    const std::string prefix = "level_" + std::to_string(level) + "_";
    const double wind = mean(data_.plain_values(prefix + "mean_wind_m_s"));
    std::vector<std::string> ordered;
    for (std::string_view q : kLevelQuantities) {
      if (quantities.count(std::string(q))) ordered.emplace_back(q);
    }
    for (const std::string& q : quantities) {
      if (q != "mean_wind_m_s" && std::find(ordered.begin(), ordered.end(), q) == ordered.end()) ordered.push_back(q);
    }
    bool first = true;
    for (const std::string& q : ordered) {
      for (std::size_t group = 0; group < (per_law ? laws.size() : 1); ++group) {
        const FlownLaw* law = per_law ? &laws[group] : nullptr;
        const std::vector<double> values = values_of(prefix + q, law);
        std::vector<double> sorted = values;
        std::sort(sorted.begin(), sorted.end());
        const std::string unit = metric_unit(q);
        const double max = sorted.empty() ? kNaN : sorted.back();
        std::vector<std::string> row = {std::to_string(level), csv_number(wind), q, unit, std::to_string(values.size()),
                                        csv_number(mean(values)), csv_number(standard_deviation(values)),
                                        csv_number(quantile_sorted(sorted, 0.05)), csv_number(quantile_sorted(sorted, 0.5)),
                                        csv_number(quantile_sorted(sorted, 0.95)), csv_number(max)};
        std::vector<std::string> shown = {first ? std::to_string(level) : "", first ? html_escape(display(wind)) : "",
                                          group == 0 ? "<code>" + html_escape(q) + "</code>" : "", html_escape(unit),
                                          std::to_string(values.size()), html_escape(display(mean(values))),
                                          html_escape(display(standard_deviation(values))),
                                          html_escape(display(quantile_sorted(sorted, 0.05))),
                                          html_escape(display(quantile_sorted(sorted, 0.5))),
                                          html_escape(display(quantile_sorted(sorted, 0.95))), html_escape(display(max))};
        if (per_law) {
          row.insert(row.begin() + 3, law->mode);
          shown.insert(shown.begin() + 3, "<code>" + html_escape(law->mode) + "</code>");
        }
        table.rows.push_back(std::move(row));
        html.push_back(std::move(shown));
        first = false;
      }
    }
  }
  std::vector<std::string> header = {"level", "mean wind [m/s]", "quantity", "unit", "n", "mean", "sd", "P5", "P50", "P95", "max"};
  std::vector<std::string> classes = {"", "", "text", "text"};
  if (per_law) {
    header.insert(header.begin() + 3, noun);
    classes.insert(classes.begin() + 3, "text");
  }
  add_table(table, html, header, classes,
            std::string("Per-level metrics over the runs") + (per_law ? ", per " + noun + " (never pooled)" : "") +
                " (e_zmax at the level's end; averages over the settled part of each level).");
  end_section();
}

}  // namespace autogyro::reports::job_page
