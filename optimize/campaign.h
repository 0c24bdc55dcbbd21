// Gain-tuning campaigns: NLopt over a campaign spec's decision variables, each evaluation a
// Monte Carlo batch of closed-loop flights on a fixed seed set, every evaluation stored in SQLite.
//
// Evaluation of a point x at stage s (common random numbers, engineering-notes A2):
//   - the seed set of stage s is fixed (training_seeds: the first stages[s] seeds of the
//     campaign), so the objective is a deterministic function of the gains;
//   - the flights of one evaluation run in parallel over the seeds (a FlightBatchRunner: OpenMP
//     threads, schedule(dynamic), or MPI ranks with `autogyro tune --mpi`, batch/flight_runner.h);
//     each flight's result goes to its seed's slot and the statistics are reduced serially in
//     seed order, so the objective is bit-identical whatever the thread count;
//   - a flight that throws, does not complete (ground strike, solver failure, non-finite state) or
//     returns a non-finite metric gets the spec's failure_value for that metric and counts as a
//     failure; so does a flight whose metrics flag it failed (counted in failure_rate, metrics
//     kept); a point that makes the scenario invalid (e.g. k1 + k2 + k3 <= 0) is an 'invalid'
//     evaluation whose every seed failed. Exceptions never leave the parallel region or cross
//     NLopt (optimize/nlopt_bridge.h);
//   - constraints go to NLopt as c(x) = (statistic - limit) / |limit| <= 0: natively for LN_COBYLA,
//     GN_ISRES and AUGLAG; as the bridge's quadratic penalty for bound-only algorithms.
//
// Stages: stage 1 runs `starts` optimisations (the spec's initial point, then points drawn in the
// unit box from the campaign seed); every later stage one, warm-started from the previous stage's
// best point. The best point of a stage is its best feasible evaluation (lowest objective), or,
// when none is feasible, the least infeasible one (lowest sum of scaled violations). Then the
// final best and the reference gains (the seed paper's) are evaluated on the last stage's seeds
// (in sample) and on validation_seeds fresh seeds (out of sample; stage index = stages.size()).
//
// Storage and resume: the campaign is the job of kind 'campaign' with the spec's hash (the same
// spec resumes the same campaign; jobs/campaign_spec.h hashes the parsed spec, so comments and
// layout do not matter; a campaign stored under one of former_hashes resumes too). Before simulating, every point is looked up by its exact
// gains and stage (ResultsStore::find_evaluation); single flights are looked up by gains and seed
// across stages. The optimisers are deterministic given the objective values (NLopt's RNG is
// seeded from the campaign seed in the optimising thread), so a resumed campaign replays the
// stored evaluations without simulating them and continues where it stopped, reaching the same
// result as an uninterrupted run - unless max_time_s cut a stage short (wall time is not replayed).
//
// Watchdog: NLopt's maxtime is the remaining time of max_time_s, and the campaign checks the same
// deadline (and the cancel flag) before every new evaluation and stops NLopt with forced_stop.
// The optimisation then ends with the best point so far; validation still runs. A cancel
// (Ctrl-C) ends the campaign at once as interrupted; stored evaluations are kept.
//
// The loop knows no TOML: the caller (jobs/tune_campaign.h) hands it a CampaignProblem, the typed
// options with what it cannot know itself (the spec text and hash, the scenario of a point and
// seed, the reference gains, the provenance). It returns a CampaignSummary with brief and full
// reports (in the manner of Ceres Solver's Options / Summary).
//
// Thread safety: run_campaign() uses the store and the runner from the calling thread only; the
// simulator is called concurrently from the runner's threads and must be thread-safe
// (run_closed_loop is).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <map>
#include <string>
#include <vector>

#include "batch/flight_runner.h"
#include "core/closed_loop.h"
#include "optimize/sample_statistics.h"
#include "optimize/tuning_options.h"
#include "storage/results_store.h"

