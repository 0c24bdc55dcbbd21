// The job page's single-run section: one flight, the seed paper's figure set.
#include "reports/job_page.h"

namespace autogyro::reports::job_page {

// ---- One run: the seed paper's figure set --------------------------------------------------------

void ReportBuilder::single_run_section(std::int64_t run_index) {
  const RunRecord* run = data_.run(run_index);
  if (run == nullptr) throw ReportError(fmt::format("run {} is not in job {}", run_index, data_.job.id));
  begin_section("run", options_.flight_scenario.empty() ? fmt::format("Run {}: the flight", run_index) : std::string("The flight"));
  page_.raw_html("<p>Seed <code>" + std::to_string(run->seed) + "</code>, status <b>" +
           html_escape(std::string(storage::to_string(run->status))) + "</b>");
  if (!run->failure_reason.empty()) page_.raw_html(" (" + html_escape(run->failure_reason) + ")");
  if (run->wall_time_s) page_.raw_html(", computed in " + html_escape(display(*run->wall_time_s)) + " s");
  std::string sampled = parameter_lines(run_index);
  for (std::size_t at = sampled.find("<br>"); at != std::string::npos; at = sampled.find("<br>", at)) sampled.replace(at, 4, "; ");
  page_.raw_html(". Sampled parameters: " + (sampled.empty() ? std::string("none") : sampled) +
                 (options_.show_replay ? ". Replay: <code>" + html_escape(replay_command(run_index)) + "</code>" : std::string()) +
                 ".</p>\n");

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
    const SeriesRecord* mean_wind = usable(channel::kMeanWind);
    const std::map<int, double> level_wind = data_.per_level(run_index, "mean_wind_m_s");
    // The run's true beta|zmax per level as a trace over time (from its level metrics).
    std::optional<Trace> true_pitch, constrained_pitch;
    if (mean_wind != nullptr) {
      const auto beta_max = data_.per_level(run_index, "beta_max_deg");
      const auto beta_c = data_.per_level(run_index, "beta_constrained_deg");
      if (!beta_max.empty()) true_pitch = level_trace(level_wind, beta_max, *mean_wind);
      if (!beta_c.empty()) constrained_pitch = level_trace(level_wind, beta_c, *mean_wind);
    }
    // (a) Altitude against pitch, coloured by time, with each level's equilibrium curve z(beta)
    // and its true (and constrained) maximum.
    const SeriesRecord* z = usable(channel::kAltitude);
    const SeriesRecord* beta = usable(channel::kPitch);
    if (z != nullptr && beta != nullptr) {
      PlotRequest plot;
      plot.id = "z-beta";
      Datablock flight{"flight", {}};
      const Trace zt = trace_of(*z);
      for (std::size_t k = 0; k < zt.t.size(); ++k) {
        const double b = value_at(*beta, zt.t[k]);
        if (!std::isfinite(b) || !std::isfinite(zt.y[k])) continue;
        flight.rows.push_back({b, zt.y[k], zt.t[k]});
      }
      std::string commands = page::plot_preamble() + axis_settings("pitch beta [deg]", "altitude z [m]") +
                             "set cblabel 'time [s]'\nset palette defined (0 '#440154', 1 '#3b528b', 2 '#21918c', "
                             "3 '#5ec962', 4 '#fde725')\nset key outside top center horizontal\n";
      std::vector<std::string> items;
      for (const EquilibriumCurve& curve : options_.equilibrium_curves) {
        const bool dry = curve.without_tether_air_load;
        Datablock block{fmt::format("eq{}{}", dry ? "dry" : "", curve.level), {}};
        for (std::size_t k = 0; k < curve.pitch_deg.size() && k < curve.altitude_m.size(); ++k) {
          block.rows.push_back({curve.pitch_deg[k], curve.altitude_m[k]});
        }
        if (block.rows.empty()) continue;
        plot.data.push_back(block);
        items.push_back(fmt::format("${} using 1:2 with lines dt {} lw {} lc rgb '{}' title {}", block.name, dry ? 3 : 2,
                                    dry ? 1.0 : 1.6, page::colour(static_cast<std::size_t>(curve.level)),
                                    page::gnuplot_quote(fmt::format("equilibria z(beta), level {} ({} m/s){}", curve.level,
                                                                    display(curve.wind_m_s),
                                                                    dry ? ", tether without air load" : ""))));
      }
      items.push_back("$flight using 1:2:3 with lines lw 1.4 lc palette title 'flight (colour: time)'");
      const auto beta_max = data_.per_level(run_index, "beta_max_deg"), z_max = data_.per_level(run_index, "z_max_m");
      const auto beta_c = data_.per_level(run_index, "beta_constrained_deg"), z_c = data_.per_level(run_index, "z_constrained_m");
      Datablock maxima{"maxima", {}}, constrained{"constrained", {}};
      for (const auto& [level, b] : beta_max) {
        if (z_max.count(level)) maxima.rows.push_back({b, z_max.at(level)});
      }
      for (const auto& [level, b] : beta_c) {
        if (z_c.count(level)) constrained.rows.push_back({b, z_c.at(level)});
      }
      if (!maxima.rows.empty()) {
        plot.data.push_back(maxima);
        items.push_back("$maxima using 1:2 with points pt 9 ps 1.6 lc rgb '#111111' title 'true maximum (beta|zmax, z_max) per level'");
      }
      if (!constrained.rows.empty()) {
        plot.data.push_back(constrained);
        items.push_back(fmt::format("$constrained using 1:2 with points pt 5 ps 1.2 lc rgb '#b3261e' title {}",
                                    page::gnuplot_quote(fmt::format("constrained maximum (mu >= {}, T <= {} N)",
                                                                    display(limits_.mu_min), display(limits_.tension_limit_n)))));
      }
      if (!flight.rows.empty()) {
        plot.data.push_back(flight);
        plot.height_px = 440;
        commands += "plot ";
        for (std::size_t k = 0; k < items.size(); ++k) commands += (k ? ", \\\n     " : "") + items[k];
        plot.commands = commands + "\n";
        figure(std::move(plot), std::string("Altitude against pitch angle over the flight (colour: time)") +
                                    (options_.equilibrium_curves.empty()
                                         ? ""
                                         : ", over the quasi-static equilibria z(beta) of the nominal parameters at each "
                                           "level's mean wind (dashed)") +
                                    ", with each level's true maximum (triangle) and constrained maximum (square) of this "
                                    "run's parameters - seed Fig. 6(a).");
      }
    } else {
      note("Altitude against pitch: channel z_m or beta_deg not stored.");
    }

    enum class Truth { kNone, kTruePitch, kTensionLimit };
    struct SeriesFigure {
      std::vector<std::pair<std::string, std::string>> lines;  // (channel, legend title)
      std::string ylabel;
      std::string default_unit;
      std::string caption;
      bool dashed_second = false;
      Truth truth = Truth::kNone;
      double mean_window_s = 0.0;  // > 0: draw the running mean over this window
    };
    const std::vector<SeriesFigure> figures = {
        {{{channel::kPitchAtMaximumEstimate, "estimated beta|zmax"}}, "estimated beta|zmax", "deg",
         "Estimated pitch angle of maximum altitude beside the true beta|zmax and the constrained beta_c of each "
         "level - seed Fig. 6(b).", false, Truth::kTruePitch},
        {{{channel::kWind, "wind speed"}, {channel::kMeanWind, "mean wind speed"}}, "wind speed", "m/s",
         "Wind speed at the vehicle and the mean wind of the schedule - seed Fig. 6(c)."},
        {{{channel::kEstimateA, "a_hat"}}, "a_hat", "m/rad^2", "Estimated coefficient a_hat of z = -a beta^2 + b beta + c - seed Fig. 6(d)."},
        {{{channel::kEstimateB, "b_hat"}}, "b_hat", "m/rad", "Estimated coefficient b_hat - seed Fig. 6(e)."},
        {{{channel::kEstimateC, "c_hat"}}, "c_hat", "m", "Estimated coefficient c_hat - seed Fig. 6(f)."},
        {{{channel::kVertexError, "e_zmax"}}, "e_zmax", "m",
         "Error e_zmax between the true maximum altitude and the vertex of the estimated curve - seed Fig. 6(g-i)."},
        {{{channel::kAltitude, "altitude z"}, {channel::kTrueMaximumAltitude, "true maximum altitude z_max"}}, "altitude", "m",
         "Altitude and the true maximum altitude at the current mean wind - seed Fig. 7(a).", true},
        {{{channel::kPitch, "pitch beta"}, {channel::kPitchReference, "reference beta_ref"}}, "pitch angle", "deg",
         "Pitch angle and its reference beside the true beta|zmax and the constrained beta_c of each level - seed Fig. 7(b).",
         true, Truth::kTruePitch},
        {{{channel::kBrakeTorque1, "u_1 (rotor 1), 10 s mean"}, {channel::kBrakeTorque2, "u_2 (rotor 2), 10 s mean"}},
         "braking torque", "N m",
         "Regenerative braking torques, the control inputs, as running means over 10 s per rotor (the brakes switch "
         "far faster than the page can draw) - seed Fig. 7(c).", true, Truth::kNone, 10.0},
        {{{channel::kThrust1, "rotor 1"}, {channel::kThrust2, "rotor 2"}}, "rotor thrust", "N", "Rotor thrusts - seed Fig. 7(d).", true},
        {{{channel::kTension, "tether tension"}}, "tether tension", "N", "Tether tension at the vehicle and its limit.", false,
         Truth::kTensionLimit},
        {{{channel::kRotorSpeed1, "rotor 1"}, {channel::kRotorSpeed2, "rotor 2"}}, "rotor speed", "rad/s", "Rotor speeds.", true},
    };
    std::vector<std::string> valueless;  // stored, but without a value in this flight (a law without an estimator)
    for (const SeriesFigure& spec : figures) {
      PlotRequest plot;
      std::vector<Line> lines;
      std::vector<std::string> missing;
      double t_low = std::numeric_limits<double>::infinity(), t_high = -t_low;
      for (std::size_t k = 0; k < spec.lines.size(); ++k) {
        const SeriesRecord* record = usable(spec.lines[k].first);
        if (record == nullptr) {
          missing.push_back(spec.lines[k].first);
          continue;
        }
        const std::string block = fmt::format("s{}", k);
        const Trace trace = trace_of(spec.mean_window_s > 0 ? running_mean(*record, spec.mean_window_s) : *record);
        if (!trace.t.empty()) t_low = std::min(t_low, trace.t.front()), t_high = std::max(t_high, trace.t.back());
        plot.data.push_back(trace_block(block, trace));
        std::string style = line_style(k);
        if (spec.dashed_second && k == 1) style += " dt 2";
        lines.push_back({block, spec.lines[k].second, style});
      }
      if (lines.empty()) {
        if (series.count(spec.lines.front().first)) {
          valueless.push_back(spec.lines.front().first);
        } else {
          note(spec.caption + " Not drawn: channel " + spec.lines.front().first + " not stored.");
        }
        continue;
      }
      if (spec.truth == Truth::kTruePitch) {
        if (true_pitch) {
          plot.data.push_back(trace_block("truth", *true_pitch));
          lines.push_back({"truth", "true beta|zmax", "with lines lw 2.2 lc rgb '#111111'"});
        }
        if (constrained_pitch) {
          plot.data.push_back(trace_block("constrained", *constrained_pitch));
          lines.push_back({"constrained", "constrained beta_c", "with lines lw 1.8 dt 3 lc rgb '#b3261e'"});
        }
      } else if (spec.truth == Truth::kTensionLimit && t_high >= t_low) {
        plot.data.push_back(Datablock{"limit", {{t_low, limits_.tension_limit_n}, {t_high, limits_.tension_limit_n}}});
        lines.push_back({"limit", fmt::format("limit {} N", display(limits_.tension_limit_n)), "with lines lw 2 dt 2 lc rgb '#b3261e'"});
      }
      const std::string unit = unit_of(spec.lines.front().first, spec.default_unit);
      plot.commands = plot_lines(axis_settings("time [s]", with_unit(spec.ylabel, unit)), lines);
      std::string caption = spec.caption;
      for (const std::string& name : missing) caption += " (" + name + " not stored.)";
      figure(std::move(plot), caption);
    }
    if (!valueless.empty()) {
      std::string names;
      for (const std::string& name : valueless) names += (names.empty() ? "" : ", ") + name;
      note(fmt::format("Not drawn: {} {} no value in this flight: the law it flew does not estimate {} (only the seed's adaptive "
                       "law's estimator does).",
                       names, valueless.size() == 1 ? "has" : "have", valueless.size() == 1 ? "it" : "them"));
    }
    // The advance ratio with the band below mu_min where the rotor model is not valid.
    if (const SeriesRecord* mu = usable(channel::kAdvanceRatio1)) {
      const Trace trace = trace_of(*mu);
      PlotRequest plot;
      plot.id = "mu";
      const double t0 = trace.t.front(), t1 = trace.t.back();
      double low = limits_.mu_min, high = limits_.mu_max;
      for (double v : trace.y) {
        if (std::isfinite(v)) low = std::min(low, v), high = std::max(high, v);
      }
      const double pad = 0.05 * (high - low + 1e-3);
      plot.data = {trace_block("mu", trace),
                   Datablock{"below", {{t0, low - pad, limits_.mu_min}, {t1, low - pad, limits_.mu_min}}},
                   Datablock{"above", {{t0, limits_.mu_max, high + pad}, {t1, limits_.mu_max, high + pad}}}};
      plot.commands = page::plot_preamble() + axis_settings("time [s]", "advance ratio mu_1 [-]") +
                      fmt::format("set yrange [{}:{}]\nset style fill transparent solid 0.18 noborder\n", low - pad, high + pad) +
                      "plot $below using 1:2:3 with filledcurves lc rgb '#b3261e' title " +
                      page::gnuplot_quote(fmt::format("outside the model's range: mu < {}", display(limits_.mu_min))) +
                      ", \\\n     $above using 1:2:3 with filledcurves lc rgb '#e89a1c' title " +
                      page::gnuplot_quote(fmt::format("mu > {}", display(limits_.mu_max))) +
                      ", \\\n     $mu using 1:2 " + line_style(0) + " title 'mu (rotor 1)'\n";
      const double mu_min = data_.metric(run_index, "mu_min").value_or(kNaN);
      figure(std::move(plot), fmt::format("Advance ratio of rotor 1 against the model's validity range {} < mu < {} (shaded "
                                          "outside); lowest mu of the flight {}{}.",
                                          display(limits_.mu_min), display(limits_.mu_max), display(mu_min),
                                          run->failure_reason.find("mu") != std::string::npos ? " - the flight failed on mu" : ""));
    } else {
      note("Advance ratio: channel mu_1 not stored.");
    }
    end_figures();
  }


  // The run's metrics and solver statistics.
  std::vector<std::string> names;
  for (const Quantity& q : main_metrics()) {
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
