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

namespace autogyro::reports {
namespace {

namespace fs = std::filesystem;
using storage::JobKind;
using storage::RunRecord;
using storage::RunStatus;
using storage::SeriesRecord;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kMaximumHtmlRunRows = 200;
constexpr std::size_t kMaximumPlotPoints = 4000;

const std::vector<double> kProbabilities = {0.05, 0.5, 0.95, 0.99};
constexpr const char* kProbabilityKeys[] = {"p5", "p50", "p95", "p99"};
constexpr const char* kProbabilityLabels[] = {"P5", "P50", "P95", "P99"};

// ---- Names, labels and units -----------------------------------------------------------------

struct Quantity {
  std::string_view name;
  std::string_view label;
  std::string_view unit;
};

constexpr Quantity kMainMetrics[] = {
    {"e_zmax_rms_m", "e_zmax RMS after loop closure", "m"},
    {"altitude_deficit_mean_m", "mean altitude deficit z_max - z", "m"},
    {"pitch_tracking_rms_deg", "pitch tracking RMS beta - beta_ref", "deg"},
    {"tension_max_n", "maximum tether tension", "N"},
    {"tension_p99_n", "P99 tether tension", "N"},
    {"time_above_tension_limit_s", "time above the tension limit", "s"},
    {"brake_saturation_fraction", "brake saturation fraction", ""},
    {"mu_min", "minimum advance ratio mu", ""},
    {"mu_max", "maximum advance ratio mu", ""},
    {"energy_harvested_j", "energy harvested by braking", "J"},
    {"solver_rhs_evaluations", "solver RHS evaluations", ""},
    {"solver_steps", "solver steps", ""},
};
constexpr std::string_view kScatterMetrics[] = {"e_zmax_rms_m", "altitude_deficit_mean_m", "tension_max_n",
                                                "pitch_tracking_rms_deg"};
constexpr std::string_view kLevelQuantities[] = {"e_zmax_end_m", "altitude_deficit_mean_m", "altitude_mean_m",
                                                 "pitch_mean_deg", "pitch_at_max_estimate_end_deg"};

bool is_main_metric(std::string_view name) {
  return std::any_of(std::begin(kMainMetrics), std::end(kMainMetrics), [&](const Quantity& q) { return q.name == name; });
}

bool is_flag_or_level(std::string_view name) {
  return name == "failed" || name.starts_with("failed_") || name.starts_with("level_");
}

std::string unit_from_name(std::string_view name) {
  static constexpr std::pair<std::string_view, std::string_view> kSuffixes[] = {
      {"_m_s", "m/s"}, {"_mps", "m/s"}, {"_rad_s", "rad/s"}, {"_nm", "N m"}, {"_deg", "deg"}, {"_rad", "rad"},
      {"_m", "m"},     {"_n", "N"},     {"_s", "s"},         {"_j", "J"},    {"_w", "W"},     {"_hz", "Hz"}};
  for (const auto& [suffix, unit] : kSuffixes) {
    if (name.ends_with(suffix)) return std::string(unit);
  }
  return "";
}

std::string metric_unit(std::string_view name) {
  for (const Quantity& q : kMainMetrics) {
    if (q.name == name) return std::string(q.unit);
  }
  return unit_from_name(name);
}

std::string metric_label(std::string_view name) {
  for (const Quantity& q : kMainMetrics) {
    if (q.name == name) return std::string(q.label);
  }
  return std::string(name);
}

std::string with_unit(const std::string& label, const std::string& unit) {
  return unit.empty() || unit == "1" ? label : label + " [" + unit + "]";
}

// ---- Text formatting -------------------------------------------------------------------------

using page::csv_field;
using page::csv_number;
using page::display;
using page::utc_time;

std::string shell_quote(const std::string& word) {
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

bool has_finite(const std::vector<double>& values) {
  return std::any_of(values.begin(), values.end(), [](double v) { return std::isfinite(v); });
}

double sample_time(const SeriesRecord& series, std::size_t k) { return series.t0_s + static_cast<double>(k) * series.dt_s; }

// The series as (t, y) points, at most kMaximumPlotPoints: longer series keep the minimum and the
// maximum of each of kMaximumPlotPoints / 2 buckets, so peaks (tension!) survive.
Trace trace_of(const SeriesRecord& series) {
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
double value_at(const SeriesRecord& series, double t) {
  if (series.samples.empty()) return kNaN;
  const double position = (t - series.t0_s) / series.dt_s;
  if (position < -1e-9 || position > static_cast<double>(series.samples.size() - 1) + 1e-9) return kNaN;
  const auto below = static_cast<std::size_t>(std::clamp(std::floor(position), 0.0, static_cast<double>(series.samples.size() - 1)));
  const std::size_t above = std::min(below + 1, series.samples.size() - 1);
  const double fraction = std::clamp(position - static_cast<double>(below), 0.0, 1.0);
  if (fraction == 0.0) return series.samples[below];
  return series.samples[below] + fraction * (series.samples[above] - series.samples[below]);
}

Datablock trace_block(const std::string& name, const Trace& trace) {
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

std::string plot_lines(const std::string& settings, const std::vector<Line>& lines) {
  std::string commands = page::plot_preamble() + settings + "plot ";
  for (std::size_t k = 0; k < lines.size(); ++k) {
    if (k) commands += ", \\\n     ";
    commands += "$" + lines[k].block + " using 1:2 " + lines[k].style + " title " + page::gnuplot_quote(lines[k].title);
  }
  return commands + "\n";
}

std::string axis_settings(const std::string& xlabel, const std::string& ylabel) {
  return "set xlabel " + page::gnuplot_quote(xlabel) + "\nset ylabel " + page::gnuplot_quote(ylabel) + "\n";
}

std::string line_style(std::size_t index, double width = 1.5) {
  return fmt::format("with lines lw {} lc rgb '{}'", width, page::colour(index));
}

// ---- The job as read from the database -------------------------------------------------------

struct JobData {
  storage::JobRecord job;
  std::vector<RunRecord> runs;
  storage::MetricTable metrics;
  std::map<std::int64_t, std::map<std::string, double>> parameters;  // numeric sampled values
  std::vector<std::string> parameter_names;                         // sorted
  std::vector<std::string> metric_names;                            // sorted
  std::int64_t finished = 0;

  const RunRecord* run(std::int64_t index) const {
    const auto found = std::lower_bound(runs.begin(), runs.end(), index,
                                        [](const RunRecord& r, std::int64_t i) { return r.run_index < i; });
    return found != runs.end() && found->run_index == index ? &*found : nullptr;
  }

  static bool is_finished(const RunRecord& run) { return run.status == RunStatus::kDone || run.status == RunStatus::kFailed; }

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

  bool has_metric(const std::string& name) const {
    return std::binary_search(metric_names.begin(), metric_names.end(), name);
  }
};

void collect_parameters(const std::string& prefix, const nlohmann::json& value, std::map<std::string, double>& out) {
  if (value.is_object()) {
    for (const auto& [key, item] : value.items()) collect_parameters(prefix.empty() ? key : prefix + "." + key, item, out);
  } else if (value.is_number()) {
    out[prefix] = value.get<double>();
  } else if (value.is_boolean()) {
    out[prefix] = value.get<bool>() ? 1.0 : 0.0;
  }
}

JobData load_job(storage::ResultsReader& reader, std::int64_t job_id, const std::string& db_path) {
  JobData data;
  std::optional<storage::JobRecord> job = reader.job(job_id);
  if (!job) throw ReportError(fmt::format("job {} is not in {}", job_id, db_path));
  data.job = std::move(*job);
  data.runs = reader.runs(job_id);
  data.metrics = reader.metrics(job_id);
  data.metric_names = reader.metric_names(job_id);
  std::set<std::string> names;
  for (const RunRecord& run : data.runs) {
    if (JobData::is_finished(run)) ++data.finished;
    if (run.parameters_json.empty()) continue;
    const nlohmann::json parsed = nlohmann::json::parse(run.parameters_json, nullptr, false);
    if (parsed.is_discarded()) continue;
    std::map<std::string, double>& values = data.parameters[run.run_index];
    collect_parameters("", parsed, values);
    for (const auto& [key, value] : values) names.insert(key);
  }
  data.parameter_names.assign(names.begin(), names.end());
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
  void levels_section();
  void worst_runs_section();
  void overlay_section();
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
};

std::string ReportBuilder::replay_command(std::int64_t run_index) const {
  const std::string database = options_.replay_database.empty() ? db_path_ : options_.replay_database;
  return fmt::format("autogyro replay {} {} --db {} --out replay-{}-{}", data_.job.id, run_index, shell_quote(database),
                     data_.job.id, run_index);
}

// The sampled values of a run as HTML lines "key = value" (4 significant digits).
std::string ReportBuilder::parameter_lines(std::int64_t run_index) const {
  const auto found = data_.parameters.find(run_index);
  if (found == data_.parameters.end() || found->second.empty()) return "";
  std::string lines;
  for (const auto& [key, value] : found->second) {
    if (!lines.empty()) lines += "<br>";
    lines += "<span class=\"kv\"><code>" + html_escape(key) + "</code> = " + html_escape(display(value)) + "</span>";
  }
  return lines;
}

std::vector<std::string> ReportBuilder::varied_parameters() const {
  std::vector<std::string> varied;
  for (const std::string& name : data_.parameter_names) {
    std::set<double> distinct;
    for (const auto& [run, values] : data_.parameters) {
      if (const auto found = values.find(name); found != values.end() && std::isfinite(found->second)) distinct.insert(found->second);
      if (distinct.size() > 1) break;
    }
    if (distinct.size() > 1) varied.push_back(name);
  }
  return varied;
}

// ---- Side by side: the columns of a paired ("each") job ------------------------------------------

std::string value_with_interval(double value, const Interval& interval) {
  return html_escape(display(value)) + "<span class=\"ci\">[" + html_escape(display(interval.lower)) + ", " +
         html_escape(display(interval.upper)) + "]</span>";
}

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

// ---- Provenance --------------------------------------------------------------------------------

void ReportBuilder::provenance_section() {
  const storage::JobRecord& job = data_.job;
  begin_section("provenance", "Provenance");
  std::map<RunStatus, std::int64_t> counts;
  std::vector<double> wall_times;
  double first_start = std::numeric_limits<double>::infinity(), last_finish = -std::numeric_limits<double>::infinity();
  for (const RunRecord& run : data_.runs) {
    ++counts[run.status];
    if (run.wall_time_s && std::isfinite(*run.wall_time_s)) wall_times.push_back(*run.wall_time_s);
    if (run.started_at) first_start = std::min(first_start, *run.started_at);
    if (run.finished_at) last_finish = std::max(last_finish, *run.finished_at);
  }
  double total_wall = 0.0;
  for (double w : wall_times) total_wall += w;
  const double elapsed = last_finish >= first_start ? last_finish - first_start : kNaN;

  CsvTable table{"provenance", {"field", "value"}, {}};
  std::vector<std::vector<std::string>> html;
  auto row = [&](const std::string& field, const std::string& csv_value, const std::string& shown) {
    table.rows.push_back({field, csv_value});
    html.push_back({"<code>" + html_escape(field) + "</code>", shown});
  };
  auto text_row = [&](const std::string& field, const std::string& value) { row(field, value, html_escape(value)); };
  auto number_row = [&](const std::string& field, double value, const std::string& unit) {
    row(field, csv_number(value), html_escape(display(value) + (unit.empty() || std::isnan(value) ? "" : " " + unit)));
  };
  text_row("job.id", std::to_string(job.id));
  text_row("job.name", job.name);
  text_row("job.kind", std::string(storage::to_string(job.kind)));
  text_row("job.status", std::string(storage::to_string(job.status)));
  text_row("job.spec_hash", job.spec_hash);
  text_row("job.seed", std::to_string(job.job_seed));
  text_row("job.run_count", std::to_string(job.run_count));
  row("job.created_at", csv_number(job.created_at), html_escape(utc_time(job.created_at)));
  for (RunStatus status : {RunStatus::kDone, RunStatus::kFailed, RunStatus::kPending, RunStatus::kRunning, RunStatus::kCancelled}) {
    text_row("runs." + std::string(storage::to_string(status)), std::to_string(counts[status]));
  }
  number_row("wall_time.total_s", wall_times.empty() ? kNaN : total_wall, "s");
  number_row("wall_time.per_run_mean_s", mean(wall_times), "s");
  number_row("wall_time.per_run_median_s", quantile(wall_times, 0.5), "s");
  number_row("wall_time.per_run_min_s", wall_times.empty() ? kNaN : *std::min_element(wall_times.begin(), wall_times.end()), "s");
  number_row("wall_time.per_run_max_s", wall_times.empty() ? kNaN : *std::max_element(wall_times.begin(), wall_times.end()), "s");
  number_row("wall_time.elapsed_s", elapsed, "s");
  const auto provenance = page::flatten_json_fields(job.provenance_json);
  for (const auto& [key, value] : provenance) text_row("provenance." + key, value);
  if (provenance.empty()) text_row("provenance", "(none stored)");
  text_row("report.database", db_path_);
  text_row("report.generated_at", utc_time(storage::wall_clock_seconds()));
  text_row("report.gnuplot", gnuplot_version());

  if (counts[RunStatus::kPending] + counts[RunStatus::kRunning] > 0) {
    page_.raw_html("<p class=\"warning\">This job is not finished: " + std::to_string(counts[RunStatus::kPending]) +
             " runs pending and " + std::to_string(counts[RunStatus::kRunning]) +
             " running. The statistics below cover the finished runs only.</p>\n");
  }
  add_table(table, html, {"field", "value"}, {"text", "text"},
            "The job as stored: identity, run counts, wall time (per-run compute time measured by the workers; "
            "elapsed is first start to last finish) and the provenance recorded at submission.");
  page_.raw_html("<h3>Spec</h3>\n<pre class=\"spec\">" + html_escape(job.spec_text) + "</pre>\n");
  end_section();
}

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
      const SeriesRecord* mean_wind = usable("mean_wind_mps");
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
        {{{"wind_mps", "wind speed"}, {"mean_wind_mps", "mean wind speed"}}, "wind speed", "m/s",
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
        {{{"u_1_nm", "u_1 (rotor 1)"}, {"u_2_nm", "u_2 (rotor 2)"}}, "braking torque", "N m",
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
        const std::string block = "s" + std::to_string(k);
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
  std::vector<std::vector<std::string>> html;
  for (const std::string& name : metrics) {
    const std::vector<double> values = data_.plain_values(name);
    const Summary s = summarize(values, kProbabilities, options_.confidence);
    const std::string unit = metric_unit(name);
    std::vector<std::string> row = {name,
                                    unit,
                                    std::to_string(s.n),
                                    std::to_string(data_.finished - static_cast<std::int64_t>(s.n)),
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
    table.rows.push_back(std::move(row));
    html.push_back(std::move(shown));
  }
  add_table(table, html, header, {"text"},
            fmt::format("{} over {} finished runs; {:g} % confidence intervals in brackets.", title, data_.finished,
                        100 * options_.confidence));
  end_section();
}

void ReportBuilder::kpi_sections() {
  std::vector<std::string> main, further;
  for (const Quantity& q : kMainMetrics) {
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
  CsvTable table{"failures", {"event", "count", "trials", "rate", "wilson_lower", "wilson_upper", "confidence"}, {}};
  std::vector<std::vector<std::string>> html;
  auto add = [&](const std::string& event, const std::string& meaning, std::int64_t count, std::int64_t trials) {
    const Interval interval = wilson_interval(count, trials, options_.confidence);
    const double rate = trials > 0 ? static_cast<double>(count) / static_cast<double>(trials) : kNaN;
    table.rows.push_back({event, std::to_string(count), std::to_string(trials), csv_number(rate), csv_number(interval.lower),
                          csv_number(interval.upper), csv_number(options_.confidence)});
    html.push_back({"<code>" + html_escape(event) + "</code>", html_escape(meaning), std::to_string(count),
                    std::to_string(trials), html_escape(display(rate)),
                    html_escape("[" + display(interval.lower) + ", " + display(interval.upper) + "]")});
  };
  std::int64_t failed = 0;
  for (const RunRecord& run : data_.runs) failed += run.status == RunStatus::kFailed;
  add("run_failed", "run status 'failed' (any reason)", failed, data_.finished);
  for (const std::string& name : data_.metric_names) {
    if (!name.starts_with("failed_")) continue;
    const auto values = data_.values(name);
    std::int64_t count = 0;
    for (const auto& [index, value] : values) count += value > 0.5;
    add(name, "flag " + name.substr(7) + " set", count, static_cast<std::int64_t>(values.size()));
  }
  if (data_.has_metric("time_above_tension_limit_s")) {
    const auto values = data_.values("time_above_tension_limit_s");
    std::int64_t count = 0;
    for (const auto& [index, value] : values) count += value > 0.0;
    add("tension_above_limit", "P(max tension > limit): time_above_tension_limit_s > 0", count,
        static_cast<std::int64_t>(values.size()));
  }
  add_table(table, html, {"event", "meaning", "runs", "of", "rate", fmt::format("Wilson {:g} % CI", 100 * options_.confidence)},
            {"text", "text"}, "Failure and constraint-violation rates with Wilson score intervals.");

  std::map<std::string, std::vector<std::int64_t>> reasons;
  for (const RunRecord& run : data_.runs) {
    if (run.status == RunStatus::kFailed) reasons[run.failure_reason.empty() ? "(no reason stored)" : run.failure_reason].push_back(run.run_index);
  }
  if (!reasons.empty()) {
    std::vector<std::pair<std::string, std::vector<std::int64_t>>> sorted(reasons.begin(), reasons.end());
    std::stable_sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.second.size() > b.second.size(); });
    CsvTable reason_table{"failure-reasons", {"reason", "count", "runs"}, {}};
    std::vector<std::vector<std::string>> rows;
    for (const auto& [reason, indices] : sorted) {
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
    add_table(reason_table, rows, {"reason", "runs", "run indices"}, {"text", "", "text"}, "Why runs failed.");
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
  for (const std::string name : {"tension_max_n", "altitude_deficit_mean_m"}) {
    const std::vector<double> values = data_.plain_values(name);
    const std::string axis = with_unit(metric_label(name), metric_unit(name));
    if (values.size() < 2) {
      note(fmt::format("{}: {} finite value(s); no distribution to draw.", name, values.size()));
      continue;
    }
    const Histogram bins = histogram(values, default_bin_count(values.size()));
    PlotRequest hist;
    Datablock block{"h", {}};
    double highest = 0;
    for (std::size_t k = 0; k < bins.counts.size(); ++k) {
      block.rows.push_back({bins.bin_center(k), static_cast<double>(bins.counts[k])});
      highest = std::max(highest, static_cast<double>(bins.counts[k]));
    }
    const double p50 = quantile(values, 0.5), p95 = quantile(values, 0.95);
    hist.data = {block, Datablock{"p50", {{p50, 0}, {p50, highest * 1.05}}}, Datablock{"p95", {{p95, 0}, {p95, highest * 1.05}}}};
    hist.commands = plot_lines(axis_settings(axis, "runs") + fmt::format("set boxwidth {} absolute\nset style fill solid 0.55 border "
                                                                         "lc rgb '#1f4e79'\nset yrange [0:{}]\n"
                                                                         "set key inside top right opaque box lc rgb '#bbbbbb'\n",
                                                                         bins.bin_width * 0.92, highest * 1.4 + 0.5),
                               {{"h", fmt::format("runs (n = {})", values.size()), "with boxes lc rgb '#1f77b4'"},
                                {"p50", "P50 = " + display(p50), "with lines dt 2 lw 2 lc rgb '#2ca02c'"},
                                {"p95", "P95 = " + display(p95), "with lines dt 2 lw 2 lc rgb '#d62728'"}});
    figure(std::move(hist), fmt::format("Histogram of {} ({}) over {} runs.", metric_label(name), name, values.size()));

    const std::vector<ExceedancePoint> curve = exceedance_curve(values);
    PlotRequest exceed;
    Datablock points{"e", {}};
    // Every point of the upper tail (the last kMaximumPlotPoints / 2), every k-th point below it.
    const std::size_t tail_from = curve.size() > kMaximumPlotPoints ? curve.size() - kMaximumPlotPoints / 2 : 0;
    const std::size_t stride = tail_from > 0 ? (tail_from + kMaximumPlotPoints / 2 - 1) / (kMaximumPlotPoints / 2) : 1;
    for (std::size_t k = 0; k < curve.size(); ++k) {
      if (k < tail_from && k % stride != 0) continue;
      points.rows.push_back({curve[k].value, curve[k].probability});
    }
    exceed.data = {points};
    const double floor_probability = 1.0 / static_cast<double>(values.size());
    exceed.commands = plot_lines(axis_settings(axis, "fraction of runs >= x") +
                                     fmt::format("set logscale y\nset yrange [{}:1.15]\nset format y '%g'\nset ytics ("
                                                 "1, 0.5, 0.2, 0.1, 0.05, 0.02, 0.01, 0.005, 0.002, 0.001, 0.0005, 0.0002, "
                                                 "0.0001, 0.00005, 0.00002, 0.00001)\n",
                                                 floor_probability * 0.7),
                                 {{"e", "empirical P(X >= x)", "with fsteps lw 1.8 lc rgb '#1f77b4'"},
                                  {"e", "", "with points pt 7 ps 0.55 lc rgb '#1f77b4'"}});
    figure(std::move(exceed), fmt::format("Exceedance curve of {} ({}), log scale: the fraction of runs at or above each value; "
                                          "the smallest fraction {} runs can show is 1/{} = {}.",
                                          metric_label(name), name, values.size(), values.size(), display(floor_probability)));
  }
  end_figures();
  end_section();
}

// ---- Batch: sensitivity ------------------------------------------------------------------------

void ReportBuilder::sensitivity_section() {
  begin_section("sensitivity", "Sensitivity to the sampled inputs");
  const std::vector<std::string> varied = varied_parameters();
  if (varied.empty()) {
    note("No sampled parameter varies across the runs, so there is nothing to correlate with (the runs differ by "
         "their wind seed only).");
    end_section();
    return;
  }
  std::vector<std::string> metrics;
  for (const Quantity& q : kMainMetrics) {
    if (data_.has_metric(std::string(q.name))) metrics.emplace_back(q.name);
  }
  auto pairs = [&](const std::string& parameter, const std::string& metric) {
    std::vector<double> x, y;
    std::vector<bool> failed;
    for (const RunRecord& run : data_.runs) {
      if (!JobData::is_finished(run)) continue;
      const auto p = data_.parameters.find(run.run_index);
      if (p == data_.parameters.end()) continue;
      const auto value = p->second.find(parameter);
      const auto m = data_.metric(run.run_index, metric);
      if (value == p->second.end() || !std::isfinite(value->second) || !m) continue;
      x.push_back(value->second);
      y.push_back(*m);
      failed.push_back(run.status == RunStatus::kFailed);
    }
    return std::make_tuple(x, y, failed);
  };

  CsvTable table{"sensitivity", {"parameter", "metric", "n", "spearman_rho", "p_value"}, {}};
  std::vector<std::vector<std::string>> html;
  std::map<std::pair<std::string, std::string>, RankCorrelation> correlations;
  for (const std::string& parameter : varied) {
    std::vector<std::string> row = {"<code>" + html_escape(parameter) + "</code>"};
    for (const std::string& metric : metrics) {
      const auto [x, y, failed] = pairs(parameter, metric);
      const RankCorrelation r = spearman(x, y);
      correlations[{parameter, metric}] = r;
      table.rows.push_back({parameter, metric, std::to_string(r.n), csv_number(r.rho), csv_number(r.p_value)});
      std::string cell = html_escape(display(r.rho));
      if (std::isfinite(r.rho)) {
        const double alpha = std::min(0.85, std::fabs(r.rho)) * 0.6;
        const char* colour = r.rho >= 0 ? "31,119,180" : "214,39,40";
        cell = fmt::format("<span class=\"rho\" style=\"background: rgba({},{:.2f})\">{}</span>", colour, alpha, cell);
        if (std::isfinite(r.p_value) && r.p_value < 0.05) cell += "<span class=\"ci\">p = " + html_escape(display(r.p_value)) + "</span>";
      }
      row.push_back(cell);
    }
    html.push_back(std::move(row));
  }
  std::vector<std::string> header = {"parameter"};
  for (const std::string& metric : metrics) header.push_back("<code>" + html_escape(metric) + "</code>");
  add_table(table, html, header, {"text"},
            "Spearman rank correlation of each KPI with each sampled parameter that varies (p < 0.05 shown under rho; "
            "p from the t approximation). Blue: the KPI grows with the parameter; red: it falls.");

  // Scatter plots, strongest |rho| first when there are too many.
  struct Scatter {
    std::string parameter, metric;
    RankCorrelation r;
  };
  std::vector<Scatter> scatters;
  for (const std::string_view metric_view : kScatterMetrics) {
    const std::string metric(metric_view);
    if (!data_.has_metric(metric)) continue;
    for (const std::string& parameter : varied) scatters.push_back({parameter, metric, correlations[{parameter, metric}]});
  }
  if (static_cast<int>(scatters.size()) > kMaximumScatterPlots) {
    std::stable_sort(scatters.begin(), scatters.end(), [](const Scatter& a, const Scatter& b) {
      const double ra = std::isfinite(a.r.rho) ? std::fabs(a.r.rho) : -1, rb = std::isfinite(b.r.rho) ? std::fabs(b.r.rho) : -1;
      return ra > rb;
    });
    note(fmt::format("{} scatter plots would be drawn; the {} with the strongest |rho| are shown.", scatters.size(),
                     kMaximumScatterPlots));
    scatters.resize(kMaximumScatterPlots);
  }
  begin_figures(true);
  for (const Scatter& s : scatters) {
    const auto [x, y, failed] = pairs(s.parameter, s.metric);
    if (x.empty()) continue;
    Datablock done{"done", {}}, bad{"bad", {}};
    // At most kMaximumPlotPoints points per plot (every k-th run, every failed run).
    const std::size_t stride = (x.size() + kMaximumPlotPoints - 1) / kMaximumPlotPoints;
    std::size_t shown = 0;
    for (std::size_t k = 0; k < x.size(); ++k) {
      if (!failed[k] && k % stride != 0) continue;
      (failed[k] ? bad : done).rows.push_back({x[k], y[k]});
      ++shown;
    }
    PlotRequest plot;
    plot.width_px = 460;
    plot.height_px = 320;
    std::vector<Line> lines;
    if (!done.rows.empty()) {
      plot.data.push_back(done);
      lines.push_back({"done", "done", "with points pt 7 ps 0.7 lc rgb '#1f77b4'"});
    }
    if (!bad.rows.empty()) {
      plot.data.push_back(bad);
      lines.push_back({"bad", "failed", "with points pt 2 ps 1.0 lw 1.5 lc rgb '#d62728'"});
    }
    plot.commands = plot_lines(axis_settings(s.parameter, with_unit(metric_label(s.metric), metric_unit(s.metric))) +
                                   "set xtics rotate by -30\n",
                               lines);
    std::string caption = fmt::format("{} against {}: Spearman rho = {}", s.metric, s.parameter, display(s.r.rho));
    if (std::isfinite(s.r.p_value)) caption += fmt::format(" (p = {})", display(s.r.p_value));
    caption += fmt::format(", n = {}.", s.r.n);
    if (shown < x.size()) caption += fmt::format(" One run in {} and every failed run drawn ({} points).", stride, shown);
    figure(std::move(plot), caption);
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
      const std::vector<double> values = data_.plain_values(prefix + q);
      std::vector<double> sorted = values;
      std::sort(sorted.begin(), sorted.end());
      const std::string unit = unit_from_name(q);
      const double max = sorted.empty() ? kNaN : sorted.back();
      table.rows.push_back({std::to_string(level), csv_number(wind), q, unit, std::to_string(values.size()),
                            csv_number(mean(values)), csv_number(standard_deviation(values)),
                            csv_number(quantile_sorted(sorted, 0.05)), csv_number(quantile_sorted(sorted, 0.5)),
                            csv_number(quantile_sorted(sorted, 0.95)), csv_number(max)});
      html.push_back({first ? std::to_string(level) : "", first ? html_escape(display(wind)) : "",
                      "<code>" + html_escape(q) + "</code>", html_escape(unit), std::to_string(values.size()),
                      html_escape(display(mean(values))), html_escape(display(standard_deviation(values))),
                      html_escape(display(quantile_sorted(sorted, 0.05))), html_escape(display(quantile_sorted(sorted, 0.5))),
                      html_escape(display(quantile_sorted(sorted, 0.95))), html_escape(display(max))});
      first = false;
    }
  }
  add_table(table, html, {"level", "mean wind [m/s]", "quantity", "unit", "n", "mean", "sd", "P5", "P50", "P95", "max"},
            {"", "", "text", "text"},
            "Per-level metrics over the runs (e_zmax at the level's end; averages over the settled part of each level).");
  end_section();
}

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

void ReportBuilder::overlay_section() {
  begin_section("overlays", "Worst and median runs over time");
  struct Chosen {
    std::int64_t run;
    std::string role;   // for the text
    std::string label;  // short, for the legend
  };
  std::vector<Chosen> chosen;
  auto choose = [&](std::int64_t run, const std::string& role, const std::string& label) {
    for (Chosen& c : chosen) {
      if (c.run == run) {
        c.role += ", " + role;
        c.label += ", " + label;
        return;
      }
    }
    chosen.push_back({run, role, label});
  };
  if (const auto w = worst(data_, "altitude_deficit_mean_m", 1); !w.empty()) choose(w[0].first, "worst altitude deficit", "worst deficit");
  if (const auto w = worst(data_, "tension_max_n", 1); !w.empty()) choose(w[0].first, "highest tension", "max tension");
  {
    const std::string median_metric = data_.has_metric("altitude_deficit_mean_m") ? "altitude_deficit_mean_m" : "tension_max_n";
    auto values = data_.values(median_metric);
    std::stable_sort(values.begin(), values.end(), [](const auto& a, const auto& b) { return a.second < b.second; });
    if (!values.empty()) choose(values[(values.size() - 1) / 2].first, "median " + median_metric, "median");
  }
  if (chosen.empty()) {
    note("No run has the metrics to choose worst and median runs by.");
    end_section();
    return;
  }
  struct Overlay {
    std::string channel, ylabel, caption;
  };
  const Overlay overlays[] = {
      {"z_m", "altitude z [m]", "Altitude of the worst and median runs."},
      {"tension_n", "tether tension [N]", "Tether tension of the worst and median runs."},
      {"wind_mps", "wind speed [m/s]", "Wind at the vehicle in the worst and median runs."},
  };
  std::string legend;
  for (const Chosen& c : chosen) legend += fmt::format("{}run {}: {}", legend.empty() ? "" : "; ", c.run, c.role);
  page_.raw_html("<p>Runs shown: " + html_escape(legend) + ".</p>\n");
  begin_figures();
  for (const Overlay& overlay : overlays) {
    PlotRequest plot;
    std::vector<Line> lines;
    std::vector<std::int64_t> without;
    for (std::size_t k = 0; k < chosen.size(); ++k) {
      const std::optional<SeriesRecord> series = reader_.series(data_.job.id, chosen[k].run, overlay.channel);
      if (!series || !has_finite(series->samples)) {
        without.push_back(chosen[k].run);
        continue;
      }
      const std::string block = "r" + std::to_string(k);
      plot.data.push_back(trace_block(block, trace_of(*series)));
      lines.push_back({block, fmt::format("run {} ({})", chosen[k].run, chosen[k].label), line_style(k, 1.3)});
    }
    if (lines.empty()) {
      note(overlay.caption + " Not drawn: no stored " + overlay.channel + " series for these runs.");
      continue;
    }
    plot.commands = plot_lines(axis_settings("time [s]", overlay.ylabel), lines);
    std::string caption = overlay.caption;
    for (std::int64_t run : without) caption += fmt::format(" (run {} has no stored {}.)", run, overlay.channel);
    figure(std::move(plot), caption);
  }
  end_figures();
  end_section();
}

// ---- Runs, campaign ----------------------------------------------------------------------------

void ReportBuilder::runs_section() {
  begin_section("runs", "All runs");
  CsvTable table{"runs", {"run_index", "seed", "status", "attempts", "wall_time_s", "failure_reason", "parameters_json"}, {}};
  for (const std::string& name : data_.parameter_names) table.columns.push_back("parameter:" + name);
  for (const std::string& name : data_.metric_names) table.columns.push_back(name);
  std::vector<std::vector<std::string>> html;
  for (const RunRecord& run : data_.runs) {
    std::vector<std::string> row = {std::to_string(run.run_index), std::to_string(run.seed), std::string(storage::to_string(run.status)),
                                    std::to_string(run.attempts), run.wall_time_s ? csv_number(*run.wall_time_s) : "",
                                    run.failure_reason, run.parameters_json};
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
                      html_escape(std::string(storage::to_string(run.status))), std::to_string(run.attempts),
                      html_escape(run.wall_time_s ? display(*run.wall_time_s) : display(kNaN)), html_escape(run.failure_reason),
                      parameter_lines(run.run_index)});
    }
  }
  if (data_.runs.size() > kMaximumHtmlRunRows) {
    note(fmt::format("The first {} of {} runs are listed; the CSV has them all, with every parameter and metric.",
                     kMaximumHtmlRunRows, data_.runs.size()));
  }
  add_table(table, html, {"run", "seed", "status", "attempts", "wall time [s]", "failure reason", "sampled parameters"},
            {"", "", "text", "", "", "text", "text params"}, "Every run of the job (the CSV adds every parameter and metric).");
  end_section();
}

void ReportBuilder::campaign_section() {
  begin_section("campaign", "Campaign");
  page_.raw_html("<p class=\"warning\">This is a tuning campaign: its page (evaluations, best gains against the reference, "
           "validation) is written by <code>autogyro report</code> (reports/campaign_report.h); this page shows its provenance only.</p>\n");
  end_section();
}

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
      std::vector<double> values;
      for (std::int64_t run : law.runs) {
        if (const RunRecord* record = data_.run(run); record && JobData::is_finished(*record)) {
          if (const auto value = data_.metric(run, name)) values.push_back(*value);
        }
      }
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

// ---- Assembly ----------------------------------------------------------------------------------


ReportFiles ReportBuilder::build() {
  const storage::JobRecord& job = data_.job;
  const bool campaign = job.kind == JobKind::kCampaign;
  const bool single = !campaign && (job.run_count == 1 || data_.runs.size() == 1);
  if (!campaign && !single) {
    const ComparisonDesign design = find_comparison(data_.runs);
    if (!design.empty()) side_by_side_section(design);
  }
  // The run a single-run page shows: the one asked for, else the job's first.
  const std::int64_t shown_run = options_.run_index.value_or(data_.runs.empty() ? 0 : data_.runs.front().run_index);
  if (!campaign) laws_section(single ? std::vector<std::int64_t>{shown_run} : std::vector<std::int64_t>{});
  provenance_section();
  if (campaign) {
    campaign_section();
  } else if (single) {
    single_run_section(shown_run);
  } else {
    if (options_.run_index) single_run_section(*options_.run_index);
    kpi_sections();
    failure_section();
    inputs_section();
    distribution_section();
    sensitivity_section();
    levels_section();
    worst_runs_section();
    overlay_section();
    runs_section();
  }
  return page_.write(fmt::format("Job {}: {}", job.id, job.name),
                     fmt::format("{} job, {} run{}, {} finished; spec {}; generated {}", storage::to_string(job.kind),
                                 job.run_count, job.run_count == 1 ? "" : "s", data_.finished,
                                 job.spec_hash.substr(0, std::min<std::size_t>(job.spec_hash.size(), 16)),
                                 utc_time(storage::wall_clock_seconds())),
                     "Written by autogyro report from " + db_path_ + ". Self-contained: no script, no external resource.");
}

}  // namespace

std::string html_escape(std::string_view text) {
  std::string escaped;
  escaped.reserve(text.size() + text.size() / 8);
  for (char c : text) {
    switch (c) {
      case '&': escaped += "&amp;"; break;
      case '<': escaped += "&lt;"; break;
      case '>': escaped += "&gt;"; break;
      case '"': escaped += "&quot;"; break;
      case '\'': escaped += "&#39;"; break;
      default: escaped += c;
    }
  }
  return escaped;
}

std::string csv_path_for(const std::string& out_html, const std::string& table) {
  const fs::path path(out_html);
  return (path.parent_path() / path.stem()).string() + "-" + table + ".csv";
}

ReportFiles write_job_report(const std::string& db_path, std::int64_t job_id, const std::string& out_html,
                             const ReportOptions& options) {
  if (!(options.confidence > 0.0 && options.confidence < 1.0)) {
    throw std::invalid_argument(fmt::format("report confidence {} is outside (0, 1)", options.confidence));
  }
  if (options.worst_run_count < 1) {
    throw std::invalid_argument(fmt::format("report worst_run_count {} must be >= 1", options.worst_run_count));
  }
  if (out_html.empty()) throw ReportError("no output file given for the report");
  if (!fs::exists(db_path)) throw ReportError("no database at '" + db_path + "'");
  storage::ResultsReader reader(db_path);
  JobData data = load_job(reader, job_id, db_path);
  if (options.run_index && data.run(*options.run_index) == nullptr) {
    throw ReportError(fmt::format("run {} is not in job {} (runs 0..{})", *options.run_index, job_id, data.job.run_count - 1));
  }
  const fs::path parent = fs::path(out_html).parent_path();
  if (!parent.empty()) {
    std::error_code error;
    fs::create_directories(parent, error);
    if (error) throw ReportError("cannot create the directory " + parent.string() + ": " + error.message());
  }
  ReportBuilder builder(reader, data, db_path, out_html, options);
  return builder.build();
}

}  // namespace autogyro::reports
