// Small results databases for the report tests (reports, jobs and the long browser test), written
// through storage::ResultsStore exactly as workers write them: create_job, claim, store_results.
//
// A batch job of N runs samples two parameters that vary (wind.turbulence.intensity,
// controller.adaptive.k1) and one that does not (model.tether_length_m); runs 5 and 9 fail (when
// N > 9) with partial metrics; e_zmax_rms_m of failed runs is not finite (stored NULL). Every run
// stores the 20 series channels of batch/run_execution.cc over a 2400 s flight with three wind levels
// (8, 10, 12 m/s), and each level's true and constrained maxima (level_K_beta_max_deg, ...). What
// was stored is returned so tests can recompute every statistic.
#pragma once

#include <cmath>
#include <cstdint>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "storage/results_store.h"
#include "tests/support/csv.h"
#include "tests/support/text.h"

namespace autogyro::reports::testing {

struct StoredJob {
  std::int64_t id = 0;
  std::map<std::int64_t, std::map<std::string, double>> metrics;     // NaN where stored NULL
  std::map<std::int64_t, std::map<std::string, double>> parameters;  // sampled values
  std::map<std::int64_t, std::uint64_t> seeds;
  std::map<std::int64_t, bool> failed;
};

inline constexpr double kFlightSeconds = 2400.0;
inline constexpr double kSeriesPeriodSeconds = 10.0;

inline double level_wind(double t) { return t < 800 ? 8.0 : t < 1600 ? 10.0 : 12.0; }
inline double level_start(double t) { return t < 800 ? 0.0 : t < 1600 ? 800.0 : 1600.0; }
inline double level_true_maximum(double wind) { return wind == 8.0 ? 560.0 : wind == 10.0 ? 610.0 : 640.0; }

// The sampled values of run i of a batch.
inline double turbulence_intensity(std::int64_t i) { return 0.05 + 0.01 * static_cast<double>((i * 5) % 12); }
inline double adaptive_k1(std::int64_t i) { return -0.0003 * (1.0 + static_cast<double>((i * 7) % 12) / 12.0); }

inline std::map<std::string, double> run_metrics(std::int64_t i, bool failed) {
  const double intensity = turbulence_intensity(i), k1 = adaptive_k1(i);
  const double d = static_cast<double>(i);
  std::map<std::string, double> m;
  m["tension_max_n"] = 1250.0 + 2000.0 * intensity + 15.0 * static_cast<double>(i % 4);
  m["tension_p99_n"] = m["tension_max_n"] - 40.0 - d;
  m["altitude_deficit_mean_m"] = 8.0 + 60.0 * intensity + 3.0 * static_cast<double>(i % 3) + (failed ? 25.0 : 0.0);
  m["e_zmax_rms_m"] = failed ? NAN : 3.0 + 5000.0 * std::fabs(k1);
  m["pitch_tracking_rms_deg"] = 0.2 + 0.01 * d;
  m["time_above_tension_limit_s"] = std::max(0.0, m["tension_max_n"] - 1500.0) * 0.1;
  m["brake_saturation_fraction"] = 0.02 * d / 12.0;
  m["mu_min"] = 0.15 - 0.002 * d;
  m["mu_max"] = 0.35 + 0.003 * d;
  m["energy_harvested_j"] = 1.5e5 + 1.0e3 * d;
  m["solver_rhs_evaluations"] = 20000.0 + 137.0 * d;
  m["solver_steps"] = 9000.0 + 50.0 * d;
  m["altitude_final_m"] = 600.0 + d;
  m["failed"] = failed ? 1.0 : 0.0;
  m["failed_ground_strike"] = i == 5 ? 1.0 : 0.0;
  m["failed_mu_out_of_range"] = i == 9 ? 1.0 : 0.0;
  m["failed_solver"] = 0.0;
  double deficits = 0, constrained_deficits = 0, settled_above = 0;
  for (int level = 1; level <= 3; ++level) {
    const std::string prefix = "level_" + std::to_string(level) + "_";
    const double wind = 6.0 + 2.0 * level;
    m[prefix + "mean_wind_m_s"] = wind;
    m[prefix + "e_zmax_end_m"] = 1.0 + 0.1 * level + 0.01 * d;
    m[prefix + "altitude_deficit_mean_m"] = 5.0 + level + 0.2 * d;
    m[prefix + "altitude_mean_m"] = 550.0 + 30.0 * level - d;
    m[prefix + "pitch_mean_deg"] = 9.0 - 0.5 * level + 0.01 * d;
    // The true values the flight is judged against (core/run_metrics.h: add_constrained_metrics).
    m[prefix + "beta_max_deg"] = 10.5 - 0.4 * (wind - 8.0);
    m[prefix + "z_max_m"] = level_true_maximum(wind);
    m[prefix + "beta_constrained_deg"] = m[prefix + "beta_max_deg"] - 1.5;
    m[prefix + "z_constrained_m"] = level_true_maximum(wind) - 12.0;
    m[prefix + "constrained_deficit_mean_m"] = m[prefix + "altitude_deficit_mean_m"] - 12.0 + 0.1 * d;
    m[prefix + "settled_time_above_tension_limit_s"] = m["time_above_tension_limit_s"] / 3.0;
    deficits += m[prefix + "altitude_deficit_mean_m"];
    constrained_deficits += m[prefix + "constrained_deficit_mean_m"];
    settled_above += m[prefix + "settled_time_above_tension_limit_s"];
  }
  m["settled_deficit_mean_m"] = deficits / 3.0;
  m["settled_constrained_deficit_mean_m"] = constrained_deficits / 3.0;
  m["settled_time_above_tension_limit_s"] = settled_above;
  return m;
}

inline std::vector<storage::SeriesRecord> run_series(std::int64_t i) {
  const std::size_t n = static_cast<std::size_t>(kFlightSeconds / kSeriesPeriodSeconds) + 1;
  const double phase = static_cast<double>(i);
  std::map<std::string, std::pair<std::string, std::vector<double>>> channels;
  auto add = [&](const std::string& name, const std::string& unit, double value) {
    auto& channel = channels[name];
    channel.first = unit;
    channel.second.push_back(value);
  };
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * kSeriesPeriodSeconds;
    const double mean_wind = level_wind(t), since = t - level_start(t);
    const double z_true = level_true_maximum(mean_wind);
    const double settle = std::exp(-since / 150.0);
    const double z = z_true - 40.0 * settle - 5.0 - 0.5 * phase + 2.0 * std::sin(0.03 * t + phase);
    const double beta = 8.5 + 2.0 * (1.0 - settle) - 0.4 * (mean_wind - 8.0) + 0.3 * std::sin(0.05 * t + phase);
    const double s = 0.8 * std::sin(0.02 * t + phase);
    add("z_m", "m", z);
    add("x_m", "m", 720.0 - 0.1 * z);
    add("beta_deg", "deg", beta);
    add("beta_ref_deg", "deg", beta + 0.2 * std::sin(0.01 * t));
    add("tension_n", "N", 900.0 + 30.0 * mean_wind + 80.0 * std::sin(0.07 * t + phase));
    add("u_1_n_m", "N m", std::min(0.0, s));
    add("u_2_n_m", "N m", std::min(0.0, -s));
    add("wind_m_s", "m/s", mean_wind + 1.2 * std::sin(0.05 * t + phase) + 0.5 * std::sin(0.31 * t));
    add("mean_wind_m_s", "m/s", mean_wind);
    add("rotor_speed_1_rad_s", "rad/s", 28.0 + 1.5 * mean_wind + std::sin(0.04 * t));
    add("rotor_speed_2_rad_s", "rad/s", 27.5 + 1.5 * mean_wind + std::sin(0.04 * t + 0.5));
    add("mu_1", "1", 0.25 + 0.02 * std::sin(0.05 * t));
    add("thrust_1_n", "N", 780.0 + 20.0 * mean_wind + 10.0 * std::sin(0.05 * t));
    add("thrust_2_n", "N", 775.0 + 20.0 * mean_wind + 10.0 * std::sin(0.05 * t + 0.3));
    add("a_hat", "m/rad^2", 600.0 + 20.0 * (mean_wind - 8.0) * (1.0 - settle));
    add("b_hat", "m/rad", 200.0 - 5.0 * (mean_wind - 8.0) * (1.0 - settle));
    add("c_hat", "m", 500.0 + 10.0 * (mean_wind - 8.0) * (1.0 - settle));
    add("beta_zmax_deg", "deg", 10.5 - 0.4 * (mean_wind - 8.0) * (1.0 - settle));
    add("e_zmax_m", "m", t < 50 ? NAN : 30.0 * settle + 0.5 * std::sin(0.02 * t));
    add("z_max_true_m", "m", z_true);
  }
  std::vector<storage::SeriesRecord> series;
  for (auto& [name, channel] : channels) {
    series.push_back({name, channel.first, 0.0, kSeriesPeriodSeconds, std::move(channel.second)});
  }
  return series;
}

