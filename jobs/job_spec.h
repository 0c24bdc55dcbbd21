// Job specs (TOML): a job is a scenario (the [scenario] table, the format of scenario files) plus
// what varies across runs and how many runs there are:
//
//   [job]       name, runs, seed, sampling = "monte_carlo" | "latin_hypercube"
//   [[vary]]    key = "model.chord_m" | "controller.adaptive.k1" | "wind.turbulence.intensity" |
//               "wind.speeds_m_s[1]" | ... (any numeric scenario key, by its dotted path),
//               distribution = "fixed" | "uniform" | "normal" | "lognormal" | "choice", with
//               value | low, high | mean, sd (normal; lognormal: of the logarithm) | values = [...]
//   [record]    series_period_s (decimated series stored per run; 0: none),
//               flagged_series_period_s (finer series for failed runs)
//
// Every run's wind seed and sampled values derive from (job seed, run index) only, so a run can
// be replayed alone and batches give the same results whatever the thread count. A sampled value
// is applied by rewriting the scenario table and reading it again, so every sampled scenario is
// validated exactly like a hand-written one.
//
// Thread safety: JobSpec is an immutable value after parsing; functions are pure.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/closed_loop.h"
#include "jobs/toml_reader.h"

namespace autogyro::jobs {

// Limits a service applies to any job (refused above them, with the limit in the message).
constexpr std::int64_t kMaximumRunsPerJob = 100000;

enum class Sampling { kMonteCarlo, kLatinHypercube };
enum class Distribution { kFixed, kUniform, kNormal, kLogNormal, kChoice };

struct VariedParameter {
  std::string key;  // dotted scenario path, e.g. "controller.adaptive.k1" or "wind.speeds_m_s[1]"
  Distribution distribution = Distribution::kFixed;
  double value = 0, low = 0, high = 0, mean = 0, standard_deviation = 0;
  std::vector<double> choices;
};

struct JobSpec {
  std::string name;
  std::string source;                 // file name, for messages
  std::string text;                   // the spec as submitted
  std::string hash;                   // SHA-256 of text, hex
  std::uint64_t seed = 1;
  std::int64_t run_count = 1;
  Sampling sampling = Sampling::kMonteCarlo;
  bool vary_wind_seed = true;         // each run gets its own wind seed from (job seed, index)
  std::vector<VariedParameter> varied;
  double series_period_s = 10.0;      // decimated series stored for every run (0: none)
  double flagged_series_period_s = 1.0;  // series stored for failed runs (0: as series_period_s)
  toml::table scenario_table;         // [scenario] as written
  core::ClosedLoopScenario base;      // [scenario] parsed, before sampling
};

// @throws SpecError naming the key, the value and what is allowed.
JobSpec parse_job_spec(const std::string& text, const std::string& source);
JobSpec load_job_spec_file(const std::string& path);

// The seed and sampled values of run `run_index` (values as a JSON object key -> number).
struct RunDesign {
  std::uint64_t seed;
  std::string parameters_json;
};
RunDesign design_run(const JobSpec& spec, std::int64_t run_index);
std::vector<RunDesign> design_runs(const JobSpec& spec);

// The scenario of one run: the base with the sampled values and the run's wind seed applied.
// @throws SpecError if a sampled value makes the scenario invalid (the run is then recorded as
// failed with that message by execute_run).
core::ClosedLoopScenario scenario_for_run(const JobSpec& spec, std::uint64_t seed, const std::string& parameters_json);

// SHA-256 of a text, as 64 hex digits.
std::string sha256_hex(const std::string& text);

}  // namespace autogyro::jobs
