// The parts of the job page (reports/html_report.h) its sections share: names, labels and units
// of the metrics, the series as plot traces, the figure helpers, the job as read from the
// database (JobData) and the page's ReportBuilder, whose sections are defined one concern per
// file: job_page_side_by_side, job_page_provenance, job_page_run (one flight), job_page_statistics
// (KPIs, failures, inputs, distributions, per level), job_page_sensitivity, job_page_runs (worst
// runs, overlays, the run list), job_page_laws; html_report.cc assembles them.
//
// Internal to reports/: not a public interface. Thread safety: a ReportBuilder belongs to one
// thread; the helpers are pure.
#pragma once

#include "reports/html_report.h"

#include <fmt/format.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>
#include <tuple>
#include <utility>
#include "reports/comparison.h"
#include "reports/gnuplot.h"
#include "reports/law_notes.h"
#include "reports/report_page.h"
#include "reports/statistics.h"
#include "storage/results_store.h"

namespace autogyro::reports::job_page {


namespace fs = std::filesystem;
using storage::JobKind;
using storage::RunRecord;
using storage::RunStatus;
using storage::SeriesRecord;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kMaximumHtmlRunRows = 200;
constexpr std::size_t kMaximumPlotPoints = 4000;

inline const std::vector<double> kProbabilities = {0.05, 0.5, 0.95, 0.99};
constexpr const char* kProbabilityKeys[] = {"p5", "p50", "p95", "p99"};
constexpr const char* kProbabilityLabels[] = {"P5", "P50", "P95", "P99"};

// ---- Names, labels and units -----------------------------------------------------------------

// The stored series channels the page reads by name (batch/run_execution.cc writes them): one
// place, so a renamed channel is a one-line change here.
namespace channel {
inline constexpr const char* kAltitude = "z_m";
inline constexpr const char* kPitch = "beta_deg";
inline constexpr const char* kPitchReference = "beta_ref_deg";
inline constexpr const char* kPitchAtMaximumEstimate = "beta_zmax_deg";
inline constexpr const char* kTrueMaximumAltitude = "z_max_true_m";
inline constexpr const char* kTension = "tension_n";
inline constexpr const char* kBrakeTorque1 = "u_1_n_m";
inline constexpr const char* kBrakeTorque2 = "u_2_n_m";
inline constexpr const char* kWind = "wind_m_s";
inline constexpr const char* kMeanWind = "mean_wind_m_s";
inline constexpr const char* kAdvanceRatio1 = "mu_1";
inline constexpr const char* kThrust1 = "thrust_1_n";
inline constexpr const char* kThrust2 = "thrust_2_n";
inline constexpr const char* kRotorSpeed1 = "rotor_speed_1_rad_s";
inline constexpr const char* kRotorSpeed2 = "rotor_speed_2_rad_s";
inline constexpr const char* kEstimateA = "a_hat";
inline constexpr const char* kEstimateB = "b_hat";
inline constexpr const char* kEstimateC = "c_hat";
inline constexpr const char* kVertexError = "e_zmax_m";
}  // namespace channel

// The limits a flight is judged against and its planned length, read from the job's spec
// ([scenario.metrics] or, for a scenario file, [metrics]; [scenario] / top-level duration_s);
// core::MetricsOptions' defaults where the spec names none.
struct JobLimits {
  double tension_limit_n = 1500.0;
  double mu_min = 0.1;
  double mu_max = 0.5;
  double duration_s = kNaN;  // NaN: not in the spec
};
JobLimits job_limits(const std::string& spec_text);

// An input's label with its unit, from its scenario key's unit suffix:
// "model.tether_mass_per_length_kg_m" -> "model.tether_mass_per_length [kg/m]".
std::string input_label(const std::string& key);

struct Quantity {
  std::string_view name;
  std::string_view label;
  std::string_view unit;  // "" for a ratio or a count
};

// The metrics every page shows first, with their labels and units from the registry of outputs
// (core/outputs.h).
const std::vector<Quantity>& main_metrics();
constexpr std::string_view kScatterMetrics[] = {"e_zmax_rms_m", "altitude_deficit_mean_m", "tension_max_n",
                                                "pitch_tracking_rms_deg"};
// Flown values beside the truths they are judged against.
constexpr std::string_view kLevelQuantities[] = {"altitude_deficit_mean_m", "constrained_deficit_mean_m", "altitude_mean_m",
                                                 "z_max_m",  "z_constrained_m", "pitch_mean_deg", "beta_max_deg",
                                                 "beta_constrained_deg", "pitch_at_max_estimate_end_deg", "e_zmax_end_m"};

inline bool is_main_metric(std::string_view name) {
  const std::vector<Quantity>& main = main_metrics();
  return std::any_of(main.begin(), main.end(), [&](const Quantity& q) { return q.name == name; });
}

inline bool is_flag_or_level(std::string_view name) {
  return name == "failed" || name.starts_with("failed_") || name.starts_with("level_");
}

// A run metric's unit from the registry of outputs ("" for a ratio, a count or a name it does not
// hold); a level metric's by its suffix ("z_max_m" or "level_2_z_max_m").
std::string metric_unit(std::string_view name);
// The registry's label of a run metric, or the name itself for one it does not hold.
std::string metric_label(std::string_view name);

inline std::string with_unit(const std::string& label, const std::string& unit) {
  return unit.empty() || unit == "1" ? label : label + " [" + unit + "]";
}

// ---- Text formatting -------------------------------------------------------------------------

using page::display;
using page::utc_time;

inline std::string shell_quote(const std::string& word) {
  const bool plain = !word.empty() && word.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                                             "0123456789_./-+:=@%,") == std::string::npos;
  if (plain) return word;
  std::string quoted = "'";
  for (char c : word) {
    if (c == '\'') quoted += "'\\''";
    else quoted += c;
  }
  return quoted + "'";
}

