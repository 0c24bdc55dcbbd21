#include "reports/campaign_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <stdexcept>

#include "optimize/campaign.h"
#include "reports/job_page.h"
#include "reports/report_page.h"
#include "reports/statistics.h"
#include "storage/results_store.h"

namespace autogyro::reports {
namespace {

namespace fs = std::filesystem;
using optimize::ConstraintSpec;
using optimize::DecisionVariable;
using optimize::ReferenceGains;
using optimize::VariableScale;
using page::display;
using page::gnuplot_quote;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kMaximumHtmlEvaluationRows = 500;

struct CampaignData {
  storage::JobRecord job;
  optimize::TuningOptions spec;
  std::vector<double> reference_gains;
  std::vector<storage::CampaignEvaluationRecord> records;  // by index
  std::vector<optimize::PointEvaluation> evaluations;                // the same, as the campaign sees them
  std::string reference_key;
  std::int64_t last_stage = -1;                            // the last training stage evaluated
  std::optional<std::size_t> best_in_sample, reference_in_sample, best_validation, reference_validation;

  std::int64_t validation_stage() const { return static_cast<std::int64_t>(spec.stages.size()); }
  std::string stage_name(std::int64_t stage) const {
    return stage >= validation_stage() ? std::string("validation") : fmt::format("stage {}", stage + 1);
  }
};

CampaignData load_campaign(const std::string& db_path, std::int64_t job_id, const CampaignSpecReader& read_spec) {
  storage::ResultsReader reader(db_path);
  CampaignData data;
  std::optional<storage::JobRecord> job = reader.job(job_id);
  if (!job) throw ReportError(fmt::format("job {} is not in {}", job_id, db_path));
  if (job->kind != storage::JobKind::kCampaign) {
    throw ReportError(fmt::format("job {} is a {} job, not a campaign", job_id, storage::to_string(job->kind)));
  }
  data.job = std::move(*job);
  try {
    CampaignDefinition definition = read_spec(data.job.spec_text, fmt::format("the stored spec of campaign {}", job_id));
    if (definition.reference_gains.size() != definition.options.variables.size()) {
      throw std::invalid_argument(fmt::format("{} reference gains for {} variables", definition.reference_gains.size(),
                                              definition.options.variables.size()));
    }
    data.spec = std::move(definition.options);
    data.reference_gains = std::move(definition.reference_gains);
  } catch (const std::exception& error) {
    throw ReportError(fmt::format("cannot read the stored spec of campaign {}: {}", job_id, error.what()));
  }
  data.records = reader.campaign_evaluations(job_id, true);
  for (const storage::CampaignEvaluationRecord& record : data.records) {
    try {
      data.evaluations.push_back(optimize::evaluation_from_record(data.spec, record));
    } catch (const std::exception& error) {
      throw ReportError(fmt::format("campaign {}, evaluation {}: {}", job_id, record.evaluation_index, error.what()));
    }
  }
  data.reference_key = optimize::point_key(data.spec, data.reference_gains);

  // Which evaluations are the best and the reference (see the header).
  std::vector<std::size_t> last, validation;
  for (std::size_t k = 0; k < data.evaluations.size(); ++k) {
    if (data.evaluations[k].stage < data.validation_stage()) data.last_stage = std::max(data.last_stage, data.evaluations[k].stage);
  }
  for (std::size_t k = 0; k < data.evaluations.size(); ++k) {
    if (data.evaluations[k].stage == data.last_stage) last.push_back(k);
    if (data.evaluations[k].stage == data.validation_stage()) validation.push_back(k);
  }
  auto key_of = [&](std::size_t k) { return data.records[k].point_key; };
  for (std::size_t k : last) {
    if (key_of(k) == data.reference_key) data.reference_in_sample = k;
  }
  for (std::size_t k : validation) {
    if (key_of(k) == data.reference_key) data.reference_validation = k;
    else data.best_validation = k;
  }
  if (data.reference_validation && !data.best_validation) data.best_validation = data.reference_validation;
  if (data.best_validation) {
    for (std::size_t k : last) {
      if (key_of(k) == key_of(*data.best_validation)) data.best_in_sample = k;
    }
  } else {
    for (std::size_t k : last) {
      const bool added_reference = last.size() > 1 && k == last.back() && key_of(k) == data.reference_key;
      if (added_reference) continue;
      if (!data.best_in_sample || optimize::better_evaluation(data.evaluations[k], data.evaluations[*data.best_in_sample])) data.best_in_sample = k;
    }
  }
  return data;
}

std::string code(const std::string& text) { return "<code>" + html_escape(text) + "</code>"; }

// "mean [lower, upper]" for people.
std::string interval_html(double mean, const Interval& interval) {
  if (!std::isfinite(interval.lower)) return html_escape(display(mean));
  return html_escape(display(mean)) + "<span class=\"ci\">[" + html_escape(display(interval.lower)) + ", " +
         html_escape(display(interval.upper)) + "]</span>";
}

// A metric's unit for axis labels: "failure_rate" is a fraction of the seeds, other metrics carry
// it in their name (reports/job_page.h).
// A gain for people: 6 significant digits (0.0012, not 0.0011999999999999997); the CSV keeps every digit.
std::string gain_text(double value) { return fmt::format("{:.6g}", value); }

std::string unit_of(const std::string& metric) { return metric == "failure_rate" ? "fraction of seeds" : job_page::metric_unit(metric); }
std::string unit_suffix(const std::string& metric) {
  const std::string unit = unit_of(metric);
  return unit.empty() || unit == "1" || unit == "fraction of seeds" ? std::string() : " " + unit;
}

// The per-seed differences best - reference of two evaluations on the same seeds, with the paired
// Student-t interval of their mean (n = the seed count).
struct PairedDifference {
  bool available = false;
  std::size_t n = 0;
  double mean = kNaN;
  Interval interval{kNaN, kNaN, 0.0};
  bool significant() const { return std::isfinite(interval.lower) && (interval.upper < 0 || interval.lower > 0); }
};
PairedDifference paired_difference(const std::vector<double>& best, const std::vector<double>& reference, double confidence) {
  PairedDifference result;
  if (best.size() != reference.size() || best.empty()) return result;
  std::vector<double> d;
  for (std::size_t i = 0; i < best.size(); ++i) d.push_back(best[i] - reference[i]);
  result.available = true;
  result.n = d.size();
  result.mean = mean(d);
  result.interval = mean_interval(d, confidence);
  return result;
}

// The y axis of a progress figure: the range of the plotted (real) values and the limits drawn,
// padded; points off it (stand-in values of invalid evaluations or failed flights) are drawn as
// markers at its top edge, never at their value.
struct YAxis {
  double low = 0.0, high = 1.0, edge = 1.0;  // the range and the off-scale markers' height
  bool log = false;
  std::string commands() const { return fmt::format("set yrange [{}:{}]\n", low, high) + (log ? "set logscale y\n" : ""); }
};
YAxis y_axis(std::vector<double> values, bool allow_log) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }), values.end());
  YAxis axis;
  if (values.empty()) return axis;
  const auto [low_it, high_it] = std::minmax_element(values.begin(), values.end());
  const double low = *low_it, high = *high_it;
  if (allow_log && low > 0 && high > 100 * low) {
    axis.log = true;
    axis.low = low / 1.5;
    axis.edge = high * 1.8;
    axis.high = high * 2.6;
    return axis;
  }
  const double span = high > low ? high - low : std::max(1e-12, 0.1 * std::abs(high) + (high == 0 ? 1.0 : 0.0));
  axis.low = low - 0.06 * span;
  axis.edge = high + 0.1 * span;
  axis.high = high + 0.16 * span;
  return axis;
}

