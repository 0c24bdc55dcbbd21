#include "core/altitude_maximum.h"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

#include "core/trim.h"

namespace autogyro::core {

namespace {

constexpr double kGridStepRad = 0.5 * 3.141592653589793 / 180.0;

// A curve point hung from another vehicle's tether (the rotor fields are the tether's inputs).
TrimPoint rehung(TrimPoint point, const AutogyroModel& model) {
  if (!(point.advance_ratio > 0.0)) return point;  // no autorotation: nothing to hang
  point.feasible = false;
  point.reason.clear();
  hang_from_tether(model.parameters(), model.total_mass(), point);
  return point;
}

// The quartic through five equally spaced values y[0..4] at x = -2..2 (in grid steps), at t.
double quartic(const double (&y)[5], double t) {
  double value = 0.0;
  for (int i = 0; i < 5; ++i) {
    double basis = 1.0;
    for (int j = 0; j < 5; ++j) {
      if (j != i) basis *= (t - (j - 2)) / static_cast<double>(i - j);
    }
    value += basis * y[i];
  }
  return value;
}

// Golden-section search for the maximum of a unimodal f on [low, high], down to a bracket of
// `width`; returns the bracket's midpoint.
template <typename Function>
double golden_section_maximum(Function&& f, double low, double high, double width) {
  const double ratio = (std::sqrt(5.0) - 1.0) / 2.0;
  double x1 = high - ratio * (high - low), x2 = low + ratio * (high - low);
  double f1 = f(x1), f2 = f(x2);
  while (high - low > width) {
    if (f1 < f2) { low = x1; x1 = x2; f1 = f2; x2 = low + ratio * (high - low); f2 = f(x2); }
    else { high = x2; x2 = x1; f2 = f1; x1 = high - ratio * (high - low); f1 = f(x1); }
  }
  return 0.5 * (low + high);
}

}  // namespace

struct RotorPitchCurve::Impl {
  explicit Impl(const AutogyroParameters& parameters) : model(parameters) {}
  AutogyroModel model;
  mutable std::mutex mutex;
  std::vector<std::optional<TrimPoint>> coarse;
  std::vector<std::optional<TrimPoint>> fine;
  bool stride_solved = false;
};

RotorPitchCurve::RotorPitchCurve(const AutogyroParameters& parameters, double wind_speed_m_s, double min_pitch_rad,
                                 double max_pitch_rad)
    : impl_(std::make_unique<Impl>(parameters)), wind_speed_m_s_(wind_speed_m_s) {
  for (double pitch = min_pitch_rad; pitch <= max_pitch_rad + 1e-12; pitch += kGridStepRad) pitch_rad_.push_back(pitch);
  impl_->coarse.resize(pitch_rad_.size());
  impl_->fine.resize(pitch_rad_.size());
}

RotorPitchCurve::~RotorPitchCurve() = default;

TrimPoint RotorPitchCurve::coarse(int k) {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  auto& coarse = impl_->coarse;
  auto solve = [&](int index, const TrimPoint* start) {
    TrimOptions options;
    options.coarse_only = true;
    options.start = start;
    coarse[index] = solve_trim(impl_->model, wind_speed_m_s_, pitch_rad(index), options);
  };
  if (!impl_->stride_solved) {
    // The chain of stride points, each from the last one that autorotates.
    const TrimPoint* last = nullptr;
    for (int index = 0; index < size(); ++index) {
      if (!is_stride_point(index)) continue;
      solve(index, last);
      if (coarse[index]->advance_ratio > 0.0) last = &*coarse[index];
    }
    impl_->stride_solved = true;
  }
  if (!coarse[k]) {
    // From the nearest stride point (the lower on a tie) that autorotates, else cold.
    const TrimPoint* start = nullptr;
    double distance = 0.0;
    for (int index = 0; index < size(); ++index) {
      if (!is_stride_point(index) || !(coarse[index]->advance_ratio > 0.0)) continue;
      const double d = std::abs(index - k);
      if (start == nullptr || d < distance) { start = &*coarse[index]; distance = d; }
    }
    solve(k, start);
  }
  return *coarse[k];
}

TrimPoint RotorPitchCurve::fine(int k) {
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    if (impl_->fine[k]) return *impl_->fine[k];
  }
  const TrimPoint start = coarse(k);
  std::lock_guard<std::mutex> lock(impl_->mutex);
  if (!impl_->fine[k]) {
    TrimOptions options;
    if (start.advance_ratio > 0.0) options.start = &start;
    impl_->fine[k] = solve_trim(impl_->model, wind_speed_m_s_, pitch_rad(k), options);
  }
  return *impl_->fine[k];
}

int RotorPitchCurve::coarse_solved() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return static_cast<int>(std::count_if(impl_->coarse.begin(), impl_->coarse.end(), [](const auto& p) { return p.has_value(); }));
}

