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

// ---- Batch: P5-P50-P95 bands over all runs ---------------------------------------------------

namespace {

constexpr std::size_t kMaximumBandRuns = 400;     // runs per law read for a band (evenly spaced)
constexpr std::size_t kMaximumBandPoints = 1500;  // time points per band

// Runs evenly spaced over `runs`, at most `count`.
std::vector<std::int64_t> spread(const std::vector<std::int64_t>& runs, std::size_t count) {
  if (runs.size() <= count) return runs;
  std::vector<std::int64_t> out;
  for (std::size_t k = 0; k < count; ++k) out.push_back(runs[k * runs.size() / count]);
  return out;
}

struct Band {
  std::vector<double> t, p5, p50, p95;
  std::size_t runs = 0;
};

// P5, P50 and P95 across the traces at each time of the first trace's grid (thinned to at most
// kMaximumBandPoints), each trace read by linear interpolation.
Band band_of(const std::vector<SeriesRecord>& series) {
  Band band;
  band.runs = series.size();
  if (series.empty()) return band;
  const SeriesRecord* longest = &series.front();
  for (const SeriesRecord& s : series) {
    if (s.samples.size() > longest->samples.size()) longest = &s;
  }
  const std::size_t n = longest->samples.size();
  const std::size_t stride = std::max<std::size_t>(1, (n + kMaximumBandPoints - 1) / kMaximumBandPoints);
  std::vector<double> values;
  for (std::size_t k = 0; k < n; k += stride) {
    const double t = sample_time(*longest, k);
    values.clear();
    for (const SeriesRecord& s : series) {
      const double v = value_at(s, t);
      if (std::isfinite(v)) values.push_back(v);
    }
    band.t.push_back(t);
    band.p5.push_back(values.empty() ? kNaN : quantile(values, 0.05));
    band.p50.push_back(values.empty() ? kNaN : quantile(values, 0.5));
    band.p95.push_back(values.empty() ? kNaN : quantile(values, 0.95));
  }
  return band;
}

}  // namespace

