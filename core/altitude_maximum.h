// The true maximum altitude at a mean wind speed, and the pitch where it occurs, from the
// quasi-static trim: the reference against which the estimator's vertex (e_zmax) and the flown
// altitude (altitude deficit) are measured. A flight takes them through its core::ModelCache
// (core/model_cache.h), which remembers them per (fidelity, parameters, wind).
//
// Thread safety: the functions are pure and may be called from many threads.
#pragma once

#include <functional>
#include <memory>
#include <vector>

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

// The rotor solutions a full-model maximum search needs at one wind: trims on the 0.5 deg pitch
// grid from min_pitch_rad to max_pitch_rad, independent of the tether and of the vehicle's mass
// (the rotor's periodic solution depends on the rotor and air parameters, the pitch and the wind
// only; core/trim.h rotor_fingerprint() names them). Each point is computed one fixed way, whoever
// asks first and in whatever order:
//   - the stride points k = 0, 4, 8, ... and the last one (every 2 deg) are coarse trims
//     (TrimOptions::coarse_only), a chain from a cold start at the lowest pitch, each continued
//     from the one below it; they are all solved on the first call;
//   - any other coarse point is continued from its nearest stride point (the lower on a tie);
//   - a fine point is continued from the coarse point at its own pitch.
// So a point's value never depends on what was asked before: a curve shared between flights that
// differ only in their tether or mass gives each the numbers it would have computed alone.
// The points are returned as solved, hung from the builder's tether; callers re-hang them from
// their own (hang_from_tether).
//
// Thread safety: every member may be called from any number of threads (one mutex; a point is
// solved under it, so concurrent callers of one curve wait for each other).
class RotorPitchCurve {
 public:
  // @throws ParameterError if the parameters are invalid.
  RotorPitchCurve(const AutogyroParameters& parameters, double wind_speed_m_s,
                  double min_pitch_rad = 0.0349065850398866, double max_pitch_rad = 0.4363323129985824);
  ~RotorPitchCurve();
  RotorPitchCurve(const RotorPitchCurve&) = delete;
  RotorPitchCurve& operator=(const RotorPitchCurve&) = delete;

  double wind_speed_m_s() const { return wind_speed_m_s_; }
  int size() const { return static_cast<int>(pitch_rad_.size()); }
  double pitch_rad(int k) const { return pitch_rad_[static_cast<std::size_t>(k)]; }
  static constexpr int kStride = 4;  // stride points every 2 deg
  bool is_stride_point(int k) const { return k % kStride == 0 || k == size() - 1; }

  // The coarse and the fine trim at grid point k (0 <= k < size()).
  TrimPoint coarse(int k);
  TrimPoint fine(int k);

  // Trims solved so far (for tests and cost accounting).
  int coarse_solved() const;
  int fine_solved() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  double wind_speed_m_s_;
  std::vector<double> pitch_rad_;
};

// The maximum of `model`'s vehicle (its tether, its mass) on a curve solved with parameters of
// the same rotor_fingerprint() as model.parameters(): the stride points rank the pitches by altitude, the
// coarse points within 2 deg of the best stride point choose the best 0.5 deg point (z(beta) is
// unimodal there), and the fine trims at the five grid points around it give the rotor's thrust,
// H-force, advance ratio, rotor speed and inflow as quartic polynomials in beta; the altitude of
// that interpolated rotor hung from the tether is maximised by golden section to 1e-10 rad over
// the two grid intervals around the best fine point. Against a golden section to 1e-7 rad on
// fine trims, beta at the maximum agrees to about 1e-6 rad and z_max to a few micrometres at
// 6-14 m/s (tested to 5e-6 rad and 5 um: RotorPitchCurve.TheMaximumAgreesWithAGoldenSection...
// in tests/core/rotor_curve_test.cc); the old 1e-4 rad golden section on fine trims was off by
// up to 3e-5 rad.
// A maximum on a pitch bound, or one whose neighbours have no autorotation, is the best fine
// grid point.
AltitudeMaximum find_altitude_maximum(RotorPitchCurve& curve, const AutogyroModel& model);

// find_altitude_maximum on a curve of its own (nothing shared).
AltitudeMaximum find_altitude_maximum(const AutogyroModel& model, double wind_speed_m_s,
                                      double min_pitch_rad = 0.0349065850398866, double max_pitch_rad = 0.4363323129985824);

// A search over any equilibrium solver: equilibrium(pitch_rad, advance_ratio_guess) returns the
// equilibrium at that pitch (as solve_trim with TrimOptions::advance_ratio_guess). A sweep on the
// 0.5 deg grid between the bounds (every 4th point first, then the points within 2 deg of the best
// of those; all points if none is feasible), then golden-section refinement to 1e-4 rad on the
// bracket of the sweep's best point. Used for the reduced-order model's own maxima
// (core/reduced_order_model.h). `sweep_equilibrium`, when given,
// solves the sweep's points (a cheaper solver that ranks points as `equilibrium` does).
using EquilibriumAtPitch = std::function<TrimPoint(double pitch_rad, double advance_ratio_guess)>;
AltitudeMaximum find_altitude_maximum(const EquilibriumAtPitch& equilibrium, double wind_speed_m_s,
                                      double min_pitch_rad = 0.0349065850398866, double max_pitch_rad = 0.4363323129985824,
                                      const EquilibriumAtPitch& sweep_equilibrium = {});

// The maximum an equilibrium stands for (found = point.feasible).
AltitudeMaximum altitude_maximum_at(const TrimPoint& point, double wind_speed_m_s);

}  // namespace autogyro::core
