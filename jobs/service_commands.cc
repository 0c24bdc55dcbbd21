#include "jobs/service_commands.h"

#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <ostream>
#include <set>
#include <stdexcept>
#include <thread>

#include "batch/worker.h"
#include "batch/progress.h"
#include "batch/worker_support.h"
#include "jobs/build_info.h"
#include "jobs/cli_checks.h"
#include "jobs/job_spec.h"
#include "jobs/job_status.h"
#include "jobs/provenance.h"
#include "jobs/scenario_file.h"
#include "storage/output_files.h"
#include "storage/results_store.h"

namespace autogyro::jobs {
namespace {

void add_database_option(CLI::App& command, std::string& path) {
  command.add_option("--db", path, "Results database (SQLite)")->capture_default_str();
}

void add_job_argument(CLI::App& command, std::int64_t& job, bool required) {
  CLI::Option* option = command.add_option("job", job, "Job id (see autogyro status)")->check(whole_number_check("a job id", 1));
  if (required) option->required();
}

std::string provenance_json(const JobSpec& spec, const std::string& spec_path) {
  nlohmann::json provenance = base_provenance();
  provenance["spec_file"] = spec_path;
  provenance["spec_sha256"] = spec.hash;
  return provenance.dump();
}

// The job's summary, or std::invalid_argument naming the job and the database.
storage::JobSummary require_job(storage::ResultsReader& reader, std::int64_t job_id, const std::string& database_path) {
  if (std::optional<storage::JobSummary> summary = reader.job_summary(job_id)) return *summary;
  const std::vector<storage::JobSummary> jobs = reader.job_summaries();
  const std::string known = jobs.empty() ? "it holds no jobs"
                                         : fmt::format("it holds jobs {}..{}", jobs.front().job.id, jobs.back().job.id);
  throw std::invalid_argument(fmt::format("no job {} in '{}' ({})", job_id, database_path, known));
}

std::string status_line(const storage::JobSummary& s) {
  return fmt::format("job {} '{}' ({}, {}): {} runs: {} pending, {} running, {} done, {} failed, {} cancelled", s.job.id,
                     s.job.name, storage::to_string(s.job.kind), storage::to_string(s.job.status), s.job.run_count, s.pending,
                     s.running, s.done, s.failed, s.cancelled);
}

void print_metric_summary(storage::ResultsReader& reader, std::int64_t job_id, std::ostream& out) {
  std::set<std::int64_t> done;
  for (const storage::RunRecord& run : reader.runs(job_id)) {
    if (run.status == storage::RunStatus::kDone) done.insert(run.run_index);
  }
  if (done.empty()) {
    out << "  no run done: no metric summary\n";
    return;
  }
  out << fmt::format("    {:<34} {:>12} {:>12} {:>12} {:>12}\n", fmt::format("over {} done run{}", done.size(), done.size() == 1 ? "" : "s"),
                     "mean", "min", "max", "runs");
  for (const char* name : {"e_zmax_rms_m", "tension_max_n", "altitude_deficit_mean_m"}) {
    double sum = 0, minimum = std::numeric_limits<double>::infinity(), maximum = -minimum;
    std::int64_t count = 0;
    for (const auto& [run_index, value] : reader.metric_values(job_id, name)) {
      if (!done.count(run_index) || !value) continue;
      sum += *value;
      minimum = std::min(minimum, *value);
      maximum = std::max(maximum, *value);
      ++count;
    }
    if (count == 0) {
      out << fmt::format("    {:<34} {:>12}\n", name, "(none)");
    } else {
      out << fmt::format("    {:<34} {:>12.6g} {:>12.6g} {:>12.6g} {:>12}\n", name, sum / static_cast<double>(count), minimum,
                         maximum, count);
    }
  }
}

}  // namespace

// ---- options ---------------------------------------------------------------------------------------

void add_submit_options(CLI::App& command, SubmitArguments& arguments) {
  command.add_option("spec", arguments.spec_path, "Job spec (TOML), e.g. examples/seed-paper-robustness.toml")->required();
  add_database_option(command, arguments.database_path);
}

void add_worker_options(CLI::App& command, WorkerArguments& arguments) {
  add_database_option(command, arguments.database_path);
  command.add_option("--threads", arguments.threads, "Simulations in parallel (0: one per core; with --mpi: per rank, default 1)")
      ->check(thread_count_check());
  command.add_flag("--once", arguments.once, "Exit when nothing is pending (default: keep polling for new jobs)");
  command.add_option("--job", arguments.job, "Work on this job only")->check(whole_number_check("a job id", 1));
  command.add_flag("--mpi", arguments.mpi, "Distribute over MPI ranks (under mpirun): rank 0 writes, the others compute");
  command.add_option("--lease-seconds", arguments.lease_seconds, "Lease of a claimed run [s]")
      ->check(CLI::Range(0.1, 86400.0))
      ->group("");
  command.add_flag("--accept-failures", arguments.accept_failures,
                   "Exit 0 when runs this worker executed failed (default: exit 1; Monte Carlo batches where failures are results)");
}

void add_status_options(CLI::App& command, StatusArguments& arguments) {
  add_job_argument(command, arguments.job, false);
  add_database_option(command, arguments.database_path);
  command.add_flag("--json", arguments.json, "Print JSON instead of a table");
  command
      .add_option("--watch", arguments.watch_text,
                  "Refresh every SECONDS (default 2) until every job shown is finished (exit 0) or Ctrl-C (exit 130)")
      ->expected(0, 1)
      ->type_name("[SECONDS]");
  command.parse_complete_callback([&arguments, &command] {
    arguments.watch = command.get_option("--watch")->count() > 0;
    arguments.redraw = isatty(STDOUT_FILENO) != 0 && !batch::running_in_ci();
  });
}

void add_cancel_options(CLI::App& command, JobArguments& arguments) {
  add_job_argument(command, arguments.job, true);
  add_database_option(command, arguments.database_path);
}

void add_resume_options(CLI::App& command, JobArguments& arguments) { add_cancel_options(command, arguments); }

void add_run_options(CLI::App& command, RunArguments& arguments) {
  command.add_option("spec", arguments.spec_path, "Job spec (TOML)")->required();
  add_database_option(command, arguments.database_path);
  command.add_option("--threads", arguments.threads, "Simulations in parallel (0: one per core)")->check(thread_count_check());
  command.add_option("--lease-seconds", arguments.lease_seconds, "Lease of a claimed run [s]")
      ->check(CLI::Range(0.1, 86400.0))
      ->group("");
  command.add_flag("--accept-failures", arguments.accept_failures,
                   "Exit 0 when runs of the job failed (default: exit 1; Monte Carlo batches where failures are results)");
}

// ---- commands --------------------------------------------------------------------------------------

std::int64_t submit_job_file(const std::string& spec_path, const std::string& database_path) {
  check_toml_file(spec_path);  // a directory, a missing or an oversized file: refused as simulate does
  storage::OutputPlan plan;     // the database is never the spec (storage/output_files.h)
  plan.input("the job spec", spec_path);
  plan.database("--db", database_path);
  plan.check();
  return submit_job_spec(load_job_spec_file(spec_path), spec_path, database_path);  // validated before the database is touched
}

std::int64_t submit_job_spec(const JobSpec& spec, const std::string& origin, const std::string& database_path) {
  const std::vector<RunDesign> designs = design_runs(spec);
  std::vector<storage::RunSeed> seeds;
  seeds.reserve(designs.size());
  for (const RunDesign& design : designs) seeds.push_back({design.seed, design.parameters_json});
  storage::JobRecord job;
  job.kind = storage::JobKind::kBatch;
  job.name = spec.name;
  job.spec_text = spec.text;
  job.spec_hash = spec.hash;
  job.job_seed = spec.seed;
  job.provenance_json = provenance_json(spec, origin);
  storage::ResultsStore store(database_path);
  return store.create_job(job, static_cast<std::int64_t>(seeds.size()), seeds);
}

int run_submit(const SubmitArguments& arguments, std::ostream& out, std::ostream& err) {
  const std::int64_t id = submit_job_file(arguments.spec_path, arguments.database_path);
  storage::ResultsReader reader(arguments.database_path);
  const storage::JobSummary summary = require_job(reader, id, arguments.database_path);
  err << fmt::format("submitted job {} '{}': {} runs to '{}'; work them with: autogyro worker --db {}\n", id,
                     summary.job.name, summary.job.run_count, arguments.database_path, arguments.database_path);
  out << id << "\n";
  return 0;
}

int run_worker_command(const WorkerArguments& arguments, std::ostream& out, std::ostream& err) {
  batch::WorkerOptions options;
  options.database_path = arguments.database_path;
  options.threads = arguments.threads;
  options.once = arguments.once;
  if (arguments.job > 0) options.job_id = arguments.job;
  options.mpi = arguments.mpi;
  options.lease_seconds = arguments.lease_seconds;
  options.model_revision = build_git_commit();
  if (!options.mpi && options.job_id) {
    batch::detail::require_existing_database(options.database_path);
    storage::ResultsReader reader(options.database_path);
    require_job(reader, *options.job_id, options.database_path);
  }
  const batch::WorkerSummary summary = batch::run_worker(options, job_spec_preparer(), out, err);
  if (summary.failed > 0 && !arguments.accept_failures) {
    err << fmt::format("autogyro worker: {} run{} failed: exit 1 (--accept-failures exits 0; see autogyro status)\n",
                       summary.failed, summary.failed == 1 ? "" : "s");
    return 1;
  }
  return 0;
}

namespace {

// A job is finished when none of its runs is pending or running (a campaign: when it is no longer active).
bool finished(const storage::JobSummary& job) {
  if (job.job.kind == storage::JobKind::kCampaign) return job.job.status != storage::JobStatus::kActive;
  return job.pending + job.running == 0;
}

// The jobs asked for, as they are now.
std::vector<storage::JobSummary> selected_jobs(const StatusArguments& arguments, storage::ResultsReader& reader) {
  if (arguments.job > 0) return {require_job(reader, arguments.job, arguments.database_path)};
  return reader.job_summaries();
}

// One status: the table of counts, then each job's times, throughput, ETA, failures and leases.
std::string status_text(const StatusArguments& arguments, const std::vector<storage::JobSummary>& jobs,
                        storage::ResultsReader& reader, double now_s) {
  if (arguments.json) {
    nlohmann::json document = {{"database", arguments.database_path}, {"now_utc", iso8601_utc(now_s)}, {"jobs", nlohmann::json::array()}};
    for (const storage::JobSummary& job : jobs) document["jobs"].push_back(job_status_json(job_status(reader, job, now_s)));
    return document.dump(2) + "\n";
  }
  if (jobs.empty()) return "no jobs in '" + arguments.database_path + "'\n";
  std::string text = fmt::format("{:>5}  {:<24} {:<10} {:<9} {:>7} {:>8} {:>8} {:>7} {:>7} {:>9}\n", "id", "name", "kind", "status",
                                 "runs", "pending", "running", "done", "failed", "cancelled");
  for (const storage::JobSummary& s : jobs) {
    text += fmt::format("{:>5}  {:<24} {:<10} {:<9} {:>7} {:>8} {:>8} {:>7} {:>7} {:>9}\n", s.job.id, s.job.name,
                        storage::to_string(s.job.kind), storage::to_string(s.job.status), s.job.run_count, s.pending, s.running,
                        s.done, s.failed, s.cancelled);
  }
  for (const storage::JobSummary& job : jobs) text += "\n" + format_job_status(job_status(reader, job, now_s));
  return text;
}

}  // namespace

int run_status(const StatusArguments& arguments, std::ostream& out, std::ostream&) {
  batch::detail::require_existing_database(arguments.database_path);
  double period_s = arguments.watch_seconds;
  if (!arguments.watch_text.empty()) {
    std::size_t used = 0;
    try {
      period_s = std::stod(arguments.watch_text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != arguments.watch_text.size() || !std::isfinite(period_s) || period_s < 0.1 || period_s > 86400) {
      throw std::invalid_argument(
          fmt::format("--watch '{}': expected a refresh period in seconds from 0.1 to 86400", arguments.watch_text));
    }
  }
  storage::ResultsReader reader(arguments.database_path);
  if (!arguments.watch) {
    out << status_text(arguments, selected_jobs(arguments, reader), reader, storage::wall_clock_seconds());
    return 0;
  }
  // --watch: Ctrl-C stops it (130); every job finished ends it (0); a database that goes away
  // (deleted, or replaced by another file) ends it with exit 2.
  batch::detail::SignalGuard signals(true, "autogyro status: stopped");
  const auto identity = [&]() -> std::optional<std::pair<dev_t, ino_t>> {
    struct stat info {};
    if (::stat(arguments.database_path.c_str(), &info) != 0) return std::nullopt;
    return std::pair{info.st_dev, info.st_ino};
  };
  const std::optional<std::pair<dev_t, ino_t>> watched = identity();
  for (;;) {
    if (const auto now = identity(); now != watched) {
      throw std::invalid_argument(fmt::format("--watch: the database '{}' {} while it was watched; stopped",
                                              arguments.database_path, now ? "was replaced by another file" : "was deleted"));
    }
    const double now_s = storage::wall_clock_seconds();
    const std::vector<storage::JobSummary> jobs = selected_jobs(arguments, reader);
    const std::string text = status_text(arguments, jobs, reader, now_s);
    if (arguments.redraw) {
      out << "\x1b[H\x1b[2J" << text << fmt::format("\n(every {} s; Ctrl-C to stop)\n", period_s) << std::flush;
    } else {
      out << "==== autogyro status at " << iso8601_utc(now_s) << " ====\n" << text << std::flush;
    }
    if (std::all_of(jobs.begin(), jobs.end(), finished)) return 0;
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(period_s);
    while (std::chrono::steady_clock::now() < until) {
      if (batch::detail::stop_flag().load()) return 130;
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    if (batch::detail::stop_flag().load()) return 130;
  }
}

int run_cancel(const JobArguments& arguments, std::ostream& out, std::ostream&) {
  batch::detail::require_existing_database(arguments.database_path);
  {
    storage::ResultsReader reader(arguments.database_path);
    require_job(reader, arguments.job, arguments.database_path);
  }
  storage::ResultsStore store(arguments.database_path);
  const std::int64_t cancelled = store.cancel_job(arguments.job);
  out << fmt::format("job {}: {} pending runs cancelled (runs in flight finish and are kept; autogyro resume {} requeues)\n",
                     arguments.job, cancelled, arguments.job);
  return 0;
}

int run_resume(const JobArguments& arguments, std::ostream& out, std::ostream&) {
  batch::detail::require_existing_database(arguments.database_path);
  {
    storage::ResultsReader reader(arguments.database_path);
    require_job(reader, arguments.job, arguments.database_path);
  }
  storage::ResultsStore store(arguments.database_path);
  const std::int64_t requeued = store.resume_job(arguments.job);
  out << fmt::format("job {}: {} cancelled or failed runs requeued; work them with: autogyro worker --job {} --db {}\n",
                     arguments.job, requeued, arguments.job, arguments.database_path);
  return 0;
}

int run_run(const RunArguments& arguments, std::ostream& out, std::ostream& err) {
  const std::int64_t id = submit_job_file(arguments.spec_path, arguments.database_path);
  out << "submitted job " << id << " to '" << arguments.database_path << "'\n";
  batch::WorkerOptions options;
  options.database_path = arguments.database_path;
  options.threads = arguments.threads;
  options.once = true;
  options.job_id = id;
  options.lease_seconds = arguments.lease_seconds;
  options.model_revision = build_git_commit();
  const batch::WorkerSummary summary = batch::run_worker(options, job_spec_preparer(), out, err);

  storage::ResultsReader reader(arguments.database_path);
  const storage::JobSummary job = require_job(reader, id, arguments.database_path);
  out << status_line(job) << "\n";
  print_metric_summary(reader, id, out);
  if (job.failed > 0) out << fmt::format("  {} run{} failed: see autogyro export {} --csv FILE\n", job.failed, job.failed == 1 ? "" : "s", id);
  if (summary.interrupted) {
    out << fmt::format("interrupted: {} runs left; continue with: autogyro worker --job {} --db {}\n", job.pending + job.running,
                       id, arguments.database_path);
    return 130;
  }
  if (job.running > 0) out << fmt::format("  {} runs still running in other workers\n", job.running);
  if (job.failed > 0 && !arguments.accept_failures) {
    err << fmt::format("autogyro run: {} of {} runs failed: exit 1 (--accept-failures exits 0)\n", job.failed,
                       job.job.run_count);
    return 1;
  }
  return 0;
}

}  // namespace autogyro::jobs
