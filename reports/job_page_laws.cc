// The job page's "The law(s) flown" section (reports/law_notes.h) with the job's own numbers.
#include "reports/job_page.h"

namespace autogyro::reports::job_page {

// ---- The laws flown -----------------------------------------------------------------------------

// What each controller mode flown does and does not do (reports/law_notes.h), with this job's own
// settled numbers per level beside the true maximum, so the seed law's limits are read on the page.
// only_runs: the runs to describe (empty: all).
void ReportBuilder::laws_section(const std::vector<std::int64_t>& only_runs) {
  std::vector<FlownLaw> laws = flown_laws(data_.runs, data_.job.spec_text);
  if (!only_runs.empty()) {
    for (FlownLaw& law : laws) {
      std::erase_if(law.runs, [&](std::int64_t run) { return std::find(only_runs.begin(), only_runs.end(), run) == only_runs.end(); });
    }
    std::erase_if(laws, [](const FlownLaw& law) { return law.runs.empty(); });
  }
  if (laws.empty()) return;
  begin_section("laws", laws.size() == 1 ? "The law flown" : "The laws flown");
  int level_count = 0;
  while (data_.has_metric("level_" + std::to_string(level_count + 1) + "_beta_max_deg")) ++level_count;
  CsvTable table{"laws",
                 {"mode", "level", "runs", "mean_wind_m_s", "pitch_mean_deg", "beta_max_deg", "beta_constrained_deg",
                  "altitude_deficit_mean_m", "constrained_deficit_mean_m", "settled_time_above_tension_limit_s"},
                 {}};
  std::vector<std::vector<std::string>> html;
  for (const FlownLaw& law : laws) {
    // The mean over this law's finished runs of a metric (NaN when none has it).
    auto law_mean = [&](const std::string& name) {
      const std::vector<double> values = data_.plain_values(name, law.runs);
      return std::pair{mean(values), values.size()};
    };
    auto count_flag = [&](const std::string& name) {
      std::size_t count = 0;
      for (std::int64_t run : law.runs) count += data_.metric(run, name).value_or(0.0) > 0.5 ? 1 : 0;
      return count;
    };
    page_.raw_html("<h3><code>mode = \"" + html_escape(law.mode) + "\"</code>, " + std::to_string(law.runs.size()) +
             (law.runs.size() == 1 ? " run" : " runs") + "</h3>\n<p>" + html_escape(law_statement(law.mode)) + "</p>\n");
    const std::size_t mu_failed = count_flag("failed_mu_out_of_range"), pitch_lost = count_flag("failed_pitch_control_lost");
    if (data_.has_metric("failed_mu_out_of_range")) {
      page_.raw_html("<p>" + html_escape(fmt::format("In this job: {} of {} flights failed the mu check, {} lost pitch control.",
                                               mu_failed, law.runs.size(), pitch_lost)) +
               "</p>\n");
    }
    for (int level = 1; level <= level_count; ++level) {
      const std::string prefix = "level_" + std::to_string(level) + "_";
      const auto [wind, n] = law_mean(prefix + "mean_wind_m_s");
      const double pitch = law_mean(prefix + "pitch_mean_deg").first;
      const double best = law_mean(prefix + "beta_max_deg").first;
      const double constrained = law_mean(prefix + "beta_constrained_deg").first;
      const double deficit = law_mean(prefix + "altitude_deficit_mean_m").first;
      const double constrained_deficit = law_mean(prefix + "constrained_deficit_mean_m").first;
      const double above = law_mean(prefix + "settled_time_above_tension_limit_s").first;
      table.rows.push_back({law.mode, std::to_string(level), std::to_string(n), csv_number(wind), csv_number(pitch),
                            csv_number(best), csv_number(constrained), csv_number(deficit), csv_number(constrained_deficit),
                            csv_number(above)});
      html.push_back({level == 1 ? "<code>" + html_escape(law.mode) + "</code>" : "", std::to_string(level), std::to_string(n),
                      html_escape(display(wind)), "<b>" + html_escape(display(pitch)) + "</b>", html_escape(display(best)),
                      html_escape(display(constrained)), html_escape(display(deficit)), html_escape(display(constrained_deficit)),
                      html_escape(display(above))});
    }
  }
  if (!table.rows.empty()) {
    add_table(table, html,
              {"mode", "level", "runs", "mean wind [m/s]", "settled pitch [deg]", "true &beta;|zmax [deg]",
               "constrained &beta;<sub>c</sub> [deg]", "deficit below the true maximum [m]",
               "deficit below the constrained maximum [m]", "settled s above the tension limit"},
              {"text"},
              "Each law's settled pitch beside the true maximum's pitch (the free-rotor trim at the level's mean wind) "
              "and the constrained maximum's (mu and tension limits), means over its finished runs of the settled "
              "window of each level.");
  }
  end_section();
}

}  // namespace autogyro::reports::job_page
