#include "optimize/campaign.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <stdexcept>

#include "batch/flight_runner.h"
#include "batch/progress.h"
#include "batch/seeds.h"
#include "core/turbulent_wind.h"
#include "optimize/nlopt_bridge.h"

namespace autogyro::optimize {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::uint64_t kStartStream = 3;      // random multi-start points
constexpr std::uint64_t kOptimizerStream = 4;  // NLopt's RNG per stage and start
const char* const kCompletedMetric = "flight_completed";  // stored with a flight's metrics (1 / 0)

// Thrown inside the objective to end the campaign (cancel, test hook) or the optimisation
// (watchdog). The bridge carries them across NLopt and rethrows them after it stopped.
struct Interrupted : std::runtime_error {
  using std::runtime_error::runtime_error;
};
struct WatchdogExpired : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string seed_set_name(const char* set, std::size_t count) { return fmt::format("{}[0:{}]", set, count); }

std::string metrics_json(const batch::FlightOutcome& flight) {
  nlohmann::json values = nlohmann::json::object();
  for (const auto& [name, value] : flight.metrics) values[name] = std::isfinite(value) ? nlohmann::json(value) : nlohmann::json();
  values[kCompletedMetric] = flight.completed ? 1 : 0;
  return values.dump();
}

batch::FlightOutcome flight_from_record(const storage::CampaignRunRecord& run) {
  batch::FlightOutcome flight;
  flight.failed = run.failed;
  flight.failure_reason = run.failure_reason;
  flight.wall_time_s = run.wall_time_s;
  if (!run.metrics_json.empty()) {
    const nlohmann::json values = nlohmann::json::parse(run.metrics_json);
    for (const auto& [name, value] : values.items()) {
      if (name == kCompletedMetric) flight.completed = value.get<int>() != 0;
      else flight.metrics[name] = value.is_number() ? value.get<double>() : kNaN;
    }
  }
  return flight;
}

bool better(const PointEvaluation& candidate, const PointEvaluation& incumbent) {
  if (candidate.feasible != incumbent.feasible) return candidate.feasible;
  if (candidate.feasible) return candidate.objective < incumbent.objective;
  if (candidate.violation != incumbent.violation) return candidate.violation < incumbent.violation;
  return candidate.objective < incumbent.objective;
}

std::string gains_text(const TuningOptions& spec, const std::vector<double>& point) {
  std::string text;
  for (std::size_t k = 0; k < spec.variables.size() && k < point.size(); ++k) {
    text += fmt::format("{}{} = {}", k ? ", " : "", spec.variables[k].name, point[k]);  // shortest round-trip
  }
  return text;
}

// Scaled constraints, feasibility and violation from the constraint values (the in-sample
// margin applies on training stages, the plain limit on the validation stage).
void score_constraints(const TuningOptions& spec, PointEvaluation& evaluation) {
  const bool in_sample = evaluation.stage < static_cast<std::int64_t>(spec.stages.size());
  evaluation.scaled_constraints.clear();
  evaluation.feasible = true;
  evaluation.violation = 0.0;
  for (std::size_t c = 0; c < spec.constraints.size(); ++c) {
    const double scaled = spec.constraints[c].scaled(evaluation.constraint_values[c], in_sample);
    evaluation.scaled_constraints.push_back(scaled);
    if (scaled > 0) {
      evaluation.feasible = false;
      evaluation.violation += scaled;
    }
  }
}

// Statistics of a point from its flights (in seed order).
PointEvaluation summarise(const TuningOptions& spec, const std::vector<double>& point, std::int64_t stage,
                          const std::string& seed_set, const std::vector<std::uint64_t>& seeds,
                          const std::vector<batch::FlightOutcome>& flights) {
  PointEvaluation evaluation;
  evaluation.point = point;
  evaluation.stage = stage;
  evaluation.seed_set = seed_set;
  evaluation.seeds = seeds;
  auto value_of = [](const batch::FlightOutcome& flight, const std::string& metric, double failure_value) {
    if (!flight.completed) return failure_value;
    const auto found = flight.metrics.find(metric);
    return found != flight.metrics.end() && std::isfinite(found->second) ? found->second : failure_value;
  };
  evaluation.constraint_samples.resize(spec.constraints.size());
  for (const batch::FlightOutcome& flight : flights) {
    if (flight.failed) ++evaluation.failures;
    evaluation.objective_samples.push_back(value_of(flight, spec.objective.metric, spec.objective.failure_value));
    for (std::size_t c = 0; c < spec.constraints.size(); ++c) {
      const ConstraintSpec& constraint = spec.constraints[c];
      evaluation.constraint_samples[c].push_back(constraint.failure_rate() ? (flight.failed ? 1.0 : 0.0)
                                                                           : value_of(flight, constraint.metric, constraint.failure_value));
    }
  }
  evaluation.objective = evaluate_statistic(spec.objective.statistic, evaluation.objective_samples);
  for (std::size_t c = 0; c < spec.constraints.size(); ++c) {
    evaluation.constraint_values.push_back(evaluate_statistic(spec.constraints[c].statistic, evaluation.constraint_samples[c]));
  }
  score_constraints(spec, evaluation);
  evaluation.status = evaluation.failures > 0 ? "failures" : "ok";
  for (const batch::FlightOutcome& flight : flights) {
    if (flight.failed) {
      evaluation.message = flight.failure_reason;
      break;
    }
  }
  return evaluation;
}

class Campaign {
 public:
  Campaign(const CampaignProblem& problem, storage::ResultsStore& store, const CampaignOptions& options)
      : problem_(problem), spec_(*problem.options), store_(store), options_(options), start_(Clock::now()) {
    if (!problem.scenario_for_point) throw std::invalid_argument("run_campaign: the problem has no scenario_for_point");
    if (problem.reference_gains.size() != spec_.variables.size()) {
      throw std::invalid_argument(fmt::format("run_campaign: {} reference gains for {} variables", problem.reference_gains.size(),
                                              spec_.variables.size()));
    }
    result_.options = spec_;
    if (options.threads < 0) throw std::invalid_argument("threads must be >= 0, got " + std::to_string(options.threads));
    if (options.runner != nullptr) {
      runner_ = options.runner;
    } else {
      own_runner_ = std::make_unique<batch::OpenMpFlightRunner>(options.threads, options.simulator);
      runner_ = own_runner_.get();
    }
    if (spec_.max_time_s > 0) deadline_ = start_ + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(spec_.max_time_s));
  }

