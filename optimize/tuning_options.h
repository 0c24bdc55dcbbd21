// The typed tuning campaign (the value a campaign spec parses to; the TOML is jobs/campaign_spec):
// the decision variables with their unit mapping, the objective and constraints, the stages and
// seeds, and how NLopt searches. No TOML and no NLopt here (reports/ reads these types too).
//
// Thread safety: TuningOptions is an immutable value after parsing; functions are pure.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/closed_loop.h"
#include "optimize/sample_statistics.h"

namespace autogyro::optimize {

constexpr std::int64_t kMaximumCampaignSeeds = 100000;
constexpr std::int64_t kMaximumCampaignEvaluations = 1000000;

enum class VariableScale { kLinear, kLog };

struct DecisionVariable {
  std::string name;          // "k1"
  std::string scenario_key;  // "controller.adaptive.k1"
  double lower = 0.0;
  double upper = 0.0;
  double initial = 0.0;
  VariableScale scale = VariableScale::kLinear;

  // The optimiser's coordinate in [0, 1] (linear, or linear in log|x| for kLog) and back.
  double to_unit(double value) const;
  double from_unit(double unit) const;
};

struct ObjectiveSpec {
  std::string metric = "altitude_deficit_mean_m";
  Statistic statistic;
  double failure_value = 1000.0;
  std::string describe() const;  // "mean of altitude_deficit_mean_m"
};

struct ConstraintSpec {
  std::string metric;        // a run metric, or "failure_rate"
  Statistic statistic;
  double limit = 0.0;
  double failure_value = 0.0;
  // In sample (during the optimisation) the limit is tightened to limit - margin |limit| (margin
  // for a limit of 0), so the winner keeps some room for the optimism of its own seeds (the
  // winner's curse); out of sample the plain limit applies.
  double in_sample_margin = 0.0;
  bool failure_rate() const { return metric == "failure_rate"; }
  std::string name() const;  // "tension_max_n p95", "failure_rate"
  // The name as a CSV column or identifier: letters, digits and '_' only ("tension_max_n_p95",
  // "altitude_deficit_mean_m_cvar_0_75", "failure_rate").
  std::string column_name() const;
  double effective_limit(bool in_sample) const;
  // The scaled constraint for NLopt, <= 0 when met: (value - effective limit) / |limit|
  // (value - effective limit for a limit of 0).
  double scaled(double value, bool in_sample = true) const;
};

enum class ReferenceGains { kSeedPaper, kScenario };

// The campaign's options as parsed: [campaign], [[variable]], [objective], [[constraint]].
struct TuningOptions {
  std::string name;
  std::uint64_t seed = 1;
  std::string algorithm = "LN_COBYLA";
  std::string local_algorithm;
  std::vector<std::int64_t> max_evaluations;  // one per stage
  std::int64_t local_max_evaluations = 0;     // 0: a quarter of the stage's (at least 2n + 2)
  double max_time_s = 0.0;                    // 0: no limit
  std::int64_t starts = 1;
  std::vector<std::int64_t> stages = {8};     // seeds per stage
  std::int64_t validation_seeds = 16;
  double initial_step = 0.1;
  double x_tolerance = 1e-3;
  double f_tolerance = 0.0;
  double penalty_weight = 1e4;
  std::int64_t population = 0;
  ReferenceGains reference = ReferenceGains::kSeedPaper;
  // [campaign] fidelity: the model the optimiser's evaluations fly (core::ModelFidelity). With
  // kReduced the training stages fly the reduced-order model and the validation seed set (the
  // out-of-sample check of the best and the reference gains) flies the full model.
  core::ModelFidelity fidelity = core::ModelFidelity::kFull;
  std::vector<DecisionVariable> variables;
  ObjectiveSpec objective;
  std::vector<ConstraintSpec> constraints;
};

// The first `count` training seeds (stage k flies training_seeds(spec, stages[k]), so the stages'
// seed sets are nested) and the validation seeds (a separate stream, disjoint from them). Pure
// functions of the campaign seed.
std::vector<std::uint64_t> training_seeds(const TuningOptions& spec, std::size_t count);
std::vector<std::uint64_t> validation_seeds(const TuningOptions& spec);

// The exact text key of a point (hexadecimal floats, one per variable, in the options' order),
// e.g. "k1=-0x1.3a92a30553261p-12;k2=...", its JSON object {"k1": -0.0003, ...}, and the point
// of a stored key (in the options' variable order).
// @throws std::invalid_argument (point_from_key) if the key lacks one of the variables.
std::string point_key(const TuningOptions& spec, const std::vector<double>& point);
std::string point_json(const TuningOptions& spec, const std::vector<double>& point);
std::vector<double> point_from_key(const TuningOptions& spec, const std::string& key);

}  // namespace autogyro::optimize