// ---- CSV tables ------------------------------------------------------------------------------

using CsvTable = page::Table;

// ---- Series for plotting ---------------------------------------------------------------------

struct Trace {
  std::vector<double> t;
  std::vector<double> y;
};

inline bool has_finite(const std::vector<double>& values) {
  return std::any_of(values.begin(), values.end(), [](double v) { return std::isfinite(v); });
}

inline double sample_time(const SeriesRecord& series, std::size_t k) { return series.t0_s + static_cast<double>(k) * series.dt_s; }

// The series as (t, y) points, at most kMaximumPlotPoints: longer series keep the minimum and the
// maximum of each of kMaximumPlotPoints / 2 buckets, so peaks (tension!) survive.
inline Trace trace_of(const SeriesRecord& series) {
  Trace trace;
  const std::size_t n = series.samples.size();
  if (n <= kMaximumPlotPoints) {
    for (std::size_t k = 0; k < n; ++k) {
      trace.t.push_back(sample_time(series, k));
      trace.y.push_back(series.samples[k]);
    }
    return trace;
  }
  const std::size_t buckets = kMaximumPlotPoints / 2;
  for (std::size_t b = 0; b < buckets; ++b) {
    const std::size_t begin = b * n / buckets, end = (b + 1) * n / buckets;
    std::size_t low = n, high = n;
    for (std::size_t k = begin; k < end; ++k) {
      const double v = series.samples[k];
      if (!std::isfinite(v)) continue;
      if (low == n || v < series.samples[low]) low = k;
      if (high == n || v > series.samples[high]) high = k;
    }
    if (low == n) {
      trace.t.push_back(sample_time(series, begin));
      trace.y.push_back(kNaN);
      continue;
    }
    for (std::size_t k : {std::min(low, high), std::max(low, high)}) {
      trace.t.push_back(sample_time(series, k));
      trace.y.push_back(series.samples[k]);
      if (low == high) break;
    }
  }
  return trace;
}

// Linear interpolation of `series` at time t (NaN outside it).
inline double value_at(const SeriesRecord& series, double t) {
  if (series.samples.empty()) return kNaN;
  const double position = (t - series.t0_s) / series.dt_s;
  if (position < -1e-9 || position > static_cast<double>(series.samples.size() - 1) + 1e-9) return kNaN;
  const auto below = static_cast<std::size_t>(std::clamp(std::floor(position), 0.0, static_cast<double>(series.samples.size() - 1)));
  const std::size_t above = std::min(below + 1, series.samples.size() - 1);
  const double fraction = std::clamp(position - static_cast<double>(below), 0.0, 1.0);
  if (fraction == 0.0) return series.samples[below];
  return series.samples[below] + fraction * (series.samples[above] - series.samples[below]);
}