  CampaignSummary run() {
    open_campaign();
    if (options_.progress != nullptr) {
      double total = 0;
      for (std::size_t s = 0; s < spec_.stages.size(); ++s) {
        total += static_cast<double>(spec_.max_evaluations[s] * (s == 0 ? spec_.starts : 1));
      }
      total += 1 + (spec_.validation_seeds > 0 ? 2 : 0);
      progress_ = std::make_unique<batch::ProgressReporter>(*options_.progress, "tune " + spec_.name, total, "evaluations");
    }
    try {
      optimise();
      finish();
      result_.status = CampaignStatus::kCompleted;
      store_.set_campaign_done(result_.campaign_id);
    } catch (const Interrupted& stop) {
      result_.status = CampaignStatus::kInterrupted;
      result_.message = stop.what();
    }
    result_.wall_time_s = seconds_since_start();
    if (progress_) {
      progress_->finish(fmt::format("{} computed, {} from the store{}", result_.evaluations_computed, result_.evaluations_reused,
                                    result_.status == CampaignStatus::kInterrupted ? ", interrupted" : ""));
    }
    return result_;
  }

 private:
  double seconds_since_start() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

  void open_campaign() {
    std::vector<std::string> identities = {problem_.hash};
    identities.insert(identities.end(), problem_.former_hashes.begin(), problem_.former_hashes.end());
    for (const std::string& identity : identities) {
      if (identity.empty()) continue;
      if (const auto existing = store_.find_job_by_hash(storage::JobKind::kCampaign, identity)) {
        result_.campaign_id = *existing;
        result_.resumed = true;
        store_.set_campaign_done(*existing, false);
        return;
      }
    }
    storage::JobRecord job;
    job.kind = storage::JobKind::kCampaign;
    job.name = spec_.name;
    job.spec_text = problem_.text;
    job.spec_hash = problem_.hash;
    job.job_seed = spec_.seed;
    job.provenance_json = problem_.provenance_json;
    result_.campaign_id = store_.create_campaign(job);
  }

