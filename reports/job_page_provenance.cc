// The job page's provenance section: the job as stored, its spec and where it came from.
#include "reports/job_page.h"

namespace autogyro::reports::job_page {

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
  if (!options_.flight_scenario.empty()) {  // one flight of a scenario file (simulate --report): no job to speak of
    text_row("scenario.file", options_.flight_scenario);
    text_row("scenario.name", job.name);
    text_row("wind.seed", std::to_string(job.job_seed));
    number_row("flight.wall_time_s", wall_times.empty() ? kNaN : total_wall, "s");
  } else {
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
  }
  const auto provenance = page::flatten_json_fields(job.provenance_json);
  for (const auto& [key, value] : provenance) text_row("provenance." + key, value);
  if (provenance.empty()) text_row("provenance", "(none stored)");
  if (options_.flight_scenario.empty()) text_row("report.database", db_path_);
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

}  // namespace autogyro::reports::job_page
