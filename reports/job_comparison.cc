#include "reports/job_comparison.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <stdexcept>

#include "core/outputs.h"
#include "reports/comparison.h"
#include "reports/job_page.h"
#include "reports/report_page.h"
#include "reports/statistics.h"
#include "storage/results_store.h"

namespace autogyro::reports {
namespace {

namespace fs = std::filesystem;
using page::display;
using page::gnuplot_quote;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct JobSide {
  storage::JobRecord job;
  std::vector<storage::RunRecord> runs;  // by run index
  storage::MetricTable metrics;
  std::size_t failed = 0, not_done = 0;
};

struct Loaded {
  JobSide a, b;
  std::vector<std::string> common_keys, keys_only_a, keys_only_b;  // sampled parameters
  std::vector<std::string> kpis;
};

std::string code(const std::string& text) { return "<code>" + html_escape(text) + "</code>"; }

std::string value_text(const nlohmann::json& value) { return value.is_string() ? value.get<std::string>() : value.dump(); }

nlohmann::json parameters_of(const storage::RunRecord& run) {
  if (run.parameters_json.empty()) return nlohmann::json::object();
  nlohmann::json parsed = nlohmann::json::parse(run.parameters_json, nullptr, false);
  return parsed.is_object() ? parsed : nlohmann::json::object();
}

// -1: less is better; +1: more is better; 0: no preferred direction.
// From the registry of outputs (core/outputs.h); a metric it does not hold has no direction.
int direction_of(const std::string& kpi) {
  const std::optional<core::OutputInfo> info = core::find_metric(kpi);
  if (!info) return 0;
  return info->better == core::Better::kLower ? -1 : info->better == core::Better::kHigher ? +1 : 0;
}

// The KPIs of the page: the side-by-side metrics (reports/comparison.h), then the job page's main
// metrics (solver cost left out), among the metrics both jobs stored.
std::vector<std::string> kpis_of(const std::vector<std::string>& common) {
  std::vector<std::string> kpis = comparison_metrics(common);
  const std::set<std::string> names(common.begin(), common.end());
  for (const job_page::Quantity& q : job_page::main_metrics()) {
    const std::string name(q.name);
    if (name.starts_with("solver_") || names.count(name) == 0) continue;
    if (std::find(kpis.begin(), kpis.end(), name) == kpis.end()) kpis.push_back(name);
  }
  return kpis;
}

void check_design(Loaded& data) {
  const JobSide& a = data.a;
  const JobSide& b = data.b;
  const std::string name_a = fmt::format("job {} ('{}')", a.job.id, a.job.name);
  const std::string name_b = fmt::format("job {} ('{}')", b.job.id, b.job.name);
  if (a.runs.size() != b.runs.size()) {
    throw DesignMismatch(fmt::format("the designs differ: {} has {} runs, {} has {}; a paired comparison needs the same design "
                                     "points (the same run count, seeds and sampled parameters)",
                                     name_a, a.runs.size(), name_b, b.runs.size()));
  }
  if (a.runs.empty()) throw DesignMismatch(fmt::format("{} and {} have no runs to compare", name_a, name_b));
  std::set<std::string> keys_a, keys_b;
  for (std::size_t k = 0; k < a.runs.size(); ++k) {
    const storage::RunRecord& ra = a.runs[k];
    const storage::RunRecord& rb = b.runs[k];
    if (ra.run_index != rb.run_index) {
      throw DesignMismatch(fmt::format("the designs differ: the {}th run is run {} in {} and run {} in {}", k + 1, ra.run_index, name_a,
                                       rb.run_index, name_b));
    }
    if (ra.seed != rb.seed) {
      throw DesignMismatch(fmt::format("the designs differ at run {}: seed {} in {}, seed {} in {} (the jobs need the same job seed "
                                       "and run count to fly the same winds)",
                                       ra.run_index, ra.seed, name_a, rb.seed, name_b));
    }
    const nlohmann::json pa = parameters_of(ra), pb = parameters_of(rb);
    for (const auto& item : pa.items()) {
      keys_a.insert(item.key());
      const auto found = pb.find(item.key());
      if (found != pb.end() && *found != item.value()) {
        throw DesignMismatch(fmt::format("the designs differ at run {}: parameter {} = {} in {}, {} in {}", ra.run_index, item.key(),
                                         value_text(item.value()), name_a, value_text(*found), name_b));
      }
    }
    for (const auto& item : pb.items()) keys_b.insert(item.key());
  }
  for (const std::string& key : keys_a) (keys_b.count(key) ? data.common_keys : data.keys_only_a).push_back(key);
  for (const std::string& key : keys_b) {
    if (!keys_a.count(key)) data.keys_only_b.push_back(key);
  }
}

Loaded load(const std::string& db_path, std::int64_t job_a, std::int64_t job_b) {
  storage::ResultsReader reader(db_path);
  Loaded data;
  auto side = [&](std::int64_t id, JobSide& out) {
    std::optional<storage::JobRecord> job = reader.job(id);
    if (!job) throw ReportError(fmt::format("job {} is not in {}", id, db_path));
    if (job->kind == storage::JobKind::kCampaign) {
      throw ReportError(fmt::format("job {} is a tuning campaign, not a batch job: compare batch jobs (its page is `autogyro report {}`)",
                                    id, id));
    }
    out.job = std::move(*job);
    out.runs = reader.runs(id);
    out.metrics = reader.metrics(id);
    for (const storage::RunRecord& run : out.runs) {
      if (run.status == storage::RunStatus::kFailed) ++out.failed;
      else if (run.status != storage::RunStatus::kDone) ++out.not_done;
    }
  };
  side(job_a, data.a);
  side(job_b, data.b);
  check_design(data);
  std::vector<std::string> names_a = reader.metric_names(job_a), names_b = reader.metric_names(job_b), common;
  std::set_intersection(names_a.begin(), names_a.end(), names_b.begin(), names_b.end(), std::back_inserter(common));
  data.kpis = kpis_of(common);
  return data;
}

// The value of a KPI in a done run with a finite value, else nullopt.
std::optional<double> value_in(const JobSide& side, std::size_t k, const std::string& kpi) {
  const storage::RunRecord& run = side.runs[k];
  if (run.status != storage::RunStatus::kDone) return std::nullopt;
  const auto metrics = side.metrics.find(run.run_index);
  if (metrics == side.metrics.end()) return std::nullopt;
  const auto found = metrics->second.find(kpi);
  if (found == metrics->second.end() || !found->second || !std::isfinite(*found->second)) return std::nullopt;
  return *found->second;
}

struct Pairs {
  std::vector<std::size_t> runs;  // positions in the run lists
  std::vector<double> a, b, d;
};

Pairs pairs_of(const Loaded& data, const std::string& kpi) {
  Pairs pairs;
  for (std::size_t k = 0; k < data.a.runs.size(); ++k) {
    const auto va = value_in(data.a, k, kpi), vb = value_in(data.b, k, kpi);
    if (!va || !vb) continue;
    pairs.runs.push_back(k);
    pairs.a.push_back(*va);
    pairs.b.push_back(*vb);
    pairs.d.push_back(*vb - *va);
  }
  return pairs;
}

KpiComparison compare_kpi(const std::string& kpi, const Pairs& pairs, double confidence) {
  KpiComparison c;
  c.kpi = kpi;
  c.unit = job_page::metric_unit(kpi);
  c.direction = direction_of(kpi);
  c.n = pairs.d.size();
  c.mean_a = mean(pairs.a);
  c.mean_b = mean(pairs.b);
  c.mean_difference = mean(pairs.d);
  c.sd_difference = c.n >= 2 ? standard_deviation(pairs.d) : kNaN;
  const Interval interval = mean_interval(pairs.d, confidence);
  c.ci_lower = interval.lower;
  c.ci_upper = interval.upper;
  // All differences exactly 0 (identical flights): no difference, not "significant".
  c.significant = std::isfinite(c.ci_lower) && (c.ci_upper < 0 || c.ci_lower > 0);
  if (!c.significant) {
    c.judgement = c.n < 2 ? "too few pairs" : "no significant difference";
  } else if (c.direction == 0) {
    c.judgement = c.mean_difference > 0 ? "B higher" : "B lower";
  } else {
    c.judgement = (c.mean_difference < 0) == (c.direction < 0) ? "B better" : "B worse";
  }
  return c;
}

std::string with_unit_value(double value, const std::string& unit) {
  return display(value) + (unit.empty() ? std::string() : " " + unit);
}

class ComparisonPage {
 public:
  ComparisonPage(const Loaded& data, const std::string& db_path, const std::string& out_html, const JobComparisonOptions& options)
      : data_(data), db_path_(db_path), options_(options), page_(out_html, options.plot_threads) {}