namespace autogyro::optimize {

// What the campaign tunes, beyond its typed options.
struct CampaignProblem {
  const TuningOptions* options = nullptr;  // not owned; must outlive run_campaign()
  std::string source;                      // the spec's file name, for messages
  std::string text;                        // the spec as submitted (stored with the campaign job)
  std::string hash;                        // of the spec: the same hash resumes the same campaign
  // Identities the same campaign was stored under by earlier versions (e.g. the hash of the raw
  // spec text): when no campaign has `hash`, the first of these found is resumed (its stored
  // spec_hash is left as it was).
  std::vector<std::string> former_hashes;
  std::string provenance_json;             // stored with a new campaign job
  std::vector<double> reference_gains;     // one per variable: the gains the winner is compared with
  // The scenario of one flight at a point (natural units) and run seed. May throw (an invalid
  // point: the evaluation is then 'invalid', its message the exception's). Called from the
  // calling thread only.
  std::function<core::ClosedLoopScenario(const std::vector<double>& point, std::uint64_t run_seed)> scenario_for_point;
};

struct CampaignOptions {
  int threads = 0;                          // OpenMP threads per evaluation; 0: omp_get_max_threads()
  batch::FlightSimulator simulator;                // empty: batch::caching_flight_simulator()
  // How the flights of an evaluation are flown (batch/flight_runner.h); nullptr: this process's
  // OpenMP threads (an OpenMpFlightRunner of `threads` and `simulator`, which it then ignores
  // otherwise). Not owned; must outlive run_campaign().
  batch::FlightBatchRunner* runner = nullptr;
  const std::atomic<bool>* cancel = nullptr;  // set (e.g. by SIGINT) to interrupt
  // Test hook: interrupt (as a cancel would) before the (K+1)-th evaluation this call would
  // compute; -1: never. Simulates a kill after K stored evaluations.
  std::int64_t stop_after_new_evaluations = -1;
  std::ostream* progress = nullptr;         // a ProgressReporter line per evaluation (nullptr: none)
};

// One evaluated point.
struct PointEvaluation {
  std::vector<double> point;                // natural units, one per variable
  std::int64_t stage = 0;
  std::int64_t evaluation_index = -1;
  std::string seed_set;
  std::vector<std::uint64_t> seeds;
  double objective = 0.0;                   // statistic of the objective metric (failure values in)
  std::vector<double> constraint_values;    // statistic per constraint, in spec order
  std::vector<double> scaled_constraints;   // for NLopt, <= 0 met
  bool feasible = true;
  double violation = 0.0;                   // sum of positive scaled constraints
  std::int64_t failures = 0;
  std::string status;                       // "ok" | "failures" | "invalid"
  std::string message;
  std::vector<double> objective_samples;    // per seed, in seed order (failure values in)
  std::vector<std::vector<double>> constraint_samples;  // [constraint][seed] (failure_rate: 0/1)
  bool from_store = false;                  // read back, not simulated in this call
};

struct StageSummary {
  std::int64_t seeds = 0;
  std::int64_t evaluations = 0;             // points NLopt asked for in this stage (all starts)
  std::vector<std::string> terminations;    // one per start: NLopt's result, or WATCHDOG
  PointEvaluation best;
};

// The out-of-sample comparison on the validation seeds.
struct ValidationSummary {
  ConfidenceInterval best_objective;        // of the per-seed objective metric
  ConfidenceInterval reference_objective;
  ConfidenceInterval difference;            // best - reference, paired by seed
  std::vector<ConfidenceInterval> best_constraint_means;      // per constraint metric
  std::vector<ConfidenceInterval> reference_constraint_means;
};

enum class CampaignStatus { kCompleted, kInterrupted };

// What run_campaign() returns.
struct CampaignSummary {
  CampaignStatus status = CampaignStatus::kCompleted;
  std::int64_t campaign_id = 0;
  bool resumed = false;                     // the campaign existed in the store
  std::vector<StageSummary> stages;
  bool watchdog_fired = false;
  bool feasible_found = false;
  PointEvaluation best_in_sample;           // best point on the last stage's seeds
  PointEvaluation reference_in_sample;      // reference gains on the same seeds
  bool validated = false;                   // validation_seeds > 0 and completed
  PointEvaluation best_validation;
  PointEvaluation reference_validation;
  ValidationSummary validation;
  std::int64_t evaluations_asked = 0;       // all points asked (stored + computed)
  std::int64_t evaluations_computed = 0;    // simulated in this call
  std::int64_t evaluations_reused = 0;      // found in the store
  std::int64_t flights_computed = 0;
  std::int64_t flights_reused = 0;          // single flights found in the store
  double wall_time_s = 0.0;
  std::string message;                      // why interrupted, or the infeasibility report
  TuningOptions options;                    // the options tuned (for the reports)

  // One line: status, the best point's objective and feasibility, evaluations, wall time and, when
  // validated, the paired out-of-sample difference to the reference gains.
  std::string brief_report() const;
  // The printed report: best gains, objective and constraints in and out of sample with 95 %
  // confidence intervals, the same for the reference gains, and whether each constraint is met
  // out of sample.
  std::string full_report() const;
};

// Runs (or resumes) the campaign in `store`.
// @throws std::invalid_argument for options out of range; StorageError for database failures.
// Failed flights, invalid points and infeasible constraint sets are results, not exceptions.
CampaignSummary run_campaign(const CampaignProblem& problem, storage::ResultsStore& store, const CampaignOptions& options = {});

// The campaign's order of evaluations: feasible before infeasible; among feasible ones the lower
// objective, among infeasible ones the lower violation (then the lower objective). True if
// `candidate` is strictly better than `incumbent`.
bool better_evaluation(const PointEvaluation& candidate, const PointEvaluation& incumbent);

// A stored evaluation (with its runs: storage's evaluations(id, true)) as the campaign sees it:
// the per-seed samples rebuilt from the stored runs exactly as run_campaign() builds them (failure
// values in, failure_rate 0/1), the objective and constraint values as stored (what the optimiser
// saw), the constraints scored for the record's stage; from_store is true. Reports use it.
// @throws std::invalid_argument if the record's point_key lacks one of the options' variables.
PointEvaluation evaluation_from_record(const TuningOptions& options, const storage::CampaignEvaluationRecord& record);

}  // namespace autogyro::optimize
