#include "core/trim.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <optional>
#include <numbers>

#include <Eigen/Dense>

#include "core/periodic_blade.h"
#include "core/tether.h"
#include "core/tether_drag.h"

namespace autogyro::core {
namespace {

// The periodic rotor solution at one rotor speed, warm-started from the previous one.
//
// The unknowns are the followed blade's flap state at psi = 0 and the uniform inflow,
// x = (theta, theta', v_i); one revolution maps them to Phi(x) = (theta(2 pi), theta'(2 pi),
// v_target), v_target being Glauert's inflow for the revolution's mean thrust. The periodic
// solution is the fixed point x = Phi(x), found by Newton's method on F(x) = Phi(x) - x with a
// finite-difference Jacobian (three revolutions) kept across calls and rank-one (Broyden) updated
// after each step; the Jacobian is rebuilt when a step does not halve the residual. The solve
// stops on the same test the marching solver used (a revolution changes theta by < 1e-11 rad,
// theta' by < 1e-9 Omega and the inflow target by < 1e-9 m/s), so its fixed point is the
// marching solver's to within those tolerances, reached in a few revolutions instead of tens.
// If Newton does not converge in kNewtonIterations, the inflow-relaxed march finishes the job.
class PeriodicRotor {
 public:
  // `tolerance_scale` multiplies the convergence tolerances (1: the fine solve's).
  PeriodicRotor(const AutogyroModel& model, double wind_speed_m_s, double pitch_rad, int azimuth_steps,
                double tolerance_scale = 1.0)
      : model_(model), wind_(wind_speed_m_s, 0.0, 0.0), pitch_(pitch_rad), steps_(azimuth_steps),
        tolerance_scale_(tolerance_scale) {
    const double z_guess = 0.5 * model.parameters().tether_length;
    density_ = model.air_density(z_guess);
    const double radius = model.parameters().rotor_radius;
    disc_area_ = std::numbers::pi * radius * radius;
    wind_normal_m_s_ = wind_speed_m_s * std::sin(pitch_rad);
    wind_in_plane_m_s_ = wind_speed_m_s * std::cos(pitch_rad);
  }

  struct Averages {
    double torque_nm;  // whole rotor
    double thrust_n;
    double h_force_n;
  };

  // Converges the flap orbit and the inflow at rotor speed omega; returns the rotor's mean loads.
  Averages solve(double omega) {
    Eigen::Vector3d x(flap_, flap_rate_, inflow_);
    // Predictor: the orbit moves smoothly with the rotor speed; extrapolate the last two solutions.
    if (solutions_ >= 2 && omega != last_omega_ && last_omega_ != earlier_omega_) {
      x += (x - earlier_x_) * ((omega - last_omega_) / (last_omega_ - earlier_omega_));
    }
    Eigen::Vector3d previous_x = Eigen::Vector3d::Zero(), previous_residual = Eigen::Vector3d::Zero();
    double previous_size = 0.0;
    bool fresh_jacobian = false;
    for (int iteration = 0; iteration < kNewtonIterations; ++iteration) {
      const Revolution r = revolve(omega, x, true);
      const Eigen::Vector3d residual = r.image - x;
      const double size = scaled_size(residual, omega);
      if (size < 1.0) return accept(omega, x, r);
      if (!has_jacobian_ || (iteration > 0 && !fresh_jacobian && size > 0.5 * previous_size)) {
        build_jacobian(omega, x, r.image);
        fresh_jacobian = true;
      } else {
        if (iteration > 0) broyden_update(x - previous_x, residual - previous_residual);
        fresh_jacobian = false;
      }
      previous_x = x;
      previous_residual = residual;
      previous_size = size;
      x -= jacobian_.partialPivLu().solve(residual);
      if (!x.allFinite()) break;
    }
    // Fallback: march revolutions with the inflow relaxed (always converges on this problem).
    x = Eigen::Vector3d(flap_, flap_rate_, inflow_);
    Revolution r{};
    for (int revolution = 0; revolution < kMarchRevolutions; ++revolution) {
      r = revolve(omega, x, true);
      const Eigen::Vector3d residual = r.image - x;
      if (scaled_size(residual, omega) < 1.0) break;
      x.head<2>() = r.image.head<2>();
      x(2) += 0.7 * residual(2);
    }
    return accept(omega, x, r);
  }

