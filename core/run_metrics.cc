#include "core/run_metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>

#include "core/statistics.h"
#include "core/units.h"

namespace autogyro::core {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using autogyro::core::units::kDegree;

struct Accumulator {
  double sum = 0, sum_squares = 0;
  long count = 0;
  void add(double value) {
    if (!std::isfinite(value)) return;
    sum += value;
    sum_squares += value * value;
    ++count;
  }
  double mean() const { return count ? sum / count : kNaN; }
  double rms() const { return count ? std::sqrt(sum_squares / count) : kNaN; }
};

// Where the settled window of a level starts: its last settle_fraction.
double settled_start(const LevelWindow& level, const MetricsOptions& options) {
  return level.end_s - options.settle_fraction * (level.end_s - level.start_s);
}

}  // namespace

RunMetrics compute_run_metrics_with_maxima(const SimulationResult& run, const std::vector<LevelWindow>& levels,
                                           const std::vector<AltitudeMaximum>& maxima, const MetricsOptions& options) {
  RunMetrics metrics;
  auto& v = metrics.values;
  const std::vector<TimeSample>& samples = run.samples;
  const double dt = samples.size() > 1 ? samples[1].time_s - samples[0].time_s : 0.0;

  Accumulator e_zmax_after, deficit_after, pitch_error, brake_saturated;
  std::vector<double> tensions;
  tensions.reserve(samples.size());
  double tension_max = 0, time_above = 0, mu_min = 1e9, mu_max = -1e9;
  double excursion = 0, longest_excursion = 0;
  double pitch_lost = 0, longest_pitch_lost = 0, pitch_lost_at = kNaN;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const TimeSample& s = samples[k];
    if (s.time_s >= options.loop_closed_s && std::abs(s.pitch_rad - s.pitch_reference_rad) > options.pitch_lost_error_rad) {
      pitch_lost += dt;
      if (pitch_lost > longest_pitch_lost) {
        longest_pitch_lost = pitch_lost;
        if (longest_pitch_lost > options.pitch_lost_time_s && !std::isfinite(pitch_lost_at)) pitch_lost_at = s.time_s;
      }
    } else {
      pitch_lost = 0;
    }
    tensions.push_back(s.tension_n);
    tension_max = std::max(tension_max, s.tension_n);
    if (s.tension_n > options.tension_limit_n) time_above += dt;
    pitch_error.add((s.pitch_rad - s.pitch_reference_rad) / kDegree);
    const bool saturated = s.brake_torque_nm[0] <= options.brake_limit_nm || s.brake_torque_nm[1] <= options.brake_limit_nm;
    brake_saturated.add(saturated ? 1.0 : 0.0);
    const double mu = 0.5 * (s.advance_ratio[0] + s.advance_ratio[1]);
    mu_min = std::min(mu_min, mu);
    mu_max = std::max(mu_max, mu);
    if (mu < options.advance_ratio_min || mu > options.advance_ratio_max) {
      excursion += dt;
      longest_excursion = std::max(longest_excursion, excursion);
    } else {
      excursion = 0;
    }
    if (s.time_s >= options.loop_closed_s && k < maxima.size() && maxima[k].found) {
      deficit_after.add(maxima[k].altitude_m - s.z_m);
      if (std::isfinite(s.a_hat) && s.a_hat > 0) e_zmax_after.add(maxima[k].altitude_m - (s.c_hat + s.b_hat * s.b_hat / (4 * s.a_hat)));
    }
  }
  v["e_zmax_rms_m"] = e_zmax_after.rms();
  v["altitude_deficit_mean_m"] = deficit_after.mean();
  v["pitch_tracking_rms_deg"] = pitch_error.rms();
  v["tension_max_n"] = samples.empty() ? kNaN : tension_max;
  v["tension_p99_n"] = statistics::quantile(tensions, 0.99);
  v["time_above_tension_limit_s"] = time_above;
  v["brake_saturation_fraction"] = brake_saturated.mean();
  v["mu_min"] = samples.empty() ? kNaN : mu_min;
  v["mu_max"] = samples.empty() ? kNaN : mu_max;
  v["mu_longest_excursion_s"] = longest_excursion;
  v["energy_harvested_j"] = run.harvested_energy_j[0] + run.harvested_energy_j[1];
  v["energy_harvested_rotor_1_j"] = run.harvested_energy_j[0];
  v["energy_harvested_rotor_2_j"] = run.harvested_energy_j[1];
  v["altitude_final_m"] = samples.empty() ? kNaN : samples.back().z_m;

  // Per wind level: e_zmax at the level's end, and averages over its settled part.
  for (std::size_t level = 0; level < levels.size(); ++level) {
    const LevelWindow& l = levels[level];
    const double settled_from = settled_start(l, options);
    Accumulator deficit, altitude, pitch, pitch_error_max;
    double settled_above = 0;
    double e_zmax_end = kNaN, pitch_at_max_end = kNaN;
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const TimeSample& s = samples[k];
      if (s.time_s < l.start_s || s.time_s >= l.end_s) continue;
      if (k < maxima.size() && maxima[k].found && std::isfinite(s.a_hat) && s.a_hat > 0) {
        e_zmax_end = maxima[k].altitude_m - (s.c_hat + s.b_hat * s.b_hat / (4 * s.a_hat));
        pitch_at_max_end = s.pitch_at_max_rad / kDegree;
      }
      if (s.time_s >= settled_from) {
        if (k < maxima.size() && maxima[k].found) deficit.add(maxima[k].altitude_m - s.z_m);
        if (k < maxima.size() && maxima[k].found) pitch_error_max.add((s.pitch_rad - maxima[k].pitch_rad) / kDegree);
        altitude.add(s.z_m);
        pitch.add(s.pitch_rad / kDegree);
        if (s.tension_n > options.tension_limit_n) settled_above += dt;
      }
    }
    const std::string prefix = "level_" + std::to_string(level + 1) + "_";
    v[prefix + "mean_wind_m_s"] = l.mean_speed_m_s;
    v[prefix + "e_zmax_end_m"] = e_zmax_end;
    v[prefix + "pitch_at_max_estimate_end_deg"] = pitch_at_max_end;
    v[prefix + "altitude_deficit_mean_m"] = deficit.mean();
    v[prefix + "altitude_mean_m"] = altitude.mean();
    v[prefix + "pitch_mean_deg"] = pitch.mean();
    v[prefix + "pitch_error_mean_deg"] = pitch_error_max.mean();
    v[prefix + "settled_time_above_tension_limit_s"] = settled_above;
  }

  // Failure flags.
  const bool solver_failed = run.status == RunStatus::kSolverFailure;
  const bool non_finite = run.status == RunStatus::kNonFiniteState;
  const bool ground = run.status == RunStatus::kGroundStrike;
  const bool mu_out = longest_excursion > options.advance_ratio_excursion_limit_s;
  v["failed_solver"] = solver_failed;
  v["failed_non_finite"] = non_finite;
  v["failed_ground_strike"] = ground;
  v["failed_mu_out_of_range"] = mu_out;
  const bool pitch_lost_flag = longest_pitch_lost > options.pitch_lost_time_s;
  v["pitch_lost_longest_s"] = longest_pitch_lost;
  v["failed_pitch_control_lost"] = pitch_lost_flag;
  if (solver_failed || non_finite || ground) metrics.failure_reasons.push_back(run.reason);
  if (mu_out) {
    char reason[160];
    std::snprintf(reason, sizeof reason, "mu outside [%g, %g] for %.0f s (longer than %g s)", options.advance_ratio_min,
                  options.advance_ratio_max, longest_excursion, options.advance_ratio_excursion_limit_s);
    metrics.failure_reasons.push_back(reason);
  }
  if (pitch_lost_flag) {
    char reason[200];
    std::snprintf(reason, sizeof reason, "pitch control lost: |beta - beta_r| > %.3g deg for %.0f s (longer than %g s) from t = %.0f s",
                  options.pitch_lost_error_rad / kDegree, longest_pitch_lost, options.pitch_lost_time_s,
                  pitch_lost_at - options.pitch_lost_time_s);
    metrics.failure_reasons.push_back(reason);
  }
  v["failed"] = metrics.failed();
  return metrics;
}

