#include "jobs/simulate_command.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <vector>
#include <iostream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <ostream>
#include <cstdlib>
#include <sstream>

#include "batch/progress.h"
#include "batch/run_execution.h"
#include "jobs/cli_checks.h"
#include "jobs/report_command.h"
#include "reports/html_report.h"
#include "storage/output_files.h"
#include "storage/results_store.h"
#include "core/units.h"
#include "jobs/provenance.h"
#include "jobs/scenario_file.h"
#include "reports/csv.h"

namespace autogyro::jobs {
namespace {

using autogyro::core::units::kDegree;

using reports::csv_number;

// A private temporary directory, removed with everything in it when the object goes.
struct TemporaryDirectory {
  std::filesystem::path path;
  TemporaryDirectory() {
    std::string pattern = (std::filesystem::temp_directory_path() / "autogyro-simulate-XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("--report: cannot create a temporary directory in " + pattern);
    path = pattern;
  }
  ~TemporaryDirectory() {
    std::error_code ignored;
    std::filesystem::remove_all(path, ignored);
  }
  TemporaryDirectory(const TemporaryDirectory&) = delete;
  TemporaryDirectory& operator=(const TemporaryDirectory&) = delete;
};

// The flight's page: the flight stored as the one run of a job in a temporary results file, then
// the single-flight job page written from it.
reports::ReportFiles write_flight_report(const std::string& out_html, const std::string& scenario_path,
                                         const core::ClosedLoopScenario& scenario, const core::ClosedLoopRun& run) {
  const TemporaryDirectory directory;
  const std::string database = (directory.path / "flight.db").string();
  std::int64_t job_id = 0;
  {
    storage::ResultsStore store(database);
    storage::JobRecord job;
    job.kind = storage::JobKind::kSimulation;
    job.name = scenario.name;
    std::ifstream in(scenario_path);
    std::stringstream text;
    text << in.rdbuf();
    job.spec_text = text.str();
    job.spec_hash = "simulate";
    job.job_seed = scenario.wind.turbulence.seed;
    nlohmann::json provenance = base_provenance();
    provenance["command"] = "autogyro simulate " + scenario_path;
    job.provenance_json = provenance.dump();
    job_id = store.create_job(job, 1, {storage::RunSeed{scenario.wind.turbulence.seed, ""}});
    const std::optional<storage::ClaimedRun> claim = store.claim_next_run("simulate", 3600.0);
    if (!claim) throw std::runtime_error("--report: the temporary results file gave no run to store");
    batch::PreparedJob prepared;
    prepared.series_period_s = 1.0;
    prepared.flagged_series_period_s = 1.0;
    storage::RunResultRecord record = batch::flight_record(prepared, scenario, run);
    const storage::RunResultRecord address = storage::result_for(*claim);
    record.job_id = address.job_id;
    record.run_index = address.run_index;
    record.worker_id = address.worker_id;
    record.attempt = address.attempt;
    record.wall_time_s = run.simulation.wall_time_s;
    store.store_results({record});
  }
  reports::ReportOptions options;
  options.generator = "autogyro simulate --report";
  options.show_replay = false;
  options.flight_scenario = scenario_path;
  std::vector<double> winds;
  for (const core::LevelWindow& level : run.levels) winds.push_back(level.mean_speed_m_s);
  core::ModelCache cache;
  options.equilibrium_curves = equilibrium_curves(scenario, winds, cache);
  return reports::write_job_report(database, job_id, out_html, options);
}

}  // namespace

void add_simulate_options(CLI::App& command, SimulateArguments& arguments) {
  command.add_option("scenario", arguments.scenario_path, "Scenario file (TOML), e.g. examples/seed-paper.toml")
      ->required()
      ->check(CLI::ExistingFile);
  command.add_option("--out", arguments.out_dir, "Directory for timeseries.csv and metrics.json")->required();
  command.add_option("--set", arguments.assignments, "Model parameter name=value (repeatable), overrides [model]");
  command.add_option("--seed", arguments.seed, "Wind seed (overrides [wind.turbulence] seed)")
      ->check(whole_number_check("a wind seed", 0));
  command.add_option("--duration", arguments.duration_s, "Simulated seconds (overrides duration_s)")
      ->check(CLI::Range(1e-3, kMaximumDurationS));
  command.add_option("--report", arguments.report_html,
                     "Also write the flight's HTML page (verdict, figures; its tables as CSV beside it)");
}

namespace {

void write_timeseries_csv(std::ostream& csv, const core::ClosedLoopRun& run) {
  csv << "t_s,x_m,z_m,beta_deg,beta_ref_deg,rotor_speed_1_rad_s,rotor_speed_2_rad_s,mu_1,mu_2,thrust_1_n,thrust_2_n,"
         "tension_n,u_1_n_m,u_2_n_m,a_hat,b_hat,c_hat,beta_zmax_deg,e_zmax_m,wind_m_s,mean_wind_m_s,z_max_true_m,"
         "beta_zmax_true_deg,power_1_w,power_2_w\n";
  const auto& samples = run.simulation.samples;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const core::TimeSample& s = samples[k];
    const core::AltitudeMaximum& top = run.maxima[k];
    const double vertex = std::isfinite(s.a_hat) && s.a_hat > 0 ? s.c_hat + s.b_hat * s.b_hat / (4 * s.a_hat) : NAN;
    csv << fmt::format("{:.3f},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", s.time_s,
                       csv_number(s.x_m), csv_number(s.z_m), csv_number(s.pitch_rad / kDegree),
                       csv_number(s.pitch_reference_rad / kDegree), csv_number(s.rotor_speed_rad_s[0]),
                       csv_number(s.rotor_speed_rad_s[1]), csv_number(s.advance_ratio[0]), csv_number(s.advance_ratio[1]),
                       csv_number(s.thrust_n[0]), csv_number(s.thrust_n[1]), csv_number(s.tension_n),
                       csv_number(s.brake_torque_nm[0]), csv_number(s.brake_torque_nm[1]), csv_number(s.a_hat),
                       csv_number(s.b_hat), csv_number(s.c_hat), csv_number(s.pitch_at_max_rad / kDegree),
                       csv_number(top.found ? top.altitude_m - vertex : NAN), csv_number(s.wind_m_s),
                       csv_number(s.mean_wind_m_s), csv_number(top.found ? top.altitude_m : NAN),
                       csv_number(top.found ? top.pitch_rad / kDegree : NAN), csv_number(s.regenerated_power_w[0]),
                       csv_number(s.regenerated_power_w[1]));
  }
}

void write_metrics_json(std::ostream& out, const core::ClosedLoopScenario& scenario, const core::ClosedLoopRun& run) {
  nlohmann::json document;
  document["scenario"] = scenario.name;
  document["status"] = core::to_string(run.simulation.status);
  document["reason"] = run.simulation.reason;
  document["failed"] = run.metrics.failed();
  document["failure_reasons"] = run.metrics.failure_reasons;
  nlohmann::json& metrics = document["metrics"];
  for (const auto& [name, value] : run.metrics.values) metrics[name] = std::isfinite(value) ? nlohmann::json(value) : nlohmann::json();
  const core::IntegratorStatistics& stats = run.simulation.statistics;
  document["solver"] = {{"method", core::to_string(scenario.integrator.method)},
                        {"steps", stats.steps},
                        {"rhs_evaluations", stats.rhs_evaluations},
                        {"error_test_failures", stats.error_test_failures},
                        {"jacobian_evaluations", stats.jacobian_evaluations},
                        {"wall_time_s", run.simulation.wall_time_s},
                        {"simulated_s", run.simulation.end_time_s},
                        {"simulated_s_per_wall_s", run.simulation.end_time_s / std::max(run.simulation.wall_time_s, 1e-9)}};
  document["initial_estimate"] = {{"a_hat", run.initial_estimate.a},
                                  {"b_hat", run.initial_estimate.b},
                                  {"c_hat", run.initial_estimate.c},
                                  {"beta_zmax_deg", run.initial_estimate.pitch_at_vertex() / kDegree}};
  document["start"] = {{"wind_m_s", run.start.wind_speed_m_s},   {"beta_deg", run.start.pitch_rad / kDegree},
                       {"z_m", run.start.z_m},                    {"x_m", run.start.x_m},
                       {"mu", run.start.advance_ratio},          {"rotor_speed_rad_s", run.start.rotor_speed_rad_s}};
  for (std::size_t k = 0; k < run.levels.size(); ++k) {
    const core::AltitudeMaximum& top = run.level_maxima[std::min(k, run.level_maxima.size() - 1)];
    document["levels"].push_back({{"start_s", run.levels[k].start_s},
                                  {"end_s", run.levels[k].end_s},
                                  {"mean_wind_m_s", run.levels[k].mean_speed_m_s},
                                  {"z_max_true_m", top.altitude_m},
                                  {"beta_zmax_true_deg", top.pitch_rad / kDegree}});
  }
  document["wind_seed"] = scenario.wind.turbulence.seed;
  document["parameters"] = core::parameters_fingerprint(scenario.parameters);
  nlohmann::json& provenance = document["provenance"];
  for (const auto& [name, version] : library_versions()) provenance[name] = version;
  out << document.dump(2) << "\n";
}

}  // namespace

namespace {

// A number for the terminal, or "-" when the flight has no such quantity (NaN).
std::string shown(double value, const char* format) {
  return std::isfinite(value) ? fmt::format(fmt::runtime(format), value) : std::string("-");
}

}  // namespace

void print_flight_verdict(const core::ClosedLoopScenario& scenario, const core::ClosedLoopRun& run, std::ostream& out) {
  const auto value = [&](const std::string& name) {
    const auto found = run.metrics.values.find(name);
    return found == run.metrics.values.end() ? NAN : found->second;
  };
  const core::MetricsOptions& limits = scenario.metrics;
  const double above = value("time_above_tension_limit_s"), settled_above = value("settled_time_above_tension_limit_s");
  const double mu_min = value("mu_min");
  // The answer first, as the flight's page gives it: failed or not, the tension limit, mu.
  std::vector<std::string> warnings;
  if (above > 0) {
    warnings.push_back(fmt::format("above the {:.0f} N tether limit for {:.0f} s of {:.0f} s ({:.0f} s in the levels' settled windows)",
                                   limits.tension_limit_n, above, run.simulation.end_time_s, settled_above));
  }
  if (mu_min < limits.advance_ratio_min && !run.metrics.failed()) {
    warnings.push_back(fmt::format("mu down to {:.3f}, below mu_min = {} (not for long enough to fail the check)", mu_min,
                                   limits.advance_ratio_min));
  }
  const std::string answer = run.metrics.failed() ? "FAILED"
                             : warnings.empty()   ? fmt::format("PASS: no check failed, within the {:.0f} N tether limit, mu >= {}",
                                                                limits.tension_limit_n, limits.advance_ratio_min)
                                                  : "passes its checks, but";
  out << fmt::format("{}: {} after {:.0f} s simulated ({:.1f} s wall): {}\n", scenario.name, core::to_string(run.simulation.status),
                     run.simulation.end_time_s, run.simulation.wall_time_s, answer);
  for (const std::string& reason : run.metrics.failure_reasons) out << "  FAILED: " << reason << "\n";
  for (const std::string& warning : warnings) out << "  WARNING: " << warning << "\n";
  for (std::size_t k = 0; k < run.levels.size(); ++k) {
    const std::string prefix = "level_" + std::to_string(k + 1) + "_";
    std::string line = fmt::format("  level {} ({:.1f} m/s): settled deficit {} m below the true maximum ({} m at {} deg), {} m below "
                                   "the constrained maximum ({} m at {} deg); pitch {} deg",
                                   k + 1, run.levels[k].mean_speed_m_s, shown(value(prefix + "altitude_deficit_mean_m"), "{:.2f}"),
                                   shown(value(prefix + "z_max_m"), "{:.1f}"), shown(value(prefix + "beta_max_deg"), "{:.2f}"),
                                   shown(value(prefix + "constrained_deficit_mean_m"), "{:.2f}"),
                                   shown(value(prefix + "z_constrained_m"), "{:.1f}"), shown(value(prefix + "beta_constrained_deg"), "{:.2f}"),
                                   shown(value(prefix + "pitch_mean_deg"), "{:.2f}"));
    if (const double e = value(prefix + "e_zmax_end_m"); std::isfinite(e)) line += fmt::format("; e_zmax at end {:.2f} m", e);
    out << line << "\n";
  }
  out << fmt::format("  tension max {} N (P99 {} N; limit {:.0f} N), mu min {} (bound {}), energy harvested {} kJ\n",
                     shown(value("tension_max_n"), "{:.0f}"), shown(value("tension_p99_n"), "{:.0f}"), limits.tension_limit_n,
                     shown(mu_min, "{:.3f}"), limits.advance_ratio_min, shown(value("energy_harvested_j") / 1000, "{:.0f}"));
}

const std::vector<std::string>& flight_file_names() {
  static const std::vector<std::string> names = {"timeseries.csv", "metrics.json"};
  return names;
}

void write_flight_files(const std::string& out_dir, const core::ClosedLoopScenario& scenario, const core::ClosedLoopRun& run) {
  const std::filesystem::path folder(out_dir);
  storage::OutputFiles files;
  files.add("--out", (folder / "timeseries.csv").string(), [&](std::ostream& csv) { write_timeseries_csv(csv, run); });
  files.add("--out", (folder / "metrics.json").string(), [&](std::ostream& json) { write_metrics_json(json, scenario, run); });
  files.commit();
}

int run_simulate(const SimulateArguments& arguments, std::ostream& out, std::ostream& err) {
  core::ClosedLoopScenario scenario = load_scenario_file(arguments.scenario_path);
  if (!arguments.assignments.empty()) core::apply_assignments(scenario.parameters, arguments.assignments);
  if (arguments.seed >= 0) scenario.wind.turbulence.seed = static_cast<std::uint64_t>(arguments.seed);
  if (arguments.duration_s > 0) {
    scenario.duration_s = arguments.duration_s;
    scenario.wind.turbulence.record_duration_s = arguments.duration_s;
  }
  // Every output is planned and checked before the flight (storage/output_files.h).
  storage::OutputPlan plan;
  plan.input("the scenario file", arguments.scenario_path);
  plan.folder("--out", arguments.out_dir, flight_file_names());
  if (!arguments.report_html.empty()) plan.page("--report", arguments.report_html, storage::OutputPlan::Folder::kCreate);
  plan.check();

  batch::ProgressOptions progress_options;
  progress_options.setup = batch::kReferenceSetup;
  batch::ProgressReporter progress(err, "simulate " + scenario.name, scenario.duration_s, "s simulated", progress_options);
  const core::ClosedLoopRun run = core::run_closed_loop(
      scenario, [&](double time_s) { progress.update(time_s, batch::flight_stage(time_s, scenario.duration_s)); });
  progress.update(run.simulation.end_time_s);
  progress.finish(fmt::format("{:.0f} simulated s per wall s",
                              run.simulation.end_time_s / std::max(run.simulation.wall_time_s, 1e-9)));

  const std::string csv_path = (std::filesystem::path(arguments.out_dir) / "timeseries.csv").string();
  const std::string json_path = (std::filesystem::path(arguments.out_dir) / "metrics.json").string();
  write_flight_files(arguments.out_dir, scenario, run);

  print_flight_verdict(scenario, run, out);
  out << "wrote " << csv_path << " and " << json_path << "\n";
  if (!arguments.report_html.empty()) {
    const reports::ReportFiles files = write_flight_report(arguments.report_html, arguments.scenario_path, scenario, run);
    for (const std::string& warning : files.warnings) err << "autogyro simulate: warning: " << warning << "\n";
    out << fmt::format("wrote {} ({} figures)\n", files.html_path, files.figure_count);
  }
  return run.metrics.failed() ? 1 : 0;
}

}  // namespace autogyro::jobs
