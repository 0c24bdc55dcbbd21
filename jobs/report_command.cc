#include "jobs/report_command.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <filesystem>
#include <ostream>

#include "jobs/campaign_spec.h"
#include "jobs/cli_checks.h"
#include "jobs/output_files.h"
#include "reports/campaign_report.h"
#include "reports/gnuplot.h"
#include "reports/html_report.h"
#include "storage/database.h"
#include "storage/results_store.h"

namespace autogyro::jobs {

void add_report_options(CLI::App& command, ReportArguments& arguments) {
  command.add_option("job", arguments.job_id, "Job id")->required()->check(whole_number_check("a job id", 1));
  command.add_option("--db", arguments.database_path, "Database file")->capture_default_str();
  command.add_option("--out", arguments.out_html, "The HTML page to write; its tables go beside it as <stem>-<table>.csv")
      ->required();
  command.add_option("--run", arguments.run_index, "Also draw the single-flight figure set of this run of a batch")
      ->check(whole_number_check("a run index", 0));
  command.add_option("--confidence", arguments.confidence, "Two-sided confidence level of every interval")
      ->check(CLI::Range(0.5, 0.9999))
      ->capture_default_str();
}

namespace {

// Whether the job is a tuning campaign (its page is reports/campaign_report.h); false when the
// database or the job is missing (the batch report then says so).
bool is_campaign(const std::string& database_path, std::int64_t job_id) {
  if (!std::filesystem::exists(database_path)) return false;
  storage::ResultsReader reader(database_path);
  const auto job = reader.job(job_id);
  return job && job->kind == storage::JobKind::kCampaign;
}

}  // namespace

int run_report(const ReportArguments& arguments, std::ostream& out, std::ostream& err) {
  reports::ReportOptions options;
  if (arguments.run_index >= 0) options.run_index = arguments.run_index;
  options.confidence = arguments.confidence;
  const auto start = std::chrono::steady_clock::now();
  refuse_database_report("--out", arguments.out_html, arguments.database_path);
  reports::ReportFiles files;
  try {
    if (is_campaign(arguments.database_path, arguments.job_id)) {
      if (arguments.run_index >= 0) {
        err << "autogyro report: --run " << arguments.run_index << ": job " << arguments.job_id
            << " is a tuning campaign, which has no runs to draw (its flights are in the evaluations table)\n";
        return 2;
      }
      reports::CampaignReportOptions campaign;
      campaign.confidence = arguments.confidence;
      files = reports::write_campaign_report(arguments.database_path, arguments.job_id, arguments.out_html,
                                            campaign_definition_reader(), campaign);
    } else {
      files = reports::write_job_report(arguments.database_path, arguments.job_id, arguments.out_html, options);
    }
  } catch (const storage::StorageError& error) {
    err << "autogyro report: cannot read the database: " << error.what() << "\n";
    return 2;
  } catch (const reports::ReportError& error) {
    err << "autogyro report: " << error.what() << "\n";
    return 2;
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const std::string& warning : files.warnings) err << "autogyro report: warning: " << warning << "\n";
  out << fmt::format("report of job {}: {} ({} figures, {:.2f} s)\n", arguments.job_id, files.html_path, files.figure_count,
                     seconds);
  out << "tables:\n";
  for (const std::string& path : files.csv_paths) out << "  " << path << "\n";
  return 0;
}

}  // namespace autogyro::jobs