  JobComparisonResult build() {
    for (const std::string& kpi : data_.kpis) {
      pairs_.push_back(pairs_of(data_, kpi));
      result_.kpis.push_back(compare_kpi(kpi, pairs_.back(), options_.confidence));
    }
    verdict();
    differences();
    distributions();
    pair_table();
    design();
    provenance();
    result_.files = page_.write(fmt::format("Job {} against job {}: {} vs {}", data_.b.job.id, data_.a.job.id, data_.b.job.name, data_.a.job.name),
                                fmt::format("paired over {} design points; generated {}", data_.a.runs.size(),
                                            page::utc_time(storage::wall_clock_seconds())),
                                fmt::format("Written by autogyro compare from {}. Self-contained: no script, no external resource.", db_path_));
    return result_;
  }

 private:
  std::string name_a() const { return fmt::format("A = job {} ({})", data_.a.job.id, data_.a.job.name); }
  std::string name_b() const { return fmt::format("B = job {} ({})", data_.b.job.id, data_.b.job.name); }

  void verdict() {
    std::size_t better = 0, worse = 0, other = 0, none = 0;
    for (const KpiComparison& c : result_.kpis) {
      if (c.judgement == "B better") ++better;
      else if (c.judgement == "B worse") ++worse;
      else if (c.significant) ++other;
      else ++none;
    }
    page::Verdict v;
    if (result_.kpis.empty()) {
      v.state = page::Verdict::State::kInfo;
      v.headline = fmt::format("No KPI to compare: jobs {} and {} share no stored metric.", data_.a.job.id, data_.b.job.id);
    } else {
      v.state = better > 0 && worse == 0   ? page::Verdict::State::kPass
                : worse > 0 && better == 0 ? page::Verdict::State::kFail
                : worse > 0                ? page::Verdict::State::kWarn
                                           : page::Verdict::State::kInfo;
      std::size_t n_max = 0;
      for (const KpiComparison& c : result_.kpis) n_max = std::max(n_max, c.n);
      // The KPIs that matter first lead: the settled deficit below the constrained maximum, the time
      // above the tension limit, the failures; then the count over the rest.
      std::string lead;
      for (const char* first : {"settled_constrained_deficit_mean_m", "time_above_tension_limit_s"}) {
        for (const KpiComparison& c : result_.kpis) {
          if (c.kpi != first) continue;
          lead += fmt::format("{}{} B - A = {} [{}, {}] ({})", lead.empty() ? "" : ", ", job_page::metric_label(c.kpi),
                              with_unit_value(c.mean_difference, c.unit), display(c.ci_lower), display(c.ci_upper), c.judgement);
        }
      }
      lead += fmt::format("{}failed runs {} of {} in B against {} of {} in A", lead.empty() ? "" : ", ", data_.b.failed,
                          data_.b.runs.size(), data_.a.failed, data_.a.runs.size());
      v.headline = fmt::format("Job {} ({}) against job {} ({}): {}. Over all {} KPIs: better on {}, worse on {}, {} without a significant "
                               "difference{} ({:g} % paired t intervals of B - A, up to n = {} design points).",
                               data_.b.job.id, data_.b.job.name, data_.a.job.id, data_.a.job.name, lead, result_.kpis.size(), better,
                               worse, none, other ? fmt::format(", {} different without a preferred direction", other) : "",
                               100 * options_.confidence, n_max);
    }
    result_.headline = v.headline;
    result_.spec_differences = options_.spec_differences;
    for (const KpiComparison& c : result_.kpis) {
      if (!c.significant) continue;
      v.points.push_back(fmt::format("<b>{}</b> on {}: B &minus; A = {} [{}, {}] (n = {}; A {}, B {}).",
                                     html_escape(c.judgement), code(c.kpi), html_escape(with_unit_value(c.mean_difference, c.unit)),
                                     html_escape(display(c.ci_lower)), html_escape(display(c.ci_upper)), c.n,
                                     html_escape(with_unit_value(c.mean_a, c.unit)), html_escape(with_unit_value(c.mean_b, c.unit))));
    }
    v.points.push_back(fmt::format("Failed runs: {} of {} in A, {} of {} in B{}; a pair counts for a KPI only when both runs are done "
                                   "with a finite value.",
                                   data_.a.failed, data_.a.runs.size(), data_.b.failed, data_.b.runs.size(),
                                   data_.a.not_done + data_.b.not_done
                                       ? fmt::format(" ({} and {} runs not finished)", data_.a.not_done, data_.b.not_done)
                                       : ""));
    if (options_.spec_differences.empty()) {
      v.points.push_back("<b>What differs between the jobs:</b> nothing in their specs but the job name.");
    } else {
      std::string list;
      for (const std::string& difference : options_.spec_differences) list += (list.empty() ? "" : "; ") + html_escape(difference);
      v.points.push_back(fmt::format("<b>What differs between the jobs ({} key{}):</b> {}.", options_.spec_differences.size(),
                                     options_.spec_differences.size() == 1 ? "" : "s", list));
    }
    v.points.push_back(html_escape(fmt::format("{}; {}. Paired by run index over the same seeds and sampled parameters (checked).",
                                               name_a(), name_b())));
    page_.verdict(v);
    if (result_.kpis.empty()) return;
    page::Table table{"verdict", {"kpi", "n", "mean_a", "mean_b", "mean_difference", "ci_lower", "ci_upper", "judgement"}, {}};
    std::vector<std::vector<std::string>> html;
    for (const KpiComparison& c : result_.kpis) {
      table.rows.push_back({c.kpi, std::to_string(c.n), csv_number(c.mean_a), csv_number(c.mean_b), csv_number(c.mean_difference),
                            csv_number(c.ci_lower), csv_number(c.ci_upper), c.judgement});
      const std::string judged = c.significant ? "<b>" + html_escape(c.judgement) + "</b>" : html_escape(c.judgement);
      html.push_back({code(c.kpi) + (c.unit.empty() ? "" : " <span class=\"ci\">[" + html_escape(c.unit) + "]</span>"), std::to_string(c.n),
                      html_escape(display(c.mean_a)), html_escape(display(c.mean_b)),
                      html_escape(display(c.mean_difference)) + "<span class=\"ci\">[" + html_escape(display(c.ci_lower)) + ", " +
                          html_escape(display(c.ci_upper)) + "]</span>",
                      judged});
    }
    page_.verdict_table(table, html, {"KPI", "n", "mean A", "mean B", "B - A [CI]", "judgement"}, {"text", "", "", "", "", "text"},
                        fmt::format("Per KPI: the means over the pairs, the mean paired difference B - A with its {:g} % Student-t "
                                    "interval, and the judgement (better / worse by the KPI's direction; higher / lower when it has "
                                    "none).",
                                    100 * options_.confidence));
  }

