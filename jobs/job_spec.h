// Job specs (TOML): a job is a scenario (the [scenario] table, the format of scenario files) plus
// what varies across runs and how many runs there are:
//
//   [job]       name, runs, seed, sampling = "monte_carlo" | "latin_hypercube"
//   [[vary]]    key = "model.chord_m" | "controller.adaptive.k1" | "wind.turbulence.intensity" |
//               "wind.speeds_m_s[1]" | "controller.mode" | ... (any scenario key, by its dotted
//               path), distribution = "fixed" | "uniform" | "normal" | "lognormal" | "choice" |
//               "each", with value | low, high | mean, sd (normal; lognormal: of the logarithm) |
//               values = [...] (choice, each: numbers or strings, e.g. ["adaptive", "hold"])
//   [record]    series_period_s (decimated series stored per run; 0: none),
//               flagged_series_period_s (finer series for failed runs)
//
// Design points and "each": with n = the product of the value counts of every "each" entry (1
// without one), `runs` must be a multiple of n and the job has runs / n design points. Run r flies
// design point d = r / n with combination c = r % n of the "each" values (the first "each" entry
// varies fastest). Every other sampled value (Monte Carlo, or Latin hypercube in runs / n strata)
// and the wind seed derive from (job seed, d) only, so the n runs of a design point are paired:
// the same wind seed and the same sampled values, one run per combination. Without "each", d = r
// and the designs are those of earlier versions, bit for bit.
//
// Every run's wind seed and sampled values derive from (job seed, run index) only (through its
// design point), so a run can be replayed alone and batches give the same results whatever the thread count. A sampled value
// is set as a number (or a name, for strings) on the parsed base scenario through the registry of
// core/scenario_keys.h, which holds the ranges the TOML reader applies, and the result is checked
// with core::check_scenario(), so every sampled scenario is validated like a hand-written one.
// Sampled strings are stored as JSON strings in the run's parameters.
//
// Thread safety: JobSpec is an immutable value after parsing; functions are pure.
#pragma once

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "batch/run_execution.h"
#include "core/closed_loop.h"
#include "jobs/toml_reader.h"

namespace autogyro::jobs {

// Limits a service applies to any job (refused above them, with the limit in the message).
constexpr std::int64_t kMaximumRunsPerJob = 100000;

enum class Sampling { kMonteCarlo, kLatinHypercube };
enum class Distribution { kFixed, kUniform, kNormal, kLogNormal, kChoice, kEach };

// A value of `choice` or `each`: a number or a string (e.g. a controller mode).
using DesignValue = std::variant<double, std::string>;

struct VariedParameter {
  std::string key;  // dotted scenario path, e.g. "controller.adaptive.k1" or "wind.speeds_m_s[1]"
  Distribution distribution = Distribution::kFixed;
  double value = 0, low = 0, high = 0, mean = 0, standard_deviation = 0;
  std::vector<DesignValue> choices;  // choice and each: the values, in the order written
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
  std::int64_t runs_per_design_point = 1;  // n: the product of the value counts of the "each" entries
  double series_period_s = 10.0;      // decimated series stored for every run (0: none)
  double flagged_series_period_s = 1.0;  // series stored for failed runs (0: as series_period_s)
  core::ClosedLoopScenario base;      // [scenario] parsed, before sampling
  std::vector<std::string> scenario_tables;  // the tables [scenario] writes (written_tables())
};

// @throws SpecError naming the key, the value and what is allowed.
JobSpec parse_job_spec(const std::string& text, const std::string& source);
JobSpec load_job_spec_file(const std::string& path);

// The number of design points: run_count / runs_per_design_point.
std::int64_t design_point_count(const JobSpec& spec);

// The text of a design value as a person writes it ("adaptive" quoted, numbers as %g).
std::string describe_design_value(const DesignValue& value);

// The seed and sampled values of run `run_index` (values as a JSON object key -> number, or
// key -> string for string values of choice and each).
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

// The job as the batch runner executes it (batch/run_execution.h): each run's scenario from
// scenario_for_run() and the spec's series periods. The factory holds its own copy of the spec.
batch::PreparedJob prepared_job(const JobSpec& spec);

// The worker's JobPreparer (batch/worker.h): parses a stored spec text (source "job <id> spec")
// into prepared_job(). The preparer throws SpecError for a text that does not parse.
batch::JobPreparer job_spec_preparer();

}  // namespace autogyro::jobs
