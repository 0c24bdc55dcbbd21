// Per-run metrics of a closed-loop flight, computed from its recorded samples (issue: closed loop,
// item 5). Names carry units; angles are reported in degrees (a person reads them).
//
//   e_zmax_m (per level and RMS): the seed's error between the true maximum altitude at the current
//     mean wind (quasi-static trim) and the vertex altitude of the estimated curve;
//   altitude_deficit_m: z_max(mean wind) - z_c, averaged per level and overall;
//   pitch_tracking_rms_deg: beta - beta_r;
//   level_K_*: per wind level, means over its settled window (the last settle_fraction of the
//     level): altitude deficit, pitch error against beta|zmax, time above the tension limit;
//   tension: maximum, P99, time above a limit; energy harvested by braking; brake saturation
//   fraction; mu range; failure flags with reasons.
// Statistics after the estimator loop closes use samples with t >= loop_closed_s.
//
// Thread safety: pure functions.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "core/altitude_maximum.h"
#include "core/simulation.h"

namespace autogyro::core {

// The time window of one level of the mean-wind schedule: [start_s, end_s) at mean_speed_m_s.
struct LevelWindow {
  double start_s;
  double end_s;
  double mean_speed_m_s;
};

struct MetricsOptions {
  double tension_limit_n = 1500.0;
  double advance_ratio_min = 0.1;   // momentum theory's validity range (seed section 2.2)
  double advance_ratio_max = 0.5;
  double advance_ratio_excursion_limit_s = 30.0;  // flag a run outside the range longer than this
  double loop_closed_s = 1200.0;    // the estimator loop closes here (seed timeline)
  double settle_fraction = 0.5;     // per-level averages use the last part of each level
  double brake_limit_nm = -1.0;     // the saturation bound of the brakes
  // Pitch control is lost when, after the loop closes, |beta - beta_r| stays above the error bound
  // for longer than the time bound (the brakes can no longer hold the reference).
  double pitch_lost_error_rad = 0.05235987755982988;  // 3 deg
  double pitch_lost_time_s = 120.0;
};

struct RunMetrics {
  std::map<std::string, double> values;  // name -> value (NaN when not defined for this run)
  std::vector<std::string> failure_reasons;
  bool failed() const { return !failure_reasons.empty(); }
};

// `maximum_at(V)` gives the true maximum at mean wind V (e.g. linear between the levels' maxima).
template <typename MaximumLookup>
RunMetrics compute_run_metrics(const SimulationResult& run, const std::vector<LevelWindow>& levels,
                               const MaximumLookup& maximum_at, const MetricsOptions& options);

// The non-template core: the true maxima are given per sample.
RunMetrics compute_run_metrics_with_maxima(const SimulationResult& run, const std::vector<LevelWindow>& levels,
                                           const std::vector<AltitudeMaximum>& maxima_per_sample,
                                           const MetricsOptions& options);

// Adds the settled-window metrics against each level's constrained maximum (the highest free-rotor
// equilibrium with mu >= mu_min and tension <= the limit; core/tracking_map.h) and the true values
// the figures are judged against:
//   level_K_beta_max_deg, level_K_z_max_m              unconstrained maximum (free-rotor trim)
//   level_K_beta_constrained_deg, level_K_z_constrained_m
//   level_K_constrained_deficit_mean_m, level_K_constrained_pitch_error_mean_deg (settled window)
//   settled_deficit_mean_m, settled_constrained_deficit_mean_m (mean over levels),
//   settled_time_above_tension_limit_s (sum over levels' settled windows).
// @pre metrics holds compute_run_metrics_with_maxima()'s values for the same run and levels.
void add_constrained_metrics(const SimulationResult& run, const std::vector<LevelWindow>& levels,
                             const std::vector<AltitudeMaximum>& level_maxima,
                             const std::vector<AltitudeMaximum>& level_constrained_maxima, const MetricsOptions& options,
                             RunMetrics& metrics);

template <typename MaximumLookup>
RunMetrics compute_run_metrics(const SimulationResult& run, const std::vector<LevelWindow>& levels,
                               const MaximumLookup& maximum_at, const MetricsOptions& options) {
  std::vector<AltitudeMaximum> maxima;
  maxima.reserve(run.samples.size());
  for (const TimeSample& sample : run.samples) maxima.push_back(maximum_at(sample.mean_wind_m_s));
  return compute_run_metrics_with_maxima(run, levels, maxima, options);
}

}  // namespace autogyro::core
