#include "core/trim.h"

#include <cmath>
#include <functional>
#include <optional>
#include <numbers>

#include "core/periodic_blade.h"
#include "core/tether.h"

namespace autogyro::core {
namespace {

// The periodic rotor solution at one rotor speed, warm-started from the previous one.
class PeriodicRotor {
 public:
  PeriodicRotor(const AutogyroModel& model, double wind_speed_m_s, double pitch_rad)
      : model_(model), wind_(wind_speed_m_s, 0.0, 0.0), pitch_(pitch_rad) {
    const double z_guess = 0.5 * model.parameters().tether_length;
    density_ = model.air_density(z_guess);
  }

  void set_density(double density) { density_ = density; }

  struct Averages {
    double torque_nm;  // whole rotor
    double thrust_n;
    double h_force_n;
  };

  // Converges the flap orbit and the inflow at rotor speed omega; returns the rotor's mean loads.
  Averages solve(double omega) {
    const AutogyroParameters& p = model_.parameters();
    const double disc_area = std::numbers::pi * p.rotor_radius * p.rotor_radius;
    const double normal = wind_.x() * std::sin(pitch_);
    const double in_plane = wind_.x() * std::cos(pitch_);
    Averages averages{};
    for (int revolution = 0; revolution < 400; ++revolution) {
      const double start_flap = flap_, start_rate = flap_rate_;
      averages = one_revolution(omega);
      const double resultant = std::max(std::hypot(in_plane, normal - inflow_), 0.1);
      const double target = averages.thrust_n / (2.0 * density_ * disc_area * resultant);
      const double inflow_change = target - inflow_;
      inflow_ += 0.7 * inflow_change;
      if (std::abs(flap_ - start_flap) < 1e-11 && std::abs(flap_rate_ - start_rate) < 1e-9 * std::max(omega, 1.0) &&
          std::abs(inflow_change) < 1e-9) {
        break;
      }
    }
    return averages;
  }

  double inflow() const { return inflow_; }
  const std::array<double, kTrimAzimuthSteps>& flap_table() const { return flap_table_; }
  const std::array<double, kTrimAzimuthSteps>& flap_rate_table() const { return flap_rate_table_; }

 private:
  Averages one_revolution(double omega) {
    const BladeAirflow air{pitch_, omega, inflow_, wind_, density_};
    BladeRevolutionSums sum;
    revolve_blade(model_, air, kTrimAzimuthSteps, flap_, flap_rate_, &sum, flap_table_.data(), flap_rate_table_.data());
    const double blades = kBladesPerRotor;
    return {blades * sum.shaft_torque_nm / kTrimAzimuthSteps, blades * sum.thrust_n / kTrimAzimuthSteps,
            blades * sum.h_force_n / kTrimAzimuthSteps};
  }