  // ---- One evaluation ------------------------------------------------------------------------------

  // Checks a simulated flight for the metrics the campaign needs.
  void check_metrics(batch::FlightOutcome& flight) const {
    std::vector<std::string> needed = {spec_.objective.metric};
    for (const ConstraintSpec& constraint : spec_.constraints) {
      if (!constraint.failure_rate()) needed.push_back(constraint.metric);
    }
    if (!flight.completed && !flight.failed) {
      flight.failed = true;
      flight.failure_reason = "the flight did not complete";
    }
    for (const std::string& metric : needed) {
      const auto found = flight.metrics.find(metric);
      if (flight.completed && (found == flight.metrics.end() || !std::isfinite(found->second))) {
        flight.failed = true;
        flight.failure_reason += (flight.failure_reason.empty() ? "" : "; ") + ("metric " + metric + " is not finite");
      }
    }
  }

  void check_stop(bool optimising) {
    if (options_.cancel != nullptr && options_.cancel->load()) throw Interrupted("interrupted (cancelled)");
    if (options_.stop_after_new_evaluations >= 0 && result_.evaluations_computed >= options_.stop_after_new_evaluations) {
      throw Interrupted("interrupted after " + std::to_string(result_.evaluations_computed) + " new evaluations (test hook)");
    }
    if (optimising && deadline_ && Clock::now() >= *deadline_) {
      throw WatchdogExpired(fmt::format("max_time_s = {:g} s reached", spec_.max_time_s));
    }
  }

  PointEvaluation evaluate(const std::vector<double>& point, std::int64_t stage, const std::string& seed_set,
                           const std::vector<std::uint64_t>& seeds, bool optimising) {
    ++result_.evaluations_asked;
    const std::string key = point_key(spec_, point);
    if (const auto stored = store_.find_evaluation(result_.campaign_id, stage, key)) {
      PointEvaluation evaluation = evaluation_from_record(spec_, *stored);
      evaluation.point = point;
      evaluation.seed_set = seed_set;
      evaluation.seeds = seeds;
      ++result_.evaluations_reused;
      report(evaluation);
      return evaluation;
    }
    check_stop(optimising);
    const auto began = Clock::now();

    std::vector<batch::FlightOutcome> flights(seeds.size());
    std::vector<core::ClosedLoopScenario> scenarios;
    std::string invalid;
    try {
      for (std::uint64_t seed : seeds) scenarios.push_back(problem_.scenario_for_point(point, seed));
    } catch (const std::exception& error) {
      invalid = error.what();
    }
    std::vector<std::size_t> todo;
    for (std::size_t i = 0; i < seeds.size(); ++i) {
      if (!invalid.empty()) {
        flights[i].failed = true;
        flights[i].failure_reason = "invalid point: " + invalid;
        continue;
      }
      if (const auto run = store_.find_campaign_run(result_.campaign_id, key, seeds[i])) {
        flights[i] = flight_from_record(*run);
        ++result_.flights_reused;
      } else {
        todo.push_back(i);
      }
    }
    simulate(point, seeds, scenarios, todo, flights);
    result_.flights_computed += static_cast<std::int64_t>(todo.size());

    PointEvaluation evaluation = summarise(spec_, point, stage, seed_set, seeds, flights);
    if (!invalid.empty()) {
      evaluation.status = "invalid";
      evaluation.message = invalid;
    }
    storage::CampaignEvaluationRecord record;
    record.job_id = result_.campaign_id;
    record.stage = stage;
    record.point_key = key;
    record.gains_json = point_json(spec_, point);
    record.seed_set = seed_set;
    record.seed_count = static_cast<std::int64_t>(seeds.size());
    record.objective = evaluation.objective;
    record.feasible = evaluation.feasible;
    record.status = evaluation.status;
    record.failure_count = evaluation.failures;
    record.message = evaluation.message;
    record.wall_time_s = std::chrono::duration<double>(Clock::now() - began).count();
    for (std::size_t c = 0; c < spec_.constraints.size(); ++c) {
      record.constraints.push_back({spec_.constraints[c].name(), evaluation.constraint_values[c], spec_.constraints[c].limit});
    }
    for (std::size_t i = 0; i < seeds.size(); ++i) {
      storage::CampaignRunRecord run;
      run.seed_index = static_cast<std::int64_t>(i);
      run.seed = seeds[i];
      run.failed = flights[i].failed;
      run.failure_reason = flights[i].failed ? (flights[i].failure_reason.empty() ? "failed" : flights[i].failure_reason) : "";
      run.metrics_json = invalid.empty() ? metrics_json(flights[i]) : "";
      run.wall_time_s = flights[i].wall_time_s;
      record.runs.push_back(std::move(run));
    }
    evaluation.evaluation_index = store_.store_evaluation(record);
    ++result_.evaluations_computed;
    report(evaluation);
    return evaluation;
  }