class CampaignPage {
 public:
  CampaignPage(const CampaignData& data, const std::string& db_path, const std::string& out_html, const CampaignReportOptions& options)
      : data_(data), db_path_(db_path), options_(options), page_(out_html, options.plot_threads) {}

  ReportFiles build() {
    verdict();
    best();
    progress();
    evaluation_table();
    provenance();  // provenance and spec last: the answer comes first
    const storage::JobRecord& job = data_.job;
    return page_.write(fmt::format("Campaign {}: {}", job.id, job.name),
                       fmt::format("tuning campaign, {} evaluations, {}; spec {}; generated {}", data_.evaluations.size(),
                                   storage::to_string(job.status), job.spec_hash.substr(0, std::min<std::size_t>(job.spec_hash.size(), 16)),
                                   page::utc_time(storage::wall_clock_seconds())),
                       fmt::format("Written by autogyro report from {}. Self-contained: no script, no external resource.", db_path_));
  }

 private:
  const optimize::TuningOptions& spec() const { return data_.spec; }

  const char* reference_label() const { return spec().reference == ReferenceGains::kSeedPaper ? "seed paper" : "scenario"; }

  // "best - reference mean = d [lo, hi] m (95 % paired t, n = 8): significantly lower" for a set.
  std::string difference_point(const std::string& set, const optimize::PointEvaluation& b, const optimize::PointEvaluation* r) const {
    const std::string metric = spec().objective.metric;
    if (r == nullptr || r->seeds != b.seeds) {
      return fmt::format("<b>{}</b>: no {} evaluation on the same seeds to compare with.", html_escape(set), reference_label());
    }
    const PairedDifference d = paired_difference(b.objective_samples, r->objective_samples, options_.confidence);
    const std::string unit = unit_suffix(metric);
    std::string judged;
    if (!std::isfinite(d.interval.lower)) judged = "no interval (fewer than 2 seeds)";
    else if (d.interval.upper < 0) judged = "<b>significantly lower</b> (better)";
    else if (d.interval.lower > 0) judged = "<b>significantly higher</b> (worse)";
    else judged = "not significant (the interval contains 0)";
    return fmt::format("<b>{}</b> ({}, n = {} seeds): {}, best &minus; {} gains per seed: mean {}{} "
                       "[{}, {}]{} ({:g} % paired t interval): {}. Objective ({}): best {}, {} {}.",
                       html_escape(set), html_escape(b.seed_set), d.n, code(metric), reference_label(), html_escape(display(d.mean)),
                       html_escape(unit), html_escape(display(d.interval.lower)), html_escape(display(d.interval.upper)),
                       html_escape(unit), 100 * options_.confidence, judged, html_escape(spec().objective.describe()),
                       html_escape(display(b.objective) + unit), reference_label(), html_escape(display(r->objective) + unit));
  }

  // Per constraint of one evaluation: value against the applied limit, met or not.
  std::string constraints_point(const std::string& set, const optimize::PointEvaluation& e, const std::string& who) const {
    const bool in_sample = e.stage < data_.validation_stage();
    std::string text = fmt::format("<b>Constraints, {} gains, {}</b>: ", html_escape(who), html_escape(set));
    for (std::size_t c = 0; c < spec().constraints.size(); ++c) {
      const ConstraintSpec& constraint = spec().constraints[c];
      const double applied = constraint.effective_limit(in_sample);
      const std::string unit = unit_suffix(constraint.metric);
      const bool met = e.scaled_constraints[c] <= 0;
      text += fmt::format("{}{} = {}{} &le; {}{}{} {}", c ? "; " : "", code(constraint.name()), html_escape(display(e.constraint_values[c])),
                          html_escape(unit), html_escape(fmt::format("{}", applied)), html_escape(unit),
                          applied != constraint.limit
                              ? html_escape(fmt::format(" (the limit {} less the {:g} % in-sample margin)", constraint.limit,
                                                        100 * constraint.in_sample_margin))
                              : std::string(),
                          met ? "met" : "<b>NOT MET</b>");
    }
    if (spec().constraints.empty()) text += "none";
    return text + fmt::format("; failed flights {} of {}.", e.failures, e.seeds.size());
  }