  void differences() {
    page_.begin_section("differences", "Paired differences B - A");
    page::Table table{"differences",
                      {"kpi", "unit", "direction", "n", "mean_a", "mean_b", "mean_difference", "sd_difference", "ci_lower", "ci_upper",
                       "confidence", "significant", "judgement"},
                      {}};
    std::vector<std::vector<std::string>> html;
    for (const KpiComparison& c : result_.kpis) {
      const char* direction = c.direction < 0 ? "lower is better" : c.direction > 0 ? "higher is better" : "none";
      table.rows.push_back({c.kpi, c.unit, direction, std::to_string(c.n), csv_number(c.mean_a), csv_number(c.mean_b),
                            csv_number(c.mean_difference), csv_number(c.sd_difference), csv_number(c.ci_lower), csv_number(c.ci_upper),
                            csv_number(options_.confidence), c.significant ? "1" : "0", c.judgement});
      html.push_back({code(c.kpi), html_escape(c.unit), direction, std::to_string(c.n), html_escape(display(c.mean_a)),
                      html_escape(display(c.mean_b)), html_escape(display(c.mean_difference)), html_escape(display(c.sd_difference)),
                      html_escape(display(c.ci_lower)) + ", " + html_escape(display(c.ci_upper)), html_escape(c.judgement)});
    }
    page_.table(table, html, {"KPI", "unit", "direction", "n", "mean A", "mean B", "mean B - A", "sd of B - A", "CI", "judgement"},
                {"text", "text", "text", "", "", "", "", "", "", "text"},
                fmt::format("Paired by design point: n pairs with a finite value in both jobs; the interval is mean(B - A) -+ t sd / sqrt(n) "
                            "at {:g} %.",
                            100 * options_.confidence));
    // The forest plot: every KPI's mean difference with its interval, in % of A's mean.
    Datablock rows{"forest", {}};
    std::string tics;
    std::size_t drawn = 0;
    for (std::size_t k = 0; k < result_.kpis.size(); ++k) {
      const KpiComparison& c = result_.kpis[k];
      if (!(std::fabs(c.mean_a) > 0) || !std::isfinite(c.ci_lower)) continue;
      const double scale = 100.0 / std::fabs(c.mean_a);
      const double y = static_cast<double>(result_.kpis.size() - k);
      rows.rows.push_back({c.mean_difference * scale, y, c.ci_lower * scale, c.ci_upper * scale});
      tics.append(drawn ? ", " : "").append(fmt::format("{} {}", gnuplot_quote(c.kpi), y));
      ++drawn;
    }
    if (drawn > 0) {
      page::Plot plot;
      plot.id = "forest";
      plot.data.push_back(std::move(rows));
      plot.data.push_back({"zero", {{0.0, 0.0}, {0.0, static_cast<double>(result_.kpis.size() + 1)}}});
      plot.commands = page::plot_preamble() + fmt::format("set ytics ({}) font ',9'\nset yrange [0:{}]\nset lmargin 34\n", tics,
                                                          result_.kpis.size() + 1) +
                      "set xlabel 'mean B - A, in % of the mean of A [%]'\nset ylabel ''\n"
                      "plot $zero using 1:2 with lines lw 1.5 dt 2 lc rgb '#444444' title 'no difference', \\\n"
                      "     $forest using 1:2:3:4 with xerrorbars pt 7 ps 0.9 lc rgb '#1f77b4' title " +
                      gnuplot_quote(fmt::format("mean difference with its {:g} % paired t interval", 100 * options_.confidence)) + "\n";
      plot.width_px = 860;
      plot.height_px = std::max(260, 60 + 26 * static_cast<int>(result_.kpis.size()));
      page_.begin_figures();
      page_.figure(std::move(plot), "Every KPI's mean paired difference B - A with its interval, relative to A's mean (an interval "
                                    "clear of the dashed line is a significant difference; see the table for the direction).");
      page_.end_figures();
    }
    page_.end_section();
  }

