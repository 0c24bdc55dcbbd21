#include "core/tracking_map.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace autogyro::core {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool meets(const TrimPoint& point, const TrackingConstraints& constraints) {
  return point.feasible && within_constraints(point.advance_ratio, point.tension_n, constraints);
}

// Vertex of the parabola through (x0 - h, y0), (x0, y1), (x0 + h, y2); x0 when it is not concave.
std::pair<double, double> parabola_vertex(double x1, double h, double y0, double y1, double y2) {
  const double curvature = y0 - 2 * y1 + y2;
  if (!(curvature < 0)) return {x1, y1};
  const double offset = std::clamp(0.5 * h * (y0 - y2) / curvature, -h, h);
  const double t = offset / h;
  return {x1 + offset, y1 + 0.5 * t * (y2 - y0) + 0.5 * t * t * curvature};
}

}  // namespace

TrackingMap::TrackingMap(const EquilibriumAt& equilibrium, const TrackingMapGrid& grid,
                         const TrackingConstraints& constraints)
    : grid_(grid), constraints_(constraints) {
  if (!(grid.wind_step_m_s > 0) || !(grid.highest_wind_m_s >= grid.lowest_wind_m_s) || !(grid.pitch_step_rad > 0) ||
      !(grid.highest_pitch_rad > grid.lowest_pitch_rad)) {
    throw std::invalid_argument("tracking map: an empty or inverted grid");
  }
  const int winds = static_cast<int>(std::floor((grid.highest_wind_m_s - grid.lowest_wind_m_s) / grid.wind_step_m_s + 1e-9)) + 1;
  const int pitches = static_cast<int>(std::floor((grid.highest_pitch_rad - grid.lowest_pitch_rad) / grid.pitch_step_rad + 1e-9)) + 1;
  grid_.highest_wind_m_s = grid.lowest_wind_m_s + (winds - 1) * grid.wind_step_m_s;
  grid_.highest_pitch_rad = grid.lowest_pitch_rad + (pitches - 1) * grid.pitch_step_rad;
  for (int j = 0; j < winds; ++j) {
    TrackingMapColumn column;
    column.wind_speed_m_s = grid.lowest_wind_m_s + j * grid.wind_step_m_s;
    double guess = 0.0;
    for (int k = 0; k < pitches; ++k) {
      const TrimPoint point = equilibrium(column.wind_speed_m_s, pitch_at(k), guess);
      if (point.advance_ratio > 0) guess = point.advance_ratio;
      column.altitude_m.push_back(point.feasible ? point.z_m : kNaN);
      column.advance_ratio.push_back(point.feasible ? point.advance_ratio : kNaN);
      column.tension_n.push_back(point.feasible ? point.tension_n : kNaN);
    }
    int best = -1;
    for (int k = 0; k < pitches; ++k) {
      if (std::isfinite(column.altitude_m[k]) && (best < 0 || column.altitude_m[k] > column.altitude_m[best])) best = k;
    }
    if (best >= 0) {
      column.found = true;
      column.best_pitch_rad = pitch_at(best);
      column.best_altitude_m = column.altitude_m[best];
      if (best > 0 && best + 1 < pitches && std::isfinite(column.altitude_m[best - 1]) && std::isfinite(column.altitude_m[best + 1])) {
        std::tie(column.best_pitch_rad, column.best_altitude_m) = parabola_vertex(
            pitch_at(best), grid.pitch_step_rad, column.altitude_m[best - 1], column.altitude_m[best], column.altitude_m[best + 1]);
      }
    }
    columns_.push_back(std::move(column));
  }
  // Constrained maxima (needs every column for constraint_pitch's lookups of its own column).
  for (TrackingMapColumn& column : columns_) {
    if (!column.found) continue;
    const double limit = constraint_pitch(column.wind_speed_m_s, 0.0, 0.0);
    column.constrained_pitch_rad = std::min(column.best_pitch_rad, limit);
    // Altitude there: linear between the grid points around it.
    const double position = (column.constrained_pitch_rad - grid_.lowest_pitch_rad) / grid_.pitch_step_rad;
    const int below = std::clamp(static_cast<int>(std::floor(position)), 0, pitches - 1);
    const int above = std::min(below + 1, pitches - 1);
    const double w = position - below;
    const double z0 = column.altitude_m[below], z1 = column.altitude_m[above];
    column.constrained_altitude_m = column.constrained_pitch_rad == column.best_pitch_rad ? column.best_altitude_m
                                    : std::isfinite(z0) && std::isfinite(z1) ? z0 + w * (z1 - z0)
                                                                             : column.best_altitude_m;
    best_maxima_.emplace_back(column.wind_speed_m_s, column.best_pitch_rad);
    constrained_maxima_.emplace_back(column.wind_speed_m_s, column.constrained_pitch_rad);
  }
}

