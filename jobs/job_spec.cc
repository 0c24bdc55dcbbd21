#include "jobs/job_spec.h"

#include <openssl/evp.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numeric>
#include <sstream>

#include "batch/seeds.h"
#include "core/turbulent_wind.h"
#include "jobs/scenario_file.h"
#include "reports/statistics.h"

namespace autogyro::jobs {
namespace {

constexpr std::uint64_t kWindStream = 1;
constexpr std::uint64_t kParameterStreamBase = 1000;

double sample_value(const VariedParameter& parameter, double u) {
  switch (parameter.distribution) {
    case Distribution::kFixed: return parameter.value;
    case Distribution::kUniform: return parameter.low + u * (parameter.high - parameter.low);
    case Distribution::kNormal: return parameter.mean + parameter.standard_deviation * reports::normal_quantile(u);
    case Distribution::kLogNormal: return std::exp(parameter.mean + parameter.standard_deviation * reports::normal_quantile(u));
    case Distribution::kChoice: {
      const std::size_t index = std::min(parameter.choices.size() - 1, static_cast<std::size_t>(u * parameter.choices.size()));
      return parameter.choices[index];
    }
  }
  return parameter.value;
}

// The Latin-hypercube strata of parameter k: a permutation of 0..N-1 drawn from the job seed, the
// same for every run of the job (Fisher-Yates).
std::vector<std::int64_t> strata_permutation(const JobSpec& spec, std::size_t parameter) {
  std::vector<std::int64_t> strata(static_cast<std::size_t>(spec.run_count));
  std::iota(strata.begin(), strata.end(), 0);
  core::PortableRandom job_random(batch::derive_stream_seed(batch::mix64(spec.seed), kParameterStreamBase + parameter));
  for (std::size_t k = strata.size() - 1; k > 0; --k) {
    const std::size_t j = static_cast<std::size_t>(job_random.uniform() * (k + 1));
    std::swap(strata[k], strata[std::min(j, k)]);
  }
  return strata;
}

// A uniform in (0, 1) for parameter k of run i: Monte Carlo from the run's stream; Latin hypercube
// from the run's stratum plus a jitter from the run's stream.
double design_uniform(const JobSpec& spec, std::size_t parameter, std::int64_t run_index, std::uint64_t run_seed,
                      const std::vector<std::vector<std::int64_t>>& permutations) {
  core::PortableRandom run_random(batch::derive_stream_seed(run_seed, kParameterStreamBase + parameter));
  const double jitter = std::max(run_random.uniform(), 1e-12);
  if (spec.sampling == Sampling::kMonteCarlo || spec.run_count <= 1) return jitter;
  const double stratum = static_cast<double>(permutations[parameter][static_cast<std::size_t>(run_index)]);
  return (stratum + jitter) / static_cast<double>(spec.run_count);
}

std::vector<std::vector<std::int64_t>> all_permutations(const JobSpec& spec) {
  std::vector<std::vector<std::int64_t>> permutations;
  if (spec.sampling != Sampling::kLatinHypercube || spec.run_count <= 1) return permutations;
  for (std::size_t k = 0; k < spec.varied.size(); ++k) permutations.push_back(strata_permutation(spec, k));
  return permutations;
}

RunDesign design_with(const JobSpec& spec, std::int64_t run_index, const std::vector<std::vector<std::int64_t>>& permutations) {
  RunDesign design;
  design.seed = batch::derive_run_seed(spec.seed, static_cast<std::uint64_t>(run_index));
  nlohmann::json values = nlohmann::json::object();
  for (std::size_t k = 0; k < spec.varied.size(); ++k) {
    values[spec.varied[k].key] = sample_value(spec.varied[k], design_uniform(spec, k, run_index, design.seed, permutations));
  }
  design.parameters_json = values.dump();
  return design;
}

VariedParameter read_varied(TableReader& reader) {
  VariedParameter parameter;
  const std::optional<std::string> key = reader.optional_text("key");
  if (!key || key->empty()) reader.refuse("key", "missing", "the dotted scenario key to vary, e.g. \"model.chord_m\"");
  parameter.key = *key;
  const std::string distribution =
      reader.choice("distribution", "fixed", {"fixed", "uniform", "normal", "lognormal", "choice"});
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
    parameter.distribution = Distribution::kChoice;
    parameter.choices = reader.reals("values", -kBig, kBig);
    if (parameter.choices.empty()) reader.refuse("values", "[]", "a non-empty array of numbers for distribution = \"choice\"");
  }
  reader.finish();
  return parameter;
}

}  // namespace

std::string sha256_hex(const std::string& text) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  EVP_Digest(text.data(), text.size(), digest, &length, EVP_sha256(), nullptr);
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned int k = 0; k < length; ++k) {
    out.push_back(hex[digest[k] >> 4]);
    out.push_back(hex[digest[k] & 15]);
  }
  return out;
}

JobSpec parse_job_spec(const std::string& text, const std::string& source) {
  JobSpec spec;
  spec.source = source;
  spec.text = text;
  spec.hash = sha256_hex(text);
  const toml::table root_table = parse_toml(text, source);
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
  spec.scenario_table = embedded_scenario_table(root);
  spec.base = read_scenario_table(spec.scenario_table, source);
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
      // The key must be a scenario key whose every value of the distribution's support is valid
      // at its ends: check with the extreme (or central) values now, so a typo fails at submit.
      std::vector<double> probes;
      switch (parameter.distribution) {
        case Distribution::kFixed: probes = {parameter.value}; break;
        case Distribution::kUniform: probes = {parameter.low, parameter.high}; break;
        case Distribution::kNormal: probes = {parameter.mean}; break;
        case Distribution::kLogNormal: probes = {std::exp(parameter.mean)}; break;
        case Distribution::kChoice: probes = parameter.choices; break;
      }
      for (double probe : probes) {
        toml::table trial = spec.scenario_table;
        try {
          assign_scenario_value(trial, parameter.key, probe);
        } catch (const std::invalid_argument& error) {
          reader.refuse("key", "\"" + parameter.key + "\"", std::string("a numeric scenario key: ") + error.what());
        }
        try {
          read_scenario_table(trial, source);
        } catch (const SpecError& error) {
          throw SpecError(source + ": vary[" + std::to_string(k) + "] (" + parameter.key + " = " + std::to_string(probe) +
                          "): " + error.what());
        }
      }
      spec.varied.push_back(parameter);
    }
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
  toml::table table = spec.scenario_table;
  const nlohmann::json values = nlohmann::json::parse(parameters_json.empty() ? "{}" : parameters_json);
  for (const auto& [key, value] : values.items()) {
    try {
      assign_scenario_value(table, key, value.get<double>());
    } catch (const std::exception& error) {
      throw SpecError(spec.source + ": sampled " + key + ": " + error.what());
    }
  }
  core::ClosedLoopScenario scenario = read_scenario_table(table, spec.source);
  if (spec.vary_wind_seed) scenario.wind.turbulence.seed = batch::derive_stream_seed(seed, kWindStream);
  return scenario;
}

}  // namespace autogyro::jobs