  void distributions() {
    page_.begin_section("distributions", "Distributions of A and B");
    if (result_.kpis.empty()) page_.note("No KPI to draw.");
    page_.begin_figures(true);
    for (std::size_t k = 0; k < result_.kpis.size(); ++k) {
      const KpiComparison& c = result_.kpis[k];
      const Pairs& pairs = pairs_[k];
      if (pairs.a.empty()) continue;
      page::Plot plot;
      plot.id = "ecdf-" + c.kpi;
      std::string commands;
      double low = std::numeric_limits<double>::infinity(), high = -low;
      auto ecdf = [&](const std::string& name, std::vector<double> values, const char* colour, const std::string& title) {
        std::sort(values.begin(), values.end());
        Datablock block{name, {}};
        if (!values.empty()) block.rows.push_back({values.front(), 0.0});  // the step up from 0
        for (std::size_t i = 0; i < values.size(); ++i) {
          block.rows.push_back({values[i], static_cast<double>(i + 1) / static_cast<double>(values.size())});
          low = std::min(low, values[i]);
          high = std::max(high, values[i]);
        }
        commands += fmt::format("{}${} using 1:2 with steps lw 2 lc rgb '{}' title {}", commands.empty() ? "" : ", \\\n     ", name, colour,
                                gnuplot_quote(title));
        plot.data.push_back(std::move(block));
      };
      ecdf("a", pairs.a, page::colour(0), fmt::format("A, mean {}", with_unit_value(c.mean_a, c.unit)));
      ecdf("b", pairs.b, page::colour(1), fmt::format("B, mean {}", with_unit_value(c.mean_b, c.unit)));
      plot.data.push_back({"means", {{c.mean_a, 0.0}, {c.mean_a, 1.0}, {}, {c.mean_b, 0.0}, {c.mean_b, 1.0}}});
      commands += ", \\\n     $means using 1:2 with lines lw 1 dt 3 lc rgb '#666666' title 'means'";
      std::size_t limit_count = 0;
      for (const KpiLimit& limit : options_.limits) {
        if (limit.kpi != c.kpi || !std::isfinite(limit.value)) continue;
        const std::string name = fmt::format("limit{}", limit_count++);
        plot.data.push_back({name, {{limit.value, 0.0}, {limit.value, 1.0}}});
        commands += fmt::format(", \\\n     ${} using 1:2 with lines lw 2 dt 2 lc rgb '#c62828' title {}", name,
                                gnuplot_quote(fmt::format("{} {}", limit.label, with_unit_value(limit.value, c.unit))));
        low = std::min(low, limit.value);
        high = std::max(high, limit.value);
      }
      const double pad = high > low ? 0.05 * (high - low) : std::max(1e-9, 0.05 * std::fabs(high) + (high == 0 ? 1 : 0));
      plot.commands = page::plot_preamble() + fmt::format("set xrange [{}:{}]\nset yrange [0:1.05]\n", low - pad, high + pad) +
                      "set xlabel " + gnuplot_quote(job_page::with_unit(c.kpi, c.unit)) + "\nset ylabel 'fraction of runs <= x [-]'\n" +
                      "plot " + commands + "\n";
      plot.width_px = 520;
      plot.height_px = 340;
      page_.figure(std::move(plot), fmt::format("{}: the empirical distributions of A and B over the {} pairs{}; B - A = {} [{}, {}], {}.",
                                                c.kpi, c.n, limit_count ? ", with the limit" : "",
                                                with_unit_value(c.mean_difference, c.unit), display(c.ci_lower), display(c.ci_upper),
                                                c.judgement));
    }
    page_.end_figures();
    page_.end_section();
  }

