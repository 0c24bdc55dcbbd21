// The job page's answer (the verdict block at the top of the page, reports/report_page.h): for a
// batch, the failure rate with its interval and the reasons, the flights above the tension limit
// and their time above it, the flights below mu_min, the settled deficits per level and law with
// their intervals beside the true and the constrained maxima, and the law flown; for one flight
// the same numbers of that flight.
#include <toml++/toml.h>

#include <cctype>

#include "core/outputs.h"
#include "reports/job_page.h"
#include "reports/failure_reasons.h"

namespace autogyro::reports::job_page {

JobLimits job_limits(const std::string& spec_text) {
  JobLimits limits;
  toml::table spec;
  try {
    spec = toml::parse(spec_text);
  } catch (const std::exception&) {
    return limits;  // the page still renders; the provenance section shows the spec as stored
  }
  const toml::node_view<toml::node> scenario = spec["scenario"].is_table() ? spec["scenario"] : toml::node_view<toml::node>(spec);
  const toml::node_view<toml::node> metrics = scenario["metrics"];
  if (auto v = metrics["tension_limit_n"].value<double>()) limits.tension_limit_n = *v;
  if (auto v = metrics["mu_min"].value<double>()) limits.mu_min = *v;
  if (auto v = metrics["mu_max"].value<double>()) limits.mu_max = *v;
  if (auto v = scenario["duration_s"].value<double>()) limits.duration_s = *v;
  return limits;
}

const std::vector<Quantity>& main_metrics() {
  static const std::vector<Quantity> list = [] {
    std::vector<Quantity> metrics;
    for (const char* name : {"settled_deficit_mean_m", "settled_constrained_deficit_mean_m", "e_zmax_rms_m",
                             "altitude_deficit_mean_m", "pitch_tracking_rms_deg", "tension_max_n", "tension_p99_n",
                             "time_above_tension_limit_s", "brake_saturation_fraction", "mu_min", "mu_max",
                             "energy_harvested_j", "solver_rhs_evaluations", "solver_steps"}) {
      for (const core::OutputInfo& info : core::metric_catalogue()) {
        if (info.kind == core::OutputKind::kRunMetric && info.name == name) {
          metrics.push_back({info.name, info.label, info.unit == "1" ? std::string_view() : std::string_view(info.unit)});
        }
      }
    }
    return metrics;
  }();
  return list;
}

std::string metric_unit(std::string_view name) {
  std::optional<core::OutputInfo> info = core::find_metric(name);
  if (!info) {  // a level metric's suffix alone
    for (const core::OutputInfo& entry : core::metric_catalogue()) {
      if (entry.kind == core::OutputKind::kLevelMetric && entry.name == name) info = entry;
    }
  }
  return !info || info->unit == "1" ? std::string() : info->unit;
}

std::string metric_label(std::string_view name) {
  const std::optional<core::OutputInfo> info = core::find_metric(name);
  return info && info->kind == core::OutputKind::kRunMetric ? info->label : std::string(name);
}

namespace {

// An input's unit from its scenario key's suffix (inputs only: outputs take theirs from the
// registry of outputs).
std::string unit_from_name(std::string_view name) {
  static constexpr std::pair<std::string_view, std::string_view> kSuffixes[] = {
      {"_m_s", "m/s"}, {"_mps", "m/s"}, {"_rad_s", "rad/s"}, {"_n_m", "N m"}, {"_nm", "N m"}, {"_kg_m", "kg/m"},
      {"_kg", "kg"},   {"_deg", "deg"}, {"_rad", "rad"},     {"_m", "m"},     {"_n", "N"},   {"_s", "s"},
      {"_j", "J"},     {"_w", "W"},     {"_hz", "Hz"}};
  for (const auto& [suffix, unit] : kSuffixes) {
    if (name.ends_with(suffix)) return std::string(unit);
  }
  return "";
}

}  // namespace

std::string input_label(const std::string& key) {
  std::string base = key;
  std::string index;
  if (const std::size_t bracket = base.find('['); bracket != std::string::npos) {
    index = base.substr(bracket);
    base.resize(bracket);
  }
  const std::string unit = unit_from_name(base);
  if (unit.empty()) return key;
  // Drop the suffix that spelled the unit.
  static constexpr std::string_view kSuffixes[] = {"_m_s", "_mps", "_rad_s", "_n_m", "_nm", "_kg_m", "_kg", "_deg",
                                                   "_rad", "_m",   "_n",    "_s",   "_j",  "_w",    "_hz"};
  for (std::string_view suffix : kSuffixes) {
    if (base.ends_with(suffix) && unit_from_name(std::string(suffix)) == unit) {
      base.resize(base.size() - suffix.size());
      break;
    }
  }
  return base + index + " [" + unit + "]";
}

int ReportBuilder::level_count() const {
  int count = 0;
  while (data_.has_metric(fmt::format("level_{}_mean_wind_m_s", count + 1))) ++count;
  return count;
}

namespace {

std::string fraction_text(std::int64_t count, std::int64_t of) { return fmt::format("{} of {}", count, of); }

std::string interval_text(const Interval& interval) {
  return fmt::format("[{}, {}]", display(interval.lower), display(interval.upper));
}

// The simulated seconds of a run from its solver statistics (NaN when not stored).
double simulated_seconds(const RunRecord& run) {
  if (run.solver_json.empty()) return kNaN;
  const nlohmann::json solver = nlohmann::json::parse(run.solver_json, nullptr, false);
  if (solver.is_discarded() || !solver.contains("simulated_s") || !solver["simulated_s"].is_number()) return kNaN;
  return solver["simulated_s"].get<double>();
}

}  // namespace

void ReportBuilder::level_verdict_table(const std::vector<FlownLaw>& laws, bool intervals) {
  const int levels = level_count();
  if (levels == 0) return;
  CsvTable table{"verdict-levels",
                 {"mode", "level", "runs", "mean_wind_m_s", "beta_max_deg", "z_max_m", "beta_constrained_deg",
                  "z_constrained_m", "pitch_mean_deg", "altitude_deficit_mean_m", "altitude_deficit_ci_lower",
                  "altitude_deficit_ci_upper", "constrained_deficit_mean_m", "constrained_deficit_ci_lower",
                  "constrained_deficit_ci_upper", "settled_time_above_tension_limit_s", "confidence"},
                 {}};
  std::vector<std::vector<std::string>> html;
  for (const FlownLaw& law : laws) {
    const auto sample = [&](const std::string& name) { return data_.plain_values(name, law.runs); };
    for (int level = 1; level <= levels; ++level) {
      const std::string prefix = fmt::format("level_{}_", level);
      const std::vector<double> deficit = sample(prefix + "altitude_deficit_mean_m");
      const std::vector<double> constrained = sample(prefix + "constrained_deficit_mean_m");
      const Interval deficit_ci = mean_interval(deficit, options_.confidence);
      const Interval constrained_ci = mean_interval(constrained, options_.confidence);
      const double wind = mean(sample(prefix + "mean_wind_m_s"));
      const double beta_max = mean(sample(prefix + "beta_max_deg")), z_max = mean(sample(prefix + "z_max_m"));
      const double beta_c = mean(sample(prefix + "beta_constrained_deg")), z_c = mean(sample(prefix + "z_constrained_m"));
      const double pitch = mean(sample(prefix + "pitch_mean_deg"));
      const double above = mean(sample(prefix + "settled_time_above_tension_limit_s"));
      table.rows.push_back({law.mode, std::to_string(level), std::to_string(deficit.size()), csv_number(wind),
                            csv_number(beta_max), csv_number(z_max), csv_number(beta_c), csv_number(z_c),
                            csv_number(pitch), csv_number(mean(deficit)), csv_number(deficit_ci.lower),
                            csv_number(deficit_ci.upper), csv_number(mean(constrained)), csv_number(constrained_ci.lower),
                            csv_number(constrained_ci.upper), csv_number(above), csv_number(options_.confidence)});
      auto shown = [&](double value, const Interval& interval) {
        return intervals && std::isfinite(interval.lower) ? value_with_interval(value, interval) : html_escape(display(value));
      };
      html.push_back({level == 1 ? "<code>" + html_escape(law.mode) + "</code>" : "",
                      fmt::format("{} ({} m/s)", level, html_escape(display(wind))),
                      html_escape(display(beta_max)) + " / " + html_escape(display(z_max)),
                      html_escape(display(beta_c)) + " / " + html_escape(display(z_c)),
                      html_escape(display(pitch)),
                      shown(mean(deficit), deficit_ci),
                      shown(mean(constrained), constrained_ci),
                      html_escape(display(above))});
    }
  }
  page_.verdict_table(table, html,
                      {"law", "level", "beta|zmax / z_max", "beta_c / z_c", "flown beta", "deficit vs z_max [m]",
                       "vs z_c [m]", "above T limit [s]"},
                      {"text", "text"},
                      intervals ? fmt::format("Per wind level (mean wind) and law, over the finished runs: the true maximum "
                                              "beta|zmax [deg] / z_max [m] (free-rotor trim) and the constrained maximum (mu >= {}, tension <= {} N) beside the "
                                              "flown pitch; settled deficits (last part of each level) as means with "
                                              "{:g} % t intervals; flown pitch and maxima are means over the runs.",
                                              display(limits_.mu_min), display(limits_.tension_limit_n),
                                              100 * options_.confidence)
                                : fmt::format("Per wind level (mean wind): the true maximum beta|zmax [deg] / z_max [m] "
                                              "(free-rotor trim) and the constrained maximum beta_c / z_c (mu >= {}, tension <= {} N) beside the flown pitch and the "
                                              "settled deficits of this flight (last part of each level).",
                                              display(limits_.mu_min), display(limits_.tension_limit_n)));
}

void ReportBuilder::batch_verdict() {
  std::int64_t failed = 0, pending = 0;
  std::vector<std::pair<std::string, std::int64_t>> reason_parts;
  std::vector<double> flown;
  for (const RunRecord& run : data_.runs) {
    if (run.status == RunStatus::kFailed) {
      ++failed;
      // A run's reason may list several ("; "): count each.
      std::string text = run.failure_reason.empty() ? "(no reason stored)" : run.failure_reason;
      for (std::size_t at = 0; at <= text.size();) {
        const std::size_t end = std::min(text.find("; ", at), text.size());
        reason_parts.emplace_back(text.substr(at, end - at), run.run_index);
        at = end + 2;
      }
    }
    if (run.status == RunStatus::kPending || run.status == RunStatus::kRunning) ++pending;
    if (JobData::is_finished(run)) {
      if (const double s = simulated_seconds(run); std::isfinite(s)) flown.push_back(s);
    }
  }
  const std::int64_t finished = data_.finished;
  const Interval failure_ci = wilson_interval(failed, finished, options_.confidence);
  const std::string level = fmt::format("{:g} %", 100 * options_.confidence);
  page::Verdict verdict;
  std::vector<std::string> problems;
  if (failed > 0) problems.push_back(fmt::format("{} failed", fraction_text(failed, finished)));

  verdict.points.push_back(
      fmt::format("<b>Failed flights: {}</b> finished (rate {}, Wilson {} interval {}){}", fraction_text(failed, finished),
                  html_escape(display(finished > 0 ? static_cast<double>(failed) / static_cast<double>(finished) : kNaN)),
                  level, html_escape(interval_text(failure_ci)), reason_parts.empty() ? "." : ". Reasons:"));
  if (!reason_parts.empty()) {
    // Grouped by kind: reasons that differ only in their numbers, with those numbers' ranges.
    const std::vector<FailureReasonGroup> sorted = group_failure_reasons(reason_parts);
    std::string list;
    for (std::size_t k = 0; k < sorted.size() && k < 6; ++k) {
      const std::size_t count = sorted[k].runs.size();
      list += fmt::format("{}{} ({} run{})", k ? "; " : " ", html_escape(sorted[k].text), count, count == 1 ? "" : "s");
    }
    if (sorted.size() > 6) list += fmt::format("; {} other reasons (table Failure reasons)", sorted.size() - 6);
    verdict.points.back() += list + ".";
  }

  const double flown_s = flown.empty() ? limits_.duration_s : mean(flown);
  if (data_.has_metric("time_above_tension_limit_s")) {
    const std::vector<double> above = data_.plain_values("time_above_tension_limit_s");
    const auto count = static_cast<std::int64_t>(std::count_if(above.begin(), above.end(), [](double v) { return v > 0.0; }));
    const auto n = static_cast<std::int64_t>(above.size());
    const Interval share = wilson_interval(count, n, options_.confidence);
    const Interval time_ci = mean_interval(above, options_.confidence);
    if (count > 0) {
      problems.push_back(fmt::format("{} flights above the {} N tether limit for {} s{} on average",
                                     fraction_text(count, n), display(limits_.tension_limit_n), display(mean(above)),
                                     std::isfinite(flown_s) ? fmt::format(" of {} s", display(flown_s)) : std::string()));
    }
    verdict.points.push_back(fmt::format(
        "<b>Tether tension limit {} N: {} flights above it</b> (share {}, Wilson {} interval {}); time above the limit "
        "{} s on average ({} t interval {}; largest {} s) of {} s flown.",
        html_escape(display(limits_.tension_limit_n)), fraction_text(count, n),
        html_escape(display(n > 0 ? static_cast<double>(count) / static_cast<double>(n) : kNaN)), level,
        html_escape(interval_text(share)), html_escape(display(mean(above))), level, html_escape(interval_text(time_ci)),
        html_escape(display(above.empty() ? kNaN : *std::max_element(above.begin(), above.end()))),
        html_escape(display(flown_s))));
    if (data_.has_metric("tension_max_n")) {
      const std::vector<double> peak = data_.plain_values("tension_max_n");
      verdict.points.back() += fmt::format(" Peak tension P50 {} N, largest {} N.", html_escape(display(quantile(peak, 0.5))),
                                           html_escape(display(*std::max_element(peak.begin(), peak.end()))));
    }
  }
  if (data_.has_metric("mu_min")) {
    const std::vector<double> mu = data_.plain_values("mu_min");
    const double bound = limits_.mu_min;
    const auto below = static_cast<std::int64_t>(std::count_if(mu.begin(), mu.end(), [&](double v) { return v < bound; }));
    verdict.points.push_back(fmt::format("<b>Advance ratio mu &ge; {}: {} flights went below it</b> (lowest mu {}).",
                                         html_escape(display(bound)), fraction_text(below, static_cast<std::int64_t>(mu.size())),
                                         html_escape(display(mu.empty() ? kNaN : *std::min_element(mu.begin(), mu.end())))));
  }
  const std::vector<FlownLaw> laws = flown_laws(data_.runs, data_.job.spec_text);
  // What the job compares: its "each" values (the laws when controller.mode is its one each key).
  const auto [groups, noun] = compared_groups();
  const bool groups_are_laws = noun == "law";
  for (const FlownLaw& law : laws) {
    const std::vector<double> deficit = data_.plain_values("settled_deficit_mean_m", law.runs);
    const std::vector<double> constrained = data_.plain_values("settled_constrained_deficit_mean_m", law.runs);
    if (deficit.empty() && constrained.empty()) continue;
    verdict.points.push_back(fmt::format(
        "<b>Law <code>{}</code></b> ({} runs): settled deficit, mean over the levels, {} m below the true maximum "
        "{}, {} m below the constrained maximum {} ({} t intervals; per level below).",
        html_escape(law.mode), law.runs.size(), html_escape(display(mean(deficit))),
        html_escape(interval_text(mean_interval(deficit, options_.confidence))), html_escape(display(mean(constrained))),
        html_escape(interval_text(mean_interval(constrained, options_.confidence))), level));
  }
  if (pending > 0) verdict.points.push_back(fmt::format("<b>Not finished:</b> {} runs pending or running.", pending));

  if (finished == 0) {
    verdict.state = page::Verdict::State::kInfo;
    verdict.headline = fmt::format("No finished flight yet ({} runs pending or running).", pending);
  } else if (page::Verdict by_law; law_comparison_verdict(groups, by_law, groups_are_laws ? "law" : "value")) {
    // Several laws: the answer is which one is better, per KPI and level; the pooled figures follow.
    verdict.state = by_law.state;
    verdict.headline = by_law.headline;
    for (std::string& point : verdict.points) {
      if (point.rfind("<b>Law ", 0) != 0 && point.rfind("<b>Not finished", 0) != 0) {
        point = fmt::format("<b>All {}s together:</b> ", groups_are_laws ? "law" : "value") + point;
      }
    }
    verdict.points.insert(verdict.points.begin(), by_law.points.begin(), by_law.points.end());
    if (!problems.empty()) {
      std::string pooled;
      for (const std::string& problem : problems) pooled += (pooled.empty() ? "" : "; ") + problem;
      verdict.points.push_back(fmt::format("<b>All {}s together</b> (pooled, for reference only): ", groups_are_laws ? "law" : "value") +
                               html_escape(pooled) + ".");
    }
  } else if (problems.empty()) {
    verdict.state = page::Verdict::State::kPass;
    verdict.headline = fmt::format("All {} finished flights within the {} N tether limit and none failed.", finished,
                                   display(limits_.tension_limit_n));
  } else {
    verdict.state = page::Verdict::State::kFail;
    std::string headline;
    for (const std::string& problem : problems) headline += (headline.empty() ? "" : "; ") + problem;
    headline[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(headline[0])));
    verdict.headline = headline + ".";
  }
  page_.verdict(verdict);
  level_verdict_table(laws, true);
}