  // The flights of `todo` with the runner (every exception is caught there). A cancel skips the
  // flights not started yet and interrupts the campaign (nothing of the point stored).
  void simulate(const std::vector<double>& point, const std::vector<std::uint64_t>& seeds,
                const std::vector<core::ClosedLoopScenario>& scenarios, const std::vector<std::size_t>& todo,
                std::vector<batch::FlightOutcome>& flights) {
    if (todo.empty()) return;
    const batch::FlightBatch batch{&point, &seeds, &scenarios, todo};
    if (!runner_->fly(batch, flights, options_.cancel)) {
      throw Interrupted("interrupted (cancelled during an evaluation; it was not stored)");
    }
    for (std::size_t i : todo) check_metrics(flights[i]);
  }

  void report(const PointEvaluation& evaluation) {
    if (!stage_best_ || stage_best_->stage != evaluation.stage || better(evaluation, *stage_best_)) stage_best_ = evaluation;
    if (!progress_) return;
    const bool validation = evaluation.stage >= static_cast<std::int64_t>(spec_.stages.size());
    std::string detail = fmt::format("{}: {} {:.4g}", validation ? std::string("validation") : fmt::format("stage {}", evaluation.stage + 1),
                                     spec_.objective.describe(), evaluation.objective);
    const PointEvaluation* best = stage_best_ ? &*stage_best_ : nullptr;
    if (best != nullptr) {
      detail += fmt::format(", best {:.4g} ({})", best->objective, best->feasible ? "feasible" : "infeasible");
      // The limit the best point is judged against: in sample the limit less its margin.
      const bool in_sample = best->stage < static_cast<std::int64_t>(spec_.stages.size());
      for (std::size_t c = 0; c < spec_.constraints.size(); ++c) {
        const ConstraintSpec& constraint = spec_.constraints[c];
        const double applied = constraint.effective_limit(in_sample);
        const std::string margin = applied == constraint.limit
                                       ? std::string()
                                       : fmt::format(" (limit {} less the {} % in-sample margin)", constraint.limit,
                                                     100 * constraint.in_sample_margin);
        const double value = best->constraint_values[c];
        std::string value_text = fmt::format("{:.6g}", value);
        if (value != applied && value_text == fmt::format("{:.6g}", applied)) value_text = fmt::format("{}", value);  // no "x <= x VIOLATED"
        detail += fmt::format(", {} {} <= {}{} {}", constraint.name(), value_text, applied, margin,
                              best->scaled_constraints[c] <= 0 ? "ok" : "VIOLATED");
      }
    }
    detail += fmt::format(", {} from the store", result_.evaluations_reused);
    progress_->update(static_cast<double>(result_.evaluations_asked), detail);
  }

  // ---- Optimisation --------------------------------------------------------------------------------

  struct StageRun {
    std::int64_t stage;
    std::string seed_set;
    std::vector<std::uint64_t> seeds;
    std::optional<PointEvaluation> best;
    std::vector<double> best_unit;
  };

