#include "jobs/export_command.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <set>
#include <stdexcept>
#include <vector>

#include "batch/worker_support.h"
#include "jobs/campaign_spec.h"
#include "jobs/cli_checks.h"
#include "reports/csv.h"
#include "storage/output_files.h"
#include "storage/results_store.h"

namespace autogyro::jobs {
namespace {

using reports::csv_field;
using reports::csv_number;
using reports::csv_row;

// The jobs a file holds, for messages: "1 'seed' (batch), 2 'tune' (campaign)", the first ten.
std::string known_jobs(const std::vector<storage::JobSummary>& jobs) {
  if (jobs.empty()) return "it holds no jobs";
  std::string list;
  const std::size_t shown = std::min<std::size_t>(jobs.size(), 10);
  for (std::size_t k = 0; k < shown; ++k) {
    list += fmt::format("{}{} '{}' ({})", k > 0 ? ", " : "", jobs[k].job.id, jobs[k].job.name, storage::to_string(jobs[k].job.kind));
  }
  if (shown < jobs.size()) list += fmt::format(", ... ({} jobs, ids {}..{})", jobs.size(), jobs.front().job.id, jobs.back().job.id);
  return fmt::format("it holds job{} {}", jobs.size() == 1 ? "" : "s", list);
}

// The job's summary, or std::invalid_argument naming the job, the database and the jobs it holds.
storage::JobSummary require_job(storage::ResultsReader& reader, std::int64_t job_id, const std::string& database_path) {
  if (std::optional<storage::JobSummary> summary = reader.job_summary(job_id)) return *summary;
  throw std::invalid_argument(fmt::format("no job {} in '{}' ({})", job_id, database_path, known_jobs(reader.job_summaries())));
}

// A JSON object parsed from a stored column ("" and anything not an object: {}).
nlohmann::json json_object(const std::string& text) {
  if (text.empty()) return nlohmann::json::object();
  nlohmann::json value = nlohmann::json::parse(text, nullptr, false);
  return value.is_object() ? value : nlohmann::json::object();
}

nlohmann::json json_number(std::optional<double> value) {
  return value && std::isfinite(*value) ? nlohmann::json(*value) : nlohmann::json();
}

nlohmann::json json_number(double value) { return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(); }

// A JSON scalar as a CSV cell: numbers in shortest round-trip form, strings as they are.
std::string csv_cell(const nlohmann::json& value) {
  if (value.is_number()) return csv_number(value.get<double>());
  if (value.is_string()) return value.get<std::string>();
  if (value.is_null()) return "";
  return value.dump();
}

// "in" for the seeds the optimiser saw (training seed sets), "out" for the fresh validation seeds.
std::string sample_of(const std::string& seed_set) { return seed_set.rfind("validation", 0) == 0 ? "out" : "in"; }

// ---- batch and simulation jobs: runs -------------------------------------------------------------

struct RunTable {
  std::vector<storage::RunRecord> runs;
  std::vector<nlohmann::json> parameters;  // per run
  std::set<std::string> parameter_names;
  storage::MetricTable metrics;
  std::vector<std::string> metric_names;
};

RunTable read_runs(storage::ResultsReader& reader, std::int64_t job_id) {
  RunTable table;
  table.runs = reader.runs(job_id);
  table.metrics = reader.metrics(job_id);
  table.metric_names = reader.metric_names(job_id);
  for (const storage::RunRecord& run : table.runs) {
    nlohmann::json values = json_object(run.parameters_json);
    for (const auto& item : values.items()) table.parameter_names.insert(item.key());
    table.parameters.push_back(std::move(values));
  }
  return table;
}

void write_runs_csv(const RunTable& table, std::ostream& csv) {
  csv << "run_index,seed,status,failure_reason";
  for (const std::string& name : table.parameter_names) csv << "," << csv_field(name);
  for (const std::string& name : table.metric_names) csv << "," << csv_field(name);
  csv << "\n";
  for (std::size_t k = 0; k < table.runs.size(); ++k) {
    const storage::RunRecord& run = table.runs[k];
    csv << run.run_index << "," << run.seed << "," << storage::to_string(run.status) << "," << csv_field(run.failure_reason);
    for (const std::string& name : table.parameter_names) {
      csv << ",";
      const auto found = table.parameters[k].find(name);
      if (found != table.parameters[k].end()) csv << (found->is_number() ? csv_cell(*found) : csv_field(csv_cell(*found)));
    }
    const auto run_metrics = table.metrics.find(run.run_index);
    for (const std::string& name : table.metric_names) {
      csv << ",";
      if (run_metrics == table.metrics.end()) continue;
      const auto value = run_metrics->second.find(name);
      if (value != run_metrics->second.end() && value->second) csv << csv_number(*value->second);
    }
    csv << "\n";
  }
}

nlohmann::json runs_json(const RunTable& table) {
  nlohmann::json runs = nlohmann::json::array();
  for (std::size_t k = 0; k < table.runs.size(); ++k) {
    const storage::RunRecord& run = table.runs[k];
    nlohmann::json metrics = nlohmann::json::object();
    if (const auto found = table.metrics.find(run.run_index); found != table.metrics.end()) {
      for (const auto& [name, value] : found->second) metrics[name] = json_number(value);
    }
    runs.push_back({{"run_index", run.run_index},
                    {"seed", run.seed},
                    {"status", storage::to_string(run.status)},
                    {"failure_reason", run.failure_reason.empty() ? nlohmann::json() : nlohmann::json(run.failure_reason)},
                    {"attempts", run.attempts},
                    {"wall_time_s", json_number(run.wall_time_s)},
                    {"parameters", table.parameters[k]},
                    {"metrics", metrics},
                    {"solver", json_object(run.solver_json)}});
  }
  return runs;
}

// ---- tuning campaigns: evaluations ---------------------------------------------------------------

struct EvaluationTable {
  std::vector<storage::CampaignEvaluationRecord> evaluations;
  // The limits the optimiser and the campaign's page applied: in the training stages the limit
  // less its in-sample margin, in validation the limit itself (from the stored spec; when it
  // cannot be read, the stored limit).
  std::vector<std::vector<double>> applied_limits;  // per evaluation, per stored constraint
  std::vector<nlohmann::json> gains;        // per evaluation
  std::vector<std::string> gain_names;      // first seen order
  std::vector<std::string> constraint_names;  // first seen order (the spec's)
};

EvaluationTable read_evaluations(storage::ResultsReader& reader, std::int64_t job_id, bool with_runs) {
  EvaluationTable table;
  table.evaluations = reader.campaign_evaluations(job_id, with_runs);
  const std::optional<CampaignSpec> spec = stored_campaign_spec(reader, job_id);  // none: the stored limits
  for (const storage::CampaignEvaluationRecord& evaluation : table.evaluations) {
    table.applied_limits.push_back(applied_constraint_limits(spec ? &*spec : nullptr, evaluation));
  }
  auto remember = [](std::vector<std::string>& names, const std::string& name) {
    if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
  };
  for (const storage::CampaignEvaluationRecord& evaluation : table.evaluations) {
    nlohmann::json gains = json_object(evaluation.gains_json);
    for (const auto& item : gains.items()) remember(table.gain_names, item.key());
    table.gains.push_back(std::move(gains));
    for (const storage::CampaignConstraintValue& constraint : evaluation.constraints) remember(table.constraint_names, constraint.name);
  }
  return table;
}

void write_evaluations_csv(const EvaluationTable& table, std::ostream& csv) {
  std::vector<std::string> header = {"evaluation_index", "stage", "sample", "seed_set", "seed_count"};
  for (const std::string& name : table.gain_names) header.push_back(name);
  header.insert(header.end(), {"objective", "feasible", "status", "failure_count", "message", "wall_time_s"});
  for (const std::string& name : table.constraint_names) {
    header.push_back(name);
    header.push_back(name + " limit");
    header.push_back(name + " applied limit");
    header.push_back(name + " met");
  }
  csv << csv_row(header);
  for (std::size_t k = 0; k < table.evaluations.size(); ++k) {
    const storage::CampaignEvaluationRecord& e = table.evaluations[k];
    std::vector<std::string> cells = {fmt::format("{}", e.evaluation_index), fmt::format("{}", e.stage), sample_of(e.seed_set),
                                      e.seed_set, fmt::format("{}", e.seed_count)};
    for (const std::string& name : table.gain_names) {
      const auto found = table.gains[k].find(name);
      cells.push_back(found == table.gains[k].end() ? "" : csv_cell(*found));
    }
    cells.insert(cells.end(), {csv_number(e.objective), e.feasible ? "1" : "0", e.status, fmt::format("{}", e.failure_count),
                               e.message, csv_number(e.wall_time_s)});
    for (const std::string& name : table.constraint_names) {
      const auto found = std::find_if(e.constraints.begin(), e.constraints.end(),
                                      [&](const storage::CampaignConstraintValue& c) { return c.name == name; });
      if (found == e.constraints.end()) {
        cells.insert(cells.end(), {"", "", "", ""});
        continue;
      }
      const double applied = table.applied_limits[k][static_cast<std::size_t>(found - e.constraints.begin())];
      cells.push_back(csv_number(found->value));
      cells.push_back(csv_number(found->limit));
      cells.push_back(csv_number(applied));
      cells.push_back(std::isfinite(found->value) && found->value <= applied ? "1" : "0");
    }
    csv << csv_row(cells);
  }
}

nlohmann::json evaluations_json(const EvaluationTable& table) {
  nlohmann::json evaluations = nlohmann::json::array();
  for (std::size_t k = 0; k < table.evaluations.size(); ++k) {
    const storage::CampaignEvaluationRecord& e = table.evaluations[k];
    nlohmann::json constraints = nlohmann::json::array();
    for (std::size_t c = 0; c < e.constraints.size(); ++c) {
      const storage::CampaignConstraintValue& constraint = e.constraints[c];
      const double applied = table.applied_limits[k][c];
      constraints.push_back({{"name", constraint.name}, {"value", json_number(constraint.value)}, {"limit", json_number(constraint.limit)},
                             {"applied_limit", json_number(applied)},
                             {"met", std::isfinite(constraint.value) && constraint.value <= applied}});
    }
    nlohmann::json runs = nlohmann::json::array();
    for (const storage::CampaignRunRecord& run : e.runs) {
      runs.push_back({{"seed_index", run.seed_index},
                      {"seed", run.seed},
                      {"status", run.failed ? "failed" : "done"},
                      {"failure_reason", run.failure_reason.empty() ? nlohmann::json() : nlohmann::json(run.failure_reason)},
                      {"wall_time_s", json_number(run.wall_time_s)},
                      {"metrics", json_object(run.metrics_json)}});
    }
    evaluations.push_back({{"evaluation_index", e.evaluation_index},
                           {"stage", e.stage},
                           {"sample", sample_of(e.seed_set)},
                           {"seed_set", e.seed_set},
                           {"seed_count", e.seed_count},
                           {"gains", table.gains[k]},
                           {"objective", json_number(e.objective)},
                           {"feasible", e.feasible},
                           {"status", e.status},
                           {"failure_count", e.failure_count},
                           {"message", e.message.empty() ? nlohmann::json() : nlohmann::json(e.message)},
                           {"wall_time_s", json_number(e.wall_time_s)},
                           {"constraints", constraints},
                           {"runs", runs}});
  }
  return evaluations;
}

// ---- series --------------------------------------------------------------------------------------

// Refuses a --run or --channel the job does not have, naming what it has.
void check_series_request(storage::ResultsReader& reader, const ExportArguments& arguments, const RunTable& table) {
  const std::string job = fmt::format("job {}", arguments.job);
  if (arguments.run >= 0) {
    const bool exists = std::any_of(table.runs.begin(), table.runs.end(),
                                    [&](const storage::RunRecord& run) { return run.run_index == arguments.run; });
    if (!exists) {
      throw std::invalid_argument(table.runs.empty() ? fmt::format("--run {}: {} has no runs", arguments.run, job)
                                                     : fmt::format("--run {}: {} has runs {}..{}", arguments.run, job,
                                                                   table.runs.front().run_index, table.runs.back().run_index));
    }
  }
  if (arguments.channels.empty()) return;
  std::set<std::string> stored;
  for (const storage::RunRecord& run : table.runs) {
    if (arguments.run >= 0 && run.run_index != arguments.run) continue;
    for (const std::string& channel : reader.series_channels(arguments.job, run.run_index)) stored.insert(channel);
  }
  for (const std::string& channel : arguments.channels) {
    if (stored.count(channel) != 0) continue;
    std::string list;
    for (const std::string& name : stored) list += (list.empty() ? "" : ", ") + name;
    throw std::invalid_argument(stored.empty() ? fmt::format("--channel {}: {} has no stored series", channel, job)
                                               : fmt::format("--channel {}: no such series in {}; it has: {}", channel, job, list));
  }
}

std::int64_t write_series_csv(storage::ResultsReader& reader, const ExportArguments& arguments, std::ostream& csv) {
  csv << "job,run,series,unit,time_s,value\n";
  std::int64_t rows = 0;
  const std::optional<std::int64_t> run = arguments.run >= 0 ? std::optional<std::int64_t>(arguments.run) : std::nullopt;
  const std::set<std::string> wanted(arguments.channels.begin(), arguments.channels.end());
  reader.for_each_series(arguments.job, run, [&](std::int64_t run_index, const storage::SeriesRecord& series) {
    if (!wanted.empty() && wanted.count(series.channel) == 0) return;
    const std::string prefix = fmt::format("{},{},{},{},", arguments.job, run_index, csv_field(series.channel), csv_field(series.unit));
    for (std::size_t k = 0; k < series.samples.size(); ++k) {
      csv << prefix << csv_number(series.t0_s + static_cast<double>(k) * series.dt_s) << "," << csv_number(series.samples[k]) << "\n";
    }
    rows += static_cast<std::int64_t>(series.samples.size());
  });
  return rows;
}

nlohmann::json job_json(storage::ResultsReader& reader, const storage::JobSummary& summary) {
  const std::optional<storage::JobRecord> job = reader.job(summary.job.id);
  return {{"id", summary.job.id},
          {"name", summary.job.name},
          {"kind", storage::to_string(summary.job.kind)},
          {"status", storage::to_string(summary.job.status)},
          {"run_count", summary.job.run_count},
          {"runs_by_status",
           {{"pending", summary.pending}, {"running", summary.running}, {"done", summary.done}, {"failed", summary.failed},
            {"cancelled", summary.cancelled}}},
          {"job_seed", summary.job.job_seed},
          {"spec_sha256", summary.job.spec_hash},
          {"created_at", summary.job.created_at},
          {"spec_text", job ? job->spec_text : std::string()},
          {"provenance", job ? json_object(job->provenance_json) : nlohmann::json::object()}};
}

}  // namespace

void add_export_options(CLI::App& command, ExportArguments& arguments) {
  command.add_option("job", arguments.job, "Job id (see autogyro status)")->check(whole_number_check("a job id", 1))->required();
  command.add_option("--csv", arguments.csv_path, "CSV file to write: one row per run (a campaign: one row per evaluation)");
  command.add_option("--series", arguments.series_path, "CSV file of the stored series, long format: job,run,series,unit,time_s,value");
  command.add_option("--json", arguments.json_path, "JSON file: the job with its runs (parameters, metrics, status) or evaluations");
  command.add_option("--run", arguments.run, "With --series: only this run index")->check(whole_number_check("a run index", 0));
  command.add_option("--channel", arguments.channels, "With --series: only this series (repeatable), e.g. z_m");
  command.add_option("--db", arguments.database_path, "Results database (SQLite)")->capture_default_str();
}

int run_export(const ExportArguments& arguments, std::ostream& out, std::ostream&) {
  if (arguments.csv_path.empty() && arguments.series_path.empty() && arguments.json_path.empty()) {
    throw std::invalid_argument("nothing to write: give --csv FILE, --series FILE or --json FILE (or several)");
  }
  if (arguments.series_path.empty() && (arguments.run >= 0 || !arguments.channels.empty())) {
    throw std::invalid_argument(fmt::format("{} selects series: give --series FILE as well", arguments.run >= 0 ? "--run" : "--channel"));
  }
  batch::detail::require_existing_database(arguments.database_path);
  storage::OutputPlan plan;  // checked before any file is written (storage/output_files.h)
  plan.database("--db", arguments.database_path);
  for (const auto& [option, path] : {std::pair{"--csv", arguments.csv_path}, std::pair{"--series", arguments.series_path},
                                     std::pair{"--json", arguments.json_path}}) {
    if (!path.empty()) plan.file(option, path);
  }
  plan.check();
  // The files are staged and put in place together (a failed export leaves every earlier file whole).
  storage::OutputFiles files;
  std::vector<std::string> written;  // said once the files are in place
  const auto commit = [&] {
    files.commit();
    for (const std::string& line : written) out << line;
  };
  storage::ResultsReader reader(arguments.database_path);
  const storage::JobSummary summary = require_job(reader, arguments.job, arguments.database_path);
  const bool campaign = summary.job.kind == storage::JobKind::kCampaign;

  if (campaign) {
    if (!arguments.series_path.empty()) {
      throw std::invalid_argument(fmt::format(
          "--series: job {} '{}' is a tuning campaign: it stores evaluations (gains, objective, constraints), not series; "
          "--csv FILE or --json FILE writes them (autogyro report {} shows the campaign)",
          arguments.job, summary.job.name, arguments.job));
    }
    const EvaluationTable table = read_evaluations(reader, arguments.job, !arguments.json_path.empty());
    if (!arguments.csv_path.empty()) {
      files.add("--csv", arguments.csv_path, [&](std::ostream& csv) { write_evaluations_csv(table, csv); });
      written.push_back(fmt::format("wrote {} evaluations x ({} gains, {} constraints) of campaign {} to {}\n", table.evaluations.size(),
                         table.gain_names.size(), table.constraint_names.size(), arguments.job, arguments.csv_path));
    }
    if (!arguments.json_path.empty()) {
      nlohmann::json document = {{"job", job_json(reader, summary)}, {"evaluations", evaluations_json(table)}};
      files.add("--json", arguments.json_path, [&](std::ostream& json) { json << document.dump(2) << "\n"; });
      written.push_back(fmt::format("wrote {} evaluations of campaign {} to {}\n", table.evaluations.size(), arguments.job, arguments.json_path));
    }
    commit();
    return 0;
  }

  const RunTable table = read_runs(reader, arguments.job);
  if (!arguments.series_path.empty()) check_series_request(reader, arguments, table);  // before any file is written
  if (!arguments.csv_path.empty()) {
    files.add("--csv", arguments.csv_path, [&](std::ostream& csv) { write_runs_csv(table, csv); });
    written.push_back(fmt::format("wrote {} runs x ({} parameters, {} metrics) to {}\n", table.runs.size(), table.parameter_names.size(),
                       table.metric_names.size(), arguments.csv_path));
  }
  if (!arguments.series_path.empty()) {
    std::int64_t rows = 0;
    files.add("--series", arguments.series_path, [&](std::ostream& csv) { rows = write_series_csv(reader, arguments, csv); });
    written.push_back(fmt::format("wrote {} series samples of job {} to {}\n", rows, arguments.job, arguments.series_path));
  }
  if (!arguments.json_path.empty()) {
    nlohmann::json document = {{"job", job_json(reader, summary)}, {"runs", runs_json(table)}};
    files.add("--json", arguments.json_path, [&](std::ostream& json) { json << document.dump(2) << "\n"; });
    written.push_back(fmt::format("wrote {} runs of job {} to {}\n", table.runs.size(), arguments.job, arguments.json_path));
  }
  commit();
  return 0;
}

}  // namespace autogyro::jobs