  void verdict() {
    page::Verdict v;
    if (!data_.best_in_sample) {
      v.state = page::Verdict::State::kInfo;
      v.headline = "No answer yet: the campaign stored no evaluation of a training stage.";
      page_.verdict(v);
      return;
    }
    const optimize::PointEvaluation& best_in = data_.evaluations[*data_.best_in_sample];
    const optimize::PointEvaluation* reference_in = data_.reference_in_sample ? &data_.evaluations[*data_.reference_in_sample] : nullptr;
    const optimize::PointEvaluation* best_out = data_.best_validation ? &data_.evaluations[*data_.best_validation] : nullptr;
    const optimize::PointEvaluation* reference_out =
        data_.reference_validation ? &data_.evaluations[*data_.reference_validation] : nullptr;
    const optimize::PointEvaluation& judged = best_out ? *best_out : best_in;
    const optimize::PointEvaluation* judged_reference = best_out ? reference_out : reference_in;
    const std::string where = best_out ? "out of sample" : "in sample";
    PairedDifference d;
    if (judged_reference && judged_reference->seeds == judged.seeds) {
      d = paired_difference(judged.objective_samples, judged_reference->objective_samples, options_.confidence);
    }
    const bool met = judged.feasible;
    const std::string metric = spec().objective.metric;
    std::string comparison;
    if (!d.available) comparison = fmt::format("not compared with the {} gains yet", reference_label());
    else if (d.significant() && d.mean < 0) comparison = fmt::format("significantly better than the {} gains", reference_label());
    else if (d.significant()) comparison = fmt::format("significantly worse than the {} gains", reference_label());
    else comparison = fmt::format("not significantly different from the {} gains", reference_label());
    v.headline = fmt::format("Best gains {}: {}", where, comparison);
    if (d.available) {
      v.headline += fmt::format(" ({} best - {} per seed: {}{}{}, {:g} % CI [{}, {}], n = {})", metric, reference_label(),
                                d.mean > 0 ? "+" : "", display(d.mean), unit_suffix(metric), 100 * options_.confidence,
                                display(d.interval.lower), display(d.interval.upper), d.n);
    }
    v.headline += fmt::format("; constraints {} {}.", met ? "met" : "NOT met", where);
    if (!best_in.feasible) v.headline = "No feasible point found: " + v.headline;
    if (!met || !best_in.feasible || (d.significant() && d.mean > 0)) v.state = page::Verdict::State::kFail;
    else if (best_out && d.significant() && d.mean < 0 && data_.job.status == storage::JobStatus::kDone) v.state = page::Verdict::State::kPass;
    else v.state = page::Verdict::State::kWarn;
    std::string gains;
    for (std::size_t k = 0; k < spec().variables.size(); ++k) {
      gains += fmt::format("{}{} = {} ({} {})", k ? ", " : "", code(spec().variables[k].name),
                           html_escape(gain_text(best_in.point[k])), reference_label(), html_escape(gain_text(data_.reference_gains[k])));
    }
    v.points.push_back(fmt::format("<b>Best gains</b> (evaluation {}, {}): {}.", best_in.evaluation_index, html_escape(data_.stage_name(best_in.stage)),
                                   gains));
    if (best_out) {
      v.points.push_back(difference_point("Out of sample", *best_out, reference_out));
      v.points.push_back(constraints_point("out of sample (the plain limits)", *best_out, "best"));
      if (reference_out) v.points.push_back(constraints_point("out of sample", *reference_out, reference_label()));
    } else {
      v.points.push_back(spec().validation_seeds > 0 ? "<b>Out of sample</b>: not evaluated yet (the campaign has not reached its validation)."
                                                     : "<b>Out of sample</b>: not validated (validation_seeds = 0).");
    }
    v.points.push_back(difference_point("In sample", best_in, reference_in));
    v.points.push_back(constraints_point("in sample (limits less their margins)", best_in, "best"));
    if (data_.job.status != storage::JobStatus::kDone) {
      v.points.push_back("<b>Not finished</b>: the campaign is interrupted or still running; these are the evaluations stored so far.");
    }
    page_.verdict(v);
  }

