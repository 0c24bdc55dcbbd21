#include "jobs/regress_command.h"

#include <fmt/format.h>
#include <omp.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "batch/batch_executor.h"
#include "batch/worker.h"
#include "core/parameters.h"
#include "core/trim.h"
#include "core/units.h"
#include "jobs/build_info.h"
#include "jobs/cli_checks.h"
#include "jobs/job_spec.h"
#include "jobs/provenance.h"
#include "jobs/regress_compare.h"
#include "jobs/regress_suite.h"
#include "jobs/scenario_file.h"
#include "reports/regression_report.h"
#include "storage/digest.h"
#include "storage/output_files.h"
#include "storage/regression_store.h"
#include "storage/results_store.h"

namespace autogyro::jobs {
namespace {

// "a, b, c" (fmt::join trips GCC 12's -Wstringop-overflow with fmt 9 at -O3).
template <typename Items>
std::string joined(const Items& items) {
  std::string text;
  for (const auto& item : items) text.append(text.empty() ? "" : ", ").append(fmt::format("{}", item));
  return text;
}

namespace fs = std::filesystem;
using autogyro::core::units::kDegree;
constexpr double kLeaseSeconds = 7 * 86400.0;  // the runs are claimed and worked by this process alone

struct Assignment {
  std::string name;
  std::string value;
};

// Validates the --set list as `autogyro simulate --set` does and splits it.
std::vector<Assignment> parse_assignments(const std::vector<std::string>& assignments) {
  core::AutogyroParameters parameters;
  core::apply_assignments(parameters, assignments);  // @throws ParameterError naming the parameter
  std::vector<Assignment> parsed;
  for (const std::string& text : assignments) {
    const std::size_t equals = text.find('=');
    parsed.push_back({text.substr(0, equals), text.substr(equals + 1)});
  }
  return parsed;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SpecError(fmt::format("cannot read '{}'", path));
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string provenance_json(const Suite& suite, const RegressArguments& arguments, int threads) {
  nlohmann::json provenance = base_provenance();
  provenance["threads"] = threads;
  provenance["suite_file"] = suite.source;
  provenance["suite_sha256"] = suite.hash;
  provenance["set"] = arguments.assignments;
  return provenance.dump();
}

// Sets every override in `model` (a [model] table).
void apply_to_model_table(toml::table& parent, const std::vector<Assignment>& assignments) {
  if (assignments.empty()) return;
  if (!parent.contains("model")) parent.insert("model", toml::table{});
  toml::table* model = parent["model"].as_table();
  if (model == nullptr) throw SpecError("[model] is not a table");
  for (const Assignment& assignment : assignments) model->insert_or_assign(assignment.name, assignment.value);
}

std::string toml_text(const toml::table& table) {
  std::ostringstream text;
  text << toml::toml_formatter(table) << "\n";
  return text.str();
}

// The job spec text of a case: a job case's spec, or a scenario wrapped as a job of one run that
// keeps the scenario's own wind seed; overrides applied.
std::string case_job_text(const SuiteCase& suite_case, const std::vector<Assignment>& assignments) {
  const std::string original = read_file(suite_case.path);
  if (suite_case.kind == CaseKind::kJob && assignments.empty() && suite_case.duration_s <= 0 && suite_case.runs <= 0) {
    return original;
  }
  toml::table root;
  if (suite_case.kind == CaseKind::kJob) {
    root = parse_toml(original, suite_case.path);
    if (!root.contains("scenario")) root.insert("scenario", toml::table{});
    if (suite_case.runs > 0) {
      if (!root.contains("job")) root.insert("job", toml::table{});
      toml::table* job = root["job"].as_table();
      if (job == nullptr) throw SpecError(suite_case.path + ": [job] is not a table");
      job->insert_or_assign("runs", suite_case.runs);
    }
  } else {
    toml::table scenario = parse_toml(original, suite_case.path);
    toml::table job;
    job.insert("name", suite_case.name);
    job.insert("runs", 1);
    job.insert("seed", 1);
    job.insert("vary_wind_seed", false);
    root.insert("job", job);
    root.insert("scenario", scenario);
    toml::table record;
    record.insert("series_period_s", 10.0);
    root.insert("record", record);
  }
  toml::table* scenario = root["scenario"].as_table();
  if (scenario == nullptr) throw SpecError(suite_case.path + ": [scenario] is not a table");
  if (suite_case.duration_s > 0) scenario->insert_or_assign("duration_s", suite_case.duration_s);
  apply_to_model_table(*scenario, assignments);
  return toml_text(root);
}

RunOutcome outcome_of(const storage::RunResultRecord& record) {
  RunOutcome outcome;
  outcome.run_index = record.run_index;
  outcome.failed = record.failed;
  outcome.failure_reason = record.failure_reason;
  for (const storage::Metric& metric : record.metrics) outcome.metrics.emplace_back(metric.name, metric.value);
  outcome.wall_time_s = record.wall_time_s;
  if (!record.solver_json.empty()) {
    const nlohmann::json solver = nlohmann::json::parse(record.solver_json, nullptr, false);
    if (solver.is_object()) {
      outcome.steps = solver.value("steps", 0.0);
      outcome.rhs_evaluations = solver.value("rhs_evaluations", 0.0);
    }
  }
  return outcome;
}

struct PreparedCase {
  std::size_t index = 0;  // in the suite
  JobSpec spec;
  std::int64_t job_id = 0;
  std::vector<RunOutcome> outcomes;
};

// The trim points of an equilibrium case as the metrics of one run.
RunOutcome run_equilibrium_case(const SuiteCase& suite_case, const std::vector<std::string>& assignments, int threads) {
  core::AutogyroParameters parameters;
  core::apply_assignments(parameters, assignments);
  const core::AutogyroModel model(parameters);
  std::vector<double> betas;
  for (double beta : suite_case.betas_deg) betas.push_back(beta * kDegree);
  const std::size_t wind_count = suite_case.winds_m_s.size();
  std::vector<std::vector<core::TrimPoint>> sweeps(wind_count);
  std::vector<std::string> errors(wind_count);
  const auto start = std::chrono::steady_clock::now();
#pragma omp parallel for schedule(dynamic) num_threads(threads)
  for (long w = 0; w < static_cast<long>(wind_count); ++w) {
    try {
      sweeps[w] = core::solve_trim_sweep(model, suite_case.winds_m_s[w], betas);
    } catch (const std::exception& error) {
      errors[w] = error.what();
    } catch (...) {
      errors[w] = "an exception that is not a std::exception";
    }
  }
  RunOutcome outcome;
  outcome.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (std::size_t w = 0; w < wind_count; ++w) {
    if (!errors[w].empty()) {
      outcome.failed = true;
      outcome.failure_reason += fmt::format("{}trim at {} m/s failed: {}", outcome.failure_reason.empty() ? "" : "; ",
                                            suite_case.winds_m_s[w], errors[w]);
      continue;
    }
    const std::string wind = fmt::format("w{:g}_", suite_case.winds_m_s[w]);
    const core::TrimPoint* best = nullptr;
    for (const core::TrimPoint& point : sweeps[w]) {
      const std::string prefix = wind + fmt::format("b{:g}_", point.pitch_rad / kDegree);
      const double nan = std::nan("");
      outcome.metrics.emplace_back(prefix + "feasible", point.feasible ? 1.0 : 0.0);
      outcome.metrics.emplace_back(prefix + "z_m", point.feasible ? point.z_m : nan);
      outcome.metrics.emplace_back(prefix + "x_m", point.feasible ? point.x_m : nan);
      outcome.metrics.emplace_back(prefix + "tension_n", point.feasible ? point.tension_n : nan);
      outcome.metrics.emplace_back(prefix + "mu", point.feasible ? point.advance_ratio : nan);
      outcome.metrics.emplace_back(prefix + "rotor_speed_rad_s", point.feasible ? point.rotor_speed_rad_s : nan);
      outcome.metrics.emplace_back(prefix + "thrust_n", point.feasible ? point.thrust_n : nan);
      // Cost: blade revolutions integrated (in 1 deg grid equivalents), the trim's unit of work.
      outcome.rhs_evaluations += point.blade_revolutions;
      if (point.feasible && (best == nullptr || point.z_m > best->z_m)) best = &point;
    }
    outcome.metrics.emplace_back(wind + "beta_zmax_deg", best != nullptr ? best->pitch_rad / kDegree : std::nan(""));
    outcome.metrics.emplace_back(wind + "z_max_m", best != nullptr ? best->z_m : std::nan(""));
  }
  return outcome;
}

std::string equilibrium_spec_text(const SuiteCase& suite_case, const std::vector<std::string>& assignments) {
  toml::table equilibrium;
  toml::array winds, betas, set;
  for (double wind : suite_case.winds_m_s) winds.push_back(wind);
  for (double beta : suite_case.betas_deg) betas.push_back(beta);
  for (const std::string& assignment : assignments) set.push_back(assignment);
  equilibrium.insert("name", suite_case.name);
  equilibrium.insert("method", "trim");
  equilibrium.insert("winds_m_s", winds);
  equilibrium.insert("beta_deg", betas);
  equilibrium.insert("set", set);
  toml::table root;
  root.insert("equilibrium", equilibrium);
  return toml_text(root);
}

// Runs every case; returns the snapshots in suite order. A case that cannot run gets ran = false.
std::vector<storage::CaseSnapshot> run_suite(const Suite& suite, const RegressArguments& arguments,
                                             const std::vector<Assignment>& assignments, storage::ResultsStore& store,
                                             const std::string& provenance, int threads, std::ostream& err) {
  std::vector<storage::CaseSnapshot> snapshots(suite.cases.size());
  std::vector<bool> done(suite.cases.size(), false);
  const auto fail_case = [&](std::size_t k, const std::string& message) {
    snapshots[k].name = suite.cases[k].name;
    snapshots[k].kind = to_string(suite.cases[k].kind);
    snapshots[k].ran = false;
    snapshots[k].message = message;
    done[k] = true;
  };
  const std::string worker_id = batch::make_worker_id();

  // Flights: every run of every scenario and job case in one batch on the threads.
  std::vector<PreparedCase> prepared;
  std::map<std::int64_t, std::size_t> by_job;
  std::int64_t run_count = 0;
  for (std::size_t k = 0; k < suite.cases.size(); ++k) {
    const SuiteCase& suite_case = suite.cases[k];
    if (suite_case.kind == CaseKind::kEquilibrium) continue;
    try {
      PreparedCase entry;
      entry.index = k;
      const std::string text = case_job_text(suite_case, assignments);
      entry.spec = parse_job_spec(text, suite_case.path);
      storage::JobRecord job;
      job.kind = suite_case.kind == CaseKind::kJob ? storage::JobKind::kBatch : storage::JobKind::kSimulation;
      job.name = fmt::format("regress {}/{}", suite.name, suite_case.name);
      job.spec_text = text;
      job.spec_hash = entry.spec.hash;
      job.job_seed = entry.spec.seed;
      job.provenance_json = provenance;
      std::vector<storage::RunSeed> seeds;
      for (const RunDesign& design : design_runs(entry.spec)) seeds.push_back({design.seed, design.parameters_json});
      entry.job_id = store.create_job(job, static_cast<std::int64_t>(seeds.size()), seeds);
      run_count += static_cast<std::int64_t>(seeds.size());
      by_job[entry.job_id] = prepared.size();
      prepared.push_back(std::move(entry));
    } catch (const std::exception& error) {
      fail_case(k, error.what());
    }
  }
  if (run_count > 0) {
    // The cases' jobs run in this process through the same worker as `autogyro run`, in one claim
    // (every run of every case on the threads at once). Its model cache stays in memory (no build
    // revision): a stored maximum would hide the cost the suite tracks.
    batch::WorkerOptions options;
    options.database_path = store.path();
    options.threads = threads;
    options.once = true;
    for (const PreparedCase& entry : prepared) options.job_ids.push_back(entry.job_id);
    options.lease_seconds = kLeaseSeconds;
    options.claim_batch = run_count;
    options.store_batch = static_cast<std::size_t>(run_count);
    options.worker_id = worker_id;
    options.handle_signals = false;
    options.progress_label = "regress " + suite.name;
    options.on_stored = [&](const std::vector<storage::RunResultRecord>& results, const std::vector<storage::ResultOutcome>&) {
      for (const storage::RunResultRecord& record : results) {
        prepared[by_job.at(record.job_id)].outcomes.push_back(outcome_of(record));
      }
    };
    std::ostringstream summary_line;  // the worker's own summary: regress states its verdicts instead
    batch::run_worker(options, job_spec_preparer(), summary_line, err);
  }
  for (PreparedCase& entry : prepared) {
    const SuiteCase& suite_case = suite.cases[entry.index];
    try {
      snapshots[entry.index] = snapshot_runs(suite_case.name, suite_case.kind, entry.job_id, std::move(entry.outcomes),
                                             suite_case.kind == CaseKind::kJob);
      done[entry.index] = true;
    } catch (const std::exception& error) {
      fail_case(entry.index, error.what());
    }
  }

  // Equilibrium maps.
  for (std::size_t k = 0; k < suite.cases.size(); ++k) {
    const SuiteCase& suite_case = suite.cases[k];
    if (suite_case.kind != CaseKind::kEquilibrium) continue;
    try {
      err << fmt::format("regress {}: equilibrium {} ({} winds x {} pitch angles)\n", suite.name, suite_case.name,
                         suite_case.winds_m_s.size(), suite_case.betas_deg.size());
      const RunOutcome outcome = run_equilibrium_case(suite_case, arguments.assignments, threads);
      storage::JobRecord job;
      job.kind = storage::JobKind::kRegression;
      job.name = fmt::format("regress {}/{}", suite.name, suite_case.name);
      job.spec_text = equilibrium_spec_text(suite_case, arguments.assignments);
      job.spec_hash = storage::sha256_hex(job.spec_text);
      job.provenance_json = provenance;
      const std::int64_t job_id = store.create_job(job, 1, {{0, ""}});
      const std::vector<storage::ClaimedRun> claimed = store.claim_runs(worker_id, kLeaseSeconds, 1, job_id);
      storage::RunResultRecord record = storage::result_for(claimed.at(0));
      record.failed = outcome.failed;
      record.failure_reason = outcome.failure_reason;
      for (const auto& [name, value] : outcome.metrics) record.metrics.push_back({name, value});
      record.wall_time_s = outcome.wall_time_s;
      record.solver_json = nlohmann::json{{"method", "trim"}, {"steps", 0}, {"rhs_evaluations", outcome.rhs_evaluations}}.dump();
      store.store_results({record});
      snapshots[k] = snapshot_runs(suite_case.name, suite_case.kind, job_id, {outcome}, false);
      done[k] = true;
    } catch (const std::exception& error) {
      fail_case(k, error.what());
    }
  }
  return snapshots;
}

std::string format_number(double value) { return std::isfinite(value) ? fmt::format("{:.6g}", value) : "-"; }

void print_verdict(const storage::CaseVerdict& verdict, std::ostream& out) {
  std::size_t results = 0;
  for (const storage::ComparedQuantity& quantity : verdict.quantities) results += quantity.category != "cost";
  std::string worst;
  if (!verdict.worst_name.empty()) worst = fmt::format(", worst: {} rel {:.2g}", verdict.worst_name, verdict.worst_relative);
  out << fmt::format("{:<5} {}  ({} quantities{}{})\n", verdict.verdict, verdict.name, results, worst,
                     verdict.bitwise_identical ? ", bitwise identical" : "");
  if (verdict.verdict == "PASS") {
    if (verdict.message.rfind(kFailsAsBaseline, 0) == 0) out << "      " << verdict.message << "\n";  // flagged
    return;
  }
  out << "      " << verdict.message << "\n";
  std::vector<const storage::ComparedQuantity*> offenders;
  for (const storage::ComparedQuantity& quantity : verdict.quantities) {
    if (quantity.verdict != "PASS") offenders.push_back(&quantity);
  }
  const auto ratio = [](const storage::ComparedQuantity* q) {
    if (q->verdict == "FAIL" || std::isnan(q->difference)) return 1e308;
    return q->tolerance > 0 ? std::fabs(q->difference) / q->tolerance : 1e300;
  };
  std::stable_sort(offenders.begin(), offenders.end(), [&](const auto* a, const auto* b) { return ratio(a) > ratio(b); });
  for (std::size_t k = 0; k < std::min<std::size_t>(offenders.size(), 8); ++k) {
    const storage::ComparedQuantity& q = *offenders[k];
    out << fmt::format("      {} {}: baseline {} current {} difference {} (tolerance {}){}\n", q.verdict, q.name,
                       format_number(q.baseline), format_number(q.current), format_number(q.difference),
                       format_number(q.tolerance), q.note.empty() ? "" : "; " + q.note);
  }
  if (offenders.size() > 8) out << fmt::format("      ... and {} more (see the report)\n", offenders.size() - 8);
}

std::string default_report_path(const std::string& database_path, const std::string& baseline) {
  const fs::path directory = fs::path(database_path).parent_path();
  return (directory / fmt::format("regress-{}.html", baseline)).string();
}

// The baseline to compare with, from the database or imported from the suite's baseline file.
// @throws std::invalid_argument naming the baseline, the database and the file looked for.
storage::BaselineRecord resolve_baseline(const Suite& suite, const RegressArguments& arguments,
                                         storage::ResultsStore& store, std::ostream& err) {
  std::optional<storage::BaselineRecord> stored = storage::find_baseline(store.database(), arguments.baseline);
  std::string file;
  if (!suite.baseline_dir.empty()) file = baseline_file_path(suite.baseline_dir, arguments.baseline);
  if (!file.empty() && fs::is_regular_file(file)) {
    storage::BaselineRecord from_file = baseline_from_json(read_file(file), file);
    if (from_file.name != arguments.baseline) {
      throw SpecError(fmt::format("{}: holds baseline '{}', not '{}'", file, from_file.name, arguments.baseline));
    }
    if (!stored || from_file.created_at > stored->created_at) {
      const bool replaced = storage::store_baseline(store, from_file).replaced;
      err << fmt::format("imported baseline '{}' from {} into {}{}\n", arguments.baseline, file, arguments.database_path,
                         replaced ? " (replacing an older one of that name)" : "");
      stored = storage::find_baseline(store.database(), arguments.baseline);
    }
  }
  if (!stored) {
    const std::vector<std::string> names = storage::baseline_names(store.database());
    throw std::invalid_argument(fmt::format(
        "--baseline: unknown baseline '{}': not in '{}' ({}){}; record it with --update-baseline", arguments.baseline,
        arguments.database_path, names.empty() ? "it holds no baselines" : fmt::format("it holds {}", joined(names)),
        file.empty() ? ", and the suite sets no baseline_dir" : fmt::format(", and there is no file '{}'", file)));
  }
  return *stored;
}

}  // namespace

void add_regress_options(CLI::App& command, RegressArguments& arguments) {
  command.add_option("suite", arguments.suite_path, "Regression suite (TOML), e.g. examples/ci-suite.toml")->required();
  command.add_option("--baseline", arguments.baseline, "Baseline name to compare with (or to record)")->required();
  command.add_option("--db", arguments.database_path, "Results database (SQLite)")->capture_default_str();
  command.add_flag("--update-baseline", arguments.update_baseline,
                   "Run the suite and record the result as the baseline (also <baseline_dir>/<NAME>.json)");
  command.add_option("--out", arguments.out_html, "Report page (default: regress-<NAME>.html beside the database)");
  command.add_option("--threads", arguments.threads, "OpenMP threads (0: every core)")->check(thread_count_check());
  command.add_option("--set", arguments.assignments, "Model parameter name=value in every case (repeatable)");
}

int run_regress(const RegressArguments& arguments, std::ostream& out, std::ostream& err) {
  const auto start = std::chrono::steady_clock::now();
  if (arguments.baseline.empty() || arguments.baseline.find_first_of("/\\") != std::string::npos) {
    throw std::invalid_argument(fmt::format("--baseline '{}' is not allowed: expected a non-empty name without '/'",
                                            arguments.baseline));
  }
  const std::vector<Assignment> assignments = parse_assignments(arguments.assignments);
  const Suite suite = load_suite_file(arguments.suite_path);
  const std::string report_path = arguments.out_html.empty() ? default_report_path(arguments.database_path, arguments.baseline)
                                                             : arguments.out_html;
  const std::string baseline_file = suite.baseline_dir.empty() ? std::string() : baseline_file_path(suite.baseline_dir, arguments.baseline);
  {  // every output checked before any case runs (storage/output_files.h)
    storage::OutputPlan plan;
    plan.input("the suite file", arguments.suite_path);
    for (const SuiteCase& suite_case : suite.cases) {
      if (!suite_case.path.empty()) plan.input("the case file of '" + suite_case.name + "'", suite_case.path);
    }
    plan.database("--db", arguments.database_path);
    plan.page(arguments.out_html.empty() ? "the report page (default)" : "--out", report_path, storage::OutputPlan::Folder::kCreate);
    if (!baseline_file.empty()) {
      if (arguments.update_baseline) plan.file("--update-baseline (the baseline file)", baseline_file, storage::OutputPlan::Folder::kCreate);
      else plan.input("the baseline file", baseline_file);
    }
    plan.check();
  }
  storage::ResultsStore store(arguments.database_path);
  std::optional<storage::BaselineRecord> baseline;
  if (!arguments.update_baseline) baseline = resolve_baseline(suite, arguments, store, err);
  if (baseline && baseline->suite_hash != suite.hash) {
    err << fmt::format("note: baseline '{}' was recorded with another version of the suite or its case files\n",
                       baseline->name);
  }
  const int threads = batch::resolve_thread_count(arguments.threads);
  const std::string provenance = provenance_json(suite, arguments, threads);
  const std::vector<storage::CaseSnapshot> snapshots = run_suite(suite, arguments, assignments, store, provenance, threads, err);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  if (arguments.update_baseline) {
    storage::BaselineRecord record;
    record.name = arguments.baseline;
    record.suite_name = suite.name;
    record.suite_hash = suite.hash;
    record.created_at = storage::wall_clock_seconds();
    record.provenance_json = provenance;
    record.cases = snapshots;
    const storage::StoredBaseline stored = storage::store_baseline(store, record);
    int not_run = 0;
    for (const storage::CaseSnapshot& snapshot : snapshots) {
      out << fmt::format("{:<5} {}  ({} quantities, {} runs, {} failed){}\n", snapshot.ran ? "RAN" : "FAIL", snapshot.name,
                         snapshot.quantities.size(), snapshot.run_count, snapshot.failed_count,
                         snapshot.ran ? "" : ": " + snapshot.message);
      not_run += snapshot.ran ? 0 : 1;
    }
    out << fmt::format("{} baseline '{}' of suite '{}' in {} ({} cases) in {:.1f} s\n",
                       stored.replaced ? "replaced" : "recorded", record.name, suite.name, arguments.database_path,
                       snapshots.size(), elapsed);
    if (!baseline_file.empty()) {
      write_baseline_file(baseline_file, record);
      out << "wrote " << baseline_file << "\n";
    }
    return not_run == 0 ? 0 : 1;
  }

  storage::RegressionRecord regression;
  regression.baseline_name = baseline->name;
  regression.suite_name = suite.name;
  regression.suite_hash = suite.hash;
  regression.created_at = storage::wall_clock_seconds();
  regression.provenance_json = provenance;
  regression.baseline_provenance_json = baseline->provenance_json;
  for (std::size_t k = 0; k < suite.cases.size(); ++k) {
    const storage::CaseSnapshot* base = nullptr;
    for (const storage::CaseSnapshot& candidate : baseline->cases) {
      if (candidate.name == suite.cases[k].name) base = &candidate;
    }
    storage::CaseVerdict verdict = compare_case(suite.cases[k], base, snapshots[k], suite.confidence);
    print_verdict(verdict, out);
    if (verdict.verdict == "PASS") ++regression.pass_count;
    else if (verdict.verdict == "DIFF") ++regression.diff_count;
    else ++regression.fail_count;
    regression.cases.push_back(std::move(verdict));
  }
  for (const storage::CaseSnapshot& candidate : baseline->cases) {
    bool in_suite = false;
    for (const SuiteCase& suite_case : suite.cases) in_suite = in_suite || suite_case.name == candidate.name;
    if (!in_suite) err << fmt::format("note: baseline case '{}' is not in the suite any more\n", candidate.name);
  }
  regression.verdict = regression.fail_count > 0 ? "FAIL" : regression.diff_count > 0 ? "DIFF" : "PASS";
  regression.id = storage::store_regression(store, regression);

  std::string report_note;
  try {
    const reports::RegressionReportFiles files = reports::write_regression_report(regression, report_path);
    report_note = "; report " + files.html_path;
    for (const std::string& warning : files.warnings) err << "report: " << warning << "\n";
  } catch (const std::exception& error) {
    err << "report not written: " << error.what() << "\n";
  }
  out << fmt::format("{}: suite '{}' against baseline '{}': {} PASS, {} DIFF, {} FAIL of {} cases in {:.1f} s (regression {} in {}){}\n",
                     regression.verdict, suite.name, baseline->name, regression.pass_count, regression.diff_count,
                     regression.fail_count, suite.cases.size(), elapsed, regression.id, arguments.database_path, report_note);
  return regression.verdict == "PASS" ? 0 : 1;
}

}  // namespace autogyro::jobs
