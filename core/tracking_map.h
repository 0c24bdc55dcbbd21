// The equilibrium map a tracking controller flies by (issue 11): for the parameters being flown,
// the free-rotor quasi-static equilibria (core/trim.h, or the reduced model's) on a grid of mean
// winds and pitch angles, and from them, per wind,
//   - the unconstrained maximum beta* (the pitch of the highest equilibrium), and
//   - the constrained maximum beta_c: the highest equilibrium with mu >= mu_min and the tether
//     tension <= tension_limit (both constraints bound beta from above on this model: mu falls and
//     the tension rises as beta grows, so beta_c = min(beta*, beta_mu, beta_T)),
// and the inverse used to estimate the wind from what the vehicle measures: mu depends on beta
// almost alone, so V = mu(beta, V) Omega R / cos(beta) is solved for V by fixed-point iteration.
//
// Built once per (fidelity, parameters, grid, constraints) and shared through core::ModelCache.
//
// Angles in radians, speeds in m/s. Thread safety: a TrackingMap is immutable after build and may
// be shared by threads.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/trim.h"

namespace autogyro::core {

struct TrackingConstraints {
  double mu_min = 0.1;            // seed: momentum theory holds for 0.1 < mu < 0.5
  double tension_limit_n = 1500.0;
};

// An equilibrium with this advance ratio and tension meets the constraints: mu >= mu_min and
// tension <= tension_limit_n (what the constrained maxima are searched for).
inline bool within_constraints(double advance_ratio, double tension_n, const TrackingConstraints& constraints) {
  return advance_ratio >= constraints.mu_min && tension_n <= constraints.tension_limit_n;
}

struct TrackingMapGrid {
  double lowest_wind_m_s = 6.0;
  double highest_wind_m_s = 14.0;
  double wind_step_m_s = 2.0;
  double lowest_pitch_rad = 0.05235987755982988;   // 3 deg
  double highest_pitch_rad = 0.29670597283903605;  // 17 deg
  double pitch_step_rad = 0.008726646259971648;    // 0.5 deg
};

// One wind of the map.
struct TrackingMapColumn {
  double wind_speed_m_s = 0;
  std::vector<double> altitude_m, advance_ratio, tension_n;  // per grid pitch (NaN: infeasible)
  bool found = false;
  double best_pitch_rad = 0, best_altitude_m = 0;            // unconstrained maximum
  double constrained_pitch_rad = 0, constrained_altitude_m = 0;
};

// equilibrium(wind, pitch, advance_ratio_guess): the free-rotor equilibrium (as solve_trim).
using EquilibriumAt = std::function<TrimPoint(double wind_m_s, double pitch_rad, double advance_ratio_guess)>;

class TrackingMap {
 public:
  TrackingMap(const EquilibriumAt& equilibrium, const TrackingMapGrid& grid, const TrackingConstraints& constraints);

  const TrackingMapGrid& grid() const { return grid_; }
  const TrackingConstraints& constraints() const { return constraints_; }
  const std::vector<TrackingMapColumn>& columns() const { return columns_; }
  double pitch_at(std::size_t k) const { return grid_.lowest_pitch_rad + k * grid_.pitch_step_rad; }

  // beta* and beta_c at a mean wind (quadratic interpolation over the three nearest winds with a
  // maximum; clamped to the grid's winds).
  double best_pitch(double wind_m_s) const;
  double constrained_pitch(double wind_m_s) const;
  // The largest pitch whose equilibrium meets mu >= mu_min + mu_margin and tension <=
  // tension_limit - tension_margin (interpolated on the grid); highest_pitch when none binds.
  double constraint_pitch(double wind_m_s, double mu_margin, double tension_margin_n) const;
  // mu of the equilibrium at (wind, pitch), bilinear on the grid (clamped).
  double advance_ratio(double wind_m_s, double pitch_rad) const;
  // The mean wind whose equilibrium at `pitch_rad` turns the rotor at `rotor_speed_rad_s`:
  // V = mu(pitch, V) Omega R / cos(pitch), three fixed-point steps from `guess_m_s`.
  double wind_from_rotor(double pitch_rad, double rotor_speed_rad_s, double rotor_radius_m, double guess_m_s) const;

 private:
  double interpolate_over_wind(double wind_m_s, bool constrained) const;
  TrackingMapGrid grid_;
  TrackingConstraints constraints_;
  std::vector<TrackingMapColumn> columns_;
  // (wind, pitch) of the columns with a maximum, for the interpolation (no allocation per call).
  std::vector<std::pair<double, double>> best_maxima_, constrained_maxima_;
};

// The constrained maximum at one wind from an equilibrium solver and the unconstrained maximum's
// pitch: beta_c = beta* when the constraints hold there, else the largest pitch below beta* where
// they hold (bisection to 1e-4 rad). Returns the equilibrium there (feasible = false when none).
TrimPoint find_constrained_maximum(const std::function<TrimPoint(double pitch_rad)>& equilibrium, double best_pitch_rad,
                                   double lowest_pitch_rad, const TrackingConstraints& constraints);

}  // namespace autogyro::core