  void provenance() {
    const storage::JobRecord& job = data_.job;
    page_.begin_section("provenance", "Provenance");
    page::Table table{"provenance", {"field", "value"}, {}};
    std::vector<std::vector<std::string>> html;
    auto row = [&](const std::string& field, const std::string& csv_value, const std::string& shown) {
      table.rows.push_back({field, csv_value});
      html.push_back({code(field), html_escape(shown)});
    };
    auto text_row = [&](const std::string& field, const std::string& value) { row(field, value, value); };
    auto seconds_row = [&](const std::string& field, double value) {
      row(field, csv_number(value), std::isfinite(value) ? display(value) + " s" : display(value));
    };
    double evaluation_wall = 0.0, flight_wall = 0.0, last_created = job.created_at;
    std::size_t flights = 0;
    for (const storage::CampaignEvaluationRecord& record : data_.records) {
      evaluation_wall += record.wall_time_s;
      last_created = std::max(last_created, record.created_at);
      for (const storage::CampaignRunRecord& run : record.runs) {
        flight_wall += run.wall_time_s;
        ++flights;
      }
    }
    text_row("job.id", std::to_string(job.id));
    text_row("job.name", job.name);
    text_row("job.kind", std::string(storage::to_string(job.kind)));
    text_row("job.status", std::string(storage::to_string(job.status)));
    text_row("job.spec_hash", job.spec_hash);
    text_row("job.seed", std::to_string(job.job_seed));
    row("job.created_at", csv_number(job.created_at), page::utc_time(job.created_at));
    text_row("campaign.algorithm", spec().algorithm + (spec().local_algorithm.empty() ? "" : "/" + spec().local_algorithm));
    text_row("campaign.objective", spec().objective.describe());
    text_row("campaign.evaluations", std::to_string(data_.evaluations.size()));
    text_row("campaign.flights_stored", std::to_string(flights));
    seconds_row("wall_time.evaluations_s", evaluation_wall);
    seconds_row("wall_time.flights_total_s", flight_wall);
    seconds_row("wall_time.elapsed_s", data_.records.empty() ? kNaN : last_created - job.created_at);
    const auto fields = page::flatten_json_fields(job.provenance_json);
    for (const auto& [key, value] : fields) text_row("provenance." + key, value);
    if (fields.empty()) text_row("provenance", "(none stored)");
    text_row("report.database", db_path_);
    text_row("report.generated_at", page::utc_time(storage::wall_clock_seconds()));
    text_row("report.gnuplot", gnuplot_version());
    if (job.status != storage::JobStatus::kDone) {
      page_.warning("This campaign has not finished (interrupted, or still running): the page shows the evaluations stored so far; "
                    "running the same `autogyro tune` command again resumes it.");
    }
    page_.table(table, html, {"field", "value"}, {"text", "text"},
                "The campaign as stored: identity, counts, wall time (evaluations: wall time of each stored evaluation summed; "
                "flights: compute time of every stored flight summed; elapsed: creation to the last stored evaluation) and "
                "the provenance recorded at creation.");
    page_.raw_html("<h3>Spec</h3>\n<pre class=\"spec\">" + html_escape(job.spec_text) + "</pre>\n");
    page_.end_section();
  }

  using Value = std::function<double(const optimize::PointEvaluation&)>;
  using StandIn = std::function<bool(const optimize::PointEvaluation&)>;

  // Points per stage (feasible filled, infeasible open) of y(evaluation) against evaluation index;
  // the stand-ins (invalid evaluations, values at or above the failure value) are not drawn at
  // their value but as triangles at the axis' top edge, in one series of their own. Returns how
  // many were drawn so.
  std::size_t stage_points(page::Plot& plot, std::string& commands, const std::string& prefix, const Value& y,
                           const StandIn& stand_in, const YAxis& axis) const {
    const std::int64_t stages = data_.validation_stage() + 1;
    for (std::int64_t s = 0; s < stages; ++s) {
      for (const bool feasible : {true, false}) {
        Datablock block{fmt::format("{}s{}{}", prefix, s, feasible ? "f" : "i"), {}};
        for (const optimize::PointEvaluation& e : data_.evaluations) {
          if (e.stage == s && e.feasible == feasible && !stand_in(e) && std::isfinite(y(e))) {
            block.rows.push_back({static_cast<double>(e.evaluation_index), y(e)});
          }
        }
        if (block.rows.empty()) continue;
        commands += fmt::format("{}${} using 1:2 with points pt {} ps 0.8 lc rgb '{}' title {}", commands.empty() ? "" : ", \\\n     ",
                                block.name, feasible ? 7 : 6, page::colour(static_cast<std::size_t>(s)),
                                gnuplot_quote(fmt::format("{} {}", data_.stage_name(s), feasible ? "feasible" : "infeasible")));
        plot.data.push_back(std::move(block));
      }
    }
    Datablock off{prefix + "off", {}};
    for (const optimize::PointEvaluation& e : data_.evaluations) {
      if (stand_in(e) || !std::isfinite(y(e))) off.rows.push_back({static_cast<double>(e.evaluation_index), axis.edge});
    }
    const std::size_t count = off.rows.size();
    if (count > 0) {
      commands += fmt::format("{}${} using 1:2 with points pt 9 ps 1.1 lc rgb '#7b1fa2' title {}", commands.empty() ? "" : ", \\\n     ",
                              off.name, gnuplot_quote(fmt::format("off scale: invalid point or failure stand-in ({})", count)));
      plot.data.push_back(std::move(off));
    }
    return count;
  }

  // The values of the evaluations that are drawn at their value (not stand-ins).
  std::vector<double> real_values(const Value& y, const StandIn& stand_in) const {
    std::vector<double> values;
    for (const optimize::PointEvaluation& e : data_.evaluations) {
      if (!stand_in(e) && std::isfinite(y(e))) values.push_back(y(e));
    }
    return values;
  }