  void optimise() {
    const std::size_t n = spec_.variables.size();
    std::vector<double> previous_best_unit;
    for (std::size_t s = 0; s < spec_.stages.size(); ++s) {
      StageRun stage{static_cast<std::int64_t>(s), seed_set_name("training", static_cast<std::size_t>(spec_.stages[s])),
                     training_seeds(spec_, static_cast<std::size_t>(spec_.stages[s])), std::nullopt, {}};
      StageSummary summary;
      summary.seeds = spec_.stages[s];
      const std::int64_t starts = s == 0 ? spec_.starts : 1;
      const std::int64_t asked_before = result_.evaluations_asked;
      stage_best_.reset();
      for (std::int64_t j = 0; j < starts && !result_.watchdog_fired; ++j) {
        std::vector<double> start(n);
        if (s > 0) {
          start = previous_best_unit;
        } else if (j == 0) {
          for (std::size_t k = 0; k < n; ++k) start[k] = std::clamp(spec_.variables[k].to_unit(spec_.variables[k].initial), 0.0, 1.0);
        } else {
          core::PortableRandom random(batch::derive_stream_seed(batch::mix64(spec_.seed), kStartStream + 1000 * static_cast<std::uint64_t>(j)));
          for (double& u : start) u = random.uniform();
        }
        summary.terminations.push_back(run_optimizer(stage, start, s, j));
      }
      summary.evaluations = result_.evaluations_asked - asked_before;
      if (!stage.best) break;  // the watchdog fired before this stage evaluated anything
      summary.best = *stage.best;
      result_.stages.push_back(summary);
      previous_best_unit = stage.best_unit;
      last_stage_ = stage;
      if (result_.watchdog_fired) break;
    }
  }

  // One NLopt run from `start` (unit coordinates); returns its termination.
  std::string run_optimizer(StageRun& stage, const std::vector<double>& start, std::size_t s, std::int64_t j) {
    const std::size_t n = spec_.variables.size();
    OptimizerOptions options;
    options.algorithm = spec_.algorithm;
    options.local_algorithm = spec_.local_algorithm;
    options.lower_bounds.assign(n, 0.0);
    options.upper_bounds.assign(n, 1.0);
    options.max_evaluations = static_cast<int>(spec_.max_evaluations[s]);
    options.relative_x_tolerance = 0.0;
    if (spec_.x_tolerance > 0) options.absolute_x_tolerance.assign(n, spec_.x_tolerance);
    options.absolute_f_tolerance = spec_.f_tolerance;
    options.initial_step.assign(n, spec_.initial_step);
    options.local_max_evaluations = spec_.local_max_evaluations > 0
                                        ? static_cast<int>(spec_.local_max_evaluations)
                                        : static_cast<int>(std::max<std::int64_t>(2 * static_cast<std::int64_t>(n) + 2, spec_.max_evaluations[s] / 4));
    options.population = static_cast<unsigned>(spec_.population);
    options.penalty_weight = spec_.penalty_weight;
    options.constraint_tolerance = 0.0;
    options.random_seed = batch::derive_stream_seed(batch::mix64(spec_.seed), kOptimizerStream + 1000 * s + static_cast<std::uint64_t>(j));
    if (deadline_) {
      const double remaining = std::chrono::duration<double>(*deadline_ - Clock::now()).count();
      if (remaining <= 0) {
        result_.watchdog_fired = true;
        return "WATCHDOG";
      }
      options.max_time_s = remaining;
    }
    const ConstrainedObjective function = [&](const std::vector<double>& unit) {
      std::vector<double> point(n);
      for (std::size_t k = 0; k < n; ++k) point[k] = spec_.variables[k].from_unit(unit[k]);
      PointEvaluation evaluation = evaluate(point, stage.stage, stage.seed_set, stage.seeds, true);
      if (!stage.best || better(evaluation, *stage.best)) {
        stage.best = evaluation;
        stage.best_unit = unit;
      }
      return ConstrainedValue{evaluation.objective, evaluation.scaled_constraints};
    };
    try {
      const OptimizerResult outcome = minimize_constrained(function, spec_.constraints.size(), start, options);
      return outcome.termination + (outcome.message.empty() ? "" : " (" + outcome.message + ")");
    } catch (const WatchdogExpired& expired) {
      result_.watchdog_fired = true;
      return std::string("WATCHDOG: ") + expired.what();
    }
  }