double TrackingMap::interpolate_over_wind(double wind_m_s, bool constrained) const {
  const std::vector<std::pair<double, double>>& points = constrained ? constrained_maxima_ : best_maxima_;
  if (points.empty()) return kNaN;
  if (points.size() == 1) return points[0].second;
  const double v = std::clamp(wind_m_s, points.front().first, points.back().first);
  if (points.size() == 2) {
    const double w = (v - points[0].first) / (points[1].first - points[0].first);
    return points[0].second + w * (points[1].second - points[0].second);
  }
  // The three nearest winds: quadratic Lagrange interpolation.
  std::size_t nearest = 0;
  for (std::size_t k = 1; k < points.size(); ++k) {
    if (std::abs(points[k].first - v) < std::abs(points[nearest].first - v)) nearest = k;
  }
  const std::size_t first = std::min(nearest == 0 ? 0 : nearest - 1, points.size() - 3);
  const auto& [x0, y0] = points[first];
  const auto& [x1, y1] = points[first + 1];
  const auto& [x2, y2] = points[first + 2];
  return y0 * (v - x1) * (v - x2) / ((x0 - x1) * (x0 - x2)) + y1 * (v - x0) * (v - x2) / ((x1 - x0) * (x1 - x2)) +
         y2 * (v - x0) * (v - x1) / ((x2 - x0) * (x2 - x1));
}

double TrackingMap::best_pitch(double wind_m_s) const { return interpolate_over_wind(wind_m_s, false); }
double TrackingMap::constrained_pitch(double wind_m_s) const { return interpolate_over_wind(wind_m_s, true); }

double TrackingMap::constraint_pitch(double wind_m_s, double mu_margin, double tension_margin_n) const {
  const double mu_bound = constraints_.mu_min + mu_margin;
  const double tension_bound = constraints_.tension_limit_n - tension_margin_n;
  auto column_limit = [&](const TrackingMapColumn& column) {
    const std::size_t count = column.altitude_m.size();
    std::size_t k = 0;
    while (k < count && !std::isfinite(column.advance_ratio[k])) ++k;
    if (k == count) return grid_.lowest_pitch_rad;
    auto holds = [&](std::size_t i) { return column.advance_ratio[i] >= mu_bound && column.tension_n[i] <= tension_bound; };
    if (!holds(k)) return pitch_at(k);
    for (std::size_t i = k + 1; i < count; ++i) {
      if (!std::isfinite(column.advance_ratio[i])) return pitch_at(i - 1);
      if (holds(i)) continue;
      // Cross between i - 1 and i: the first bound to be reached.
      double fraction = 1.0;
      const double mu0 = column.advance_ratio[i - 1], mu1 = column.advance_ratio[i];
      if (mu1 < mu_bound && mu1 != mu0) fraction = std::min(fraction, (mu0 - mu_bound) / (mu0 - mu1));
      const double t0 = column.tension_n[i - 1], t1 = column.tension_n[i];
      if (t1 > tension_bound && t1 != t0) fraction = std::min(fraction, (tension_bound - t0) / (t1 - t0));
      return pitch_at(i - 1) + std::clamp(fraction, 0.0, 1.0) * grid_.pitch_step_rad;
    }
    return grid_.highest_pitch_rad;
  };
  const double v = std::clamp(wind_m_s, columns_.front().wind_speed_m_s, columns_.back().wind_speed_m_s);
  std::size_t upper = 1;
  while (upper + 1 < columns_.size() && columns_[upper].wind_speed_m_s < v) ++upper;
  if (columns_.size() == 1) return column_limit(columns_[0]);
  const TrackingMapColumn& a = columns_[upper - 1];
  const TrackingMapColumn& b = columns_[upper];
  const double w = (v - a.wind_speed_m_s) / (b.wind_speed_m_s - a.wind_speed_m_s);
  return column_limit(a) + w * (column_limit(b) - column_limit(a));
}

