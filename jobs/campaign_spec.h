// Tuning-campaign specs (TOML): a scenario (the [scenario] table, the format of scenario files),
// the decision variables, the objective and the constraints, and how NLopt searches:
//
//   [campaign]   name, seed, algorithm = "LN_COBYLA" | "LN_BOBYQA" | "LN_SBPLX" | "GN_ISRES" |
//                "GN_DIRECT_L" | "G_MLSL_LDS" | "AUGLAG" | ... (optimize::supported_algorithms()),
//                local_algorithm (G_MLSL_LDS, AUGLAG, AUGLAG_EQ), max_evaluations (per start and
//                stage; a number or one per stage), local_max_evaluations, max_time_s (the
//                watchdog over all stages), starts (multi-start count, stage 1), stages (seed
//                counts, e.g. [4, 8]: each stage warm-started from the previous stage's best),
//                validation_seeds (fresh seeds for the out-of-sample check), initial_step and
//                x_tolerance (fractions of each variable's scaled range), f_tolerance (objective
//                units; set it above the Monte Carlo standard error), penalty_weight (bound-only
//                algorithms), population (GN_ISRES, G_MLSL_LDS), reference = "seed_paper" |
//                "scenario" (the gains compared with the winner), fidelity = "full" | "reduced"
//                (the model the training stages fly; validation always flies the full model)
//   [scenario]   as a scenario file
//   [[variable]] key = "k1" | "k2" | "k3" | "kp2" | "ki2" | "e_amax" | "e_bmax" |
//                "min_pitch_reference_deg" | "max_pitch_reference_deg" | "estimator_period_s" |
//                "pi_period_s", or a tracking law's key (mode = "map_schedule" | "slope_seeking" |
//                "extremum_seeking"): "wind_time_constant_s" | "max_reference_rate_deg_s" |
//                "mu_margin" | "tension_margin_n" | "map_bias_deg" | "dither_amplitude_deg" |
//                "dither_period_s" | "gain" | "window_s" | "response_time_s" | "phase_deg";
//                lower, upper, initial (default: the scenario's value),
//                scale = "linear" | "log" (log: bounds of one sign, not zero)
//   [objective]  metric (a run metric, default "altitude_deficit_mean_m"), statistic = "mean" |
//                "max" | "percentile" (with p in (0, 100]) | "p95" | "p99" | "cvar" (with alpha in
//                [0, 1)), failure_value (the metric of a run that did not complete; default 1000)
//   [[constraint]] metric (a run metric with statistic as above and limit: statistic <= limit;
//                failure_value, default 10 |limit|) or metric = "failure_rate" with limit in
//                [0, 1] (the fraction of seeds whose flight failed); in_sample_margin (a fraction
//                of |limit| kept free in sample, default 0). Every statistic is minimised
//                or bounded above. Braking within its bounds is not a constraint: the PI law
//                saturates u1, u2 to [torque_min_n_m, torque_max_n_m] (a property of the model);
//                constrain "brake_saturation_fraction" to limit how often it sits on the bound.
//
// Every evaluated point is applied by writing the gains into the scenario table at their dotted
// keys and reading the scenario again, so every evaluated scenario is validated exactly like a
// hand-written one; a point that makes the scenario invalid (e.g. k1 + k2 + k3 <= 0) is
// refused by that read and becomes a penalised evaluation, not an error.
//
// Thread safety: CampaignSpec is an immutable value after parsing; functions are pure.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/closed_loop.h"
#include "jobs/toml_reader.h"
#include "optimize/tuning_options.h"
#include "reports/campaign_report.h"
#include "storage/results_store.h"

namespace autogyro::jobs {

using optimize::ConstraintSpec;
using optimize::DecisionVariable;
using optimize::kMaximumCampaignEvaluations;
using optimize::kMaximumCampaignSeeds;
using optimize::ObjectiveSpec;
using optimize::point_json;
using optimize::point_key;
using optimize::ReferenceGains;
using optimize::training_seeds;
using optimize::validation_seeds;
using optimize::VariableScale;

// The campaign as submitted: the typed options (optimize/tuning_options.h) and the [scenario]
// they tune.
struct CampaignSpec : optimize::TuningOptions {
  std::string source;   // file name, for messages
  std::string text;     // the spec as submitted
  // SHA-256 of canonical_campaign_text() of the parsed spec: the campaign's identity (the same
  // hash resumes the same campaign). Comments, white space, the order of keys and tables and the
  // spelling of a number (1350 or 1350.0) do not change it; any value does.
  std::string hash;
  // SHA-256 of text as written: the identity of campaigns stored before the canonical hash, which
  // a campaign still resumes when no campaign has `hash` (CampaignProblem::former_hashes).
  std::string text_hash;
  core::ClosedLoopScenario base;    // [scenario] parsed
  std::vector<std::string> scenario_tables;  // the tables [scenario] writes (jobs::written_tables())
};

// The canonical text of a parsed campaign file that CampaignSpec::hash digests: a version line,
// then the tables as JSON with the keys sorted (at every level), arrays in order, strings
// JSON-escaped, numbers in shortest round-trip form (whole numbers as integers), dates and times
// as toml++ writes them.
std::string canonical_campaign_text(const toml::table& root);

// @throws SpecError naming the key, the value and what is allowed.
CampaignSpec parse_campaign_spec(const std::string& text, const std::string& source);
CampaignSpec load_campaign_spec_file(const std::string& path);

// The decision variables a campaign may tune and their scenario keys, in this order.
const std::vector<std::pair<std::string, std::string>>& tunable_variables();
// Whether `name` is a metric every run produces (level_K_ metrics for K <= level_count).
bool is_run_metric(const std::string& name, std::size_t level_count);

// The values of the variables in the seed paper (core defaults) or in the [scenario].
std::vector<double> reference_point(const CampaignSpec& spec);
std::vector<double> initial_point(const CampaignSpec& spec);

// The spec of a stored campaign, or nullopt when the job is not stored or its spec does not parse
// with this version (callers then fall back to what the store holds).
std::optional<CampaignSpec> stored_campaign_spec(storage::ResultsReader& reader, std::int64_t job_id);

// The limit the optimiser and the campaign's page applied to each stored constraint of an
// evaluation: in a training stage the spec's limit less its in-sample margin, in validation the
// limit itself; the stored limit where `spec` is null (a spec this version cannot read) or does
// not name the constraint. One per evaluation.constraints, in order.
std::vector<double> applied_constraint_limits(const CampaignSpec* spec, const storage::CampaignEvaluationRecord& evaluation);

// The reader reports/campaign_report.h needs: parse_campaign_spec() of a stored spec text, as the
// typed options and reference_point().
reports::CampaignSpecReader campaign_definition_reader();

// The scenario of one flight: the parsed [scenario] with the point set at the variables' keys
// through core/scenario_keys.h and checked (core::check_scenario), with the wind seed derived
// from run_seed as job specs do.
// @throws SpecError if the point makes the scenario invalid (the message says which key).
core::ClosedLoopScenario scenario_for_point(const CampaignSpec& spec, const std::vector<double>& point,
                                            std::uint64_t run_seed);

}  // namespace autogyro::jobs