void ReportBuilder::band_section() {
  begin_section("bands", "All runs over time: P5-P50-P95");
  const std::vector<FlownLaw> laws = compared_groups().first;  // per law, or per value of another each key
  std::vector<std::vector<std::int64_t>> law_runs;
  for (const FlownLaw& law : laws) {
    std::vector<std::int64_t> finished;
    for (std::int64_t run : law.runs) {
      if (const RunRecord* record = data_.run(run); record && JobData::is_finished(*record)) finished.push_back(run);
    }
    law_runs.push_back(spread(finished, kMaximumBandRuns));
  }
  page_.raw_html("<p>" + html_escape(fmt::format(
      "Every finished run, not hand-picked ones: at each time the 5th, 50th and 95th percentile across the runs of each "
      "law (band: P5 to P95, line: P50), with what the flights are judged against. Up to {} runs per law are read.",
      kMaximumBandRuns)) + "</p>\n");
  struct BandFigure {
    const char* channel;
    std::string ylabel, caption, id;
  };
  const BandFigure figures[] = {
      {channel::kAltitude, "altitude z [m]", "Altitude of all runs, with the median over the runs of the true maximum z_max "
                                             "at the current mean wind.", "band-altitude"},
      {channel::kPitch, "pitch beta [deg]", "Pitch angle of all runs, the median of each law's reference beta_ref, and the "
                                            "median over the runs of the true beta|zmax and the constrained beta_c per level.",
       "band-pitch"},
      {channel::kTension, "tether tension [N]", "Tether tension of all runs against the tension limit.", "band-tension"},
  };
  begin_figures();
  for (const BandFigure& spec : figures) {
    PlotRequest plot;
    plot.id = spec.id;
    std::vector<std::string> items;
    double t_low = std::numeric_limits<double>::infinity(), t_high = -t_low;
    std::size_t drawn_runs = 0;
    for (std::size_t l = 0; l < laws.size(); ++l) {
      std::vector<SeriesRecord> series;
      for (std::int64_t run : law_runs[l]) {
        if (auto s = reader_.series(data_.job.id, run, spec.channel); s && has_finite(s->samples)) series.push_back(std::move(*s));
      }
      const Band band = band_of(series);
      if (band.t.empty()) continue;
      drawn_runs += band.runs;
      t_low = std::min(t_low, band.t.front());
      t_high = std::max(t_high, band.t.back());
      Datablock block{fmt::format("b{}", l), {}};
      for (std::size_t k = 0; k < band.t.size(); ++k) block.rows.push_back({band.t[k], band.p5[k], band.p50[k], band.p95[k]});
      plot.data.push_back(block);
      const std::string name = laws.size() > 1 ? laws[l].mode + ": " : "";
      items.push_back(fmt::format("${} using 1:2:4 with filledcurves fs transparent solid 0.22 noborder lc rgb '{}' title {}",
                                  block.name, page::colour(l), page::gnuplot_quote(fmt::format("{}P5-P95 ({} runs)", name, band.runs))));
      items.push_back(fmt::format("${} using 1:3 with lines lw 1.8 lc rgb '{}' title {}", block.name, page::colour(l),
                                  page::gnuplot_quote(name + "P50")));
      if (std::string(spec.channel) == channel::kPitch) {
        std::vector<SeriesRecord> reference;
        for (std::int64_t run : law_runs[l]) {
          if (auto s = reader_.series(data_.job.id, run, channel::kPitchReference); s && has_finite(s->samples)) {
            reference.push_back(std::move(*s));
          }
        }
        const Band ref = band_of(reference);
        if (!ref.t.empty()) {
          Datablock r{fmt::format("ref{}", l), {}};
          for (std::size_t k = 0; k < ref.t.size(); ++k) r.rows.push_back({ref.t[k], ref.p50[k]});
          plot.data.push_back(r);
          items.push_back(fmt::format("${} using 1:2 with lines lw 1.2 dt 2 lc rgb '{}' title {}", r.name, page::colour(l),
                                      page::gnuplot_quote(name + "beta_ref P50")));
        }
      }
    }
    if (items.empty()) {
      note(spec.caption + fmt::format(" Not drawn: no run has a stored {} series.", spec.channel));
      continue;
    }
    // What the flights are judged against.
    std::vector<std::int64_t> all;
    for (const auto& runs : law_runs) all.insert(all.end(), runs.begin(), runs.end());
    all = spread(all, kMaximumBandRuns);
    if (std::string(spec.channel) == channel::kAltitude) {
      std::vector<SeriesRecord> truth;
      for (std::int64_t run : all) {
        if (auto s = reader_.series(data_.job.id, run, channel::kTrueMaximumAltitude); s && has_finite(s->samples)) truth.push_back(std::move(*s));
      }
      const Band band = band_of(truth);
      if (!band.t.empty()) {
        Datablock block{"truth", {}};
        for (std::size_t k = 0; k < band.t.size(); ++k) block.rows.push_back({band.t[k], band.p50[k]});
        plot.data.push_back(block);
        items.push_back("$truth using 1:2 with lines lw 2.2 lc rgb '#111111' title 'true maximum z_max (P50 over runs)'");
      }
    } else if (std::string(spec.channel) == channel::kPitch) {
      struct Truth {
        const char* quantity;
        const char* title;
        const char* style;
      };
      static constexpr Truth kTruths[] = {
          {"beta_max_deg", "true beta|zmax (P50 over runs)", "lw 2.2 lc rgb '#111111'"},
          {"beta_constrained_deg", "constrained beta_c (P50 over runs)", "lw 1.8 dt 3 lc rgb '#b3261e'"}};
      for (const Truth& truth : kTruths) {
        const std::string quantity = truth.quantity, title = truth.title, style = truth.style;
        std::vector<SeriesRecord> traces;
        for (std::int64_t run : all) {
          const auto wind = reader_.series(data_.job.id, run, channel::kMeanWind);
          const auto values = data_.per_level(run, quantity);
          if (!wind || values.empty()) continue;
          const Trace trace = level_trace(data_.per_level(run, "mean_wind_m_s"), values, *wind);
          SeriesRecord record = *wind;
          record.samples = trace.y;
          traces.push_back(std::move(record));
        }
        const Band band = band_of(traces);
        if (band.t.empty()) continue;
        Datablock block{"truth_" + quantity, {}};
        for (std::size_t k = 0; k < band.t.size(); ++k) block.rows.push_back({band.t[k], band.p50[k]});
        plot.data.push_back(block);
        items.push_back(fmt::format("${} using 1:2 with lines {} title {}", block.name, style, page::gnuplot_quote(title)));
      }
    } else if (std::string(spec.channel) == channel::kTension && t_high >= t_low) {
      plot.data.push_back(Datablock{"limit", {{t_low, limits_.tension_limit_n}, {t_high, limits_.tension_limit_n}}});
      items.push_back(fmt::format("$limit using 1:2 with lines lw 2 dt 2 lc rgb '#b3261e' title {}",
                                  page::gnuplot_quote(fmt::format("limit {} N", display(limits_.tension_limit_n)))));
    }
    std::string commands = page::plot_preamble() + axis_settings("time [s]", spec.ylabel) + "plot ";
    for (std::size_t k = 0; k < items.size(); ++k) commands += (k ? ", \\\n     " : "") + items[k];
    plot.commands = commands + "\n";
    plot.height_px = 420;
    figure(std::move(plot), spec.caption + fmt::format(" P5-P50-P95 across {} runs.", drawn_runs));
  }
  end_figures();
  end_section();
}

