#include "jobs/report_command.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <optional>
#include <filesystem>
#include <ostream>

#include "core/tether_drag.h"
#include "core/reduced_order_model.h"
#include "core/trim.h"
#include "core/units.h"
#include "jobs/campaign_spec.h"
#include "jobs/job_spec.h"
#include "jobs/cli_checks.h"
#include "reports/campaign_report.h"
#include "reports/gnuplot.h"
#include "reports/html_report.h"
#include "storage/output_files.h"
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

std::vector<reports::EquilibriumCurve> curves_of(const core::ClosedLoopScenario& scenario, const core::AutogyroParameters& parameters,
                                                 const std::vector<double>& level_winds, core::ModelCache& cache) {
  using core::units::kDegree;
  std::vector<reports::EquilibriumCurve> curves;
  const core::AutogyroModel model(parameters);
  const bool reduced = scenario.fidelity == core::ModelFidelity::kReduced;
  std::optional<core::ReducedOrderModel> reduced_model;
  try {
    if (reduced) reduced_model.emplace(parameters, cache.rotor_load_table(parameters));
  } catch (const std::exception&) {
    return curves;
  }
  const core::EquilibriumAt trim_at = [&](double wind_m_s, double pitch, double advance_ratio_guess) {
    core::TrimOptions options;
    options.advance_ratio_guess = advance_ratio_guess;
    return reduced ? core::solve_reduced_trim(*reduced_model, wind_m_s, pitch, options)
                   : core::solve_trim(model, wind_m_s, pitch, options);
  };
  const std::string key = std::string("report-curves|") + core::to_string(scenario.fidelity) + "|" +
                          core::parameters_fingerprint(parameters);
  for (std::size_t level = 0; level < level_winds.size(); ++level) {
    const double wind = level_winds[level];
    if (!std::isfinite(wind) || wind <= 0) continue;
    core::TrackingMapGrid grid;
    grid.lowest_wind_m_s = grid.highest_wind_m_s = wind;
    grid.wind_step_m_s = 1.0;
    grid.lowest_pitch_rad = 2.0 * kDegree;
    grid.highest_pitch_rad = 20.0 * kDegree;
    grid.pitch_step_rad = 1.0 * kDegree;
    try {
      const auto map = cache.tracking_map(key, trim_at, grid, core::TrackingConstraints{scenario.metrics.advance_ratio_min,
                                                                                          scenario.metrics.tension_limit_n});
      if (map->columns().empty()) continue;
      reports::EquilibriumCurve curve;
      curve.level = static_cast<int>(level + 1);
      curve.wind_m_s = wind;
      const core::TrackingMapColumn& column = map->columns().front();
      for (std::size_t k = 0; k < column.altitude_m.size(); ++k) {
        curve.pitch_deg.push_back(map->pitch_at(k) / kDegree);
        curve.altitude_m.push_back(column.altitude_m[k]);
      }
      curves.push_back(std::move(curve));
    } catch (const std::exception&) {
      continue;  // this level's curve is left out
    }
  }
  return curves;
}

}  // namespace

std::vector<reports::EquilibriumCurve> equilibrium_curves(const core::ClosedLoopScenario& scenario,
                                                          const std::vector<double>& level_winds, core::ModelCache& cache) {
  std::vector<reports::EquilibriumCurve> curves = curves_of(scenario, scenario.parameters, level_winds, cache);
  if (core::has_air_load(scenario.parameters)) {
    // The same tether without its air load (the seed's catenary), to read what the drag costs.
    for (reports::EquilibriumCurve& curve : curves_of(scenario, core::without_air_load(scenario.parameters), level_winds, cache)) {
      curve.without_tether_air_load = true;
      curves.push_back(std::move(curve));
    }
  }
  return curves;
}

namespace {

// The mean over the job's finished runs of each level's mean wind (level_K_mean_wind_m_s).
std::vector<double> stored_level_winds(storage::ResultsReader& reader, std::int64_t job_id) {
  const storage::MetricTable metrics = reader.metrics(job_id);
  std::vector<double> winds;
  for (int level = 1; level < 100; ++level) {
    const std::string name = fmt::format("level_{}_mean_wind_m_s", level);
    double sum = 0;
    int count = 0;
    for (const auto& [run, values] : metrics) {
      const auto found = values.find(name);
      if (found != values.end() && found->second && std::isfinite(*found->second)) sum += *found->second, ++count;
    }
    if (count == 0) break;
    winds.push_back(sum / count);
  }
  return winds;
}

// The curves for a stored batch job: its spec's nominal scenario at the stored level winds. None
// (an empty list) when the spec does not parse as a job spec.
std::vector<reports::EquilibriumCurve> job_equilibrium_curves(const std::string& database_path, std::int64_t job_id) {
  if (!std::filesystem::exists(database_path)) return {};
  storage::ResultsReader reader(database_path);
  const auto job = reader.job(job_id);
  if (!job || job->kind == storage::JobKind::kCampaign) return {};
  try {
    const JobSpec spec = parse_job_spec(job->spec_text, fmt::format("job {}", job_id));
    core::ModelCache cache;
    return equilibrium_curves(spec.base, stored_level_winds(reader, job_id), cache);
  } catch (const std::exception&) {
    return {};
  }
}

// Whether the job is a tuning campaign (its page is reports/campaign_report.h); false when the
// database or the job is missing (the batch report then says so).
bool is_campaign(const std::string& database_path, std::int64_t job_id) {
  if (!std::filesystem::exists(database_path)) return false;
  storage::ResultsReader reader(database_path);
  const auto job = reader.job(job_id);
  return job && job->kind == storage::JobKind::kCampaign;
}

}  // namespace

reports::ReportFiles write_report_page(const std::string& database_path, std::int64_t job_id, const std::string& out_html,
                                       std::optional<std::int64_t> run_index, double confidence, int plot_threads) {
  if (is_campaign(database_path, job_id)) {
    if (run_index) {
      throw std::invalid_argument(fmt::format("--run {}: job {} is a tuning campaign, which has no runs to draw (its flights "
                                              "are in the evaluations table)",
                                              *run_index, job_id));
    }
    reports::CampaignReportOptions campaign;
    campaign.confidence = confidence;
    campaign.plot_threads = plot_threads;
    return reports::write_campaign_report(database_path, job_id, out_html, campaign_definition_reader(), campaign);
  }
  reports::ReportOptions options;
  options.run_index = run_index;
  options.confidence = confidence;
  options.plot_threads = plot_threads;
  options.equilibrium_curves = job_equilibrium_curves(database_path, job_id);
  return reports::write_job_report(database_path, job_id, out_html, options);
}

int run_report(const ReportArguments& arguments, std::ostream& out, std::ostream& err) {
  const auto start = std::chrono::steady_clock::now();
  storage::OutputPlan plan;  // checked before any work (storage/output_files.h)
  plan.database("--db", arguments.database_path);
  plan.page("--out", arguments.out_html, storage::OutputPlan::Folder::kCreate);  // as it always did
  plan.check();
  reports::ReportFiles files;
  try {
    files = write_report_page(arguments.database_path, arguments.job_id, arguments.out_html,
                              arguments.run_index >= 0 ? std::optional<std::int64_t>(arguments.run_index) : std::nullopt,
                              arguments.confidence);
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
