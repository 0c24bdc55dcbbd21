#include "jobs/campaign_spec.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <numbers>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "batch/seeds.h"
#include "core/outputs.h"
#include "core/scenario_keys.h"
#include "jobs/job_spec.h"
#include "jobs/scenario_file.h"
#include "optimize/nlopt_bridge.h"
#include "storage/digest.h"

namespace autogyro::jobs {
namespace {

// The canonical text of one parsed TOML value (see canonical_campaign_text()).
void append_canonical(const toml::node& node, std::string& out) {
  if (const toml::table* table = node.as_table()) {
    // toml::table orders its keys: the text does not depend on the order they were written in.
    std::vector<std::string_view> keys;
    for (const auto& [key, value] : *table) keys.push_back(key.str());
    std::sort(keys.begin(), keys.end());
    out += '{';
    for (std::size_t k = 0; k < keys.size(); ++k) {
      if (k) out += ',';
      out += nlohmann::json(std::string(keys[k])).dump();
      out += ':';
      append_canonical(*table->get(keys[k]), out);
    }
    out += '}';
  } else if (const toml::array* array = node.as_array()) {
    out += '[';
    for (std::size_t k = 0; k < array->size(); ++k) {
      if (k) out += ',';
      append_canonical(*array->get(k), out);
    }
    out += ']';
  } else if (const auto* text = node.as_string()) {
    out += nlohmann::json(text->get()).dump();
  } else if (const auto* integer = node.as_integer()) {
    out += fmt::format("{}", integer->get());
  } else if (const auto* number = node.as_floating_point()) {
    // A number is its value: 1350 and 1350.0 are the same limit. Whole numbers print as integers.
    const double value = number->get();
    if (std::isfinite(value) && value == std::trunc(value) && std::abs(value) < 9007199254740992.0) {
      out += fmt::format("{}", static_cast<std::int64_t>(value));
    } else {
      out += fmt::format("{}", value);
    }
  } else if (const auto* flag = node.as_boolean()) {
    out += flag->get() ? "true" : "false";
  } else {
    std::ostringstream other;  // dates and times: toml++'s own (canonical) form
    if (const auto* date = node.as_date()) other << date->get();
    else if (const auto* time = node.as_time()) other << time->get();
    else if (const auto* date_time = node.as_date_time()) other << date_time->get();
    out += nlohmann::json(other.str()).dump();
  }
}

constexpr std::uint64_t kWindStream = 1;        // as job specs: the wind seed of a run seed
constexpr double kBig = 1e15;

// A decision variable: its short name and scenario key (range, unit and value from the registry
// of core/scenario_keys.h), and the controller modes that use it: any, "adaptive" only, the
// tracking modes only, or those that update at a period of their own (adaptive and tracking:
// estimator_period_s). A variable is named by its short name or by its scenario key.
struct VariableInfo {
  std::string name;
  std::string scenario_key;
  enum class Needs { kAnyMode, kAdaptive, kTracking, kAdaptiveOrTracking } needs;
};
constexpr auto kAny = VariableInfo::Needs::kAnyMode;
constexpr auto kAdaptive = VariableInfo::Needs::kAdaptive;
constexpr auto kTracking = VariableInfo::Needs::kTracking;
constexpr auto kAdaptiveOrTracking = VariableInfo::Needs::kAdaptiveOrTracking;

// The adaptive and PI gains and the controller's periods and bounds, then every numeric key of
// [controller.tracking] in the registry's order (core/tracking_supervisor.h), so that a tracking
// key added to the registry is tunable without a second list.
const std::vector<VariableInfo>& variables() {
  static const std::vector<VariableInfo> list = [] {
    std::vector<VariableInfo> all = {
        {"k1", "controller.adaptive.k1", kAdaptive},
        {"k2", "controller.adaptive.k2", kAdaptive},
        {"k3", "controller.adaptive.k3", kAdaptive},
        {"kp2", "controller.pi.kp2", kAny},
        {"ki2", "controller.pi.ki2", kAny},
        {"e_amax", "controller.adaptive.e_amax", kAdaptive},
        {"e_bmax", "controller.adaptive.e_bmax", kAdaptive},
        {"min_pitch_reference_deg", "controller.min_pitch_reference_deg", kAny},
        {"max_pitch_reference_deg", "controller.max_pitch_reference_deg", kAny},
        {"estimator_period_s", "controller.estimator_period_s", kAdaptiveOrTracking},
        {"pi_period_s", "controller.pi_period_s", kAny},
    };
    const std::string tracking = "controller.tracking.";
    for (const core::ScenarioKeyInfo& key : core::scenario_key_catalogue()) {
      if (key.kind == core::ScenarioKeyKind::kNumber && key.name.rfind(tracking, 0) == 0) {
        all.push_back({key.name.substr(tracking.size()), key.name, kTracking});
      }
    }
    return all;
  }();
  return list;
}

// The variable named by its short name or its scenario key.
const VariableInfo& variable_info(const std::string& name) {
  for (const VariableInfo& info : variables()) {
    if (name == info.name || name == info.scenario_key) return info;
  }
  throw std::invalid_argument("unknown variable '" + name + "'");
}

std::string number_text(double value) {
  char text[40];
  std::snprintf(text, sizeof text, "%.12g", value);
  return text;
}

// The metrics every flight produces, from the registry of outputs (core/outputs.h).
std::string known_metrics_text(std::size_t level_count) {
  std::string text;
  // Appended piece by piece: GCC 12 at -O3 warns (-Wrestrict, a false positive) on
  // "literal" + std::string(...) here, and CI builds with -Werror.
  for (const core::OutputInfo& info : core::metric_catalogue()) {
    if (info.kind != core::OutputKind::kRunMetric || !info.every_flight) continue;
    if (!text.empty()) text += ", ";
    text += info.name;
  }
  if (level_count > 0) {
    text += ", level_K_<";
    bool first = true;
    for (const core::OutputInfo& info : core::metric_catalogue()) {
      if (info.kind != core::OutputKind::kLevelMetric) continue;
      if (!first) text += "|";
      text += info.name;
      first = false;
    }
    text += "> for K = 1.." + std::to_string(level_count);
  }
  return text;
}

std::vector<std::int64_t> integers(TableReader& reader, const std::string& key, std::int64_t lower, std::int64_t upper) {
  std::vector<std::int64_t> values;
  const toml::node* node = reader.node(key);
  if (node == nullptr) return values;
  const toml::array* array = node->as_array();
  if (array == nullptr) reader.refuse(key, describe(*node), "an array of whole numbers");
  for (std::size_t k = 0; k < array->size(); ++k) {
    const auto* integral = array->get(k)->as_integer();
    const std::string item = key + "[" + std::to_string(k) + "]";
    const std::string range = "a whole number in [" + std::to_string(lower) + ", " + std::to_string(upper) + "]";
    if (integral == nullptr) reader.refuse(item, describe(*array->get(k)), range);
    if (integral->get() < lower || integral->get() > upper) reader.refuse(item, describe(*array->get(k)), range);
    values.push_back(integral->get());
  }
  return values;
}

optimize::Statistic read_statistic(TableReader& reader, const std::string& fallback) {
  optimize::Statistic statistic;
  const std::string kind = reader.choice("statistic", fallback, {"mean", "max", "percentile", "p95", "p99", "cvar"});
  if (kind.empty()) reader.refuse("statistic", "missing", "one of \"mean\", \"max\", \"percentile\" (with p), \"p95\", \"p99\", \"cvar\" (with alpha)");
  if (kind == "mean") statistic.kind = optimize::StatisticKind::kMean;
  else if (kind == "max") statistic.kind = optimize::StatisticKind::kMax;
  else if (kind == "p95" || kind == "p99") {
    statistic.kind = optimize::StatisticKind::kPercentile;
    statistic.percent = kind == "p95" ? 95.0 : 99.0;
  } else if (kind == "percentile") {
    statistic.kind = optimize::StatisticKind::kPercentile;
    const auto p = reader.optional_real("p", 0.0, 100.0, true);
    if (!p) reader.refuse("p", "missing", "a percentile p in (0, 100] with statistic = \"percentile\"");
    statistic.percent = *p;
  } else {
    statistic.kind = optimize::StatisticKind::kCvar;
    const auto alpha = reader.optional_real("alpha", 0.0, 1.0);
    if (!alpha || *alpha >= 1.0) {
      reader.refuse("alpha", alpha ? number_text(*alpha) : "missing",
                    "a tail level alpha in [0, 1) with statistic = \"cvar\" (the mean of the worst 1 - alpha)");
    }
    statistic.alpha = *alpha;
  }
  return statistic;
}

DecisionVariable read_variable(TableReader& reader, const core::ClosedLoopScenario& base) {
  std::vector<std::string> names;  // the short names, then the scenario keys
  for (const VariableInfo& info : variables()) names.push_back(info.name);
  for (const VariableInfo& info : variables()) names.push_back(info.scenario_key);
  const std::string given = reader.choice("key", "", names);
  if (given.empty()) {
    std::string list;
    for (const VariableInfo& info : variables()) list += (list.empty() ? "" : ", ") + info.name;
    reader.refuse("key", "missing", "the variable to tune, one of " + list + " (or its scenario key, e.g. controller.tracking.mu_margin)");
  }
  const VariableInfo& info = variable_info(given);
  const std::string& name = info.name;
  DecisionVariable variable;
  variable.name = name;
  variable.scenario_key = info.scenario_key;
  const core::ScenarioKeyRange key_range = core::scenario_key_info(info.scenario_key).range;
  const std::string range = std::string(key_range.lower_open ? "(" : "[") + number_text(key_range.lower) + ", " +
                            number_text(key_range.upper) + "] (the range of scenario." + info.scenario_key + ")";
  const auto lower = reader.optional_real("lower", -kBig, kBig);
  const auto upper = reader.optional_real("upper", -kBig, kBig);
  if (!lower || !upper) reader.refuse(lower ? "upper" : "lower", "missing", "lower and upper bounds, numbers in " + range);
  if (!key_range.contains(*lower)) reader.refuse("lower", number_text(*lower), "a number in " + range);
  if (!key_range.contains(*upper)) reader.refuse("upper", number_text(*upper), "a number in " + range);
  if (!(*lower < *upper)) {
    reader.refuse("upper", number_text(*upper), "a value above lower = " + number_text(*lower) + " (the range is empty or inverted)");
  }
  variable.lower = *lower;
  variable.upper = *upper;
  variable.scale = reader.choice("scale", "linear", {"linear", "log"}) == "log" ? VariableScale::kLog : VariableScale::kLinear;
  if (variable.scale == VariableScale::kLog && !(variable.lower * variable.upper > 0)) {
    reader.refuse("scale", "\"log\"", "bounds of one sign, neither zero, for a log scale (lower = " + number_text(*lower) +
                                          ", upper = " + number_text(*upper) + ")");
  }
  const auto initial = reader.optional_real("initial", -kBig, kBig);
  variable.initial = initial ? *initial : core::get_scenario_value(base, info.scenario_key);
  if (!(variable.initial >= variable.lower && variable.initial <= variable.upper)) {
    reader.refuse("initial", initial ? number_text(*initial) : number_text(variable.initial) + " (the scenario's value)",
                  "a start within [lower, upper] = [" + number_text(*lower) + ", " + number_text(*upper) + "]");
  }
  if (info.needs == kAdaptive && base.supervisor.mode != core::SupervisorMode::kAdaptive) {
    reader.refuse("key", "\"" + name + "\"", "a variable the controller uses: " + name +
                                                 " needs [scenario.controller] mode = \"adaptive\"");
  }
  if (info.needs == kTracking && !core::is_tracking_mode(base.supervisor.mode)) {
    reader.refuse("key", "\"" + name + "\"", "a variable the controller uses: " + name +
                                                 " needs [scenario.controller] mode = \"map_schedule\", \"slope_seeking\" or \"extremum_seeking\"");
  }
  if (info.needs == kAdaptiveOrTracking && base.supervisor.mode != core::SupervisorMode::kAdaptive &&
      !core::is_tracking_mode(base.supervisor.mode)) {
    reader.refuse("key", "\"" + name + "\"", "a variable the controller uses: " + name +
                                                 " needs [scenario.controller] mode = \"adaptive\", \"map_schedule\", "
                                                 "\"slope_seeking\" or \"extremum_seeking\"");
  }
  reader.finish();
  return variable;
}

ConstraintSpec read_constraint(TableReader& reader, std::size_t level_count) {
  ConstraintSpec constraint;
  const auto metric = reader.optional_text("metric");
  if (!metric || metric->empty()) {
    reader.refuse("metric", "missing", "\"failure_rate\" or a run metric such as \"tension_max_n\"");
  }
  constraint.metric = *metric;
  if (constraint.failure_rate()) {
    const auto limit = reader.optional_real("limit", 0.0, 1.0);
    if (!limit) reader.refuse("limit", "missing", "the largest failure rate allowed, in [0, 1]");
    constraint.limit = *limit;
    constraint.statistic.kind = optimize::StatisticKind::kMean;
    constraint.in_sample_margin = reader.real("in_sample_margin", 0.0, 0.0, 1.0);
    reader.finish();
    return constraint;
  }
  if (!is_run_metric(constraint.metric, level_count)) {
    if (constraint.metric.rfind("brak", 0) == 0) {
      reader.refuse("metric", "\"" + constraint.metric + "\"",
                    "a run metric: braking within its bounds is a property of the model (the PI law saturates u1, u2 "
                    "to [torque_min_n_m, torque_max_n_m]); constrain \"brake_saturation_fraction\" to limit the time "
                    "on the bound");
    }
    reader.refuse("metric", "\"" + constraint.metric + "\"", "\"failure_rate\" or a run metric: " + known_metrics_text(level_count));
  }
  constraint.statistic = read_statistic(reader, "");
  const auto limit = reader.optional_real("limit", -kBig, kBig);
  if (!limit) reader.refuse("limit", "missing", "the upper limit of the statistic (statistic <= limit)");
  constraint.limit = *limit;
  constraint.failure_value = reader.real("failure_value", constraint.limit == 0 ? 1.0 : 10 * std::abs(constraint.limit), -kBig, kBig);
  constraint.in_sample_margin = reader.real("in_sample_margin", 0.0, 0.0, 1.0);
  reader.finish();
  return constraint;
}

}  // namespace

const std::vector<std::pair<std::string, std::string>>& tunable_variables() {
  static const std::vector<std::pair<std::string, std::string>> list = [] {
    std::vector<std::pair<std::string, std::string>> names;
    for (const VariableInfo& info : variables()) names.emplace_back(info.name, info.scenario_key);
    return names;
  }();
  return list;
}

bool is_run_metric(const std::string& name, std::size_t level_count) {
  int level = 0;
  const std::optional<core::OutputInfo> info = core::find_metric(name, &level);
  if (!info || !info->every_flight) return false;
  return info->kind == core::OutputKind::kRunMetric || static_cast<std::size_t>(level) <= level_count;
}

std::string canonical_campaign_text(const toml::table& root) {
  std::string text = "autogyro campaign spec, canonical form 1\n";
  append_canonical(root, text);
  return text;
}

CampaignSpec parse_campaign_spec(const std::string& text, const std::string& source) {
  CampaignSpec spec;
  spec.source = source;
  spec.text = text;
  spec.text_hash = storage::sha256_hex(text);
  const toml::table root_table = parse_toml(text, source);
  spec.hash = storage::sha256_hex(canonical_campaign_text(root_table));
  if (std::optional<std::string> hint = file_kind_hint(root_table, source, SpecFileKind::kCampaign)) throw SpecError(*hint);
  TableReader root(root_table, "", source);

  // The scenario first: variables take their defaults from it.
  const toml::table scenario_table = embedded_scenario_table(root);
  spec.base = read_scenario_table(scenario_table, source);
  spec.scenario_tables = written_tables(scenario_table);
  const std::size_t level_count = spec.base.wind.schedule.levels.size();

  std::int64_t default_evaluations = 40;
  std::vector<std::int64_t> evaluations;
  if (auto campaign = root.table("campaign")) {
    spec.name = campaign->optional_text("name").value_or("");
    spec.seed = static_cast<std::uint64_t>(campaign->integer("seed", 1, 0, std::numeric_limits<std::int64_t>::max()));
    spec.algorithm = campaign->choice("algorithm", spec.algorithm, optimize::supported_algorithms());
    const auto local = campaign->optional_text("local_algorithm");
    if (optimize::needs_local_algorithm(spec.algorithm)) {
      if (!local) {
        campaign->refuse("local_algorithm", "missing",
                         "a local algorithm for " + spec.algorithm + " (with its own tolerances), e.g. \"LN_BOBYQA\" or \"LN_COBYLA\"");
      }
      spec.local_algorithm = campaign->choice("local_algorithm", "", optimize::supported_algorithms());
      if (optimize::needs_local_algorithm(spec.local_algorithm) || spec.local_algorithm.rfind("GN_", 0) == 0) {
        campaign->refuse("local_algorithm", "\"" + spec.local_algorithm + "\"",
                         "a local algorithm (LN_COBYLA, LN_BOBYQA, LN_SBPLX, LN_NELDERMEAD)");
      }
    } else if (local) {
      campaign->refuse("local_algorithm", "\"" + *local + "\"",
                       "no local_algorithm with algorithm = \"" + spec.algorithm + "\" (only G_MLSL_LDS, AUGLAG, AUGLAG_EQ take one)");
    }
    if (const toml::node* node = campaign->node("max_evaluations"); node != nullptr && node->is_array()) {
      evaluations = integers(*campaign, "max_evaluations", 1, kMaximumCampaignEvaluations);
    } else {
      default_evaluations = campaign->integer("max_evaluations", default_evaluations, 1, kMaximumCampaignEvaluations);
    }
    spec.local_max_evaluations = campaign->integer("local_max_evaluations", 0, 0, kMaximumCampaignEvaluations);
    spec.max_time_s = campaign->real("max_time_s", 0.0, 0.0, 1e8);
    spec.starts = campaign->integer("starts", 1, 1, 1000);
    if (campaign->has("stages")) {
      spec.stages = integers(*campaign, "stages", 1, kMaximumCampaignSeeds);
      if (spec.stages.empty()) campaign->refuse("stages", "[]", "at least one stage, e.g. [4, 8] (seeds per stage)");
      if (spec.stages.size() > 20) campaign->refuse("stages", std::to_string(spec.stages.size()) + " stages", "at most 20 stages");
    }
    spec.validation_seeds = campaign->integer("validation_seeds", spec.validation_seeds, 0, kMaximumCampaignSeeds);
    spec.fidelity = core::parse_model_fidelity(campaign->choice("fidelity", "full", {"full", "reduced"}));
    spec.initial_step = campaign->real("initial_step", spec.initial_step, 0.0, 1.0, true);
    spec.x_tolerance = campaign->real("x_tolerance", spec.x_tolerance, 0.0, 0.5);
    spec.f_tolerance = campaign->real("f_tolerance", spec.f_tolerance, 0.0, 1e12);
    spec.penalty_weight = campaign->real("penalty_weight", spec.penalty_weight, 0.0, 1e12, true);
    spec.population = campaign->integer("population", 0, 0, 100000);
    spec.reference = campaign->choice("reference", "seed_paper", {"seed_paper", "scenario"}) == "scenario"
                         ? ReferenceGains::kScenario
                         : ReferenceGains::kSeedPaper;
    if (!evaluations.empty() && evaluations.size() != spec.stages.size()) {
      campaign->refuse("max_evaluations", std::to_string(evaluations.size()) + " values",
                       "one number, or one per stage (" + std::to_string(spec.stages.size()) + " stages)");
    }
    campaign->finish();
  }
  if (spec.name.empty()) spec.name = spec.base.name;
  spec.max_evaluations = evaluations.empty() ? std::vector<std::int64_t>(spec.stages.size(), default_evaluations) : evaluations;

  const toml::node* variables = root.node("variable");
  if (variables == nullptr) root.refuse("variable", "missing", "at least one [[variable]] table (key, lower, upper)");
  const toml::array* entries = variables->as_array();
  if (entries == nullptr || !entries->is_array_of_tables() || entries->empty()) {
    root.refuse("variable", describe(*variables), "[[variable]] tables (key, lower, upper)");
  }
  for (std::size_t k = 0; k < entries->size(); ++k) {
    TableReader reader(*entries->get(k)->as_table(), "variable[" + std::to_string(k) + "]", source);
    DecisionVariable variable = read_variable(reader, spec.base);
    for (const DecisionVariable& earlier : spec.variables) {
      if (earlier.name == variable.name) reader.refuse("key", "\"" + variable.name + "\"", "each variable once");
    }
    spec.variables.push_back(variable);
  }

  if (auto objective = root.table("objective")) {
    spec.objective.metric = objective->optional_text("metric").value_or(spec.objective.metric);
    if (!is_run_metric(spec.objective.metric, level_count)) {
      objective->refuse("metric", "\"" + spec.objective.metric + "\"", "a run metric to minimise: " + known_metrics_text(level_count));
    }
    spec.objective.statistic = read_statistic(*objective, "mean");
    spec.objective.failure_value = objective->real("failure_value", spec.objective.failure_value, -kBig, kBig);
    objective->finish();
  }

  if (const toml::node* constraints = root.node("constraint")) {
    const toml::array* list = constraints->as_array();
    if (list == nullptr || !list->is_array_of_tables()) root.refuse("constraint", describe(*constraints), "[[constraint]] tables");
    for (std::size_t k = 0; k < list->size(); ++k) {
      TableReader reader(*list->get(k)->as_table(), "constraint[" + std::to_string(k) + "]", source);
      ConstraintSpec constraint = read_constraint(reader, level_count);
      for (const ConstraintSpec& earlier : spec.constraints) {
        if (earlier.name() == constraint.name()) reader.refuse("metric", "\"" + constraint.metric + "\"", "each constraint once");
      }
      spec.constraints.push_back(constraint);
    }
  }
  root.finish();

  // The start must be a valid scenario (a typo in [scenario] or a bad initial fails here).
  try {
    scenario_for_point(spec, initial_point(spec), 0);
  } catch (const SpecError& error) {
    throw SpecError(source + ": the initial point makes the scenario invalid: " + error.what());
  }
  return spec;
}

CampaignSpec load_campaign_spec_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SpecError(path + ": cannot read the file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_campaign_spec(text.str(), path);
}

std::vector<double> reference_point(const CampaignSpec& spec) {
  const core::ClosedLoopScenario seed_paper;
  std::vector<double> point;
  for (const DecisionVariable& variable : spec.variables) {
    const VariableInfo& info = variable_info(variable.name);
    point.push_back(core::get_scenario_value(spec.reference == ReferenceGains::kSeedPaper ? seed_paper : spec.base, info.scenario_key));
  }
  return point;
}

std::vector<double> initial_point(const CampaignSpec& spec) {
  std::vector<double> point;
  for (const DecisionVariable& variable : spec.variables) point.push_back(variable.initial);
  return point;
}

reports::CampaignSpecReader campaign_definition_reader() {
  return [](const std::string& text, const std::string& source) {
    const CampaignSpec spec = parse_campaign_spec(text, source);
    return reports::CampaignDefinition{spec, reference_point(spec)};
  };
}

core::ClosedLoopScenario scenario_for_point(const CampaignSpec& spec, const std::vector<double>& point,
                                            std::uint64_t run_seed) {
  if (point.size() != spec.variables.size()) {
    throw std::invalid_argument("scenario_for_point: " + std::to_string(point.size()) + " values for " +
                                std::to_string(spec.variables.size()) + " variables");
  }
  core::ClosedLoopScenario scenario = spec.base;
  try {
    std::vector<std::string> keys;
    for (const DecisionVariable& variable : spec.variables) keys.push_back(variable.scenario_key);
    read_tables_of_keys(scenario, spec.scenario_tables, keys);
    for (std::size_t k = 0; k < point.size(); ++k) core::set_scenario_value(scenario, spec.variables[k].scenario_key, point[k]);
    core::check_scenario(scenario);
  } catch (const std::invalid_argument& error) {
    throw SpecError(scenario_error_message(error, spec.source));
  }
  scenario.wind.turbulence.seed = batch::derive_stream_seed(run_seed, kWindStream);
  if (spec.fidelity == core::ModelFidelity::kReduced) {
    // Training flies the reduced model, the validation seed set the full one (every rank decides
    // alike from the seed alone).
    const std::vector<std::uint64_t> validation = validation_seeds(spec);
    const bool validating = std::find(validation.begin(), validation.end(), run_seed) != validation.end();
    scenario.fidelity = validating ? core::ModelFidelity::kFull : core::ModelFidelity::kReduced;
  }
  return scenario;
}

std::optional<CampaignSpec> stored_campaign_spec(storage::ResultsReader& reader, std::int64_t job_id) {
  try {
    if (const std::optional<storage::JobRecord> job = reader.job(job_id)) {
      return parse_campaign_spec(job->spec_text, "the stored spec of campaign " + std::to_string(job_id));
    }
  } catch (const std::exception&) {
    // a spec this version cannot read
  }
  return std::nullopt;
}

std::vector<double> applied_constraint_limits(const CampaignSpec* spec, const storage::CampaignEvaluationRecord& evaluation) {
  std::vector<double> applied;
  const bool in_sample = spec != nullptr && evaluation.stage < static_cast<std::int64_t>(spec->stages.size());
  for (const storage::CampaignConstraintValue& stored : evaluation.constraints) {
    double limit = stored.limit;
    if (spec != nullptr) {
      for (const optimize::ConstraintSpec& constraint : spec->constraints) {
        if (constraint.name() == stored.name) limit = constraint.effective_limit(in_sample);
      }
    }
    applied.push_back(limit);
  }
  return applied;
}

}  // namespace autogyro::jobs