  void progress() {
    page_.begin_section("progress", "Where the optimiser went");
    if (data_.evaluations.empty()) {
      page_.note("No evaluation is stored yet.");
      page_.end_section();
      return;
    }
    page_.begin_figures();
    const std::string x_axis = "set xlabel 'evaluation index [-]'\n";
    const double first = static_cast<double>(data_.evaluations.front().evaluation_index);
    const double last = static_cast<double>(data_.evaluations.back().evaluation_index);
    const std::string x_range = last == first ? fmt::format("set xrange [{}:{}]\n", first - 1, last + 1) : "";
    {
      const Value y = [](const optimize::PointEvaluation& e) { return e.objective; };
      const double failure_value = spec().objective.failure_value;
      const StandIn stand_in = [failure_value](const optimize::PointEvaluation& e) {
        return e.status == "invalid" || e.objective >= failure_value;
      };
      const YAxis axis = y_axis(real_values(y, stand_in), true);
      page::Plot plot;
      plot.id = "objective";
      std::string commands;
      const std::size_t off = stage_points(plot, commands, "objective", y, stand_in, axis);
      // The best feasible objective so far within each training stage (stages fly different seeds).
      Datablock best{"bestsofar", {}};
      for (std::int64_t s = 0; s < data_.validation_stage(); ++s) {
        double incumbent = kNaN;
        bool any = false;
        for (const optimize::PointEvaluation& e : data_.evaluations) {
          if (e.stage != s) continue;
          if (e.feasible && !stand_in(e) && (std::isnan(incumbent) || e.objective < incumbent)) incumbent = e.objective;
          if (std::isfinite(incumbent)) {
            best.rows.push_back({static_cast<double>(e.evaluation_index), incumbent});
            any = true;
          }
        }
        if (any) best.rows.push_back({});
      }
      if (!best.rows.empty()) {
        commands += ", \\\n     $bestsofar using 1:2 with steps lw 2 lc rgb '#222222' title 'best feasible so far (per stage)'";
        plot.data.push_back(std::move(best));
      }
      const std::string unit = unit_of(spec().objective.metric);
      plot.commands = page::plot_preamble() + x_axis + x_range + "set ylabel " +
                      gnuplot_quote(job_page::with_unit(spec().objective.describe(), unit)) + "\n" + axis.commands() + "plot " +
                      commands + "\n";
      page_.figure(std::move(plot),
                   fmt::format("The objective ({}) of every evaluation against its index{}: filled points are feasible, open ones "
                               "infeasible; the line is the best feasible objective so far within each stage (each stage flies its own "
                               "seed set).{}",
                               spec().objective.describe(), axis.log ? " (log scale)" : "",
                               off ? fmt::format(" {} evaluation{} with a stand-in objective (an invalid point, or the failure value "
                                                 "{:g}{}) {} drawn as triangles at the top edge, not at {} value.",
                                                 off, off == 1 ? "" : "s", failure_value, unit_suffix(spec().objective.metric),
                                                 off == 1 ? "is" : "are", off == 1 ? "its" : "their")
                                   : ""));
    }
    for (std::size_t c = 0; c < spec().constraints.size(); ++c) {
      const ConstraintSpec& constraint = spec().constraints[c];
      const Value y = [c](const optimize::PointEvaluation& e) { return e.constraint_values[c]; };
      // A constraint's stand-in: an invalid point, or a statistic at or above the failure value.
      const StandIn constraint_stand_in = [&constraint, c](const optimize::PointEvaluation& e) {
        return e.status == "invalid" || (!constraint.failure_rate() && e.constraint_values[c] >= constraint.failure_value &&
                                         constraint.failure_value > constraint.limit);
      };
      std::vector<double> values = real_values(y, constraint_stand_in);
      values.push_back(constraint.limit);
      values.push_back(constraint.effective_limit(true));
      const YAxis axis = y_axis(values, false);
      page::Plot plot;
      plot.id = "constraint-" + constraint.column_name();
      std::string commands;
      const std::size_t off = stage_points(plot, commands, fmt::format("c{}", c), y, constraint_stand_in, axis);
      plot.data.push_back({"limit", {{first, constraint.limit}, {last, constraint.limit}}});
      commands += fmt::format(", \\\n     $limit using 1:2 with lines lw 2 dt 2 lc rgb '#c62828' title {}",
                              gnuplot_quote(fmt::format("limit {}{}", constraint.limit, unit_suffix(constraint.metric))));
      if (constraint.effective_limit(true) != constraint.limit) {
        plot.data.push_back({"insample", {{first, constraint.effective_limit(true)}, {last, constraint.effective_limit(true)}}});
        commands += fmt::format(", \\\n     $insample using 1:2 with lines lw 1.5 dt 3 lc rgb '#e89a1c' title {}",
                                gnuplot_quote(fmt::format("in-sample limit {}{} ({:g} % margin)", constraint.effective_limit(true),
                                                          unit_suffix(constraint.metric), 100 * constraint.in_sample_margin)));
      }
      plot.commands = page::plot_preamble() + x_axis + x_range + "set ylabel " +
                      gnuplot_quote(job_page::with_unit(constraint.name(), unit_of(constraint.metric))) + "\n" + axis.commands() +
                      "plot " + commands + "\n";
      page_.figure(std::move(plot),
                   fmt::format("Constraint {} <= {}{} at every evaluation, with its limit{}.{}", constraint.name(), constraint.limit,
                               unit_suffix(constraint.metric),
                               constraint.effective_limit(true) != constraint.limit
                                   ? fmt::format(" and the in-sample limit {} applied on the training stages", constraint.effective_limit(true))
                                   : "",
                               off ? fmt::format(" {} evaluation{} with a stand-in value (an invalid point, or the failure value {:g}) "
                                                 "{} drawn as triangles at the top edge; the axis is set by the real values and the limits.",
                                                 off, off == 1 ? "" : "s", constraint.failure_value, off == 1 ? "is" : "are")
                                   : ""));
    }
    {
      page::Plot plot;
      std::string commands;
      for (std::size_t k = 0; k < spec().variables.size(); ++k) {
        const DecisionVariable& variable = spec().variables[k];
        Datablock block{fmt::format("v{}", k), {}};
        for (const optimize::PointEvaluation& e : data_.evaluations) {
          block.rows.push_back({static_cast<double>(e.evaluation_index), variable.to_unit(e.point[k])});
        }
        commands += fmt::format("{}$v{} using 1:2 with linespoints lw 1.2 pt 7 ps 0.5 lc rgb '{}' title {}", k ? ", \\\n     " : "", k,
                                page::colour(k),
                                gnuplot_quote(fmt::format("{} [{:g}, {:g}]{}", variable.name, variable.lower, variable.upper,
                                                          variable.scale == VariableScale::kLog ? " log" : "")));
        plot.data.push_back(std::move(block));
      }
      plot.commands = page::plot_preamble() + x_axis + "set ylabel 'position within the bounds (0 = lower, 1 = upper)'\n" +
                      "set yrange [-0.05:1.05]\nplot " + commands + "\n";
      page_.figure(std::move(plot), "The decision variables of every evaluation, normalised to their bounds (log-scaled variables "
                                    "linearly in log|x|): where the optimiser went.");
    }
    page_.end_figures();
    page_.end_section();
  }