void add_constrained_metrics(const SimulationResult& run, const std::vector<LevelWindow>& levels,
                             const std::vector<AltitudeMaximum>& level_maxima,
                             const std::vector<AltitudeMaximum>& level_constrained, const MetricsOptions& options,
                             RunMetrics& metrics) {
  auto& v = metrics.values;
  Accumulator deficit_over_levels, constrained_over_levels;
  double settled_above = 0;
  for (std::size_t level = 0; level < levels.size(); ++level) {
    const LevelWindow& l = levels[level];
    const std::string prefix = "level_" + std::to_string(level + 1) + "_";
    const AltitudeMaximum* top = level < level_maxima.size() && level_maxima[level].found ? &level_maxima[level] : nullptr;
    const AltitudeMaximum* constrained =
        level < level_constrained.size() && level_constrained[level].found ? &level_constrained[level] : nullptr;
    v[prefix + "beta_max_deg"] = top ? top->pitch_rad / kDegree : kNaN;
    v[prefix + "z_max_m"] = top ? top->altitude_m : kNaN;
    v[prefix + "beta_constrained_deg"] = constrained ? constrained->pitch_rad / kDegree : kNaN;
    v[prefix + "z_constrained_m"] = constrained ? constrained->altitude_m : kNaN;
    const double settled_from = settled_start(l, options);
    Accumulator deficit, pitch_error;
    if (constrained) {
      for (const TimeSample& s : run.samples) {
        if (s.time_s < settled_from || s.time_s >= l.end_s) continue;
        deficit.add(constrained->altitude_m - s.z_m);
        pitch_error.add((s.pitch_rad - constrained->pitch_rad) / kDegree);
      }
    }
    const auto above = v.find(prefix + "settled_time_above_tension_limit_s");  // from compute_run_metrics_with_maxima
    if (above != v.end()) settled_above += above->second;
    v[prefix + "constrained_deficit_mean_m"] = deficit.mean();
    v[prefix + "constrained_pitch_error_mean_deg"] = pitch_error.mean();
    const auto unconstrained = v.find(prefix + "altitude_deficit_mean_m");
    if (unconstrained != v.end()) deficit_over_levels.add(unconstrained->second);
    constrained_over_levels.add(deficit.mean());
  }
  v["settled_deficit_mean_m"] = deficit_over_levels.mean();
  v["settled_constrained_deficit_mean_m"] = constrained_over_levels.mean();
  v["settled_time_above_tension_limit_s"] = settled_above;
}

}  // namespace autogyro::core