  double inflow() const { return inflow_; }
  long revolutions() const { return revolutions_; }
  int azimuth_steps() const { return steps_; }
  void set_tolerance_scale(double scale) { tolerance_scale_ = scale; }
  void set_state(double flap_rad, double flap_rate_rad_s, double inflow_m_s) {
    flap_ = flap_rad;
    flap_rate_ = flap_rate_rad_s;
    inflow_ = inflow_m_s;
  }
  const std::array<double, kTrimAzimuthSteps>& flap_table() const { return flap_table_; }
  const std::array<double, kTrimAzimuthSteps>& flap_rate_table() const { return flap_rate_table_; }

  // Starts from another rotor's solution (a coarser azimuth grid of the same point).
  void warm_start_from(const PeriodicRotor& other) {
    flap_ = other.flap_;
    flap_rate_ = other.flap_rate_;
    inflow_ = other.inflow_;
    jacobian_ = other.jacobian_;
    has_jacobian_ = other.has_jacobian_;
    solutions_ = 0;
  }

 private:
  static constexpr int kNewtonIterations = 30;
  static constexpr int kMarchRevolutions = 400;

  struct Revolution {
    Eigen::Vector3d image;  // Phi(x)
    Averages averages;
  };

  // |F| in units of the convergence tolerances (< 1 is converged).
  double scaled_size(const Eigen::Vector3d& residual, double omega) const {
    return std::max({std::abs(residual(0)) / 1e-11, std::abs(residual(1)) / (1e-9 * std::max(omega, 1.0)),
                     std::abs(residual(2)) / 1e-9}) / tolerance_scale_;
  }

  Averages accept(double omega, const Eigen::Vector3d& x, const Revolution& r) {
    if (omega != last_omega_ || solutions_ == 0) {
      earlier_omega_ = last_omega_;
      earlier_x_ = Eigen::Vector3d(flap_, flap_rate_, inflow_);
      last_omega_ = omega;
      ++solutions_;
    }
    flap_ = x(0);
    flap_rate_ = x(1);
    inflow_ = x(2);
    return r.averages;
  }

  Revolution revolve(double omega, const Eigen::Vector3d& x, bool keep_tables) {
    ++revolutions_;
    const BladeAirflow air{pitch_, omega, x(2), wind_, density_};
    BladeRevolutionSums sum;
    double flap = x(0), rate = x(1);
    revolve_blade(model_, air, steps_, flap, rate, &sum, keep_tables ? flap_table_.data() : nullptr,
                  keep_tables ? flap_rate_table_.data() : nullptr);
    const double blades = kBladesPerRotor;
    Revolution r;
    r.averages = {blades * sum.shaft_torque_nm / steps_, blades * sum.thrust_n / steps_,
                  blades * sum.h_force_n / steps_};
    const double resultant = std::max(std::hypot(wind_in_plane_m_s_, wind_normal_m_s_ - x(2)), 0.1);
    r.image = Eigen::Vector3d(flap, rate, r.averages.thrust_n / (2.0 * density_ * disc_area_ * resultant));
    return r;
  }

  // dF/dx by forward differences of Phi around x (Phi(x) = image given).
  void build_jacobian(double omega, const Eigen::Vector3d& x, const Eigen::Vector3d& image) {
    const Eigen::Vector3d step(1e-7, 1e-7 * std::max(omega, 1.0), 1e-7 * std::max(std::abs(x(2)), 1.0));
    for (int column = 0; column < 3; ++column) {
      Eigen::Vector3d moved = x;
      moved(column) += step(column);
      jacobian_.col(column) = (revolve(omega, moved, false).image - image) / step(column);
    }
    jacobian_ -= Eigen::Matrix3d::Identity();
    has_jacobian_ = true;
  }

  void broyden_update(const Eigen::Vector3d& s, const Eigen::Vector3d& y) {
    const double ss = s.squaredNorm();
    if (ss > 0.0) jacobian_ += (y - jacobian_ * s) * s.transpose() / ss;
  }