  // ---- In-sample comparison and validation ---------------------------------------------------------

  void finish() {
    if (!last_stage_ || !last_stage_->best) {
      throw Interrupted("the watchdog (max_time_s) stopped the campaign before its first evaluation");
    }
    const StageRun& stage = *last_stage_;
    result_.best_in_sample = *stage.best;
    result_.feasible_found = stage.best->feasible;
    result_.reference_in_sample = evaluate(problem_.reference_gains, stage.stage, stage.seed_set, stage.seeds, false);
    if (!result_.feasible_found) {
      std::string violated;
      for (std::size_t c = 0; c < spec_.constraints.size(); ++c) {
        if (stage.best->scaled_constraints[c] > 0) {
          violated += fmt::format("{}{} = {:.6g} > {:g}", violated.empty() ? "" : ", ", spec_.constraints[c].name(),
                                  stage.best->constraint_values[c], spec_.constraints[c].limit);
        }
      }
      result_.message = fmt::format(
          "no feasible point found in {} evaluations: the constraints may be infeasible; the least infeasible point "
          "({}) has {}",
          result_.evaluations_asked, gains_text(spec_, stage.best->point), violated);
    }
    if (spec_.validation_seeds <= 0) return;
    const std::vector<std::uint64_t> seeds = validation_seeds(spec_);
    const std::string set = seed_set_name("validation", seeds.size());
    const auto validation_stage = static_cast<std::int64_t>(spec_.stages.size());
    result_.best_validation = evaluate(stage.best->point, validation_stage, set, seeds, false);
    result_.reference_validation = evaluate(problem_.reference_gains, validation_stage, set, seeds, false);
    result_.validated = true;
    ValidationSummary& v = result_.validation;
    v.best_objective = mean_confidence_interval(result_.best_validation.objective_samples);
    v.reference_objective = mean_confidence_interval(result_.reference_validation.objective_samples);
    std::vector<double> difference;
    for (std::size_t i = 0; i < seeds.size(); ++i) {
      difference.push_back(result_.best_validation.objective_samples[i] - result_.reference_validation.objective_samples[i]);
    }
    v.difference = mean_confidence_interval(difference);
    for (std::size_t c = 0; c < spec_.constraints.size(); ++c) {
      v.best_constraint_means.push_back(mean_confidence_interval(result_.best_validation.constraint_samples[c]));
      v.reference_constraint_means.push_back(mean_confidence_interval(result_.reference_validation.constraint_samples[c]));
    }
  }

  const CampaignProblem& problem_;
  const TuningOptions& spec_;
  storage::ResultsStore& store_;
  const CampaignOptions& options_;
  std::unique_ptr<batch::FlightBatchRunner> own_runner_;
  batch::FlightBatchRunner* runner_ = nullptr;
  Clock::time_point start_;
  std::optional<Clock::time_point> deadline_;
  std::unique_ptr<batch::ProgressReporter> progress_;
  std::optional<PointEvaluation> stage_best_;
  std::optional<StageRun> last_stage_;
  CampaignSummary result_;
};

std::string interval_text(const ConfidenceInterval& interval) {
  if (!std::isfinite(interval.lower)) return fmt::format("{:.4g}", interval.mean);
  return fmt::format("{:.4g} [{:.4g}, {:.4g}]", interval.mean, interval.lower, interval.upper);
}

}  // namespace

bool better_evaluation(const PointEvaluation& candidate, const PointEvaluation& incumbent) { return better(candidate, incumbent); }