// The mean over a centred window of `window_s` of each sample (NaN samples left out); a series
// of samples closer than the window is returned as is.
inline SeriesRecord running_mean(const SeriesRecord& series, double window_s) {
  SeriesRecord out = series;
  if (!(series.dt_s > 0) || window_s <= series.dt_s) return out;
  const auto half = static_cast<std::size_t>(std::llround(0.5 * window_s / series.dt_s));
  const std::size_t n = series.samples.size();
  std::vector<double> sum(n + 1, 0.0), count(n + 1, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const bool finite = std::isfinite(series.samples[k]);
    sum[k + 1] = sum[k] + (finite ? series.samples[k] : 0.0);
    count[k + 1] = count[k] + (finite ? 1.0 : 0.0);
  }
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t begin = k > half ? k - half : 0, end = std::min(n, k + half + 1);
    const double c = count[end] - count[begin];
    out.samples[k] = c > 0 ? (sum[end] - sum[begin]) / c : kNaN;
  }
  return out;
}

// The per-level value of metric level_K_<quantity> of one run, as a trace over the run's mean
// wind series: a sample at level K's mean wind gets level K's value, samples on a ramp between
// levels NaN (a gap).
inline Trace level_trace(const std::map<int, double>& level_wind, const std::map<int, double>& level_value,
                         const SeriesRecord& mean_wind) {
  Trace trace;
  for (std::size_t k = 0; k < mean_wind.samples.size(); ++k) {
    double value = kNaN;
    for (const auto& [level, wind] : level_wind) {
      if (std::fabs(mean_wind.samples[k] - wind) <= 1e-6 * std::max(1.0, std::fabs(wind))) {
        if (const auto found = level_value.find(level); found != level_value.end()) value = found->second;
        break;
      }
    }
    trace.t.push_back(sample_time(mean_wind, k));
    trace.y.push_back(value);
  }
  return trace;
}

inline Datablock trace_block(const std::string& name, const Trace& trace) {
  Datablock block{name, {}};
  block.rows.reserve(trace.t.size());
  for (std::size_t k = 0; k < trace.t.size(); ++k) block.rows.push_back({trace.t[k], trace.y[k]});
  return block;
}

// ---- Figures ---------------------------------------------------------------------------------

using PlotRequest = page::Plot;

struct Line {
  std::string block;
  std::string title;
  std::string style;  // gnuplot style after "using 1:2", e.g. "with lines lw 1.5 lc rgb '#1f77b4'"
};

inline std::string plot_lines(const std::string& settings, const std::vector<Line>& lines) {
  std::string commands = page::plot_preamble() + settings + "plot ";
  for (std::size_t k = 0; k < lines.size(); ++k) {
    if (k) commands += ", \\\n     ";
    commands += "$" + lines[k].block + " using 1:2 " + lines[k].style + " title " + page::gnuplot_quote(lines[k].title);
  }
  return commands + "\n";
}

inline std::string axis_settings(const std::string& xlabel, const std::string& ylabel) {
  return "set xlabel " + page::gnuplot_quote(xlabel) + "\nset ylabel " + page::gnuplot_quote(ylabel) + "\n";
}

inline std::string line_style(std::size_t index, double width = 1.5) {
  return fmt::format("with lines lw {} lc rgb '{}'", width, page::colour(index));
}

// A value with its interval, as HTML.
inline std::string value_with_interval(double value, const Interval& interval) {
  return html_escape(display(value)) + "<span class=\"ci\">[" + html_escape(display(interval.lower)) + ", " +
         html_escape(display(interval.upper)) + "]</span>";
}

// ---- The job as read from the database -------------------------------------------------------

struct JobData {
  storage::JobRecord job;
  std::vector<RunRecord> runs;
  storage::MetricTable metrics;
  std::map<std::int64_t, std::map<std::string, double>> parameters;  // numeric sampled values
  std::vector<std::string> parameter_names;                         // sorted
  std::map<std::int64_t, std::map<std::string, std::string>> text_parameters;  // sampled text values (e.g. controller.mode)
  std::vector<std::string> text_parameter_names;                               // sorted
  std::vector<std::string> metric_names;                            // sorted
  std::int64_t finished = 0;