  void pair_table() {
    page_.begin_section("pairs", "Every pair");
    constexpr std::size_t kHtmlRows = 200;
    page::Table table{"pairs", {"run_index", "seed", "kpi", "a", "b", "difference"}, {}};
    std::vector<std::vector<std::string>> html;
    for (std::size_t k = 0; k < result_.kpis.size(); ++k) {
      const Pairs& pairs = pairs_[k];
      for (std::size_t i = 0; i < pairs.runs.size(); ++i) {
        const storage::RunRecord& run = data_.a.runs[pairs.runs[i]];
        table.rows.push_back({std::to_string(run.run_index), std::to_string(run.seed), result_.kpis[k].kpi, csv_number(pairs.a[i]),
                              csv_number(pairs.b[i]), csv_number(pairs.d[i])});
        if (html.size() < kHtmlRows) {
          html.push_back({std::to_string(run.run_index), code(std::to_string(run.seed)), code(result_.kpis[k].kpi),
                          html_escape(display(pairs.a[i])), html_escape(display(pairs.b[i])), html_escape(display(pairs.d[i]))});
        }
      }
    }
    if (table.rows.size() > kHtmlRows) {
      page_.note(fmt::format("The first {} of {} pairs are listed; the CSV has them all.", kHtmlRows, table.rows.size()));
    }
    page_.table(table, html, {"run index", "seed", "KPI", "A", "B", "B - A"}, {"", "text", "text"},
                "One row per design point and KPI: the values of A and B in the same design point and their difference.");
    page_.end_section();
  }

