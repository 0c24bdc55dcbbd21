#include "core/altitude_maximum.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "core/trim.h"

namespace autogyro::core {

AltitudeMaximum find_altitude_maximum(const AutogyroModel& model, double wind_speed_m_s, double min_pitch_rad,
                                      double max_pitch_rad) {
  // The sweep only ranks points: coarse trims; the golden section's are fine ones. Every trim
  // starts from the nearest one solved before.
  TrimContinuation continuation(model, wind_speed_m_s);
  return find_altitude_maximum([&](double pitch, double) { return continuation.solve(pitch); }, wind_speed_m_s,
                               min_pitch_rad, max_pitch_rad,
                               [&](double pitch, double) { return continuation.solve(pitch, true); });
}

AltitudeMaximum find_altitude_maximum(const EquilibriumAtPitch& equilibrium, double wind_speed_m_s,
                                      double min_pitch_rad, double max_pitch_rad,
                                      const EquilibriumAtPitch& sweep_equilibrium) {
  AltitudeMaximum best;
  best.wind_speed_m_s = wind_speed_m_s;
  const double step = 0.5 * 3.141592653589793 / 180.0;
  std::vector<double> grid;
  for (double pitch = min_pitch_rad; pitch <= max_pitch_rad + 1e-12; pitch += step) grid.push_back(pitch);
  // The sweep: every 4th grid point (2 deg) first, then the grid points within 2 deg of the best
  // of those (z(beta) is unimodal: the best 0.5 deg point lies there), each continued from the last.
  const int count = static_cast<int>(grid.size());
  std::vector<TrimPoint> sweep(count);
  std::vector<bool> solved(count, false);
  double continued_guess = 0.0;
  auto solve_at = [&](int k) {
    if (solved[k]) return;
    sweep[k] = sweep_equilibrium ? sweep_equilibrium(grid[k], continued_guess) : equilibrium(grid[k], continued_guess);
    solved[k] = true;
    if (sweep[k].advance_ratio > 0) continued_guess = sweep[k].advance_ratio;
  };
  constexpr int kStride = 4;
  auto best_solved = [&] {
    int best_k = -1;
    for (int k = 0; k < count; ++k) {
      if (solved[k] && sweep[k].feasible && (best_k < 0 || sweep[k].z_m > sweep[best_k].z_m)) best_k = k;
    }
    return best_k;
  };
  for (int k = 0; k < count; k += kStride) solve_at(k);
  solve_at(count - 1);
  int best_index = best_solved();
  if (best_index < 0) {
    for (int k = 0; k < count; ++k) solve_at(k);  // nothing feasible on the 2 deg grid: every point
  } else {
    for (int k = std::max(best_index - kStride, 0); k <= std::min(best_index + kStride, count - 1); ++k) solve_at(k);
  }
  best_index = best_solved();
  if (best_index < 0) return best;
  // Golden section on [beta_{k-1}, beta_{k+1}] (the sweep is unimodal near its maximum).
  double low = grid[std::max(best_index - 1, 0)];
  double high = grid[std::min(best_index + 1, static_cast<int>(grid.size()) - 1)];
  const double guess = sweep[best_index].advance_ratio;
  auto altitude = [&](double pitch) {
    const TrimPoint point = equilibrium(pitch, guess);
    return point.feasible ? point.z_m : -1e9;
  };
  const double ratio = (std::sqrt(5.0) - 1.0) / 2.0;
  double x1 = high - ratio * (high - low), x2 = low + ratio * (high - low);
  double f1 = altitude(x1), f2 = altitude(x2);
  while (high - low > 1e-4) {
    if (f1 < f2) { low = x1; x1 = x2; f1 = f2; x2 = low + ratio * (high - low); f2 = altitude(x2); }
    else { high = x2; x2 = x1; f2 = f1; x1 = high - ratio * (high - low); f1 = altitude(x1); }
  }
  const TrimPoint top = equilibrium(0.5 * (low + high), guess);
  if (!top.feasible) return best;
  return altitude_maximum_at(top, wind_speed_m_s);
}

AltitudeMaximum altitude_maximum_at(const TrimPoint& point, double wind_speed_m_s) {
  AltitudeMaximum maximum;
  maximum.wind_speed_m_s = wind_speed_m_s;
  maximum.found = point.feasible;
  maximum.pitch_rad = point.pitch_rad;
  maximum.altitude_m = point.z_m;
  maximum.drift_m = point.x_m;
  maximum.tension_n = point.tension_n;
  maximum.advance_ratio = point.advance_ratio;
  return maximum;
}

}  // namespace autogyro::core