  const RunRecord* run(std::int64_t index) const {
    const auto found = std::lower_bound(runs.begin(), runs.end(), index,
                                        [](const RunRecord& r, std::int64_t i) { return r.run_index < i; });
    return found != runs.end() && found->run_index == index ? &*found : nullptr;
  }

  static bool is_finished(const RunRecord& run) { return run.status == RunStatus::kDone || run.status == RunStatus::kFailed; }

  // level K -> level_K_<quantity> of a run, for the levels that have it.
  std::map<int, double> per_level(std::int64_t run_index, const std::string& quantity) const {
    std::map<int, double> out;
    for (int level = 1; level < 1000; ++level) {
      if (!has_metric(fmt::format("level_{}_mean_wind_m_s", level))) break;
      if (const auto value = metric(run_index, fmt::format("level_{}_{}", level, quantity))) out[level] = *value;
    }
    return out;
  }

  std::optional<double> metric(std::int64_t run_index, const std::string& name) const {
    const auto per_run = metrics.find(run_index);
    if (per_run == metrics.end()) return std::nullopt;
    const auto value = per_run->second.find(name);
    if (value == per_run->second.end() || !value->second || !std::isfinite(*value->second)) return std::nullopt;
    return value->second;
  }

  // Finite values of a metric over the finished runs, by run index.
  std::vector<std::pair<std::int64_t, double>> values(const std::string& name) const {
    std::vector<std::pair<std::int64_t, double>> out;
    for (const RunRecord& run : runs) {
      if (!is_finished(run)) continue;
      if (const auto value = metric(run.run_index, name)) out.emplace_back(run.run_index, *value);
    }
    return out;
  }

  std::vector<double> plain_values(const std::string& name) const {
    std::vector<double> out;
    for (const auto& [index, value] : values(name)) out.push_back(value);
    return out;
  }

  // The same over the finished runs among `run_indices` (a group of the job: a law, an "each"
  // value), in their order.
  std::vector<double> plain_values(const std::string& name, const std::vector<std::int64_t>& run_indices) const {
    std::vector<double> out;
    for (const std::int64_t index : run_indices) {
      const RunRecord* record = run(index);
      if (record == nullptr || !is_finished(*record)) continue;
      if (const auto value = metric(index, name)) out.push_back(*value);
    }
    return out;
  }

  // How many of `run_indices` are finished.
  std::int64_t finished_count(const std::vector<std::int64_t>& run_indices) const {
    std::int64_t count = 0;
    for (const std::int64_t index : run_indices) {
      const RunRecord* record = run(index);
      count += record != nullptr && is_finished(*record) ? 1 : 0;
    }
    return count;
  }

  bool has_metric(const std::string& name) const {
    return std::binary_search(metric_names.begin(), metric_names.end(), name);
  }
};

inline void collect_parameters(const std::string& prefix, const nlohmann::json& value, std::map<std::string, double>& out) {
  if (value.is_object()) {
    for (const auto& [key, item] : value.items()) collect_parameters(prefix.empty() ? key : prefix + "." + key, item, out);
  } else if (value.is_number()) {
    out[prefix] = value.get<double>();
  } else if (value.is_boolean()) {
    out[prefix] = value.get<bool>() ? 1.0 : 0.0;
  }
}

inline JobData load_job(storage::ResultsReader& reader, std::int64_t job_id, const std::string& db_path) {
  JobData data;
  std::optional<storage::JobRecord> job = reader.job(job_id);
  if (!job) throw ReportError(fmt::format("job {} is not in {}", job_id, db_path));
  data.job = std::move(*job);
  data.runs = reader.runs(job_id);
  data.metrics = reader.metrics(job_id);
  data.metric_names = reader.metric_names(job_id);
  std::set<std::string> names, text_names;
  for (const RunRecord& run : data.runs) {
    if (JobData::is_finished(run)) ++data.finished;
    if (run.parameters_json.empty()) continue;
    const nlohmann::json parsed = nlohmann::json::parse(run.parameters_json, nullptr, false);
    if (parsed.is_discarded()) continue;
    std::map<std::string, double>& values = data.parameters[run.run_index];
    collect_parameters("", parsed, values);
    for (const auto& [key, value] : values) names.insert(key);
    if (parsed.is_object()) {
      for (const auto& [key, value] : parsed.items()) {
        if (!value.is_string()) continue;
        data.text_parameters[run.run_index][key] = value.get<std::string>();
        text_names.insert(key);
      }
    }
  }
  data.parameter_names.assign(names.begin(), names.end());
  data.text_parameter_names.assign(text_names.begin(), text_names.end());
  return data;
}