  const AutogyroModel& model_;
  Vector3 wind_;
  double pitch_;
  double density_;
  double flap_ = 0.03;
  double flap_rate_ = 0.0;
  double inflow_ = 0.5;
  std::array<double, kTrimAzimuthSteps> flap_table_{};
  std::array<double, kTrimAzimuthSteps> flap_rate_table_{};
};

}  // namespace

std::optional<double> solve_autorotation(const std::function<double(double)>& residual, double guess,
                                         double tolerance_nm) {
  // Bracket the stable root: residual < 0 at the lower mu, > 0 at the upper.
  double low = 0.0, high = 0.0, f_low = 0.0, f_high = 0.0;
  bool bracketed = false;
  if (guess > 0.0) {
    double a = guess / 1.05, b = guess * 1.05;
    double fa = residual(a), fb = residual(b);
    for (int widen = 0; widen < 30 && !(fa < 0 && fb > 0); ++widen) {
      if (fa >= 0) { b = a; fb = fa; a /= 1.2; fa = residual(a); }
      else { a = b; fa = fb; b *= 1.2; fb = residual(b); }
      if (b > 2.0 || a < 0.01) break;
    }
    if (fa < 0 && fb > 0) { low = a; high = b; f_low = fa; f_high = fb; bracketed = true; }
  }
  if (!bracketed) {
    double a = 0.03, fa = residual(a);
    for (double b = a * 1.2; b < 2.0; b *= 1.2) {
      const double fb = residual(b);
      if (fa < 0 && fb > 0) { low = a; high = b; f_low = fa; f_high = fb; bracketed = true; break; }
      a = b;
      fa = fb;
    }
  }
  if (!bracketed) return std::nullopt;
  // Illinois-modified regula falsi: robust and superlinear.
  double mu = low;
  int side = 0;
  for (int iteration = 0; iteration < 100; ++iteration) {
    mu = (low * f_high - high * f_low) / (f_high - f_low);
    const double f = residual(mu);
    if (std::abs(f) < tolerance_nm || (high - low) < 1e-12 * mu) break;
    if (f < 0) {
      low = mu; f_low = f;
      if (side == -1) f_high *= 0.5;
      side = -1;
    } else {
      high = mu; f_high = f;
      if (side == 1) f_low *= 0.5;
      side = 1;
    }
  }
  return mu;
}

void hang_from_tether(const AutogyroParameters& parameters, double total_mass_kg, TrimPoint& point) {
  const double cb = std::cos(point.pitch_rad), sb = std::sin(point.pitch_rad);
  const double weight = total_mass_kg * parameters.gravity;
  point.tether_vertical_force_n = kRotorCount * (point.thrust_n * cb - point.h_force_n * sb) - weight;
  point.tether_horizontal_force_n = kRotorCount * (point.thrust_n * sb + point.h_force_n * cb);
  if (!(point.tether_vertical_force_n > 0.0) || !(point.tether_horizontal_force_n > 0.0)) {
    point.reason = "rotor lift below the weight";
    return;
  }
  const TetherProperties tether = tether_properties(parameters);
  const TetherSpan span = catenary_span(tether, point.tether_horizontal_force_n, point.tether_vertical_force_n);
  point.x_m = span.horizontal_m;
  point.z_m = span.vertical_m;
  point.tension_n = std::hypot(point.tether_horizontal_force_n, point.tether_vertical_force_n);
  const double hanging =
      std::max(point.tether_vertical_force_n - tether.weight_per_length_n_m * tether.unstretched_length_m, 0.0);
  point.anchor_tension_n = std::hypot(point.tether_horizontal_force_n, hanging);
  point.feasible = true;
}

TrimPoint solve_trim(const AutogyroModel& model, double wind_speed_m_s, double pitch_rad, const TrimOptions& options) {
  const AutogyroParameters& p = model.parameters();
  TrimPoint point;
  point.wind_speed_m_s = wind_speed_m_s;
  point.pitch_rad = pitch_rad;
  if (!(wind_speed_m_s > 0.0)) {
    point.reason = "no wind";
    return point;
  }
  PeriodicRotor rotor(model, wind_speed_m_s, pitch_rad);
  const double in_plane = wind_speed_m_s * std::cos(pitch_rad);
  auto omega_of = [&](double mu) { return in_plane / (mu * p.rotor_radius); };
  // Residual: positive when the rotor accelerates (too slow, large mu).
  auto residual = [&](double mu) {
    ++point.torque_evaluations;
    return rotor.solve(omega_of(mu)).torque_nm + options.brake_torque_nm;
  };

  const std::optional<double> root =
      solve_autorotation(residual, options.advance_ratio_guess, options.torque_tolerance_nm);
  if (!root) {
    point.reason = kNoAutorotation;
    return point;
  }
  const double mu = *root;
  const double omega = omega_of(mu);
  const PeriodicRotor::Averages loads = rotor.solve(omega);
  point.advance_ratio = mu;
  point.rotor_speed_rad_s = omega;
  point.inflow_m_s = rotor.inflow();
  point.inflow_ratio = (wind_speed_m_s * std::sin(pitch_rad) - rotor.inflow()) / (omega * p.rotor_radius);
  point.thrust_n = loads.thrust_n;
  point.h_force_n = loads.h_force_n;
  point.torque_residual_nm = loads.torque_nm + options.brake_torque_nm;
  point.flap_rad = rotor.flap_table();
  point.flap_rate_rad_s = rotor.flap_rate_table();
  double mean = 0, cosine = 0, sine = 0;
  for (int k = 0; k < kTrimAzimuthSteps; ++k) {
    const double psi = 2.0 * std::numbers::pi * k / kTrimAzimuthSteps;
    mean += point.flap_rad[k];
    cosine += point.flap_rad[k] * std::cos(psi);
    sine += point.flap_rad[k] * std::sin(psi);
  }
  point.coning_rad = mean / kTrimAzimuthSteps;
  point.longitudinal_flap_rad = -2.0 * cosine / kTrimAzimuthSteps;
  point.lateral_flap_rad = -2.0 * sine / kTrimAzimuthSteps;

  hang_from_tether(p, model.total_mass(), point);
  return point;
}

std::vector<TrimPoint> solve_trim_sweep(const AutogyroModel& model, double wind_speed_m_s,
                                        const std::vector<double>& pitch_rad, const TrimOptions& options) {
  std::vector<TrimPoint> points;
  points.reserve(pitch_rad.size());
  TrimOptions continued = options;
  for (double pitch : pitch_rad) {
    points.push_back(solve_trim(model, wind_speed_m_s, pitch, continued));
    if (points.back().advance_ratio > 0) continued.advance_ratio_guess = points.back().advance_ratio;
  }
  return points;
}

std::array<double, kStateCount> initial_state_from_trim(const TrimPoint& trim) {
  std::array<double, kStateCount> state{};
  double* q = state.data();
  double* q_dot = state.data() + kCoordinateCount;
  q[kHorizontalPosition] = trim.x_m;
  q[kAltitude] = trim.z_m;
  q[kPitch] = trim.pitch_rad;
  for (int rotor = 0; rotor < kRotorCount; ++rotor) {
    q_dot[azimuth_index(rotor)] = trim.rotor_speed_rad_s;
    for (int blade = 0; blade < kBladesPerRotor; ++blade) {
      const int table_index = blade * kTrimAzimuthSteps / kBladesPerRotor;
      q[flap_index(rotor, blade)] = trim.flap_rad[table_index];
      q_dot[flap_index(rotor, blade)] = trim.flap_rate_rad_s[table_index];
    }
    state[inflow_state_index(rotor)] = trim.inflow_m_s;
  }
  return state;
}

}  // namespace autogyro::core
