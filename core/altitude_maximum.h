// The true maximum altitude at a mean wind speed, and the pitch where it occurs, from the
// quasi-static trim: the reference against which the estimator's vertex (e_zmax) and the flown
// altitude (altitude deficit) are measured. A flight takes them through its core::ModelCache
// (core/model_cache.h), which remembers them per (fidelity, parameters, wind).
//
// Thread safety: the functions are pure and may be called from many threads.
#pragma once

#include <functional>

#include "core/autogyro_model.h"
#include "core/trim.h"

namespace autogyro::core {

struct AltitudeMaximum {
  double wind_speed_m_s = 0;
  bool found = false;          // false: no feasible equilibrium between the pitch bounds
  double pitch_rad = 0;        // beta at maximum altitude
  double altitude_m = 0;       // z_max
  double drift_m = 0;          // x at the maximum
  double tension_n = 0;
  double advance_ratio = 0;
};

// A coarse sweep (0.5 deg) between the bounds, then golden-section refinement to 1e-4 rad on the
// bracket of the sweep's best point. The sweep solves every 4th point (2 deg) first, then the
// points within 2 deg of the best of those (z(beta) is unimodal, so the best 0.5 deg point is
// among them; all points if none of the 2 deg ones is feasible). The
// sweep's trims are the coarse azimuth grid's (TrimOptions::coarse_only, about 1e-6 relative and a
// few millimetres of altitude from the fine ones: enough to choose the bracket of 0.5 deg steps,
// whose altitudes differ by decimetres near the top); the golden section's are fine trims (the top
// is flat: 1e-4 rad from it the altitude drops by about 0.05 mm). Each trim is continued from the
// nearest pitch solved.
AltitudeMaximum find_altitude_maximum(const AutogyroModel& model, double wind_speed_m_s,
                                      double min_pitch_rad = 0.0349065850398866, double max_pitch_rad = 0.4363323129985824);

// The same search over any equilibrium solver: equilibrium(pitch_rad, advance_ratio_guess) returns
// the equilibrium at that pitch (as solve_trim with TrimOptions::advance_ratio_guess). Used for the
// reduced-order model's own maxima (core/reduced_order_model.h). `sweep_equilibrium`, when given,
// solves the sweep's points (a cheaper solver that ranks points as `equilibrium` does).
using EquilibriumAtPitch = std::function<TrimPoint(double pitch_rad, double advance_ratio_guess)>;
AltitudeMaximum find_altitude_maximum(const EquilibriumAtPitch& equilibrium, double wind_speed_m_s,
                                      double min_pitch_rad = 0.0349065850398866, double max_pitch_rad = 0.4363323129985824,
                                      const EquilibriumAtPitch& sweep_equilibrium = {});

// The maximum an equilibrium stands for (found = point.feasible).
AltitudeMaximum altitude_maximum_at(const TrimPoint& point, double wind_speed_m_s);

}  // namespace autogyro::core