// ---- The report ------------------------------------------------------------------------------

class ReportBuilder {
 public:
  ReportBuilder(storage::ResultsReader& reader, JobData& data, const std::string& db_path, const std::string& out_html,
                const ReportOptions& options)
      : reader_(reader), data_(data), db_path_(db_path), out_html_(out_html), options_(options) {}

  ReportFiles build();

 private:
  // Page structure: reports/report_page.h's ReportPage, the one page builder of every report.
  void begin_section(const std::string& id, const std::string& title) { page_.begin_section(id, title); }
  void end_section() { page_.end_section(); }
  void note(const std::string& text) { page_.note(text); }
  void add_table(const CsvTable& table, const std::vector<std::vector<std::string>>& html_rows,
                 const std::vector<std::string>& html_header, const std::vector<std::string>& column_classes,
                 const std::string& caption) {
    page_.table(table, html_rows, html_header, column_classes, caption);
  }
  void begin_figures(bool small = false) { page_.begin_figures(small); }
  void end_figures() { page_.end_figures(); }
  void figure(const PlotRequest& request, const std::string& caption) {
    page_.figure(request, caption);
  }

  // Sections.
  void side_by_side_section(const ComparisonDesign& design);
  void provenance_section();
  void single_run_section(std::int64_t run_index);
  void kpi_sections();
  void kpi_table(const std::string& id, const std::string& title, const std::vector<std::string>& metrics,
                 const std::string& explanation);
  void failure_section();
  void inputs_section();
  void distribution_section();
  void sensitivity_section();
  // One sensitivity section over the runs of `group` (all runs when null); `suffix` keeps its
  // section, table and figure ids apart from the other groups'.
  void sensitivity_of(const FlownLaw* group, const std::string& noun, const std::string& suffix);
  void levels_section();
  void worst_runs_section();
  void band_section();
  void batch_verdict();
  void single_verdict(std::int64_t run_index);
  // Per level and law: the true and constrained maxima beside the flown pitch and the settled
  // deficits (mean with its t interval over `runs`; one run: its values).
  void level_verdict_table(const std::vector<FlownLaw>& laws, bool intervals);
  // What the page compares and its noun: the runs per "each" value (reports/law_notes.h
  // compared_values) and "law" when those are the laws flown, else "value". Computed once per page.
  const std::pair<std::vector<FlownLaw>, std::string>& compared_groups() const { return compared_; }
  static std::pair<std::vector<FlownLaw>, std::string> compared_groups_of(const JobData& data);
  // For a job that flies several laws: the verdict names the better law on the KPIs that matter
  // first (settled deficit below the constrained maximum, time above the tension limit, failure
  // rate), with paired differences (runs paired by seed: the same design point) and their
  // intervals, and where the better law loses (a KPI, a level). Sets `verdict`'s headline and state
  // and appends its points; false (nothing set) for fewer than two laws with finished runs.
  // `noun` names what is compared: "law" when the groups are the laws flown, else "value" (of the
  // job's "each" keys).
  bool law_comparison_verdict(const std::vector<FlownLaw>& laws, page::Verdict& verdict, const std::string& noun = "law") const;
  int level_count() const;
  void runs_section();
  void campaign_section();
  void laws_section(const std::vector<std::int64_t>& only_runs);

  std::string replay_command(std::int64_t run_index) const;
  std::string parameter_lines(std::int64_t run_index) const;
  std::vector<std::string> varied_parameters() const;

  storage::ResultsReader& reader_;
  JobData& data_;
  const std::string& db_path_;
  const std::string& out_html_;
  const ReportOptions& options_;

  page::ReportPage page_{out_html_, options_.plot_threads};
  JobLimits limits_ = job_limits(data_.job.spec_text);
  std::pair<std::vector<FlownLaw>, std::string> compared_ = compared_groups_of(data_);
};

}  // namespace autogyro::reports::job_page