std::pair<std::vector<FlownLaw>, std::string> ReportBuilder::compared_groups_of(const JobData& data) {
  std::vector<FlownLaw> groups = compared_values(data.runs, data.job.spec_text);
  const std::vector<FlownLaw> laws = flown_laws(data.runs, data.job.spec_text);
  const bool are_laws = groups.size() == laws.size() && std::equal(groups.begin(), groups.end(), laws.begin(), [](const FlownLaw& a, const FlownLaw& b) {
    return a.mode == b.mode && a.runs == b.runs;
  });
  return {std::move(groups), are_laws ? "law" : "value"};
}

namespace {

// "a; b; c" (fmt::join trips GCC 12's -Wstringop-overflow with fmt 9 at -O3).
std::string joined(const std::vector<std::string>& parts, const std::string& separator) {
  std::string text;
  for (const std::string& part : parts) text += (text.empty() ? "" : separator) + part;
  return text;
}

}  // namespace

bool ReportBuilder::law_comparison_verdict(const std::vector<FlownLaw>& laws, page::Verdict& verdict, const std::string& noun) const {
  // The finished runs of each law by seed (the design point: each law flies every point once).
  struct LawRuns {
    const FlownLaw* law;
    std::map<std::uint64_t, std::int64_t> by_seed;
    std::int64_t failed = 0;
  };
  std::vector<LawRuns> flown;
  for (const FlownLaw& law : laws) {
    LawRuns runs{&law, {}, 0};
    for (const std::int64_t index : law.runs) {
      const RunRecord* record = data_.run(index);
      if (record == nullptr || !JobData::is_finished(*record)) continue;
      runs.by_seed[record->seed] = index;
      if (record->status == RunStatus::kFailed) ++runs.failed;
    }
    if (!runs.by_seed.empty()) flown.push_back(std::move(runs));
  }
  if (flown.size() < 2) return false;
  const std::string level = fmt::format("{:g} %", 100 * options_.confidence);
  const auto law_values = [&](const LawRuns& runs, const std::string& name) {
    std::vector<double> values;
    for (const auto& [seed, index] : runs.by_seed) {
      if (const auto value = data_.metric(index, name)) values.push_back(*value);
    }
    return values;
  };
  // Paired differences a - b over the seeds both flew with the metric.
  const auto paired = [&](const LawRuns& a, const LawRuns& b, const std::string& name) {
    std::vector<double> differences;
    for (const auto& [seed, index] : a.by_seed) {
      const auto other = b.by_seed.find(seed);
      if (other == b.by_seed.end()) continue;
      const auto x = data_.metric(index, name), y = data_.metric(other->second, name);
      if (x && y && std::isfinite(*x) && std::isfinite(*y)) differences.push_back(*x - *y);
    }
    return differences;
  };
  const auto failure_rate = [](const LawRuns& runs) {
    return static_cast<double>(runs.failed) / static_cast<double>(runs.by_seed.size());
  };
  // The KPIs in the order they decide, each lower-is-better.
  struct Kpi {
    std::string metric;  // "" for the failure rate
    std::string label;
    std::string unit;
  };
  const std::vector<Kpi> kpis = {
      {"settled_constrained_deficit_mean_m", "settled deficit below the constrained maximum", "m"},
      {"time_above_tension_limit_s", fmt::format("time above the {} N tension limit", display(limits_.tension_limit_n)), "s"},
      {"", "failure rate", ""},
  };
  const auto kpi_mean = [&](const LawRuns& runs, const Kpi& kpi) {
    return kpi.metric.empty() ? failure_rate(runs) : mean(law_values(runs, kpi.metric));
  };
  // The winner: the lowest mean of the first KPI that separates the laws (a paired interval that
  // excludes zero against every other law); else the lowest mean of the first KPI.
  std::size_t winner = 0;
  std::string decided_by;
  for (const Kpi& kpi : kpis) {
    std::size_t best = 0;
    for (std::size_t k = 1; k < flown.size(); ++k) {
      if (kpi_mean(flown[k], kpi) < kpi_mean(flown[best], kpi)) best = k;
    }
    bool separated = true;
    for (std::size_t k = 0; k < flown.size() && separated; ++k) {
      if (k == best) continue;
      if (kpi.metric.empty()) {
        separated = kpi_mean(flown[best], kpi) < kpi_mean(flown[k], kpi);
      } else {
        const std::vector<double> d = paired(flown[best], flown[k], kpi.metric);
        separated = d.size() >= 2 && mean_interval(d, options_.confidence).upper < 0.0;
      }
    }
    if (separated) {
      winner = best;
      decided_by = kpi.label;
      break;
    }
  }
  if (decided_by.empty()) {
    for (std::size_t k = 1; k < flown.size(); ++k) {
      if (kpi_mean(flown[k], kpis[0]) < kpi_mean(flown[winner], kpis[0])) winner = k;
    }
  }
  const LawRuns& best = flown[winner];
  const std::string name = best.law->mode;
  // The KPIs of the winner against each other law, with paired intervals.
  std::vector<std::string> against;
  std::vector<std::string> losses;
  for (std::size_t k = 0; k < flown.size(); ++k) {
    if (k == winner) continue;
    const LawRuns& other = flown[k];
    std::string text;
    for (const Kpi& kpi : kpis) {
      const double mine = kpi_mean(best, kpi), theirs = kpi_mean(other, kpi);
      if (!text.empty()) text += ", ";
      if (kpi.metric.empty()) {
        text += fmt::format("{} of {} flights failed against {} of {}", best.failed, best.by_seed.size(), other.failed,
                            other.by_seed.size());
      } else {
        const std::vector<double> d = paired(best, other, kpi.metric);
        text += fmt::format("{} {} {} against {} {}", kpi.label, display(mine), kpi.unit, display(theirs), kpi.unit);
        if (d.size() >= 2) {
          text += fmt::format(" (paired difference {} {}, {} interval {}, n = {})", display(mean(d)), kpi.unit, level,
                              interval_text(mean_interval(d, options_.confidence)), d.size());
        }
      }
      if (mine > theirs) losses.push_back(fmt::format("{} against {}: {} {} against {} {}", kpi.label, other.law->mode,
                                                      display(mine), kpi.unit, display(theirs), kpi.unit));
    }
    against.push_back(fmt::format("against <code>{}</code>: {}", html_escape(other.law->mode), html_escape(text)));
    for (int lvl = 1; lvl <= level_count(); ++lvl) {
      const std::string metric = fmt::format("level_{}_constrained_deficit_mean_m", lvl);
      const double mine = mean(law_values(best, metric)), theirs = mean(law_values(other, metric));
      if (std::isfinite(mine) && std::isfinite(theirs) && mine > theirs) {
        const double wind = mean(law_values(best, fmt::format("level_{}_mean_wind_m_s", lvl)));
        losses.push_back(fmt::format("level {} ({} m/s) against {}: settled deficit below the constrained maximum {} m against {} m",
                                     lvl, display(wind), other.law->mode, display(mine), display(theirs)));
      }
    }
  }
  const LawRuns& runner_up = flown[winner == 0 ? 1 : 0];
  verdict.headline =
      decided_by.empty()
          ? fmt::format("No {} is clearly better on these {} paired flights; {} has the lowest mean {} ({} m against {} m for {}).",
                        noun, best.by_seed.size(), name, kpis[0].label, display(kpi_mean(best, kpis[0])),
                        display(kpi_mean(runner_up, kpis[0])), runner_up.law->mode)
          : fmt::format("{} is the better {} (decided by the {}): {} m below the constrained maximum against {} m ({}); "
                        "{} s against {} s above the {} N limit; {} of {} against {} of {} flights failed.{}",
                        name, noun, decided_by, display(kpi_mean(best, kpis[0])), display(kpi_mean(runner_up, kpis[0])),
                        runner_up.law->mode, display(kpi_mean(best, kpis[1])), display(kpi_mean(runner_up, kpis[1])),
                        display(limits_.tension_limit_n), best.failed, best.by_seed.size(), runner_up.failed,
                        runner_up.by_seed.size(),
                        losses.empty() ? std::string(" It loses nowhere.") : fmt::format(" It loses on {}.", losses.front()));
  const bool clean = best.failed == 0 && !(kpi_mean(best, kpis[1]) > 0.0);
  verdict.state = decided_by.empty() ? page::Verdict::State::kInfo : clean ? page::Verdict::State::kPass : page::Verdict::State::kWarn;
  verdict.points.push_back(fmt::format("<b>The better {}: <code>{}</code></b>{}; {}.", noun, html_escape(name),
                                       decided_by.empty() ? fmt::format(" (by its mean; no paired interval separates the {}s)", noun)
                                                          : " (decided by the " + html_escape(decided_by) + ")",
                                       joined(against, "; ")));
  if (!losses.empty()) {
    std::string list;
    for (const std::string& loss : losses) list += (list.empty() ? "" : "; ") + html_escape(loss);
    verdict.points.push_back("<b>Where it loses:</b> " + list + ".");
  } else {
    verdict.points.push_back("<b>Where it loses:</b> nowhere (no KPI, no level).");
  }
  return true;
}