  void design() {
    page_.begin_section("design", "How the designs were matched");
    page::Table table{"design", {"check", "value"}, {}};
    std::vector<std::vector<std::string>> html;
    auto row = [&](const std::string& check, const std::string& value) {
      table.rows.push_back({check, value});
      html.push_back({html_escape(check), html_escape(value)});
    };
    auto joined = [](const std::vector<std::string>& items) {
      std::string text;
      for (const std::string& item : items) text += (text.empty() ? "" : ", ") + item;
      return text.empty() ? std::string("(none)") : text;
    };
    row("runs", fmt::format("{} in both jobs, paired by run index", data_.a.runs.size()));
    row("seeds", "equal in every run");
    row("parameters sampled by both (equal in every run)", joined(data_.common_keys));
    row("parameters sampled by A only", joined(data_.keys_only_a));
    row("parameters sampled by B only", joined(data_.keys_only_b));
    row("failed runs", fmt::format("A {}, B {}", data_.a.failed, data_.b.failed));
    row("runs not finished", fmt::format("A {}, B {}", data_.a.not_done, data_.b.not_done));
    row("KPIs", joined(data_.kpis));
    page_.table(table, html, {"check", "value"}, {"text", "text"},
                "The two jobs fly the same design points: the same run count, the same seed and the same values of every parameter both "
                "sample, run by run (autogyro compare refuses them otherwise). What else differs (the law, say) is in their specs.");
    page_.end_section();
  }

