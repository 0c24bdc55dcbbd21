// The job page's single-run section: one flight, the seed paper's figure set.
#include "reports/job_page.h"

namespace autogyro::reports::job_page {

// ---- One run: the seed paper's figure set --------------------------------------------------------

void ReportBuilder::single_run_section(std::int64_t run_index) {
  const RunRecord* run = data_.run(run_index);
  if (run == nullptr) throw ReportError(fmt::format("run {} is not in job {}", run_index, data_.job.id));
  begin_section("run", fmt::format("Run {}: the flight", run_index));
  page_.raw_html("<p>Seed <code>" + std::to_string(run->seed) + "</code>, status <b>" +
           html_escape(std::string(storage::to_string(run->status))) + "</b>");
  if (!run->failure_reason.empty()) page_.raw_html(" (" + html_escape(run->failure_reason) + ")");
  if (run->wall_time_s) page_.raw_html(", computed in " + html_escape(display(*run->wall_time_s)) + " s");
  std::string sampled = parameter_lines(run_index);
  for (std::size_t at = sampled.find("<br>"); at != std::string::npos; at = sampled.find("<br>", at)) sampled.replace(at, 4, "; ");
  page_.raw_html(". Sampled parameters: " + (sampled.empty() ? std::string("none") : sampled) + ". Replay: <code>" + html_escape(replay_command(run_index)) + "</code></p>\n");

  std::map<std::string, SeriesRecord> series;
  for (const std::string& channel : reader_.series_channels(data_.job.id, run_index)) {
    if (auto record = reader_.series(data_.job.id, run_index, channel)) series.emplace(channel, std::move(*record));
  }
  auto usable = [&](const std::string& channel) -> const SeriesRecord* {
    const auto found = series.find(channel);
    return found != series.end() && has_finite(found->second.samples) ? &found->second : nullptr;
  };
  auto unit_of = [&](const std::string& channel, const std::string& fallback) {
    const auto found = series.find(channel);
    return found != series.end() && !found->second.unit.empty() && found->second.unit != "1" ? found->second.unit : fallback;
  };

  if (series.empty()) {
    note("This run has no stored series (the job was submitted with series_period_s = 0, or the run did not run), "
         "so its figures cannot be drawn.");
  } else {
    begin_figures();
    // (a) Altitude against pitch, coloured by time, with the true maximum altitude of each level.
    const SeriesRecord* z = usable("z_m");
    const SeriesRecord* beta = usable("beta_deg");
    if (z != nullptr && beta != nullptr) {
      PlotRequest plot;
      Datablock flight{"flight", {}};
      double beta_low = std::numeric_limits<double>::infinity(), beta_high = -beta_low;
      const Trace zt = trace_of(*z);
      for (std::size_t k = 0; k < zt.t.size(); ++k) {
        const double b = value_at(*beta, zt.t[k]);
        if (!std::isfinite(b) || !std::isfinite(zt.y[k])) continue;
        flight.rows.push_back({b, zt.y[k], zt.t[k]});
        beta_low = std::min(beta_low, b);
        beta_high = std::max(beta_high, b);
      }
      // True maxima per level: the stored z_max_true_m where the mean wind equals the level's.
      Datablock levels{"levels", {}};
      std::string labels;
      const SeriesRecord* z_true = usable("z_max_true_m");
      const SeriesRecord* mean_wind = usable("mean_wind_m_s");
      std::vector<std::pair<double, double>> level_maxima;  // (mean wind, z_max)
      for (int level = 1; level < 100 && z_true != nullptr && mean_wind != nullptr; ++level) {
        const auto wind = data_.metric(run_index, "level_" + std::to_string(level) + "_mean_wind_m_s");
        if (!wind) break;
        double found = kNaN;
        for (std::size_t k = 0; k < mean_wind->samples.size(); ++k) {
          const double tolerance = 1e-6 * std::max(1.0, std::fabs(*wind));
          if (std::fabs(mean_wind->samples[k] - *wind) > tolerance) continue;
          const double zm = value_at(*z_true, sample_time(*mean_wind, k));
          if (std::isfinite(zm)) found = zm;
        }
        if (std::isfinite(found)) level_maxima.emplace_back(*wind, found);
      }
      if (level_maxima.empty() && z_true != nullptr) {  // no level metrics: the distinct stretches of z_max_true
        double current = kNaN;
        for (double v : z_true->samples) {
          if (std::isfinite(v) && v != current && level_maxima.size() < 8) level_maxima.emplace_back(kNaN, v);
          if (std::isfinite(v)) current = v;
        }
      }
      for (std::size_t k = 0; k < level_maxima.size() && beta_high >= beta_low; ++k) {
        const auto& [wind, zmax] = level_maxima[k];
        levels.rows.push_back({beta_low, zmax});
        levels.rows.push_back({beta_high, zmax});
        levels.rows.push_back({});
        const std::string text = std::isfinite(wind) ? fmt::format("level {}: {} m/s", k + 1, display(wind))
                                                     : fmt::format("true maximum {}", k + 1);
        labels += fmt::format("set label {} at graph 0.01, first {} offset 0,0.55 font ',9' tc rgb '#333333'\n",
                              page::gnuplot_quote(text), zmax);
      }
      if (!flight.rows.empty()) {
        plot.data.push_back(flight);
        std::string commands = page::plot_preamble() + axis_settings("pitch beta [deg]", "altitude z [m]") +
                               "set cblabel 'time [s]'\nset palette defined (0 '#440154', 1 '#3b528b', 2 '#21918c', "
                               "3 '#5ec962', 4 '#fde725')\n" + labels +
                               "plot $flight using 1:2:3 with lines lw 1.4 lc palette title 'flight (colour: time)'";
        if (!levels.rows.empty()) {
          plot.data.push_back(levels);
          commands += ", \\\n     $levels using 1:2 with lines dt 2 lw 1.8 lc rgb '#111111' title 'true maximum altitude per level'";
        }
        plot.commands = commands + "\n";
        figure(std::move(plot), "Altitude against pitch angle over the flight (colour: time), with the true maximum "
                                "altitude at each level's mean wind (dashed) - seed Fig. 6(a).");
      }
    } else {
      note("Altitude against pitch: channel z_m or beta_deg not stored.");
    }

    struct SeriesFigure {
      std::vector<std::pair<std::string, std::string>> lines;  // (channel, legend title)
      std::string ylabel;
      std::string default_unit;
      std::string caption;
      bool dashed_second = false;
    };
    const std::vector<SeriesFigure> figures = {
        {{{"beta_zmax_deg", "estimated beta|zmax"}}, "estimated beta|zmax", "deg",
         "Estimated pitch angle of maximum altitude, beta|zmax - seed Fig. 6(b)."},
        {{{"wind_m_s", "wind speed"}, {"mean_wind_m_s", "mean wind speed"}}, "wind speed", "m/s",
         "Wind speed at the vehicle and the mean wind of the schedule - seed Fig. 6(c)."},
        {{{"a_hat", "a_hat"}}, "a_hat", "m/rad^2", "Estimated coefficient a_hat of z = -a beta^2 + b beta + c - seed Fig. 6(d)."},
        {{{"b_hat", "b_hat"}}, "b_hat", "m/rad", "Estimated coefficient b_hat - seed Fig. 6(e)."},
        {{{"c_hat", "c_hat"}}, "c_hat", "m", "Estimated coefficient c_hat - seed Fig. 6(f)."},
        {{{"e_zmax_m", "e_zmax"}}, "e_zmax", "m",
         "Error e_zmax between the true maximum altitude and the vertex of the estimated curve - seed Fig. 6(g-i)."},
        {{{"z_m", "altitude z"}, {"z_max_true_m", "true maximum altitude"}}, "altitude", "m",
         "Altitude and the true maximum altitude at the current mean wind - seed Fig. 7(a).", true},
        {{{"beta_deg", "pitch beta"}, {"beta_ref_deg", "reference beta_ref"}}, "pitch angle", "deg",
         "Pitch angle and its reference - seed Fig. 7(b).", true},
        {{{"u_1_n_m", "u_1 (rotor 1)"}, {"u_2_n_m", "u_2 (rotor 2)"}}, "braking torque", "N m",
         "Regenerative braking torques, the control inputs - seed Fig. 7(c)."},
        {{{"thrust_1_n", "rotor 1"}, {"thrust_2_n", "rotor 2"}}, "rotor thrust", "N", "Rotor thrusts - seed Fig. 7(d)."},
        {{{"tension_n", "tether tension"}}, "tether tension", "N", "Tether tension at the vehicle."},
        {{{"rotor_speed_1_rad_s", "rotor 1"}, {"rotor_speed_2_rad_s", "rotor 2"}}, "rotor speed", "rad/s", "Rotor speeds."},
    };
    for (const SeriesFigure& spec : figures) {
      PlotRequest plot;
      std::vector<Line> lines;
      std::vector<std::string> missing;
      for (std::size_t k = 0; k < spec.lines.size(); ++k) {
        const SeriesRecord* record = usable(spec.lines[k].first);
        if (record == nullptr) {
          missing.push_back(spec.lines[k].first);
          continue;
        }
        const std::string block = fmt::format("s{}", k);
        plot.data.push_back(trace_block(block, trace_of(*record)));
        std::string style = line_style(k);
        if (spec.dashed_second && k == 1) style += " dt 2";
        lines.push_back({block, spec.lines[k].second, style});
      }
      if (lines.empty()) {
        note(spec.caption + " Not drawn: channel " + spec.lines.front().first + " not stored.");
        continue;
      }
      const std::string unit = unit_of(spec.lines.front().first, spec.default_unit);
      plot.commands = plot_lines(axis_settings("time [s]", with_unit(spec.ylabel, unit)), lines);
      std::string caption = spec.caption;
      for (const std::string& channel : missing) caption += " (" + channel + " not stored.)";
      figure(std::move(plot), caption);
    }
    end_figures();
  }

  // The run's metrics and solver statistics.
  std::vector<std::string> names;
  for (const Quantity& q : kMainMetrics) {
    if (data_.metrics.count(run_index) && data_.metrics.at(run_index).count(std::string(q.name))) names.emplace_back(q.name);
  }
  if (data_.metrics.count(run_index)) {
    for (const auto& [name, value] : data_.metrics.at(run_index)) {
      if (!is_main_metric(name)) names.push_back(name);
    }
  }
  CsvTable metrics{"metrics", {"metric", "unit", "value"}, {}};
  std::vector<std::vector<std::string>> html;
  for (const std::string& name : names) {
    const std::optional<double> value = data_.metrics.at(run_index).at(name);
    const std::string unit = metric_unit(name);
    metrics.rows.push_back({name, unit, value ? csv_number(*value) : ""});
    html.push_back({"<code>" + html_escape(name) + "</code>", html_escape(metric_label(name) == name ? "" : metric_label(name)),
                    html_escape(value ? display(*value) : "not finite"), html_escape(unit)});
  }
  page_.raw_html("<h3>Metrics</h3>\n");
  if (names.empty()) note("No metrics stored for this run.");
  else add_table(metrics, html, {"metric", "meaning", "value", "unit"}, {"text", "text", "", "text"}, "Metrics of the run as stored.");
  const auto solver = page::flatten_json_fields(run->solver_json);
  if (!solver.empty()) {
    CsvTable table{"solver", {"field", "value"}, {}};
    std::vector<std::vector<std::string>> rows;
    for (const auto& [key, value] : solver) {
      table.rows.push_back({key, value});
      rows.push_back({"<code>" + html_escape(key) + "</code>", html_escape(value)});
    }
    page_.raw_html("<h3>Solver</h3>\n");
    add_table(table, rows, {"field", "value"}, {"text", "text"}, "Solver statistics of the run (solver_json).");
  }
  end_section();
}

}  // namespace autogyro::reports::job_page