  void best() {
    page_.begin_section("best", "Best gains against the reference");
    const char* reference_name = spec().reference == ReferenceGains::kSeedPaper ? "seed paper" : "scenario";
    if (!data_.best_in_sample) {
      page_.note("No best point yet: the campaign stored no evaluation of a training stage.");
      page_.end_section();
      return;
    }
    const optimize::PointEvaluation& best = data_.evaluations[*data_.best_in_sample];
    const std::vector<double>& reference = data_.reference_gains;
    std::vector<double> initial;
    for (const DecisionVariable& variable : spec().variables) initial.push_back(variable.initial);
    {
      page::Table table{"best-gains", {"variable", "scenario_key", "scale", "lower", "upper", "initial", "reference", "best", "best_unit"}, {}};
      std::vector<std::vector<std::string>> html;
      for (std::size_t k = 0; k < spec().variables.size(); ++k) {
        const DecisionVariable& v = spec().variables[k];
        const char* scale = v.scale == VariableScale::kLog ? "log" : "linear";
        table.rows.push_back({v.name, v.scenario_key, scale, csv_number(v.lower), csv_number(v.upper), csv_number(initial[k]),
                              csv_number(reference[k]), csv_number(best.point[k]), csv_number(v.to_unit(best.point[k]))});
        // Gains in shortest round-trip form: the exact values flown, as in the CSV.
        html.push_back({code(v.name), code(v.scenario_key), scale, html_escape(csv_number(v.lower)), html_escape(csv_number(v.upper)),
                        html_escape(gain_text(initial[k])), html_escape(gain_text(reference[k])), "<b>" + html_escape(gain_text(best.point[k])) + "</b>",
                        html_escape(display(v.to_unit(best.point[k])))});
      }
      page_.table(table, html, {"variable", "scenario key", "scale", "lower", "upper", "initial", std::string(reference_name), "best", "best (0-1)"},
                  {"text", "text", "text"},
                  fmt::format("The best gains ({} {}, evaluation {}), the optimisation's initial point and the {} gains; best (0-1) is "
                              "the position within the bounds.",
                              data_.stage_name(best.stage), best.feasible ? "feasible" : "INFEASIBLE: the least infeasible point",
                              best.evaluation_index, reference_name));
    }
    if (!best.feasible) {
      page_.warning("No feasible point was found: the best point shown is the least infeasible one (lowest sum of scaled violations).");
    }
    page::Table table{"comparison",
                               {"set", "seeds", "quantity", "best", "best_ci_lower", "best_ci_upper", "reference", "reference_ci_lower",
                                "reference_ci_upper", "difference", "difference_ci_lower", "difference_ci_upper", "limit", "best_met",
                                "reference_met", "confidence"},
                               {}};
    std::vector<std::vector<std::string>> html;
    const std::string confidence = csv_number(options_.confidence);
    auto compare = [&](const std::string& set, const optimize::PointEvaluation& b, const optimize::PointEvaluation* r) {
      const std::string seeds = std::to_string(b.seeds.size());
      const std::string set_label = fmt::format("{} ({}, {} seeds)", set, b.seed_set, b.seeds.size());
      auto add = [&](const std::string& quantity, double best_value, const Interval* best_ci, double reference_value,
                     const Interval* reference_ci, double difference, const Interval* difference_ci, double limit,
                     const std::string& best_met, const std::string& reference_met) {
        auto lower = [](const Interval* i) { return i ? csv_number(i->lower) : std::string(); };
        auto upper = [](const Interval* i) { return i ? csv_number(i->upper) : std::string(); };
        table.rows.push_back({set, seeds, quantity, csv_number(best_value), lower(best_ci), upper(best_ci), csv_number(reference_value),
                              lower(reference_ci), upper(reference_ci), csv_number(difference), lower(difference_ci), upper(difference_ci),
                              csv_number(limit), best_met, reference_met, confidence});
        auto shown = [](double value, const Interval* ci, const std::string& met) {
          std::string cell = ci ? interval_html(value, *ci) : html_escape(display(value));
          if (!met.empty()) cell += met == "yes" ? " <span class=\"ci\">met</span>" : " <b>NOT MET</b>";
          return cell;
        };
        html.push_back({html_escape(set_label), code(quantity), shown(best_value, best_ci, best_met),
                        shown(reference_value, reference_ci, reference_met), shown(difference, difference_ci, ""),
                        html_escape(std::isnan(limit) ? std::string() : fmt::format("{}", limit))});
      };
      const bool paired = r != nullptr && r->seeds == b.seeds;
      const double reference_objective = r ? r->objective : kNaN;
      add(spec().objective.describe(), b.objective, nullptr, reference_objective, nullptr, r ? b.objective - reference_objective : kNaN, nullptr,
          kNaN, "", "");
      const Interval best_mean = mean_interval(b.objective_samples, options_.confidence);
      Interval reference_mean{kNaN, kNaN, options_.confidence}, difference_mean{kNaN, kNaN, options_.confidence};
      double difference = kNaN;
      if (r) reference_mean = mean_interval(r->objective_samples, options_.confidence);
      if (paired) {
        std::vector<double> d;
        for (std::size_t i = 0; i < b.objective_samples.size(); ++i) d.push_back(b.objective_samples[i] - r->objective_samples[i]);
        difference = mean(d);
        difference_mean = mean_interval(d, options_.confidence);
      }
      add("mean " + spec().objective.metric, mean(b.objective_samples), &best_mean,
          r ? mean(r->objective_samples) : kNaN, r ? &reference_mean : nullptr, difference, paired ? &difference_mean : nullptr,
          kNaN, "", "");
      const bool in_sample = b.stage < data_.validation_stage();
      for (std::size_t c = 0; c < spec().constraints.size(); ++c) {
        const ConstraintSpec& constraint = spec().constraints[c];
        auto met = [&](const optimize::PointEvaluation* e) { return e == nullptr ? std::string() : e->scaled_constraints[c] <= 0 ? "yes" : "no"; };
        add(constraint.name(), b.constraint_values[c], nullptr, r ? r->constraint_values[c] : kNaN, nullptr,
            r ? b.constraint_values[c] - r->constraint_values[c] : kNaN, nullptr, constraint.effective_limit(in_sample), met(&b), met(r));
        if (constraint.failure_rate()) continue;
        const Interval best_c = mean_interval(b.constraint_samples[c], options_.confidence);
        Interval reference_c{kNaN, kNaN, options_.confidence};
        if (r) reference_c = mean_interval(r->constraint_samples[c], options_.confidence);
        add("mean " + constraint.metric, mean(b.constraint_samples[c]), &best_c, r ? mean(r->constraint_samples[c]) : kNaN,
            r ? &reference_c : nullptr, kNaN, nullptr, kNaN, "", "");
      }
      add("failed flights", static_cast<double>(b.failures), nullptr, r ? static_cast<double>(r->failures) : kNaN, nullptr,
          r ? static_cast<double>(b.failures - r->failures) : kNaN, nullptr, kNaN, "", "");
    };
    const optimize::PointEvaluation* reference_in = data_.reference_in_sample ? &data_.evaluations[*data_.reference_in_sample] : nullptr;
    compare("in sample", best, reference_in);
    const optimize::PointEvaluation* best_out = data_.best_validation ? &data_.evaluations[*data_.best_validation] : nullptr;
    const optimize::PointEvaluation* reference_out = data_.reference_validation ? &data_.evaluations[*data_.reference_validation] : nullptr;
    if (best_out) compare("out of sample", *best_out, reference_out);
    page_.table(table, html, {"set", "quantity", "best", reference_name, "best - " + std::string(reference_name), "limit"}, {"text", "text"},
                fmt::format("The best and the {} gains on the same seeds: in sample (the last stage's seeds, constraints against the "
                            "in-sample limit) and out of sample (fresh validation seeds, the plain limit). Means with {:g} % Student-t "
                            "intervals; the difference of means is paired by seed. Failed flights carry the failure values.",
                            reference_name, 100 * options_.confidence));
    if (!best_out) {
      page_.note(spec().validation_seeds > 0 ? "Out of sample: not evaluated yet (the campaign has not reached its validation)."
                                             : "Out of sample: not validated (validation_seeds = 0).");
    }
    const std::optional<std::size_t> scatter_best = best_out ? data_.best_validation : data_.best_in_sample;
    const std::optional<std::size_t> scatter_reference = best_out ? data_.reference_validation : data_.reference_in_sample;
    if (scatter_best && scatter_reference && data_.evaluations[*scatter_reference].seeds == data_.evaluations[*scatter_best].seeds) {
      sample_scatter(*scatter_best, *scatter_reference, best_out != nullptr);
    }
    page_.end_section();
  }