  void provenance() {
    page_.begin_section("provenance", "Provenance");
    page::Table table{"provenance", {"job", "field", "value"}, {}};
    std::vector<std::vector<std::string>> html;
    for (const JobSide* side : {&data_.a, &data_.b}) {
      const std::string which = side == &data_.a ? "A" : "B";
      const storage::JobRecord& job = side->job;
      auto row = [&](const std::string& field, const std::string& value) {
        table.rows.push_back({which, field, value});
        html.push_back({which, code(field), html_escape(value)});
      };
      row("job.id", std::to_string(job.id));
      row("job.name", job.name);
      row("job.status", std::string(storage::to_string(job.status)));
      row("job.spec_hash", job.spec_hash);
      row("job.seed", std::to_string(job.job_seed));
      row("job.created_at", page::utc_time(job.created_at));
      for (const auto& [key, value] : page::flatten_json_fields(job.provenance_json)) row("provenance." + key, value);
    }
    table.rows.push_back({"", "report.database", db_path_});
    html.push_back({"", code("report.database"), html_escape(db_path_)});
    page_.table(table, html, {"job", "field", "value"}, {"text", "text", "text"}, "Both jobs as stored.");
    for (const JobSide* side : {&data_.a, &data_.b}) {
      page_.raw_html(fmt::format("<h3>Spec of {}</h3>\n<pre class=\"spec\">{}</pre>\n",
                                 html_escape(side == &data_.a ? name_a() : name_b()), html_escape(side->job.spec_text)));
    }
    page_.end_section();
  }

  const Loaded& data_;
  const std::string& db_path_;
  const JobComparisonOptions& options_;
  page::ReportPage page_;
  std::vector<Pairs> pairs_;
  JobComparisonResult result_;
};

}  // namespace

JobComparisonResult write_job_comparison(const std::string& db_path, std::int64_t job_a, std::int64_t job_b,
                                         const std::string& out_html, const JobComparisonOptions& options) {
  if (!(options.confidence > 0.0 && options.confidence < 1.0)) {
    throw std::invalid_argument(fmt::format("comparison confidence {} is outside (0, 1)", options.confidence));
  }
  if (out_html.empty()) throw ReportError("no output file given for the comparison");
  if (job_a == job_b) throw ReportError(fmt::format("job {} compared with itself: give two different jobs", job_a));
  if (!fs::exists(db_path)) throw ReportError("no database at '" + db_path + "'");
  const Loaded data = load(db_path, job_a, job_b);
  const fs::path parent = fs::path(out_html).parent_path();
  if (!parent.empty()) {
    std::error_code error;
    fs::create_directories(parent, error);
    if (error) throw ReportError("cannot create the directory " + parent.string() + ": " + error.message());
  }
  ComparisonPage page(data, db_path, out_html, options);
  return page.build();
}

}  // namespace autogyro::reports