PointEvaluation evaluation_from_record(const TuningOptions& spec, const storage::CampaignEvaluationRecord& record) {
  std::vector<batch::FlightOutcome> flights;
  std::vector<std::uint64_t> seeds;
  for (const storage::CampaignRunRecord& run : record.runs) {
    flights.push_back(flight_from_record(run));
    seeds.push_back(run.seed);
  }
  PointEvaluation evaluation = summarise(spec, point_from_key(spec, record.point_key), record.stage, record.seed_set, seeds, flights);
  // What the optimiser saw, exactly as stored.
  evaluation.objective = record.objective;
  for (std::size_t c = 0; c < spec.constraints.size() && c < record.constraints.size(); ++c) {
    evaluation.constraint_values[c] = record.constraints[c].value;
  }
  score_constraints(spec, evaluation);
  evaluation.status = record.status;
  evaluation.message = record.message;
  evaluation.evaluation_index = record.evaluation_index;
  evaluation.from_store = true;
  return evaluation;
}

CampaignSummary run_campaign(const CampaignProblem& problem, storage::ResultsStore& store, const CampaignOptions& options) {
  if (problem.options == nullptr) throw std::invalid_argument("run_campaign: the problem has no options");
  Campaign campaign(problem, store, options);
  return campaign.run();
}