void ReportBuilder::single_verdict(std::int64_t run_index) {
  const RunRecord* run = data_.run(run_index);
  page::Verdict verdict;
  if (run == nullptr || !JobData::is_finished(*run)) {
    verdict.headline = fmt::format("Run {} has not finished.", run_index);
    page_.verdict(verdict);
    return;
  }
  auto value = [&](const std::string& name) { return data_.metric(run_index, name).value_or(kNaN); };
  std::vector<std::string> problems;
  const bool failed = run->status == RunStatus::kFailed;
  if (failed) problems.push_back("the flight failed: " + (run->failure_reason.empty() ? std::string("no reason stored") : run->failure_reason));
  const double above = value("time_above_tension_limit_s");
  const double flown = std::isfinite(simulated_seconds(*run)) ? simulated_seconds(*run) : limits_.duration_s;
  if (above > 0.0) {
    problems.push_back(fmt::format("above the {} N tether limit for {} s of {} s", display(limits_.tension_limit_n),
                                   display(above), display(flown)));
  }
  verdict.points.push_back(fmt::format("<b>Status {}</b>{}.", html_escape(std::string(storage::to_string(run->status))),
                                       run->failure_reason.empty() ? "" : ": " + html_escape(run->failure_reason)));
  verdict.points.push_back(fmt::format("<b>Tether tension limit {} N:</b> peak {} N, P99 {} N, {} s above the limit of {} s flown.",
                                       html_escape(display(limits_.tension_limit_n)), html_escape(display(value("tension_max_n"))),
                                       html_escape(display(value("tension_p99_n"))), html_escape(display(above)),
                                       html_escape(display(flown))));
  const double mu_min = value("mu_min");
  verdict.points.push_back(fmt::format("<b>Advance ratio mu &ge; {}:</b> lowest mu {} ({}).", html_escape(display(limits_.mu_min)),
                                       html_escape(display(mu_min)),
                                       !std::isfinite(mu_min) ? "not stored" : mu_min < limits_.mu_min ? "below the bound" : "met"));
  std::vector<FlownLaw> laws = flown_laws(data_.runs, data_.job.spec_text);
  for (FlownLaw& law : laws) std::erase_if(law.runs, [&](std::int64_t r) { return r != run_index; });
  std::erase_if(laws, [](const FlownLaw& law) { return law.runs.empty(); });
  verdict.points.push_back(fmt::format("<b>Law <code>{}</code>:</b> settled deficit, mean over the levels, {} m below the true "
                                       "maximum and {} m below the constrained maximum.",
                                       html_escape(laws.empty() ? std::string("(unknown)") : laws.front().mode),
                                       html_escape(display(value("settled_deficit_mean_m"))),
                                       html_escape(display(value("settled_constrained_deficit_mean_m")))));
  // A flight of a scenario file is named by its scenario, a stored run by its index.
  const std::string who = options_.flight_scenario.empty() ? fmt::format("Run {}", run_index) : "The flight";
  if (problems.empty()) {
    verdict.state = page::Verdict::State::kPass;
    verdict.headline = fmt::format("{}: finished within the {} N tether limit.", who, display(limits_.tension_limit_n));
  } else {
    verdict.state = page::Verdict::State::kFail;
    std::string headline = who + ": ";
    for (std::size_t k = 0; k < problems.size(); ++k) headline += (k ? "; " : "") + problems[k];
    verdict.headline = headline + ".";
  }
  page_.verdict(verdict);
  level_verdict_table(laws, false);
}

}  // namespace autogyro::reports::job_page
