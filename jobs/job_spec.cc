#include "jobs/job_spec.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include "batch/seeds.h"
#include "core/scenario_keys.h"
#include "core/turbulent_wind.h"
#include "jobs/scenario_file.h"
#include "reports/statistics.h"
#include "storage/digest.h"

namespace autogyro::jobs {
namespace {

constexpr std::uint64_t kWindStream = 1;
constexpr std::uint64_t kParameterStreamBase = 1000;

nlohmann::json json_of(const DesignValue& value) {
  if (const auto* text = std::get_if<std::string>(&value)) return *text;
  return std::get<double>(value);
}

// Sets one design value through the registry (core/scenario_keys.h): a number or a name.
// @throws core::ScenarioKeyError, core::ParameterError.
void set_design_value(core::ClosedLoopScenario& scenario, const std::string& key, const DesignValue& value) {
  if (const auto* text = std::get_if<std::string>(&value)) core::set_scenario_choice(scenario, key, *text);
  else core::set_scenario_value(scenario, key, std::get<double>(value));
}

nlohmann::json sample_value(const VariedParameter& parameter, double u) {
  switch (parameter.distribution) {
    case Distribution::kFixed: return parameter.value;
    case Distribution::kUniform: return parameter.low + u * (parameter.high - parameter.low);
    case Distribution::kNormal: return parameter.mean + parameter.standard_deviation * reports::normal_quantile(u);
    case Distribution::kLogNormal: return std::exp(parameter.mean + parameter.standard_deviation * reports::normal_quantile(u));
    case Distribution::kChoice: {
      const std::size_t index = std::min(parameter.choices.size() - 1, static_cast<std::size_t>(u * parameter.choices.size()));
      return json_of(parameter.choices[index]);
    }
    case Distribution::kEach: break;  // not sampled: chosen by the run's combination index
  }
  return parameter.value;
}

// The Latin-hypercube strata of parameter k: a permutation of 0..D-1 (D design points) drawn from
// the job seed, the same for every run of the job (Fisher-Yates).
std::vector<std::int64_t> strata_permutation(const JobSpec& spec, std::size_t parameter) {
  std::vector<std::int64_t> strata(static_cast<std::size_t>(design_point_count(spec)));
  std::iota(strata.begin(), strata.end(), 0);
  core::PortableRandom job_random(batch::derive_stream_seed(batch::mix64(spec.seed), kParameterStreamBase + parameter));
  for (std::size_t k = strata.size() - 1; k > 0; --k) {
    const std::size_t j = static_cast<std::size_t>(job_random.uniform() * (k + 1));
    std::swap(strata[k], strata[std::min(j, k)]);
  }
  return strata;
}

// A uniform in (0, 1) for parameter k of design point d: Monte Carlo from the point's stream;
// Latin hypercube from the point's stratum plus a jitter from the point's stream.
double design_uniform(const JobSpec& spec, std::size_t parameter, std::int64_t design_point, std::uint64_t point_seed,
                      const std::vector<std::vector<std::int64_t>>& permutations) {
  core::PortableRandom run_random(batch::derive_stream_seed(point_seed, kParameterStreamBase + parameter));
  const double jitter = std::max(run_random.uniform(), 1e-12);
  const std::int64_t points = design_point_count(spec);
  if (spec.sampling == Sampling::kMonteCarlo || points <= 1) return jitter;
  const double stratum = static_cast<double>(permutations[parameter][static_cast<std::size_t>(design_point)]);
  return (stratum + jitter) / static_cast<double>(points);
}

std::vector<std::vector<std::int64_t>> all_permutations(const JobSpec& spec) {
  std::vector<std::vector<std::int64_t>> permutations;
  if (spec.sampling != Sampling::kLatinHypercube || design_point_count(spec) <= 1) return permutations;
  for (std::size_t k = 0; k < spec.varied.size(); ++k) permutations.push_back(strata_permutation(spec, k));
  return permutations;
}

// Run r: design point d = r / n, combination c = r % n of the "each" values (the first "each"
// entry fastest). The seed and every sampled value come from d; parameter k keeps its stream
// (k counts every entry, "each" ones too), so a job without "each" designs what it always did.
RunDesign design_with(const JobSpec& spec, std::int64_t run_index, const std::vector<std::vector<std::int64_t>>& permutations) {
  const std::int64_t per_point = std::max<std::int64_t>(spec.runs_per_design_point, 1);
  const std::int64_t design_point = run_index / per_point;
  std::int64_t combination = run_index % per_point;
  RunDesign design;
  design.seed = batch::derive_run_seed(spec.seed, static_cast<std::uint64_t>(design_point));
  nlohmann::json values = nlohmann::json::object();
  for (std::size_t k = 0; k < spec.varied.size(); ++k) {
    const VariedParameter& parameter = spec.varied[k];
    if (parameter.distribution == Distribution::kEach) {
      const auto count = static_cast<std::int64_t>(parameter.choices.size());
      values[parameter.key] = json_of(parameter.choices[static_cast<std::size_t>(combination % count)]);
      combination /= count;
      continue;
    }
    values[parameter.key] = sample_value(parameter, design_uniform(spec, k, design_point, design.seed, permutations));
  }
  design.parameters_json = values.dump();
  return design;
}

// A hash of a design value consistent with its ==: numbers by value (0.0 and -0.0 alike; values
// are finite), strings by text.
struct DesignValueHash {
  std::size_t operator()(const DesignValue& value) const {
    if (const auto* number = std::get_if<double>(&value)) return std::hash<double>{}(*number == 0.0 ? 0.0 : *number);
    return std::hash<std::string>{}(std::get<std::string>(value)) ^ 0x9e3779b97f4a7c15ULL;
  }
};

// The values of choice and each: numbers (integers read as reals) or strings, in order.
std::vector<DesignValue> read_design_values(TableReader& reader, const std::string& distribution) {
  constexpr double kBig = 1e15;
  const std::string allowed = "a non-empty array of numbers or strings for distribution = \"" + distribution + "\"";
  std::vector<DesignValue> values;
  const toml::node* found = reader.node("values");
  if (found == nullptr) reader.refuse("values", "missing", allowed);
  const toml::array* array = found->as_array();
  if (array == nullptr) reader.refuse("values", describe(*found), allowed);
  for (std::size_t k = 0; k < array->size(); ++k) {
    const toml::node& item = *array->get(k);
    const std::string item_key = "values[" + std::to_string(k) + "]";
    if (const auto* text = item.as_string()) {
      if (text->get().empty()) reader.refuse(item_key, "\"\"", "a non-empty string or a number");
      values.emplace_back(text->get());
      continue;
    }
    double value = 0;
    if (const auto* floating = item.as_floating_point()) value = floating->get();
    else if (const auto* integral = item.as_integer()) value = static_cast<double>(integral->get());
    else reader.refuse(item_key, describe(item), "a number or a string");
    if (!std::isfinite(value) || std::abs(value) > kBig) reader.refuse(item_key, describe(item), "a finite number in [-1e15, 1e15]");
    values.emplace_back(value);
  }
  if (values.empty()) reader.refuse("values", "[]", allowed);
  return values;
}

VariedParameter read_varied(TableReader& reader) {
  VariedParameter parameter;
  const std::optional<std::string> key = reader.optional_text("key");
  if (!key || key->empty()) reader.refuse("key", "missing", "the dotted scenario key to vary, e.g. \"model.chord_m\"");
  parameter.key = *key;
  const std::string distribution =
      reader.choice("distribution", "fixed", {"fixed", "uniform", "normal", "lognormal", "choice", "each"});
  constexpr double kBig = 1e15;
  if (distribution == "fixed") {
    parameter.distribution = Distribution::kFixed;
    const auto value = reader.optional_real("value", -kBig, kBig);
    if (!value) reader.refuse("value", "missing", "a number for distribution = \"fixed\"");
    parameter.value = *value;
  } else if (distribution == "uniform") {
    parameter.distribution = Distribution::kUniform;
    const auto low = reader.optional_real("low", -kBig, kBig), high = reader.optional_real("high", -kBig, kBig);
    if (!low || !high) reader.refuse(low ? "high" : "low", "missing", "low and high for distribution = \"uniform\"");
    if (!(*low < *high)) {
      reader.refuse("high", std::to_string(*high), "a value above low = " + std::to_string(*low) + " (the range is empty or inverted)");
    }
    parameter.low = *low;
    parameter.high = *high;
  } else if (distribution == "normal" || distribution == "lognormal") {
    parameter.distribution = distribution == "normal" ? Distribution::kNormal : Distribution::kLogNormal;
    const auto mean = reader.optional_real("mean", -kBig, kBig);
    const auto sd = reader.optional_real("sd", 0.0, kBig, true);
    if (!mean || !sd) reader.refuse(mean ? "sd" : "mean", "missing", "mean and sd (> 0) for distribution = \"" + distribution + "\"");
    parameter.mean = *mean;
    parameter.standard_deviation = *sd;
  } else {
    parameter.distribution = distribution == "choice" ? Distribution::kChoice : Distribution::kEach;
    parameter.choices = read_design_values(reader, distribution);
    if (parameter.distribution == Distribution::kEach) {
      // Each value once: one pass with a hash table (linear in the list; issue 26).
      std::unordered_map<DesignValue, std::size_t, DesignValueHash> first;
      first.reserve(parameter.choices.size());
      for (std::size_t k = 0; k < parameter.choices.size(); ++k) {
        const auto [at, inserted] = first.emplace(parameter.choices[k], k);
        if (!inserted) {
          reader.refuse("values[" + std::to_string(k) + "]", describe_design_value(parameter.choices[k]),
                        "each value once for distribution = \"each\" (it is also values[" + std::to_string(at->second) + "])");
        }
      }
    }
  }
  reader.finish();
  return parameter;
}

}  // namespace

std::int64_t design_point_count(const JobSpec& spec) {
  return spec.run_count / std::max<std::int64_t>(spec.runs_per_design_point, 1);
}

std::string describe_design_value(const DesignValue& value) {
  if (const auto* text = std::get_if<std::string>(&value)) return "\"" + *text + "\"";
  std::ostringstream out;
  out.precision(12);
  out << std::get<double>(value);
  return out.str();
}

JobSpec parse_job_spec(const std::string& text, const std::string& source) {
  JobSpec spec;
  spec.source = source;
  spec.text = text;
  spec.hash = storage::sha256_hex(text);
  const toml::table root_table = parse_toml(text, source);
  if (std::optional<std::string> hint = file_kind_hint(root_table, source, SpecFileKind::kJob)) throw SpecError(*hint);
  TableReader root(root_table, "", source);
  if (auto job = root.table("job")) {
    spec.name = job->optional_text("name").value_or("");
    spec.run_count = job->integer("runs", 1, 1, kMaximumRunsPerJob);
    spec.seed = static_cast<std::uint64_t>(job->integer("seed", 1, 0, std::numeric_limits<std::int64_t>::max()));
    spec.sampling = job->choice("sampling", "monte_carlo", {"monte_carlo", "latin_hypercube"}) == "latin_hypercube"
                        ? Sampling::kLatinHypercube
                        : Sampling::kMonteCarlo;
    spec.vary_wind_seed = job->boolean("vary_wind_seed", true);
    job->finish();
  }
  const toml::table scenario_table = embedded_scenario_table(root);
  spec.base = read_scenario_table(scenario_table, source);
  spec.scenario_tables = written_tables(scenario_table);
  if (spec.name.empty()) spec.name = spec.base.name;

  if (const toml::node* vary = root.node("vary")) {
    const toml::array* entries = vary->as_array();
    if (entries == nullptr || !entries->is_array_of_tables()) root.refuse("vary", describe(*vary), "[[vary]] tables");
    for (std::size_t k = 0; k < entries->size(); ++k) {
      TableReader reader(*entries->get(k)->as_table(), "vary[" + std::to_string(k) + "]", source);
      VariedParameter parameter = read_varied(reader);
      for (const VariedParameter& earlier : spec.varied) {
        if (earlier.key == parameter.key) reader.refuse("key", "\"" + parameter.key + "\"", "each key varied once");
      }
      if (parameter.distribution == Distribution::kEach &&
          spec.runs_per_design_point * static_cast<std::int64_t>(parameter.choices.size()) > kMaximumRunsPerJob) {
        reader.refuse("values", std::to_string(parameter.choices.size()) + " values",
                      "at most " + std::to_string(kMaximumRunsPerJob) + " combinations of \"each\" values in all");
      }
      // The key must be a scenario key whose every value of the distribution's support is valid
      // at its ends: check with the extreme (or central) values now, so a typo fails at submit.
      std::vector<DesignValue> probes;
      switch (parameter.distribution) {
        case Distribution::kFixed: probes = {parameter.value}; break;
        case Distribution::kUniform: probes = {parameter.low, parameter.high}; break;
        case Distribution::kNormal: probes = {parameter.mean}; break;
        case Distribution::kLogNormal: probes = {std::exp(parameter.mean)}; break;
        case Distribution::kChoice:
        case Distribution::kEach: probes = parameter.choices; break;
      }
      for (const DesignValue& probe : probes) {
        core::ClosedLoopScenario trial = spec.base;
        try {
          read_tables_of_keys(trial, spec.scenario_tables, {parameter.key});
          set_design_value(trial, parameter.key, probe);
          core::check_scenario(trial);
        } catch (const std::invalid_argument& error) {
          const auto* key_error = dynamic_cast<const core::ScenarioKeyError*>(&error);
          if (key_error != nullptr && key_error->reason() == core::ScenarioKeyError::Reason::kBadKey) {
            reader.refuse("key", "\"" + parameter.key + "\"", std::string("a scenario key: ") + error.what());
          }
          const std::string shown = std::holds_alternative<double>(probe) && parameter.distribution != Distribution::kChoice &&
                                            parameter.distribution != Distribution::kEach
                                        ? std::to_string(std::get<double>(probe))
                                        : describe_design_value(probe);
          throw SpecError(source + ": vary[" + std::to_string(k) + "] (" + parameter.key + " = " + shown +
                          "): " + scenario_error_message(error, source));
        }
      }
      if (parameter.distribution == Distribution::kEach) {
        spec.runs_per_design_point *= static_cast<std::int64_t>(parameter.choices.size());  // checked above
      }
      spec.varied.push_back(parameter);
    }
  }
  if (spec.run_count % spec.runs_per_design_point != 0) {
    std::string counts;
    for (const VariedParameter& parameter : spec.varied) {
      if (parameter.distribution != Distribution::kEach) continue;
      counts += (counts.empty() ? "" : " x ") + std::to_string(parameter.choices.size()) + " (" + parameter.key + ")";
    }
    throw SpecError(source + ": job.runs = " + std::to_string(spec.run_count) + " is not allowed: expected a multiple of n = " +
                    std::to_string(spec.runs_per_design_point) + ", the runs per design point of the \"each\" entries: " + counts);
  }
  if (auto record = root.table("record")) {
    spec.series_period_s = record->real("series_period_s", spec.series_period_s, 0.0, 3600.0);
    spec.flagged_series_period_s = record->real("flagged_series_period_s", spec.flagged_series_period_s, 0.0, 3600.0);
    record->finish();
  }
  root.finish();
  return spec;
}

JobSpec load_job_spec_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SpecError(path + ": cannot read the file");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_job_spec(text.str(), path);
}

