#include "jobs/compare_command.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <filesystem>
#include <optional>
#include <ostream>

#include "jobs/cli_checks.h"
#include "jobs/job_spec.h"
#include "storage/output_files.h"
#include "storage/results_store.h"

namespace autogyro::jobs {

void add_compare_options(CLI::App& command, CompareArguments& arguments) {
  command.add_option("job_a", arguments.job_a, "Job A (e.g. the seed law's)")->required()->check(whole_number_check("a job id", 1));
  command.add_option("job_b", arguments.job_b, "Job B, flown over the same design (e.g. a tracking law's)")
      ->required()
      ->check(whole_number_check("a job id", 1));
  command.add_option("--db", arguments.database_path, "Database file")->capture_default_str();
  command.add_option("--out", arguments.out_html, "The HTML page to write; its tables go beside it as <stem>-<table>.csv")->required();
  command.add_option("--confidence", arguments.confidence, "Two-sided confidence level of every interval")
      ->check(CLI::Range(0.5, 0.9999))
      ->capture_default_str();
}

std::vector<reports::KpiLimit> limits_of_spec(const std::string& spec_text, const std::string& who) {
  std::vector<reports::KpiLimit> limits;
  try {
    const JobSpec spec = parse_job_spec(spec_text, "the stored spec of job " + who);
    const core::MetricsOptions& metrics = spec.base.metrics;
    for (const char* kpi : {"tension_max_n", "tension_p99_n"}) {
      limits.push_back({kpi, metrics.tension_limit_n, fmt::format("tension limit ({})", who)});
    }
    limits.push_back({"mu_min", metrics.advance_ratio_min, fmt::format("mu_min bound ({})", who)});
    limits.push_back({"mu_max", metrics.advance_ratio_max, fmt::format("mu_max bound ({})", who)});
  } catch (const std::exception&) {
    limits.clear();  // a spec this version cannot read: no limits drawn (the page still compares)
  }
  return limits;
}

reports::JobComparisonResult write_comparison_page(const std::string& database_path, std::int64_t job_a, std::int64_t job_b,
                                                   const std::string& out_html, double confidence, int plot_threads) {
  reports::JobComparisonOptions options;
  options.confidence = confidence;
  options.plot_threads = plot_threads;
  if (std::filesystem::exists(database_path)) {
    storage::ResultsReader reader(database_path);
    std::vector<std::pair<std::int64_t, std::string>> sides = {{job_a, "A"}, {job_b, "B"}};
    std::vector<std::vector<reports::KpiLimit>> found;
    for (const auto& [id, who] : sides) {
      const std::optional<storage::JobRecord> job = reader.job(id);
      found.push_back(job ? limits_of_spec(job->spec_text, who) : std::vector<reports::KpiLimit>{});
    }
    // One line per limit when both jobs have the same one.
    for (const reports::KpiLimit& limit : found[0]) {
      bool same = false;
      for (const reports::KpiLimit& other : found[1]) same = same || (other.kpi == limit.kpi && other.value == limit.value);
      reports::KpiLimit shown = limit;
      if (same) shown.label = shown.label.substr(0, shown.label.rfind(" ("));
      options.limits.push_back(shown);
    }
    for (const reports::KpiLimit& limit : found[1]) {
      bool same = false;
      for (const reports::KpiLimit& other : found[0]) same = same || (other.kpi == limit.kpi && other.value == limit.value);
      if (!same) options.limits.push_back(limit);
    }
  }
  return reports::write_job_comparison(database_path, job_a, job_b, out_html, options);
}

int run_compare(const CompareArguments& arguments, std::ostream& out, std::ostream& err) {
  storage::OutputPlan plan;  // checked before any work (storage/output_files.h)
  plan.database("--db", arguments.database_path);
  plan.page("--out", arguments.out_html, storage::OutputPlan::Folder::kCreate);  // as it always did
  plan.check();
  try {
    const reports::JobComparisonResult result = write_comparison_page(arguments.database_path, arguments.job_a, arguments.job_b,
                                                                      arguments.out_html, arguments.confidence);
    out << result.headline << "\n";
    for (const reports::KpiComparison& kpi : result.kpis) {
      out << fmt::format("  {:<44} n {:>4}  B - A {:>11.5g} [{:.5g}, {:.5g}] {}  {}\n", kpi.kpi, kpi.n, kpi.mean_difference, kpi.ci_lower,
                         kpi.ci_upper, kpi.unit, kpi.judgement);
    }
    for (const std::string& warning : result.files.warnings) err << "autogyro compare: warning: " << warning << "\n";
    out << "page: " << result.files.html_path << "\ntables:\n";
    for (const std::string& path : result.files.csv_paths) out << "  " << path << "\n";
  } catch (const storage::StorageError& error) {
    err << "autogyro compare: cannot read the database: " << error.what() << "\n";
    return 2;
  } catch (const reports::ReportError& error) {
    err << "autogyro compare: " << error.what() << "\n";
    return 2;
  }
  return 0;
}

}  // namespace autogyro::jobs
