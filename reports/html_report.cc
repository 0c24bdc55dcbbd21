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
#include "storage/output_files.h"
#include "storage/results_store.h"

#include "reports/job_page.h"

namespace autogyro::reports {

namespace fs = std::filesystem;

namespace job_page {

std::string ReportBuilder::replay_command(std::int64_t run_index) const {
  const std::string database = options_.replay_database.empty() ? db_path_ : options_.replay_database;
  return fmt::format("autogyro replay {} {} --db {} --out replay-{}-{}", data_.job.id, run_index, shell_quote(database),
                     data_.job.id, run_index);
}

// The sampled values of a run as HTML lines "key = value" (4 significant digits).
std::string ReportBuilder::parameter_lines(std::int64_t run_index) const {
  std::string lines;
  if (const auto texts = data_.text_parameters.find(run_index); texts != data_.text_parameters.end()) {
    for (const auto& [key, value] : texts->second) {
      if (!lines.empty()) lines += "<br>";
      lines += "<span class=\"kv\"><code>" + html_escape(key) + "</code> = \"" + html_escape(value) + "\"</span>";
    }
  }
  const auto found = data_.parameters.find(run_index);
  if (found == data_.parameters.end() || found->second.empty()) return lines;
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

// ---- Assembly ----------------------------------------------------------------------------------


ReportFiles ReportBuilder::build() {
  const storage::JobRecord& job = data_.job;
  const bool campaign = job.kind == JobKind::kCampaign;
  const bool single = !campaign && (job.run_count == 1 || data_.runs.size() == 1);
  // The run a single-run page shows: the one asked for, else the job's first.
  const std::int64_t shown_run = options_.run_index.value_or(data_.runs.empty() ? 0 : data_.runs.front().run_index);
  // The answer first (the verdict block), provenance and the spec last.
  if (single) single_verdict(shown_run);
  else if (!campaign) batch_verdict();
  if (!campaign && !single) {
    const ComparisonDesign design = find_comparison(data_.runs);
    if (!design.empty()) side_by_side_section(design);
  }
  if (campaign) {
    campaign_section();
  } else if (single) {
    single_run_section(shown_run);
    laws_section({shown_run});
  } else {
    kpi_sections();
    failure_section();
    levels_section();
    band_section();
    distribution_section();
    if (options_.run_index) single_run_section(*options_.run_index);
    laws_section({});
    sensitivity_section();
    inputs_section();
    worst_runs_section();
    runs_section();
  }
  provenance_section();
  std::map<RunStatus, std::int64_t> counts;
  for (const RunRecord& run : data_.runs) ++counts[run.status];
  std::string status = fmt::format("{} finished ({} done, {} failed)", data_.finished, counts[RunStatus::kDone],
                                   counts[RunStatus::kFailed]);
  if (const std::int64_t open = counts[RunStatus::kPending] + counts[RunStatus::kRunning]; open > 0) {
    status += fmt::format(", {} pending or running", open);
  }
  if (counts[RunStatus::kCancelled] > 0) status += fmt::format(", {} cancelled", counts[RunStatus::kCancelled]);
  if (!options_.flight_scenario.empty()) {
    const RunRecord* run = data_.runs.empty() ? nullptr : &data_.runs.front();
    return page_.write(fmt::format("Flight: {}", job.name),
                       fmt::format("one closed-loop flight of {} ({}); generated {}", options_.flight_scenario,
                                   run == nullptr ? std::string("not flown") : std::string(storage::to_string(run->status)),
                                   utc_time(storage::wall_clock_seconds())),
                       "Written by " + options_.generator + " from " + options_.flight_scenario +
                           ". Self-contained: no script, no external resource.");
  }
  return page_.write(fmt::format("Job {}: {}", job.id, job.name),
                     fmt::format("{} job, {} run{}: {}; generated {}", storage::to_string(job.kind), job.run_count,
                                 job.run_count == 1 ? "" : "s", status, utc_time(storage::wall_clock_seconds())),
                     "Written by " + options_.generator +
                         (options_.show_replay ? " from " + db_path_ : std::string(" from a temporary results file")) +
                         ". Self-contained: no script, no external resource.");
}

}  // namespace job_page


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
  return storage::page_table_path(out_html, table);
}

using job_page::JobData;
using job_page::ReportBuilder;
using job_page::load_job;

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