inline std::string parameters_json(std::int64_t i) {
  std::ostringstream json;
  json.precision(17);
  json << "{\"wind.turbulence.intensity\": " << turbulence_intensity(i) << ", \"controller.adaptive.k1\": " << adaptive_k1(i)
       << ", \"model.tether_length_m\": 1000}";
  return json.str();
}

// Creates a job of `run_count` runs and stores every run's results. run_count == 1 gives the
// single-flight case (run 0, done).
inline StoredJob add_job(storage::ResultsStore& store, std::int64_t run_count, storage::JobKind kind,
                         const std::string& name, const std::string& spec_text) {
  storage::JobRecord job;
  job.kind = kind;
  job.name = name;
  job.spec_text = spec_text;
  job.spec_hash = "0f3c9a7d5e2b8c41a6f0d9e7b3c5a1f2e4d6c8b0a2f4e6d8c0b2a4f6e8d0c2b4";
  job.job_seed = 20250601;
  job.provenance_json =
      R"({"git_commit": "0123abcd4567", "versions": {"SUNDIALS": "6.4.1", "SQLite": "3.40.1"}, "host": "test-host", "threads": 2})";
  StoredJob stored;
  std::vector<storage::RunSeed> seeds;
  for (std::int64_t i = 0; i < run_count; ++i) {
    const std::uint64_t seed = 1000003ULL * static_cast<std::uint64_t>(i + 1) + 17;
    seeds.push_back({seed, parameters_json(i)});
    stored.seeds[i] = seed;
    stored.parameters[i] = {{"wind.turbulence.intensity", turbulence_intensity(i)},
                            {"controller.adaptive.k1", adaptive_k1(i)},
                            {"model.tether_length_m", 1000.0}};
  }
  stored.id = store.create_job(job, run_count, seeds);
  const std::vector<storage::ClaimedRun> claims = store.claim_runs("test-worker", 600.0, run_count, stored.id);
  std::vector<storage::RunResultRecord> results;
  for (const storage::ClaimedRun& claim : claims) {
    const std::int64_t i = claim.run_index;
    const bool failed = run_count > 9 && (i == 5 || i == 9);
    storage::RunResultRecord result = storage::result_for(claim);
    result.failed = failed;
    if (failed) result.failure_reason = i == 5 ? "ground strike at t = 1234.5 s" : "mu outside [0.1, 0.5] for 45 s";
    stored.metrics[i] = run_metrics(i, failed);
    stored.failed[i] = failed;
    for (const auto& [metric, value] : stored.metrics[i]) result.metrics.push_back({metric, value});
    result.series = run_series(i);
    result.solver_json = R"({"method": "cvode_bdf", "steps": )" + std::to_string(9000 + 50 * i) + R"(, "rhs_evaluations": )" +
                         std::to_string(20000 + 137 * i) + "}";
    result.wall_time_s = 1.5 + 0.1 * static_cast<double>(i);
    results.push_back(std::move(result));
  }
  store.store_results(results);
  return stored;
}

using autogyro::test_support::parse_csv;

inline std::string read_text(const std::string& path) { return autogyro::test_support::file_text(path); }

// Occurrences of `needle` in `text`.
inline std::size_t count_of(const std::string& text, const std::string& needle) {
  return autogyro::test_support::occurrences(text, needle);
}

}  // namespace autogyro::reports::testing