// ---- Runs, campaign ----------------------------------------------------------------------------

void ReportBuilder::runs_section() {
  begin_section("runs", "All runs");
  // The law each run flew, and every sampled key (text values such as controller.mode included).
  std::map<std::int64_t, std::string> law_of;
  for (const FlownLaw& law : flown_laws(data_.runs, data_.job.spec_text)) {
    for (const std::int64_t run : law.runs) law_of[run] = law.mode;
  }
  CsvTable table{"runs", {"run_index", "seed", "status", "law", "attempts", "wall_time_s", "failure_reason", "parameters_json"}, {}};
  for (const std::string& name : data_.text_parameter_names) table.columns.push_back("parameter:" + name);
  for (const std::string& name : data_.parameter_names) table.columns.push_back("parameter:" + name);
  for (const std::string& name : data_.metric_names) table.columns.push_back(name);
  std::vector<std::vector<std::string>> html;
  for (const RunRecord& run : data_.runs) {
    const std::string law = law_of.count(run.run_index) ? law_of.at(run.run_index) : "";
    std::vector<std::string> row = {std::to_string(run.run_index), std::to_string(run.seed), std::string(storage::to_string(run.status)),
                                    law, std::to_string(run.attempts), run.wall_time_s ? csv_number(*run.wall_time_s) : "",
                                    run.failure_reason, run.parameters_json};
    const auto texts = data_.text_parameters.find(run.run_index);
    for (const std::string& name : data_.text_parameter_names) {
      std::string value;
      if (texts != data_.text_parameters.end()) {
        if (const auto found = texts->second.find(name); found != texts->second.end()) value = found->second;
      }
      row.push_back(value);
    }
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
                      html_escape(std::string(storage::to_string(run.status))), "<code>" + html_escape(law) + "</code>",
                      std::to_string(run.attempts),
                      html_escape(run.wall_time_s ? display(*run.wall_time_s) : display(kNaN)), html_escape(run.failure_reason),
                      parameter_lines(run.run_index)});
    }
  }
  if (data_.runs.size() > kMaximumHtmlRunRows) {
    note(fmt::format("The first {} of {} runs are listed; the CSV has them all, with every parameter and metric.",
                     kMaximumHtmlRunRows, data_.runs.size()));
  }
  add_table(table, html, {"run", "seed", "status", "law", "attempts", "wall time [s]", "failure reason", "sampled parameters"},
            {"", "", "text", "text", "", "", "text", "text params"},
            "Every run of the job with the law it flew (the CSV adds every sampled key and metric).");
  end_section();
}

void ReportBuilder::campaign_section() {
  begin_section("campaign", "Campaign");
  page_.raw_html("<p class=\"warning\">This is a tuning campaign: its page (evaluations, best gains against the reference, "
           "validation) is written by <code>autogyro report</code> (reports/campaign_report.h); this page shows its provenance only.</p>\n");
  end_section();
}

}  // namespace autogyro::reports::job_page
