#include "jobs/replay_command.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <bit>
#include <cmath>
#include <filesystem>
#include <optional>
#include <ostream>

#include "batch/progress.h"
#include "batch/run_execution.h"
#include "jobs/cli_checks.h"
#include "jobs/job_spec.h"
#include "jobs/simulate_command.h"
#include "storage/output_files.h"
#include "storage/results_store.h"

namespace autogyro::jobs {
namespace {

// Same bits, or both "not finite" (stored as NULL).
bool same(const std::optional<double>& stored, double rerun) {
  if (!stored) return !std::isfinite(rerun);
  return std::bit_cast<std::uint64_t>(*stored) == std::bit_cast<std::uint64_t>(rerun);
}

}  // namespace

void add_replay_options(CLI::App& command, ReplayArguments& arguments) {
  command.add_option("job", arguments.job_id, "Job id")->required()->check(whole_number_check("a job id", 1));
  command.add_option("run", arguments.run_index, "Run index within the job")->required()->check(whole_number_check("a run index", 0));
  command.add_option("--db", arguments.database_path, "Database file")->capture_default_str();
  command.add_option("--out", arguments.out_dir, "Directory for timeseries.csv and metrics.json")->required();
}

int run_replay(const ReplayArguments& arguments, std::ostream& out, std::ostream& err) {
  if (!std::filesystem::exists(arguments.database_path)) {
    throw std::invalid_argument("--db: no database at '" + arguments.database_path + "'");
  }
  storage::OutputPlan plan;  // checked before the flights (storage/output_files.h)
  plan.database("--db", arguments.database_path);
  plan.folder("--out", arguments.out_dir, flight_file_names());
  plan.check();
  storage::ResultsReader reader(arguments.database_path);
  const std::optional<storage::JobRecord> job = reader.job(arguments.job_id);
  if (!job) throw std::invalid_argument(fmt::format("job {} is not in {}", arguments.job_id, arguments.database_path));
  const std::vector<storage::RunRecord> runs = reader.runs(arguments.job_id);
  const storage::RunRecord* stored = nullptr;
  for (const storage::RunRecord& run : runs)
    if (run.run_index == arguments.run_index) stored = &run;
  if (stored == nullptr) {
    throw std::invalid_argument(fmt::format("run {} is not in job {} (runs 0..{})", arguments.run_index, arguments.job_id,
                                            runs.empty() ? 0 : runs.back().run_index));
  }
  if (stored->status != storage::RunStatus::kDone && stored->status != storage::RunStatus::kFailed) {
    throw std::invalid_argument(fmt::format(
        "job {} run {} has no stored result to compare with (status {}): only a done or failed run can be replayed; "
        "compute it first with: autogyro worker --job {} --db {}",
        arguments.job_id, arguments.run_index, storage::to_string(stored->status), arguments.job_id,
        arguments.database_path));
  }
  const JobSpec spec = parse_job_spec(job->spec_text, fmt::format("job {} spec", arguments.job_id));

  out << fmt::format("replaying job {} ({}) run {}: seed {}, sampled {}\n", arguments.job_id, job->name, arguments.run_index,
                     stored->seed, stored->parameters_json);
  std::optional<core::ClosedLoopScenario> scenario;
  std::optional<core::ClosedLoopRun> run;
  core::ModelCache models;  // the two flights below share their maxima
  // Progress over both flights (the files' flight, then the stored record's), in simulated seconds.
  std::optional<batch::ProgressReporter> progress;
  double duration_s = 0;
  const auto first_flight = [&](double time_s) { progress->update(time_s, batch::flight_stage(time_s, duration_s)); };
  const auto second_flight = [&](double time_s) {
    progress->update(duration_s + time_s, time_s < 0.985 * duration_s ? "second flight: rebuilding the stored record"
                                                                      : batch::flight_stage(time_s, duration_s));
  };
  try {
    scenario = scenario_for_run(spec, stored->seed, stored->parameters_json);
    duration_s = scenario->duration_s;
    batch::ProgressOptions progress_options;
    progress_options.setup = batch::kReferenceSetup;
    progress.emplace(err, fmt::format("replay job {} run {}", arguments.job_id, arguments.run_index), 2 * duration_s,
                     "s simulated", progress_options);
    run = core::run_closed_loop(*scenario, models, first_flight);
  } catch (const std::exception&) {
    // The flight cannot start (for example no equilibrium at the mean wind). A worker stored
    // such a run as failed with the reason execute_run() gives: compare that.
    if (progress) progress->finish("the flight cannot start");
    const storage::RunResultRecord rerun = batch::execute_run(prepared_job(spec), arguments.run_index, stored->seed, stored->parameters_json, models);
    const bool stored_failed = stored->status == storage::RunStatus::kFailed;
    if (stored_failed && stored->failure_reason == rerun.failure_reason) {
      out << fmt::format("the flight cannot start, as stored: failure reproduced exactly: {}\n", rerun.failure_reason);
      out << "no flight, so no timeseries.csv or metrics.json\n";
      return 0;
    }
    err << fmt::format("  stored status {}{} but the rerun failed: {}\n", storage::to_string(stored->status),
                       stored_failed ? " (" + stored->failure_reason + ")" : "", rerun.failure_reason);
    out << "1 DIFFERENCES: the rerun could not start the flight\n";
    return 1;
  }
  write_flight_files(arguments.out_dir, *scenario, *run);

  // The stored record of the same run, rebuilt exactly as a worker builds it.
  const storage::RunResultRecord rerun =
      batch::execute_run(prepared_job(spec), arguments.run_index, stored->seed, stored->parameters_json, models, second_flight);
  progress->update(2 * duration_s);
  progress->finish("two flights");
  const storage::MetricTable table = reader.metrics(arguments.job_id);
  int differences = 0, compared = 0;
  const auto row = table.find(arguments.run_index);
  if (row == table.end() && stored->status == storage::RunStatus::kDone) {
    err << "  the stored run has no metrics\n";
    ++differences;
  }
  for (const storage::Metric& metric : rerun.metrics) {
    if (row == table.end()) break;
    ++compared;
    const auto found = row->second.find(metric.name);
    if (found == row->second.end()) {
      err << "  metric " << metric.name << " was not stored\n";
      ++differences;
    } else if (!same(found->second, metric.value)) {
      err << fmt::format("  metric {}: stored {} rerun {:.17g}\n", metric.name,
                         found->second ? fmt::format("{:.17g}", *found->second) : "null", metric.value);
      ++differences;
    }
  }
  int series_compared = 0;
  for (const storage::SeriesRecord& series : rerun.series) {
    const std::optional<storage::SeriesRecord> kept = reader.series(arguments.job_id, arguments.run_index, series.channel);
    if (!kept) continue;
    ++series_compared;
    bool equal = kept->samples.size() == series.samples.size();
    for (std::size_t k = 0; equal && k < series.samples.size(); ++k) {
      equal = std::bit_cast<std::uint64_t>(kept->samples[k]) == std::bit_cast<std::uint64_t>(series.samples[k]) ||
              (std::isnan(kept->samples[k]) && std::isnan(series.samples[k]));
    }
    if (!equal) {
      err << "  series " << series.channel << " differs\n";
      ++differences;
    }
  }
  const bool stored_failed = stored->status == storage::RunStatus::kFailed;
  if (stored_failed != rerun.failed) {
    err << fmt::format("  stored status {} but the rerun {}\n", storage::to_string(stored->status),
                       rerun.failed ? "failed: " + rerun.failure_reason : "succeeded");
    ++differences;
  }
  out << fmt::format("{} of {} metrics and {} series compared: {}\n", compared - differences, compared, series_compared,
                     differences == 0 ? "reproduced exactly" : fmt::format("{} DIFFERENCES", differences));
  out << "wrote " << arguments.out_dir << "/timeseries.csv and metrics.json\n";
  return differences == 0 ? 0 : 1;
}

}  // namespace autogyro::jobs