  // The per-seed objective metric of the best against the reference gains (the same seeds).
  void sample_scatter(std::size_t best_k, std::size_t reference_k, bool validation) {
    const optimize::PointEvaluation& best = data_.evaluations[best_k];
    const optimize::PointEvaluation& reference = data_.evaluations[reference_k];
    const std::string metric = spec().objective.metric;
    const char* reference_name = spec().reference == ReferenceGains::kSeedPaper ? "seed paper" : "scenario";
    page::Table table{validation ? "validation-samples" : "in-sample-samples",
                               {"seed_index", "seed", "best", "reference", "difference", "best_failed", "reference_failed"}, {}};
    std::vector<std::vector<std::string>> html;
    Datablock points{"samples", {}};
    double low = std::numeric_limits<double>::infinity(), high = -low;
    int better = 0;
    for (std::size_t i = 0; i < best.seeds.size(); ++i) {
      const double b = best.objective_samples[i], r = reference.objective_samples[i];
      const bool best_failed = data_.records[best_k].runs.at(i).failed;
      const bool reference_failed = data_.records[reference_k].runs.at(i).failed;
      table.rows.push_back({std::to_string(i), std::to_string(best.seeds[i]), csv_number(b), csv_number(r), csv_number(b - r),
                            best_failed ? "1" : "0", reference_failed ? "1" : "0"});
      html.push_back({std::to_string(i), code(std::to_string(best.seeds[i])), html_escape(display(b)) + (best_failed ? " (failed)" : ""),
                      html_escape(display(r)) + (reference_failed ? " (failed)" : ""), html_escape(display(b - r))});
      points.rows.push_back({r, b});
      low = std::min({low, b, r});
      high = std::max({high, b, r});
      if (b < r) ++better;
    }
    const double pad = high > low ? 0.05 * (high - low) : 0.5;
    page::Plot plot;
    plot.data.push_back(std::move(points));
    plot.data.push_back({"diagonal", {{low - pad, low - pad}, {high + pad, high + pad}}});
    const std::string unit = unit_of(metric);
    plot.commands = page::plot_preamble() + "set xlabel " + gnuplot_quote(job_page::with_unit(fmt::format("{}, {} gains", metric, reference_name), unit)) +
                    "\nset ylabel " + gnuplot_quote(job_page::with_unit(fmt::format("{}, best gains", metric), unit)) + "\n" +
                    fmt::format("set xrange [{0}:{1}]\nset yrange [{0}:{1}]\nset size square\n", low - pad, high + pad) +
                    "plot $diagonal using 1:2 with lines lw 1.5 dt 2 lc rgb '#444444' title 'y = x (no change)', \\\n"
                    "     $samples using 1:2 with points pt 7 ps 0.9 lc rgb '#1f77b4' title 'one seed'\n";
    plot.width_px = 560;
    plot.height_px = 520;
    page_.begin_figures();
    page_.figure(std::move(plot), fmt::format("Per-seed {} of the best against the {} gains on the {} seeds ({} of {} below the "
                                              "diagonal, i.e. better with the best gains).",
                                              metric, reference_name, validation ? "validation" : "last stage's", better, best.seeds.size()));
    page_.end_figures();
    page_.table(table, html, {"seed index", "seed", "best", reference_name, "difference"}, {},
                fmt::format("The per-seed {} of the figure (failure values in for failed flights).", metric));
  }