int RotorPitchCurve::fine_solved() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return static_cast<int>(std::count_if(impl_->fine.begin(), impl_->fine.end(), [](const auto& p) { return p.has_value(); }));
}

AltitudeMaximum find_altitude_maximum(RotorPitchCurve& curve, const AutogyroModel& model) {
  AltitudeMaximum none;
  none.wind_speed_m_s = curve.wind_speed_m_s();
  const int count = curve.size();
  if (count == 0) return none;
  // The highest feasible point of grid points low..high (only the stride points if asked), or -1.
  auto best_of = [&](int low, int high, auto&& point_at, bool stride_points_only) {
    int best = -1;
    double best_z = 0.0;
    for (int k = std::max(low, 0); k <= std::min(high, count - 1); ++k) {
      if (stride_points_only && !curve.is_stride_point(k)) continue;
      const TrimPoint point = rehung(point_at(k), model);
      if (point.feasible && (best < 0 || point.z_m > best_z)) { best = k; best_z = point.z_m; }
    }
    return best;
  };
  // Rank on coarse points: the stride points, then those within 2 deg of the best of them.
  auto coarse = [&](int k) { return curve.coarse(k); };
  int best = best_of(0, count - 1, coarse, true);
  best = best < 0 ? best_of(0, count - 1, coarse, false)
                  : best_of(best - RotorPitchCurve::kStride, best + RotorPitchCurve::kStride, coarse, false);
  if (best < 0) return none;
  // The best fine point, searched from the coarse one (the two grids agree to about 1e-6).
  auto fine = [&](int k) { return curve.fine(k); };
  for (int moves = 0; moves < count; ++moves) {
    const int next = best_of(best - 1, best + 1, fine, false);
    if (next < 0 || next == best) break;
    best = next;
  }
  const TrimPoint top = rehung(curve.fine(best), model);
  if (!top.feasible) return none;
  // The five fine points around it (shifted inside the grid); the top alone when one of them has
  // no autorotation or the best point is on a bound.
  if (best == 0 || best == count - 1 || count < 5) return altitude_maximum_at(top, curve.wind_speed_m_s());
  const int first = std::clamp(best - 2, 0, count - 5);
  double thrust[5], h_force[5], advance_ratio[5], rotor_speed[5], inflow[5];
  for (int i = 0; i < 5; ++i) {
    const TrimPoint point = curve.fine(first + i);
    if (!(point.advance_ratio > 0.0)) return altitude_maximum_at(top, curve.wind_speed_m_s());
    thrust[i] = point.thrust_n;
    h_force[i] = point.h_force_n;
    advance_ratio[i] = point.advance_ratio;
    rotor_speed[i] = point.rotor_speed_rad_s;
    inflow[i] = point.inflow_m_s;
  }
  const double centre = curve.pitch_rad(first + 2);
  auto interpolated = [&](double pitch) {
    const double t = (pitch - centre) / kGridStepRad;
    TrimPoint point = top;
    point.pitch_rad = pitch;
    point.thrust_n = quartic(thrust, t);
    point.h_force_n = quartic(h_force, t);
    point.advance_ratio = quartic(advance_ratio, t);
    point.rotor_speed_rad_s = quartic(rotor_speed, t);
    point.inflow_m_s = quartic(inflow, t);
    point.inflow_ratio = (curve.wind_speed_m_s() * std::sin(pitch) - point.inflow_m_s) /
                         (point.rotor_speed_rad_s * model.parameters().rotor_radius);
    return rehung(point, model);
  };
  auto altitude = [&](double pitch) {
    const TrimPoint point = interpolated(pitch);
    return point.feasible ? point.z_m : -1e9;
  };
  const TrimPoint refined =
      interpolated(golden_section_maximum(altitude, curve.pitch_rad(best - 1), curve.pitch_rad(best + 1), 1e-10));
  // The interpolant cannot be below the fine grid's best point near a true interior maximum.
  if (!refined.feasible || refined.z_m < top.z_m) return altitude_maximum_at(top, curve.wind_speed_m_s());
  return altitude_maximum_at(refined, curve.wind_speed_m_s());
}

AltitudeMaximum find_altitude_maximum(const AutogyroModel& model, double wind_speed_m_s, double min_pitch_rad,
                                      double max_pitch_rad) {
  RotorPitchCurve curve(model.parameters(), wind_speed_m_s, min_pitch_rad, max_pitch_rad);
  return find_altitude_maximum(curve, model);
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
  const double low = grid[std::max(best_index - 1, 0)];
  const double high = grid[std::min(best_index + 1, static_cast<int>(grid.size()) - 1)];
  const double guess = sweep[best_index].advance_ratio;
  auto altitude = [&](double pitch) {
    const TrimPoint point = equilibrium(pitch, guess);
    return point.feasible ? point.z_m : -1e9;
  };
  const TrimPoint top = equilibrium(golden_section_maximum(altitude, low, high, 1e-4), guess);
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
