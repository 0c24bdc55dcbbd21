#include "jobs/export_command.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <set>
#include <stdexcept>
#include <vector>

#include "batch/worker_support.h"
#include "jobs/cli_checks.h"
#include "jobs/output_files.h"
#include "reports/csv.h"
#include "storage/results_store.h"

namespace autogyro::jobs {
namespace {

using reports::csv_field;
using reports::csv_number;

void add_database_option(CLI::App& command, std::string& path) {
  command.add_option("--db", path, "Results database (SQLite)")->capture_default_str();
}

void add_job_argument(CLI::App& command, std::int64_t& job, bool required) {
  CLI::Option* option = command.add_option("job", job, "Job id (see autogyro status)")->check(whole_number_check("a job id", 1));
  if (required) option->required();
}

// The job's summary, or std::invalid_argument naming the job and the database.
storage::JobSummary require_job(storage::ResultsReader& reader, std::int64_t job_id, const std::string& database_path) {
  if (std::optional<storage::JobSummary> summary = reader.job_summary(job_id)) return *summary;
  const std::vector<storage::JobSummary> jobs = reader.job_summaries();
  const std::string known = jobs.empty() ? "it holds no jobs"
                                         : fmt::format("it holds jobs {}..{}", jobs.front().job.id, jobs.back().job.id);
  throw std::invalid_argument(fmt::format("no job {} in '{}' ({})", job_id, database_path, known));
}

}  // namespace

void add_export_options(CLI::App& command, ExportArguments& arguments) {
  add_job_argument(command, arguments.job, true);
  command.add_option("--csv", arguments.csv_path, "CSV file to write (one row per run)")->required();
  add_database_option(command, arguments.database_path);
}

int run_export(const ExportArguments& arguments, std::ostream& out, std::ostream&) {
  batch::detail::require_existing_database(arguments.database_path);
  refuse_database_output("--csv", arguments.csv_path, arguments.database_path);
  storage::ResultsReader reader(arguments.database_path);
  require_job(reader, arguments.job, arguments.database_path);
  const std::vector<storage::RunRecord> runs = reader.runs(arguments.job);
  const storage::MetricTable metrics = reader.metrics(arguments.job);
  const std::vector<std::string> metric_names = reader.metric_names(arguments.job);

  std::vector<nlohmann::json> parameters;
  std::set<std::string> parameter_names;
  for (const storage::RunRecord& run : runs) {
    nlohmann::json values = nlohmann::json::object();
    if (!run.parameters_json.empty()) {
      values = nlohmann::json::parse(run.parameters_json, nullptr, false);
      if (!values.is_object()) values = nlohmann::json::object();
    }
    for (const auto& item : values.items()) parameter_names.insert(item.key());
    parameters.push_back(std::move(values));
  }

  // A regular file is written next to the target and renamed into place (a failed export leaves
  // no partial file); links are written through, FIFOs and devices written directly.
  write_output_file("--csv", arguments.csv_path, [&](std::ostream& csv) {
    csv << "run_index,seed,status,failure_reason";
    for (const std::string& name : parameter_names) csv << "," << csv_field(name);
    for (const std::string& name : metric_names) csv << "," << csv_field(name);
    csv << "\n";
    for (std::size_t k = 0; k < runs.size(); ++k) {
      const storage::RunRecord& run = runs[k];
      csv << run.run_index << "," << run.seed << "," << storage::to_string(run.status) << "," << csv_field(run.failure_reason);
      for (const std::string& name : parameter_names) {
        csv << ",";
        const auto found = parameters[k].find(name);
        if (found == parameters[k].end()) continue;
        if (found->is_number()) {
          csv << csv_number(found->get<double>());
        } else {
          csv << csv_field(found->is_string() ? found->get<std::string>() : found->dump());
        }
      }
      const auto run_metrics = metrics.find(run.run_index);
      for (const std::string& name : metric_names) {
        csv << ",";
        if (run_metrics == metrics.end()) continue;
        const auto value = run_metrics->second.find(name);
        if (value != run_metrics->second.end() && value->second) csv << csv_number(*value->second);
      }
      csv << "\n";
    }
  });
  out << fmt::format("wrote {} runs x ({} parameters, {} metrics) to {}\n", runs.size(), parameter_names.size(),
                     metric_names.size(), arguments.csv_path);
  return 0;
}

}  // namespace autogyro::jobs