RunDesign design_run(const JobSpec& spec, std::int64_t run_index) {
  if (run_index < 0 || run_index >= spec.run_count) {
    throw std::out_of_range("run index " + std::to_string(run_index) + " outside the job's 0.." + std::to_string(spec.run_count - 1));
  }
  return design_with(spec, run_index, all_permutations(spec));
}

std::vector<RunDesign> design_runs(const JobSpec& spec) {
  const auto permutations = all_permutations(spec);
  std::vector<RunDesign> designs;
  designs.reserve(static_cast<std::size_t>(spec.run_count));
  for (std::int64_t k = 0; k < spec.run_count; ++k) designs.push_back(design_with(spec, k, permutations));
  return designs;
}

core::ClosedLoopScenario scenario_for_run(const JobSpec& spec, std::uint64_t seed, const std::string& parameters_json) {
  core::ClosedLoopScenario scenario = spec.base;
  const nlohmann::json values = nlohmann::json::parse(parameters_json.empty() ? "{}" : parameters_json);
  try {
    std::vector<std::string> keys;
    for (const auto& [key, value] : values.items()) keys.push_back(key);
    read_tables_of_keys(scenario, spec.scenario_tables, keys);
    for (const auto& [key, value] : values.items()) {
      if (value.is_string()) set_design_value(scenario, key, value.get<std::string>());
      else set_design_value(scenario, key, value.get<double>());
    }
    core::check_scenario(scenario);
  } catch (const std::invalid_argument& error) {
    throw SpecError(scenario_error_message(error, spec.source));
  }
  if (spec.vary_wind_seed) scenario.wind.turbulence.seed = batch::derive_stream_seed(seed, kWindStream);
  return scenario;
}

batch::PreparedJob prepared_job(const JobSpec& spec) {
  batch::PreparedJob job;
  auto shared = std::make_shared<const JobSpec>(spec);
  job.scenario_for_run = [shared](std::uint64_t seed, const std::string& parameters_json) {
    return scenario_for_run(*shared, seed, parameters_json);
  };
  job.series_period_s = spec.series_period_s;
  job.flagged_series_period_s = spec.flagged_series_period_s;
  return job;
}

batch::JobPreparer job_spec_preparer() {
  return [](std::int64_t job_id, const std::string& spec_text) {
    return prepared_job(parse_job_spec(spec_text, fmt::format("job {} spec", job_id)));
  };
}

}  // namespace autogyro::jobs