  void evaluation_table() {
    page_.begin_section("evaluations", "Every evaluation");
    page::Table table{"evaluations", {"evaluation_index", "stage", "seed_set", "seed_count"}, {}};
    for (const DecisionVariable& v : spec().variables) table.columns.push_back(v.name);
    table.columns.push_back("objective");
    for (const ConstraintSpec& c : spec().constraints) table.columns.push_back(c.column_name());  // "tension_max_n_p95"
    for (const std::string column : {"feasible", "violation", "failures", "status", "message", "wall_time_s"}) table.columns.push_back(column);
    std::vector<std::vector<std::string>> html;
    for (std::size_t k = 0; k < data_.evaluations.size(); ++k) {
      const optimize::PointEvaluation& e = data_.evaluations[k];
      const storage::CampaignEvaluationRecord& record = data_.records[k];
      std::vector<std::string> row = {std::to_string(e.evaluation_index), data_.stage_name(e.stage), e.seed_set, std::to_string(record.seed_count)};
      std::string gains;
      for (std::size_t v = 0; v < spec().variables.size(); ++v) {
        row.push_back(csv_number(e.point[v]));
        gains += fmt::format("{}<span class=\"kv\"><code>{}</code> = {}</span>", v ? "<br>" : "", html_escape(spec().variables[v].name),
                             html_escape(gain_text(e.point[v])));
      }
      row.push_back(csv_number(e.objective));
      std::string constraints;
      for (std::size_t c = 0; c < spec().constraints.size(); ++c) {
        row.push_back(csv_number(e.constraint_values[c]));
        constraints += fmt::format("{}<span class=\"kv\"><code>{}</code> = {}{}</span>", c ? "<br>" : "",
                                   html_escape(spec().constraints[c].name()), html_escape(display(e.constraint_values[c])),
                                   e.scaled_constraints[c] > 0 ? " <b>&gt; limit</b>" : "");
      }
      row.insert(row.end(), {e.feasible ? "1" : "0", csv_number(e.violation), std::to_string(e.failures), e.status, e.message,
                             csv_number(record.wall_time_s)});
      table.rows.push_back(std::move(row));
      if (html.size() < kMaximumHtmlEvaluationRows) {
        const bool marked = (data_.best_in_sample && k == *data_.best_in_sample) || (data_.best_validation && k == *data_.best_validation);
        html.push_back({std::to_string(e.evaluation_index) + (marked ? " <b>best</b>" : ""), html_escape(data_.stage_name(e.stage)), gains,
                        html_escape(display(e.objective)), constraints, e.feasible ? "yes" : "<b>no</b>", std::to_string(e.failures),
                        html_escape(e.status), html_escape(e.message)});
      }
    }
    if (data_.evaluations.size() > kMaximumHtmlEvaluationRows) {
      page_.note(fmt::format("The first {} of {} evaluations are listed; the CSV has them all.", kMaximumHtmlEvaluationRows,
                             data_.evaluations.size()));
    }
    page_.table(table, html, {"index", "stage", "gains", "objective", "constraints", "feasible", "failures", "status", "message"},
                {"", "text", "text params", "", "text params", "", "", "text", "text"},
                "Every stored evaluation in order: the point, its objective and constraint statistics (failure values in), whether it "
                "met every constraint (the in-sample limit on training stages), failed flights, status (ok, failures, invalid) and "
                "the first failure's reason.");
    page_.end_section();
  }

  const CampaignData& data_;
  const std::string& db_path_;
  const CampaignReportOptions& options_;
  page::ReportPage page_;
};

}  // namespace

ReportFiles write_campaign_report(const std::string& db_path, std::int64_t job_id, const std::string& out_html,
                                  const CampaignSpecReader& read_spec, const CampaignReportOptions& options) {
  if (!(options.confidence > 0.0 && options.confidence < 1.0)) {
    throw std::invalid_argument(fmt::format("report confidence {} is outside (0, 1)", options.confidence));
  }
  if (out_html.empty()) throw ReportError("no output file given for the report");
  if (!fs::exists(db_path)) throw ReportError("no database at '" + db_path + "'");
  const CampaignData data = load_campaign(db_path, job_id, read_spec);
  const fs::path parent = fs::path(out_html).parent_path();
  if (!parent.empty()) {
    std::error_code error;
    fs::create_directories(parent, error);
    if (error) throw ReportError("cannot create the directory " + parent.string() + ": " + error.message());
  }
  CampaignPage page(data, db_path, out_html, options);
  return page.build();
}

}  // namespace autogyro::reports