std::string CampaignSummary::full_report() const {
  const TuningOptions& spec = options;
  const CampaignSummary& result = *this;
  std::string out;
  std::string variables;
  for (const DecisionVariable& variable : spec.variables) variables += (variables.empty() ? "" : ", ") + variable.name;
  std::string stages;
  for (std::int64_t seeds : spec.stages) stages += (stages.empty() ? "" : ", ") + std::to_string(seeds);
  out += fmt::format("campaign \"{}\" (id {}{}): {} over {}; stages [{}] seeds, {} start{}\n", spec.name, result.campaign_id,
                     result.resumed ? ", resumed" : "", spec.algorithm + (spec.local_algorithm.empty() ? "" : "/" + spec.local_algorithm),
                     variables, stages, spec.starts, spec.starts == 1 ? "" : "s");
  out += fmt::format("  {} evaluations ({} simulated, {} from the store), {} flights simulated ({} reused), {}\n",
                     result.evaluations_asked, result.evaluations_computed, result.evaluations_reused, result.flights_computed,
                     result.flights_reused, batch::format_duration(result.wall_time_s));
  for (std::size_t s = 0; s < result.stages.size(); ++s) {
    const StageSummary& stage = result.stages[s];
    std::string terminations;
    for (const std::string& t : stage.terminations) terminations += (terminations.empty() ? "" : ", ") + t;
    out += fmt::format("  stage {} ({} seed{}): {} evaluations, {}; best {:.4g} ({})\n", s + 1, stage.seeds,
                       stage.seeds == 1 ? "" : "s", stage.evaluations,
                       terminations, stage.best.objective, stage.best.feasible ? "feasible" : "infeasible");
  }
  if (result.watchdog_fired) out += "  the watchdog (max_time_s) ended the optimisation early; the best point so far is reported\n";
  if (result.status == CampaignStatus::kInterrupted) {
    out += "INTERRUPTED: " + result.message + "\n  stored evaluations are kept; run the same command again to resume\n";
    return out;
  }
  const char* reference = spec.reference == ReferenceGains::kSeedPaper ? "seed paper" : "scenario";
  if (spec.fidelity == core::ModelFidelity::kReduced) {
    out += "\nfidelity: in sample on the reduced-order model, out of sample on the full model\n";
  }
  out += fmt::format("\n{:<20}{}\n", "best gains:", gains_text(spec, result.best_in_sample.point));
  out += fmt::format("{:<20}{}\n", std::string(reference) + " gains:", gains_text(spec, result.reference_in_sample.point));

  auto constraint_line = [&](const PointEvaluation& e, std::size_t c) {
    const bool met = e.scaled_constraints[c] <= 0;
    return fmt::format("{:.5g} {}", e.constraint_values[c], met ? "met" : "NOT MET");
  };
  const std::size_t label = 44;
  out += fmt::format("\n{:<{}}{:<26}{}\n", "", label, "best", reference);
  out += fmt::format("in sample ({}, {} seed{})\n", result.best_in_sample.seed_set, result.best_in_sample.seeds.size(),
                     result.best_in_sample.seeds.size() == 1 ? "" : "s");
  out += fmt::format("  {:<{}}{:<26.5g}{:.5g}\n", spec.objective.describe(), label - 2, result.best_in_sample.objective,
                     result.reference_in_sample.objective);
  for (std::size_t c = 0; c < spec.constraints.size(); ++c) {
    out += fmt::format("  {:<{}}{:<26}{}\n", fmt::format("{} <= {:g}", spec.constraints[c].name(), spec.constraints[c].effective_limit(true)),
                       label - 2, constraint_line(result.best_in_sample, c), constraint_line(result.reference_in_sample, c));
  }
  out += fmt::format("  {:<{}}{:<26}{}\n", "failed flights", label - 2,
                     fmt::format("{} of {}", result.best_in_sample.failures, result.best_in_sample.seeds.size()),
                     fmt::format("{} of {}", result.reference_in_sample.failures, result.reference_in_sample.seeds.size()));
  if (result.validated) {
    const ValidationSummary& v = result.validation;
    out += fmt::format("out of sample ({}, {} fresh seed{})\n", result.best_validation.seed_set, result.best_validation.seeds.size(),
                       result.best_validation.seeds.size() == 1 ? "" : "s");
    out += fmt::format("  {:<{}}{:<26.5g}{:.5g}\n", spec.objective.describe(), label - 2, result.best_validation.objective,
                       result.reference_validation.objective);
    out += fmt::format("  {:<{}}{:<26}{}\n", "mean " + spec.objective.metric + " [95% CI]", label - 2,
                       interval_text(v.best_objective), interval_text(v.reference_objective));
    out += fmt::format("  {:<{}}{}\n", std::string("best - ") + reference + " (paired) [95% CI]", label - 2, interval_text(v.difference));
    for (std::size_t c = 0; c < spec.constraints.size(); ++c) {
      out += fmt::format("  {:<{}}{:<26}{}\n", fmt::format("{} <= {:g}", spec.constraints[c].name(), spec.constraints[c].limit),
                         label - 2, constraint_line(result.best_validation, c), constraint_line(result.reference_validation, c));
      out += fmt::format("  {:<{}}{:<26}{}\n", fmt::format("  mean {} [95% CI]", spec.constraints[c].metric), label - 2,
                         interval_text(v.best_constraint_means[c]), interval_text(v.reference_constraint_means[c]));
    }
    out += fmt::format("  {:<{}}{:<26}{}\n", "failed flights", label - 2,
                       fmt::format("{} of {}", result.best_validation.failures, result.best_validation.seeds.size()),
                       fmt::format("{} of {}", result.reference_validation.failures, result.reference_validation.seeds.size()));
  } else {
    out += "out of sample: not validated (validation_seeds = 0)\n";
  }
  if (!result.feasible_found) {
    out += "\nINFEASIBLE: " + result.message + "\n";
    return out;
  }
  const PointEvaluation& checked = result.validated ? result.best_validation : result.best_in_sample;
  bool all_met = true;
  for (std::size_t c = 0; c < spec.constraints.size(); ++c) all_met = all_met && checked.scaled_constraints[c] <= 0;
  out += fmt::format("\nconstraints met {}: {}\n", result.validated ? "out of sample" : "in sample", all_met ? "yes" : "NO");
  return out;
}

std::string CampaignSummary::brief_report() const {
  std::string line = fmt::format("campaign \"{}\" (id {}): ", options.name, campaign_id);
  if (status == CampaignStatus::kInterrupted) return line + "interrupted: " + message;
  const PointEvaluation& best = validated ? best_validation : best_in_sample;
  line += fmt::format("best {} {:.4g} {} ({}), {} evaluations ({} simulated), {}", options.objective.describe(), best.objective,
                      validated ? "out of sample" : "in sample", feasible_found ? "feasible" : "INFEASIBLE", evaluations_asked,
                      evaluations_computed, batch::format_duration(wall_time_s));
  if (validated) line += fmt::format("; best - reference {}", interval_text(validation.difference));
  return line;
}

}  // namespace autogyro::optimize