  const AutogyroModel& model_;
  Vector3 wind_;
  double pitch_;
  int steps_;
  double tolerance_scale_;
  double density_;
  double disc_area_;
  double wind_normal_m_s_;    // the wind's components through and in the disc (Glauert's V')
  double wind_in_plane_m_s_;
  double flap_ = 0.03;
  double flap_rate_ = 0.0;
  double inflow_ = 0.5;
  Eigen::Matrix3d jacobian_ = Eigen::Matrix3d::Zero();  // dF/dx
  bool has_jacobian_ = false;
  long revolutions_ = 0;
  int solutions_ = 0;  // solves accepted at distinct rotor speeds (the predictor's history)
  double last_omega_ = 0.0, earlier_omega_ = 0.0;
  Eigen::Vector3d earlier_x_ = Eigen::Vector3d::Zero();
  std::array<double, kTrimAzimuthSteps> flap_table_{};
  std::array<double, kTrimAzimuthSteps> flap_rate_table_{};
};

// The coarse search's periodic solves stop at tolerances this many times the fine ones: it only
// has to place the root well enough for the fine secant steps.
constexpr double kCoarseToleranceScale = 1e5;
// A cold search's scan only needs the residual's sign: looser still.
constexpr double kScanToleranceScale = 1e6;

// A sign change of the torque residual: r(low) < 0 < r(high).
struct Bracket {
  double low, high, f_low, f_high;
};

// The scan for the stable autorotation root: mu = 0.03, then steps of 20 % below mu = 2, up to the
// first sign change from - to +. nullopt when there is none.
std::optional<Bracket> scan_for_stable_root(const std::function<double(double)>& residual) {
  double a = 0.03, f_a = residual(a);
  for (double b = a * 1.2; b < 2.0; b *= 1.2) {
    const double f_b = residual(b);
    if (f_a < 0 && f_b > 0) return Bracket{a, b, f_a, f_b};
    a = b;
    f_a = f_b;
  }
  return std::nullopt;
}

struct SecantRoot {
  double mu;
  double slope;  // the last secant's dr/dmu
};

// Secant steps from (mu0, f0) with a first slope (f0 NaN: evaluated here) until |r| < target_nm;
// when a step no longer shrinks |r| (the periodic solve's rounding floor), the best point so far
// if its |r| < tolerance_nm. nullopt otherwise (the caller falls back to the bracketing search).
std::optional<SecantRoot> refine_autorotation(const std::function<double(double)>& residual, double mu0, double f0,
                                              double slope, double tolerance_nm, double target_nm) {
  double mu = mu0, f = std::isnan(f0) ? residual(mu) : f0;
  auto settle = [&]() -> std::optional<SecantRoot> {
    if (std::abs(f) < tolerance_nm) return SecantRoot{mu, slope};
    return std::nullopt;
  };
  for (int iteration = 0; iteration < 12; ++iteration) {
    if (std::abs(f) < target_nm) return SecantRoot{mu, slope};
    if (!(slope > 0.0)) return settle();
    const double next = mu - f / slope;
    if (!(next > 0.0)) return settle();
    const double f_next = residual(next);
    if (!(std::abs(f_next) < std::abs(f))) return settle();
    const double step = next - mu;
    slope = (f_next - f) / step;
    mu = next;
    f = f_next;
    if (std::abs(step) < 1e-12 * mu) break;
  }
  return settle();
}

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
    if (const std::optional<Bracket> scanned = scan_for_stable_root(residual)) {
      low = scanned->low; high = scanned->high; f_low = scanned->f_low; f_high = scanned->f_high;
      bracketed = true;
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
  point.tension_n = std::hypot(point.tether_horizontal_force_n, point.tether_vertical_force_n);
  if (has_air_load(parameters)) {
    // The tether in the trim's wind, uniform along it as the rotors see it, in the density the
    // rotors' trim takes (at half the tether length).
    const TetherAirLoad air = tether_air_load(parameters, air_density_at(parameters, 0.5 * parameters.tether_length));
    const DragTetherSpan span = drag_tether_span(tether, air, point.wind_speed_m_s, point.tether_horizontal_force_n,
                                                 point.tether_vertical_force_n);
    if (!span.converged || !std::isfinite(span.horizontal_m) || !std::isfinite(span.vertical_m)) {
      point.reason = "no tether shape with the air load for these end forces";
      return;
    }
    point.x_m = span.horizontal_m;
    point.z_m = span.vertical_m;
    point.anchor_tension_n = std::hypot(span.anchor_horizontal_force_n, span.anchor_vertical_force_n);
    point.feasible = true;
    return;
  }
  const TetherSpan span = catenary_span(tether, point.tether_horizontal_force_n, point.tether_vertical_force_n);
  point.x_m = span.horizontal_m;
  point.z_m = span.vertical_m;
  const double hanging =
      std::max(point.tether_vertical_force_n - tether.weight_per_length_n_m * tether.unstretched_length_m, 0.0);
  point.anchor_tension_n = std::hypot(point.tether_horizontal_force_n, hanging);
  point.feasible = true;
}

std::string rotor_fingerprint(const AutogyroParameters& parameters) {
  // The tether's fields at fixed values, so that only what the rotor sees differs.
  AutogyroParameters rotor = parameters;
  const AutogyroParameters defaults;
  rotor.tether_mass_per_length = defaults.tether_mass_per_length;
  rotor.tether_axial_stiffness = defaults.tether_axial_stiffness;
  rotor.tether_diameter = defaults.tether_diameter;
  rotor.tether_drag_coefficient = defaults.tether_drag_coefficient;
  rotor.tether_tangential_drag_coefficient = defaults.tether_tangential_drag_coefficient;
  if (rotor.atmosphere == AtmosphereModel::kConstant) rotor.tether_length = defaults.tether_length;
  return "rotor|" + parameters_fingerprint(rotor);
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
  const double in_plane = wind_speed_m_s * std::cos(pitch_rad);
  auto omega_of = [&](double mu) { return in_plane / (mu * p.rotor_radius); };
  // Residual: positive when the rotor accelerates (too slow, large mu). The root is found first on
  // a coarse azimuth grid (kCoarseAzimuthSteps), then refined on the fine one (kTrimAzimuthSteps)
  // from the coarse root and state: the answer is the fine grid's root, the search mostly cheap.
  PeriodicRotor coarse(model, wind_speed_m_s, pitch_rad, kCoarseAzimuthSteps, kCoarseToleranceScale);
  PeriodicRotor rotor(model, wind_speed_m_s, pitch_rad, kTrimAzimuthSteps);
  double guess = options.advance_ratio_guess;
  if (options.start != nullptr && options.start->advance_ratio > 0.0) {
    const TrimPoint& start = *options.start;
    coarse.set_state(start.flap_rad[0], start.flap_rate_rad_s[0], start.inflow_m_s);
    guess = start.advance_ratio;
  }
  auto coarse_residual = [&](double mu) {
    ++point.torque_evaluations;
    return coarse.solve(omega_of(mu)).torque_nm + options.brake_torque_nm;
  };
  auto residual = [&](double mu) {
    ++point.torque_evaluations;
    return rotor.solve(omega_of(mu)).torque_nm + options.brake_torque_nm;
  };
  if (!(guess > 0.0)) {
    // Cold: solve_autorotation's scan (mu = 0.03, then 20 % steps, up to 2) for the first sign
    // change, the stable root, with periodic solves kScanToleranceScale looser still: only the
    // signs are used, and the secant steps below start from the bracket's linear root.
    coarse.set_tolerance_scale(kScanToleranceScale);
    if (const std::optional<Bracket> scanned = scan_for_stable_root(coarse_residual)) {
      guess = scanned->low - scanned->f_low * (scanned->high - scanned->low) / (scanned->f_high - scanned->f_low);
    }
    coarse.set_tolerance_scale(kCoarseToleranceScale);
  }

  std::optional<double> root;
  PeriodicRotor* solution = &rotor;
  const double coarse_tolerance_nm = kCoarseToleranceScale * options.torque_tolerance_nm;
  std::optional<SecantRoot> coarse_root;
  if (guess > 0.0) {
    // Near a known solution: secant steps from it (the slope by a small difference); the bracketing
    // search below when they do not converge.
    const double nudged = guess * (1.0 + 1e-3);
    const double r_nudged = coarse_residual(nudged);
    const double r_guess = coarse_residual(guess);
    coarse_root = refine_autorotation(coarse_residual, guess, r_guess, (r_nudged - r_guess) / (nudged - guess),
                                      coarse_tolerance_nm, coarse_tolerance_nm);
  }
  if (!coarse_root) {
    if (const std::optional<double> bracketed = solve_autorotation(coarse_residual, guess, coarse_tolerance_nm)) {
      const double mu1 = *bracketed * (1.0 + 1e-4);
      const double r1 = coarse_residual(mu1);
      const double r0 = coarse_residual(*bracketed);
      coarse_root = SecantRoot{*bracketed, (r1 - r0) / (mu1 - *bracketed)};
    }
  }
  if (coarse_root && options.coarse_only) {
    root = coarse_root->mu;
    solution = &coarse;
  } else if (coarse_root) {
    rotor.warm_start_from(coarse);
    // One secant step past the tolerance where it still helps: the fine root to about 1e-3 of
    // torque_tolerance_nm, as tight as the bracketing search it replaces usually ended.
    if (const std::optional<SecantRoot> fine =
            refine_autorotation(residual, coarse_root->mu, std::nan(""), coarse_root->slope,
                                options.torque_tolerance_nm, 1e-3 * options.torque_tolerance_nm)) {
      root = fine->mu;
    }
  }
  if (!root) root = solve_autorotation(residual, guess, options.torque_tolerance_nm);
  auto count_revolutions = [&] {
    point.blade_revolutions = coarse.revolutions() * kCoarseAzimuthSteps / kTrimAzimuthSteps + rotor.revolutions();
  };
  if (!root) {
    count_revolutions();
    point.reason = kNoAutorotation;
    return point;
  }
  const double mu = *root;
  const double omega = omega_of(mu);
  const PeriodicRotor::Averages loads = solution->solve(omega);
  count_revolutions();
  point.azimuth_steps = solution->azimuth_steps();
  point.advance_ratio = mu;
  point.rotor_speed_rad_s = omega;
  point.inflow_m_s = solution->inflow();
  point.inflow_ratio = (wind_speed_m_s * std::sin(pitch_rad) - point.inflow_m_s) / (omega * p.rotor_radius);
  point.thrust_n = loads.thrust_n;
  point.h_force_n = loads.h_force_n;
  point.torque_residual_nm = loads.torque_nm + options.brake_torque_nm;
  point.flap_rad = solution->flap_table();
  point.flap_rate_rad_s = solution->flap_rate_table();
  const int steps = point.azimuth_steps;
  double mean = 0, cosine = 0, sine = 0;
  for (int k = 0; k < steps; ++k) {
    const double psi = 2.0 * std::numbers::pi * k / steps;
    mean += point.flap_rad[k];
    cosine += point.flap_rad[k] * std::cos(psi);
    sine += point.flap_rad[k] * std::sin(psi);
  }
  point.coning_rad = mean / steps;
  point.longitudinal_flap_rad = -2.0 * cosine / steps;
  point.lateral_flap_rad = -2.0 * sine / steps;

  hang_from_tether(p, model.total_mass(), point);
  return point;
}

std::vector<TrimPoint> solve_trim_sweep(const AutogyroModel& model, double wind_speed_m_s,
                                        const std::vector<double>& pitch_rad, const TrimOptions& options) {
  std::vector<TrimPoint> points;
  points.reserve(pitch_rad.size());
  TrimContinuation continuation(model, wind_speed_m_s, options);
  for (double pitch : pitch_rad) points.push_back(continuation.solve(pitch));
  return points;
}

TrimContinuation::TrimContinuation(const AutogyroModel& model, double wind_speed_m_s, const TrimOptions& options)
    : model_(model), wind_speed_m_s_(wind_speed_m_s), options_(options) {}

TrimPoint TrimContinuation::solve(double pitch_rad, bool coarse_only, double advance_ratio_guess) {
  TrimOptions options = options_;
  options.coarse_only = coarse_only;
  if (advance_ratio_guess > 0.0) options.advance_ratio_guess = advance_ratio_guess;
  const TrimPoint* nearest = nullptr;
  for (const TrimPoint& point : solved_) {
    if (nearest == nullptr || std::abs(point.pitch_rad - pitch_rad) < std::abs(nearest->pitch_rad - pitch_rad)) {
      nearest = &point;
    }
  }
  if (nearest != nullptr) options.start = nearest;
  TrimPoint point = solve_trim(model_, wind_speed_m_s_, pitch_rad, options);
  if (point.advance_ratio > 0.0) {
    if (solved_.size() >= kRemembered) solved_.erase(solved_.begin());
    solved_.push_back(point);
  }
  return point;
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
      const int table_index = blade * trim.azimuth_steps / kBladesPerRotor;
      q[flap_index(rotor, blade)] = trim.flap_rad[table_index];
      q_dot[flap_index(rotor, blade)] = trim.flap_rate_rad_s[table_index];
    }
    state[inflow_state_index(rotor)] = trim.inflow_m_s;
  }
  return state;
}

}  // namespace autogyro::core