double TrackingMap::advance_ratio(double wind_m_s, double pitch_rad) const {
  const double v = std::clamp(wind_m_s, grid_.lowest_wind_m_s, grid_.highest_wind_m_s);
  const double p = std::clamp(pitch_rad, grid_.lowest_pitch_rad, grid_.highest_pitch_rad);
  const double jv = columns_.size() > 1 ? (v - grid_.lowest_wind_m_s) / grid_.wind_step_m_s : 0.0;
  const std::size_t count = columns_.front().advance_ratio.size();
  const double kp = (p - grid_.lowest_pitch_rad) / grid_.pitch_step_rad;
  const std::size_t j0 = std::min(static_cast<std::size_t>(jv), columns_.size() - 1);
  const std::size_t j1 = std::min(j0 + 1, columns_.size() - 1);
  const std::size_t k0 = std::min(static_cast<std::size_t>(kp), count - 1);
  const std::size_t k1 = std::min(k0 + 1, count - 1);
  const double wv = jv - j0, wp = kp - k0;
  auto mu = [&](std::size_t j, std::size_t k) {
    // An infeasible grid point takes its nearest feasible neighbour along beta.
    const std::vector<double>& column = columns_[j].advance_ratio;
    if (std::isfinite(column[k])) return column[k];
    for (std::size_t d = 1; d < count; ++d) {
      if (k + d < count && std::isfinite(column[k + d])) return column[k + d];
      if (k >= d && std::isfinite(column[k - d])) return column[k - d];
    }
    return kNaN;
  };
  const double along0 = mu(j0, k0) + wp * (mu(j0, k1) - mu(j0, k0));
  const double along1 = mu(j1, k0) + wp * (mu(j1, k1) - mu(j1, k0));
  return along0 + wv * (along1 - along0);
}

double TrackingMap::wind_from_rotor(double pitch_rad, double rotor_speed_rad_s, double rotor_radius_m, double guess_m_s) const {
  double wind = guess_m_s;
  for (int iteration = 0; iteration < 3; ++iteration) {
    const double mu = advance_ratio(wind, pitch_rad);
    if (!std::isfinite(mu)) return guess_m_s;
    wind = mu * rotor_speed_rad_s * rotor_radius_m / std::cos(pitch_rad);
  }
  return wind;
}

TrimPoint find_constrained_maximum(const std::function<TrimPoint(double pitch_rad)>& equilibrium, double best_pitch_rad,
                                   double lowest_pitch_rad, const TrackingConstraints& constraints) {
  TrimPoint top = equilibrium(best_pitch_rad);
  if (meets(top, constraints)) return top;
  // Step down by 1 deg until the constraints hold, then bisect the boundary.
  const double step = 0.017453292519943295;
  double high = best_pitch_rad, low = best_pitch_rad;
  TrimPoint low_point;
  for (;;) {
    low = std::max(low - step, lowest_pitch_rad);
    low_point = equilibrium(low);
    if (meets(low_point, constraints)) break;
    high = low;
    if (low <= lowest_pitch_rad) {
      TrimPoint none = low_point;
      none.feasible = false;
      none.reason = "no equilibrium meets mu >= mu_min and tension <= limit";
      return none;
    }
  }
  while (high - low > 1e-4) {
    const double middle = 0.5 * (low + high);
    TrimPoint point = equilibrium(middle);
    if (meets(point, constraints)) {
      low = middle;
      low_point = std::move(point);
    } else {
      high = middle;
    }
  }
  return low_point;
}

}  // namespace autogyro::core
