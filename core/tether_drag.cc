#include "core/tether_drag.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "core/parameters.h"

namespace autogyro::core {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kPi = 3.14159265358979323846;

constexpr double kMinimumHorizontalSpanM = 1e-4;        // l = max(|x|, 1e-4), as core/tether
constexpr double kToleranceRelative = 1e-9;             // |residual| < 1e-9 L, as core/tether
constexpr double kIterateHorizontalForceFloorN = 1e-9;  // iterates never go below this
constexpr double kBoundaryFraction = 0.1;               // a step may shrink H or V to 1/10, no more
constexpr double kArmijoSlope = 1e-4;
constexpr int kMaximumHalvings = 40;
constexpr int kWarmIterations = 25;
constexpr int kChordSteps = 2;  // integrations without derivatives tried before refreshing them
constexpr int kColdIterations = 60;
constexpr int kMaximumSegments = 100000;
constexpr int kHeightIterations = 12;  // forward map's inner solve for the vehicle height

// ---- Forward-mode derivatives ----------------------------------------------------------------------
// A value and its derivatives by (H, V, vehicle height, U_ref).
constexpr int kDirections = 4;
struct Dual {
  double v = 0.0;
  double d[kDirections] = {0.0, 0.0, 0.0, 0.0};
};

inline Dual constant(double value) {
  Dual r;
  r.v = value;
  return r;
}
inline Dual operator+(const Dual& a, const Dual& b) {
  Dual r;
  r.v = a.v + b.v;
  for (int k = 0; k < kDirections; ++k) r.d[k] = a.d[k] + b.d[k];
  return r;
}
inline Dual operator-(const Dual& a, const Dual& b) {
  Dual r;
  r.v = a.v - b.v;
  for (int k = 0; k < kDirections; ++k) r.d[k] = a.d[k] - b.d[k];
  return r;
}
inline Dual operator-(const Dual& a) {
  Dual r;
  r.v = -a.v;
  for (int k = 0; k < kDirections; ++k) r.d[k] = -a.d[k];
  return r;
}
inline Dual operator*(const Dual& a, const Dual& b) {
  Dual r;
  r.v = a.v * b.v;
  for (int k = 0; k < kDirections; ++k) r.d[k] = a.d[k] * b.v + a.v * b.d[k];
  return r;
}
inline Dual operator*(const Dual& a, double b) {
  Dual r;
  r.v = a.v * b;
  for (int k = 0; k < kDirections; ++k) r.d[k] = a.d[k] * b;
  return r;
}
inline Dual operator*(double b, const Dual& a) { return a * b; }
inline Dual operator+(const Dual& a, double b) {
  Dual r = a;
  r.v += b;
  return r;
}
inline Dual operator+(double b, const Dual& a) { return a + b; }
inline Dual operator-(const Dual& a, double b) {
  Dual r = a;
  r.v -= b;
  return r;
}
inline Dual operator-(double b, const Dual& a) { return -a + b; }
// A function of one argument with value f and derivative df at a.v.
inline Dual chain(const Dual& a, double f, double df) {
  Dual r;
  r.v = f;
  for (int k = 0; k < kDirections; ++k) r.d[k] = df * a.d[k];
  return r;
}
inline Dual reciprocal(const Dual& a) {
  const double inverse = 1.0 / a.v;
  return chain(a, inverse, -inverse * inverse);
}
inline Dual operator/(const Dual& a, const Dual& b) { return a * reciprocal(b); }
inline Dual sqrt(const Dual& a) {
  const double root = std::sqrt(a.v);
  return chain(a, root, 0.5 / root);
}
inline double sqrt(double a) { return std::sqrt(a); }
// |a| a, continuously differentiable.
inline Dual signed_square(const Dual& a) { return chain(a, std::abs(a.v) * a.v, 2.0 * std::abs(a.v)); }
// log1p(y)/y, 1 at y = 0; y > -1.
inline Dual log1p_ratio(const Dual& y) {
  const double x = y.v;
  if (std::abs(x) < 1e-4) {
    return chain(y, 1.0 + x * (-0.5 + x * (1.0 / 3.0 - 0.25 * x)), -0.5 + x * (2.0 / 3.0 - 0.75 * x));
  }
  const double log = std::log1p(x);
  return chain(y, log / x, (x / (1.0 + x) - log) / (x * x));
}
// shear.factor(z)^2 and its derivative (the factor is clamped below minimum_height_m).
inline Dual shear_squared(const WindShear& shear, const Dual& z) {
  const double factor = shear.factor(z.v);
  double derivative = 0.0;  // d factor / dz
  if (z.v > shear.minimum_height_m) {
    if (shear.profile == ShearProfile::kPowerLaw) {
      derivative = shear.power_law_exponent * factor / z.v;
    } else if (shear.profile == ShearProfile::kLogLaw) {
      derivative = 1.0 / (z.v * std::log(shear.reference_height_m / shear.roughness_length_m));
    }
  }
  return chain(z, factor * factor, 2.0 * factor * derivative);
}

// The same functions on plain values (the integration without derivatives).
inline double value(double a) { return a; }
inline double value(const Dual& a) { return a.v; }
inline double reciprocal(double a) { return 1.0 / a; }
inline double signed_square(double a) { return std::abs(a) * a; }
inline double log1p_ratio(double x) {
  if (std::abs(x) < 1e-4) return 1.0 + x * (-0.5 + x * (1.0 / 3.0 - 0.25 * x));
  return std::log1p(x) / x;
}
inline double shear_squared(const WindShear& shear, double z) {
  const double factor = shear.factor(z);
  return factor * factor;
}
template <class Scalar>
Scalar make_constant(double v) {
  if constexpr (std::is_same_v<Scalar, double>) {
    return v;
  } else {
    return constant(v);
  }
}

template <class Scalar>
struct Vector {
  Scalar x;
  Scalar z;
};

// ---- The scheme ---------------------------------------------------------------------------------
struct Model {
  double length;            // L
  double weight_per_length; // w
  double compliance;        // 1/EA
  double normal_drag;       // C_n d
  double tangential_drag;   // C_t pi d
  const WindShear* shear;
  bool uniform_load;
  double uniform_x;
  double uniform_z;
  int segments;
};

Model make_model(const TetherProperties& tether, const TetherAirLoad& air, const DragTetherOptions& options) {
  return {tether.unstretched_length_m,
          tether.weight_per_length_n_m,
          1.0 / tether.axial_stiffness_n,
          air.normal_drag_coefficient * air.diameter_m,
          air.tangential_drag_coefficient * kPi * air.diameter_m,
          &air.shear,
          options.replace_drag_by_uniform_load,
          options.uniform_load_horizontal_n_m,
          options.uniform_load_vertical_n_m,
          options.segments};
}

// The drag per unit unstretched length at tension t (magnitude |t| given) and height z; q = rho/2 U|U|.
template <class S>
Vector<S> drag_load(const Model& m, const Vector<S>& t, const S& magnitude, const S& z, const S& q) {
  if (m.uniform_load) return {make_constant<S>(m.uniform_x), make_constant<S>(m.uniform_z)};
  const S inverse = reciprocal(magnitude);
  const S tx = t.x * inverse;
  const S tz = t.z * inverse;
  const S scale = q * shear_squared(*m.shear, z) * (1.0 + magnitude * m.compliance);
  const S normal = m.normal_drag * signed_square(tz);          // C_n d |t_z| t_z
  const S tangential = m.tangential_drag * signed_square(tx);  // C_t pi d |t_x| t_x
  return {scale * (normal * tz + tangential * tx), scale * (tangential * tz - normal * tx)};
}

template <class S>
struct Integration {
  S horizontal;  // l (relative extent vehicle - anchor, with the grounded part)
  S vertical;    // h
  double anchor_x;
  double anchor_z;
  double grounded_length;
  double drag_x;
  double drag_z;
};

// One segment of length ds (unstretched) from its top tension `top` (magnitude top_magnitude) under
// the constant load f: adds r_top - r_bottom to the spans; returns the bottom tension's magnitude.
template <class S, class Length>
S segment(const Model& m, const Vector<S>& top, const S& top_magnitude, const Vector<S>& f, const Length& ds,
          const Vector<S>& bottom, Integration<S>& out) {
  const S bottom_magnitude = sqrt(bottom.x * bottom.x + bottom.z * bottom.z);
  const S f_magnitude = sqrt(f.x * f.x + f.z * f.z);
  const S f_inverse = reciprocal(f_magnitude);
  const S ux = f.x * f_inverse;  // f^
  const S uz = f.z * f_inverse;
  const S p = top.x * ux + top.z * uz;  // T_top . f^
  const S c = top.z * ux - top.x * uz;  // T . n^, n^ = (-uz, ux)
  const S load = f_magnitude * ds;      // |f| ds
  const S q = p + load;                 // T_bottom . f^
  const S sum_inverse = reciprocal(top_magnitude + bottom_magnitude);
  const S along = (2.0 * p + load) * ds * sum_inverse;  // (|T_b| - |T_t|)/|f|
  // asinh(q/|c|) - asinh(p/|c|) = log1p(y), y = |f| ds K / base, in the orientation free of cancellation.
  const S ratio = (p + q) * sum_inverse;
  const bool forward = value(p) + value(q) >= 0.0;
  const S k = forward ? 1.0 + ratio : 1.0 - ratio;
  const S base = forward ? p + top_magnitude : bottom_magnitude - q;
  const S k_over_base = k * reciprocal(base);
  const S asinh_over_load = ds * k_over_base * log1p_ratio(load * k_over_base);  // [asinh - asinh]/|f|
  const S across = c * asinh_over_load;
  out.horizontal = out.horizontal + (along * ux - across * uz) + (top.x * ds + f.x * ds * ds * 0.5) * m.compliance;
  out.vertical = out.vertical + (across * ux + along * uz) + (top.z * ds + f.z * ds * ds * 0.5) * m.compliance;
  return bottom_magnitude;
}

// Integrates from the vehicle (forces H, V, height h) down to the anchor. q = rho/2 U|U| (with its
// derivative by U in direction 3 for Dual).
template <class S>
Integration<S> integrate(const Model& m, double h_force, double v_force, double vehicle_height, const S& q) {
  Integration<S> out{};
  const double w = m.weight_per_length;
  const double ds = m.length / m.segments;
  Vector<S> top{make_constant<S>(h_force), make_constant<S>(v_force)};
  S z = make_constant<S>(vehicle_height);
  if constexpr (!std::is_same_v<S, double>) {
    top.x.d[0] = 1.0;
    top.z.d[1] = 1.0;
    z.d[2] = 1.0;
  }
  S magnitude = sqrt(top.x * top.x + top.z * top.z);
  // The load at the previous midpoint (at first: at the vehicle) and its slope along the tether.
  Vector<S> previous = drag_load(m, top, magnitude, z, q);
  previous.z = previous.z - w;
  Vector<S> slope{make_constant<S>(0.0), make_constant<S>(0.0)};
  double drag_x = 0.0;
  double drag_z = 0.0;
  bool grounded = false;
  for (int j = 0; j < m.segments; ++j) {
    // The midpoint, predicted by a half step with the load extrapolated to the quarter point.
    const Vector<S> predictor{previous.x + slope.x * (0.75 * ds), previous.z + slope.z * (0.75 * ds)};
    const Vector<S> middle{top.x + predictor.x * (0.5 * ds), top.z + predictor.z * (0.5 * ds)};
    const S middle_z = z - top.z * (reciprocal(magnitude) + m.compliance) * (0.5 * ds);
    const S middle_magnitude = sqrt(middle.x * middle.x + middle.z * middle.z);
    const Vector<S> drag = drag_load(m, middle, middle_magnitude, middle_z, q);
    const Vector<S> f{drag.x, drag.z - w};
    const double spacing_inverse = j == 0 ? 2.0 / ds : 1.0 / ds;
    slope = Vector<S>{(f.x - previous.x) * spacing_inverse, (f.z - previous.z) * spacing_inverse};
    Vector<S> bottom{top.x + f.x * ds, top.z + f.z * ds};
    const S before = out.vertical;
    if (value(bottom.z) <= 0.0) {
      // Touchdown inside this segment: Tz is linear in s, zero at ds_t = Tz_top / (-f_z).
      const S touch = value(f.z) < 0.0 ? top.z * reciprocal(-f.z) : make_constant<S>(0.0);
      bottom = Vector<S>{top.x + f.x * touch, make_constant<S>(0.0)};
      segment(m, top, magnitude, f, touch, bottom, out);
      drag_x += value(drag.x) * value(touch);
      drag_z += value(drag.z) * value(touch);
      const S on_ground = (m.length - j * ds) - touch;
      out.horizontal = out.horizontal + on_ground * (1.0 + bottom.x * m.compliance);
      out.grounded_length = value(on_ground);
      out.anchor_x = value(bottom.x);
      out.anchor_z = 0.0;
      grounded = true;
      break;
    }
    magnitude = segment(m, top, magnitude, f, ds, bottom, out);
    // T is linear in a segment; the load's slope f' bends it by f' s (s - ds)/2, which to first
    // order moves the spans by -(ds^3/12) [(I - t t')/|T| + I/EA] f' (t, |T| at the midpoint).
    const Vector<S> mid{top.x + f.x * (0.5 * ds), top.z + f.z * (0.5 * ds)};
    const S mid_inverse = reciprocal(sqrt(mid.x * mid.x + mid.z * mid.z));
    const S tx = mid.x * mid_inverse;
    const S tz = mid.z * mid_inverse;
    const S slope_along = tx * slope.x + tz * slope.z;
    const double bend = -ds * ds * ds / 12.0;
    out.horizontal = out.horizontal + bend * ((slope.x - tx * slope_along) * mid_inverse + slope.x * m.compliance);
    out.vertical = out.vertical + bend * ((slope.z - tz * slope_along) * mid_inverse + slope.z * m.compliance);
    drag_x += value(drag.x) * ds;
    drag_z += value(drag.z) * ds;
    z = z - (out.vertical - before);
    top = bottom;
    previous = f;
  }
  if (!grounded) {
    out.anchor_x = value(top.x);
    out.anchor_z = value(top.z);
    out.grounded_length = 0.0;
  }
  out.drag_x = drag_x;
  out.drag_z = drag_z;
  return out;
}

Dual dynamic_pressure(const TetherAirLoad& air, double wind_speed) {
  // rho/2 U|U|, derivative rho |U| in direction 3.
  Dual q = constant(0.5 * air.air_density_kg_m3 * wind_speed * std::abs(wind_speed));
  q.d[3] = air.air_density_kg_m3 * std::abs(wind_speed);
  return q;
}

bool has_drag(const TetherAirLoad& air, const DragTetherOptions& options, double wind_speed) {
  if (options.replace_drag_by_uniform_load || !options.closed_form_without_drag) return true;
  return (air.normal_drag_coefficient != 0.0 || air.tangential_drag_coefficient != 0.0) && wind_speed != 0.0;
}

void fail(const std::string& field, double value, const char* allowed) {
  std::ostringstream message;
  message.precision(15);
  message << field << " = " << value << " is not allowed: " << allowed;
  throw std::invalid_argument(message.str());
}

double max_abs(double a, double b) { return std::max(std::abs(a), std::abs(b)); }

// The Newton step J d = -r for (H, V), J = [[a, b], [c, d]], applied if it keeps H and V above
// the fraction-to-the-boundary bounds; false (H, V unchanged) otherwise.
bool newton_step(double a, double b, double c, double d, double r_l, double r_h, double& h_force, double& v_force) {
  const double determinant = a * d - b * c;
  if (!std::isfinite(determinant) || determinant == 0.0) return false;
  const double next_h = h_force + (b * r_h - d * r_l) / determinant;
  const double next_v = v_force + (c * r_l - a * r_h) / determinant;
  if (!(next_h > std::max(kBoundaryFraction * h_force, kIterateHorizontalForceFloorN) &&
        next_v > kBoundaryFraction * v_force)) {
    return false;
  }
  h_force = next_h;
  v_force = next_v;
  return true;
}

// The inverse problem's residual and Jacobian at (H, V) for the target (l, h).
struct Evaluation {
  Integration<Dual> integration;
  double r_l;
  double r_h;
  double residual;
};

Evaluation evaluate(const Model& m, double h_force, double v_force, double l, double h, const Dual& q) {
  Evaluation e{};
  e.integration = integrate(m, h_force, v_force, h, q);
  e.r_l = e.integration.horizontal.v - l;
  e.r_h = e.integration.vertical.v - h;
  e.residual = max_abs(e.r_l, e.r_h);
  if (!std::isfinite(e.residual)) e.residual = kInf;
  return e;
}

// `e` with the values of an integration without derivatives for the same target: its derivatives
// are kept (the same forces', or an earlier solve's for a chord step).
Evaluation with_values_of(Evaluation e, const Integration<double>& plain, double l, double h) {
  e.integration.horizontal.v = plain.horizontal;
  e.integration.vertical.v = plain.vertical;
  e.integration.anchor_x = plain.anchor_x;
  e.integration.anchor_z = plain.anchor_z;
  e.integration.grounded_length = plain.grounded_length;
  e.integration.drag_x = plain.drag_x;
  e.integration.drag_z = plain.drag_z;
  e.r_l = plain.horizontal - l;
  e.r_h = plain.vertical - h;
  e.residual = max_abs(e.r_l, e.r_h);
  if (!std::isfinite(e.residual)) e.residual = kInf;
  return e;
}

struct NewtonOutcome {
  double horizontal_force;
  double vertical_force;
  Evaluation evaluation;
  int iterations;
  int integrations;
  bool converged;
};

// Damped Newton on r(H, V) = span(H, V; h) - (l, h), backtracking on |r|^2.
NewtonOutcome newton(const Model& m, double l, double h, const Dual& q, double h_force, double v_force,
                     int maximum_iterations, double tolerance) {
  NewtonOutcome out{};
  h_force = std::max(h_force, kIterateHorizontalForceFloorN);
  v_force = std::max(v_force, 1e-12 * m.weight_per_length * m.length);
  out.horizontal_force = h_force;
  out.vertical_force = v_force;
  out.evaluation.residual = kInf;
  if (!std::isfinite(h_force) || !std::isfinite(v_force)) return out;
  Evaluation e = evaluate(m, h_force, v_force, l, h, q);
  int iterations = 0;
  int integrations = 1;
  while (std::isfinite(e.residual)) {
    if (e.residual <= tolerance) {
      out.converged = true;
      break;
    }
    if (iterations >= maximum_iterations) break;
    const double a = e.integration.horizontal.d[0];
    const double b = e.integration.horizontal.d[1];
    const double c = e.integration.vertical.d[0];
    const double d = e.integration.vertical.d[1];
    const double determinant = a * d - b * c;
    if (!std::isfinite(determinant) || determinant == 0.0) break;
    const double step_h = (b * e.r_h - d * e.r_l) / determinant;
    const double step_v = (c * e.r_l - a * e.r_h) / determinant;
    double step = 1.0;
    const double h_lowest = std::max(kBoundaryFraction * h_force, kIterateHorizontalForceFloorN);
    if (h_force + step_h < h_lowest) step = std::min(step, (h_lowest - h_force) / step_h);
    const double v_lowest = kBoundaryFraction * v_force;
    if (v_force + step_v < v_lowest) step = std::min(step, (v_lowest - v_force) / step_v);
    if (!(step > 0.0)) break;
    const double merit = e.r_l * e.r_l + e.r_h * e.r_h;
    bool accepted = false;
    for (int halving = 0; halving < kMaximumHalvings; ++halving) {
      const double trial_h = h_force + step * step_h;
      const double trial_v = v_force + step * step_v;
      const Evaluation t = evaluate(m, trial_h, trial_v, l, h, q);
      ++integrations;
      const double trial_merit = t.r_l * t.r_l + t.r_h * t.r_h;
      if (trial_merit <= (1.0 - 2.0 * kArmijoSlope * step) * merit) {
        h_force = trial_h;
        v_force = trial_v;
        e = t;
        accepted = true;
        break;
      }
      step *= 0.5;
    }
    ++iterations;
    if (!accepted) break;
  }
  out.horizontal_force = h_force;
  out.vertical_force = v_force;
  out.evaluation = e;
  out.iterations = iterations;
  out.integrations = integrations;
  return out;
}

DragTetherSolution from_catenary(const TetherSolution& s, double weight) {
  DragTetherSolution out{};
  static_cast<TetherSolution&>(out) = s;
  out.anchor_horizontal_force_n = s.horizontal_force_n;
  out.anchor_vertical_force_n = std::max(s.vertical_force_n - weight, 0.0);
  out.drag_horizontal_n = 0.0;
  out.drag_vertical_n = 0.0;
  out.integrations = 0;
  out.closed_form = true;
  return out;
}

}  // namespace

bool has_air_load(const AutogyroParameters& parameters) {
  return parameters.tether_drag_coefficient > 0.0 || parameters.tether_tangential_drag_coefficient > 0.0;
}

AutogyroParameters without_air_load(const AutogyroParameters& parameters) {
  AutogyroParameters dry = parameters;
  dry.tether_drag_coefficient = 0.0;
  dry.tether_tangential_drag_coefficient = 0.0;
  return dry;
}

TetherAirLoad tether_air_load(const AutogyroParameters& parameters, double air_density_kg_m3, const WindShear& shear) {
  TetherAirLoad air;
  air.normal_drag_coefficient = parameters.tether_drag_coefficient;
  air.tangential_drag_coefficient = parameters.tether_tangential_drag_coefficient;
  air.diameter_m = parameters.tether_diameter;
  air.air_density_kg_m3 = air_density_kg_m3;
  air.shear = shear;
  return air;
}

void validate_air_load(const TetherAirLoad& air) {
  const auto non_negative = [](const char* field, double value) {
    if (!(std::isfinite(value) && value >= 0.0)) fail(field, value, "must be finite and >= 0");
  };
  const auto positive = [](const char* field, double value) {
    if (!(std::isfinite(value) && value > 0.0)) fail(field, value, "must be finite and in (0, inf)");
  };
  non_negative("TetherAirLoad.normal_drag_coefficient", air.normal_drag_coefficient);
  non_negative("TetherAirLoad.tangential_drag_coefficient", air.tangential_drag_coefficient);
  positive("TetherAirLoad.diameter_m", air.diameter_m);
  positive("TetherAirLoad.air_density_kg_m3", air.air_density_kg_m3);
  air.shear.validate();
}

void validate_drag_tether_options(const DragTetherOptions& options) {
  if (options.segments < 1 || options.segments > kMaximumSegments) {
    fail("DragTetherOptions.segments", options.segments, "must be in [1, 100000]");
  }
  if (!std::isfinite(options.uniform_load_horizontal_n_m)) {
    fail("DragTetherOptions.uniform_load_horizontal_n_m", options.uniform_load_horizontal_n_m, "must be finite");
  }
  if (!std::isfinite(options.uniform_load_vertical_n_m)) {
    fail("DragTetherOptions.uniform_load_vertical_n_m", options.uniform_load_vertical_n_m, "must be finite");
  }
}

DragTetherSpan drag_tether_span(const TetherProperties& properties, const TetherAirLoad& air_load,
                                double reference_wind_speed_m_s, double horizontal_force_n, double vertical_force_n,
                                const DragTetherOptions& options) {
  DragTetherSpan out{kNaN, kNaN, {kNaN, kNaN, kNaN, kNaN}, kNaN, kNaN, kNaN, kNaN, kNaN, false};
  if (!(std::isfinite(horizontal_force_n) && std::isfinite(vertical_force_n) && horizontal_force_n > 0.0 &&
        vertical_force_n >= 0.0 && std::isfinite(reference_wind_speed_m_s))) {
    return out;
  }
  const double weight = properties.weight_per_length_n_m * properties.unstretched_length_m;
  if (!has_drag(air_load, options, reference_wind_speed_m_s)) {
    const TetherSpan span = catenary_span(properties, horizontal_force_n, vertical_force_n);
    out.horizontal_m = span.horizontal_m;
    out.vertical_m = span.vertical_m;
    out.jacobian = catenary_span_jacobian(properties, horizontal_force_n, vertical_force_n);
    out.anchor_horizontal_force_n = horizontal_force_n;
    out.anchor_vertical_force_n = std::max(vertical_force_n - weight, 0.0);
    out.grounded_length_m =
        std::max(properties.unstretched_length_m - vertical_force_n / properties.weight_per_length_n_m, 0.0);
    out.drag_horizontal_n = 0.0;
    out.drag_vertical_n = 0.0;
    out.converged = true;
    return out;
  }
  const Model m = make_model(properties, air_load, options);
  const Dual q = dynamic_pressure(air_load, reference_wind_speed_m_s);
  // Newton on g(h) = vertical_span(H, V; h) - h, from the zero-drag catenary's height.
  double height = catenary_span(properties, horizontal_force_n, vertical_force_n).vertical_m;
  if (!std::isfinite(height)) height = 0.0;
  // Accepted at 1e-12 L, then iterated on while that still halves |g| (to rounding).
  const double length = properties.unstretched_length_m;
  Integration<Dual> i{};
  bool converged = false;
  double previous = kInf;
  for (int k = 0; k < kHeightIterations; ++k) {
    i = integrate(m, horizontal_force_n, vertical_force_n, height, q);
    const double g = i.vertical.v - height;
    const double slope = i.vertical.d[2] - 1.0;
    if (!std::isfinite(g) || !std::isfinite(slope) || slope == 0.0) break;
    if (std::abs(g) <= 1e-12 * length) converged = true;
    if (converged && (std::abs(g) <= 1e-15 * length || std::abs(g) > 0.5 * previous)) break;
    previous = std::abs(g);
    height -= g / slope;
  }
  // The spans at the self-consistent height h*: l = l(H, V; h*), h = h*, with
  // dh*/dp = (d h_span/dp) / (1 - d h_span/dh) and dl/dp = d l/dp + d l/dh dh*/dp.
  const double one_minus = 1.0 - i.vertical.d[2];
  const double dh_dh_force = i.vertical.d[0] / one_minus;
  const double dh_dv_force = i.vertical.d[1] / one_minus;
  out.horizontal_m = i.horizontal.v;
  out.vertical_m = i.vertical.v;
  out.jacobian.horizontal_by_horizontal_force = i.horizontal.d[0] + i.horizontal.d[2] * dh_dh_force;
  out.jacobian.horizontal_by_vertical_force = i.horizontal.d[1] + i.horizontal.d[2] * dh_dv_force;
  out.jacobian.vertical_by_horizontal_force = dh_dh_force;
  out.jacobian.vertical_by_vertical_force = dh_dv_force;
  out.anchor_horizontal_force_n = i.anchor_x;
  out.anchor_vertical_force_n = i.anchor_z;
  out.grounded_length_m = i.grounded_length;
  out.drag_horizontal_n = i.drag_x;
  out.drag_vertical_n = i.drag_z;
  out.converged = converged;
  return out;
}

DragTetherSolver::DragTetherSolver(const TetherProperties& properties, const TetherAirLoad& air_load,
                                   const DragTetherOptions& options)
    : air_load_(air_load), options_(options), catenary_solver_(properties) {
  validate_air_load(air_load);
  validate_drag_tether_options(options);
}

void DragTetherSolver::reset() {
  has_warm_start_ = false;
  catenary_solver_.reset();
}

DragTetherSolution DragTetherSolver::solve(double horizontal_span_m, double vertical_span_m,
                                           double reference_wind_speed_m_s) {
  const TetherProperties& tether = catenary_solver_.properties();
  const double length = tether.unstretched_length_m;
  const double weight = tether.weight_per_length_n_m * length;
  if (!std::isfinite(horizontal_span_m) || !std::isfinite(vertical_span_m) ||
      !std::isfinite(reference_wind_speed_m_s)) {
    DragTetherSolution out = from_catenary(catenary_solver_.solve(kNaN, kNaN), weight);
    out.closed_form = false;
    return out;
  }
  if (!has_drag(air_load_, options_, reference_wind_speed_m_s) || !(vertical_span_m > 0.0)) {
    return from_catenary(catenary_solver_.solve(horizontal_span_m, vertical_span_m), weight);
  }
  const double l = std::max(std::abs(horizontal_span_m), kMinimumHorizontalSpanM);
  const double h = vertical_span_m;
  // Mirrored frame for a vehicle upwind of the anchor: the wind blows towards the anchor side.
  const double wind = horizontal_span_m < 0.0 ? -reference_wind_speed_m_s : reference_wind_speed_m_s;
  const Model m = make_model(tether, air_load_, options_);
  const Dual q = dynamic_pressure(air_load_, wind);
  const double tolerance = kToleranceRelative * length;

  NewtonOutcome best{};
  best.evaluation.residual = kInf;
  best.horizontal_force = kIterateHorizontalForceFloorN;
  int iterations = 0;
  int integrations = 0;
  const auto attempt = [&](double h_force, double v_force, int maximum_iterations) {
    const NewtonOutcome outcome = newton(m, l, h, q, h_force, v_force, maximum_iterations, tolerance);
    iterations += outcome.iterations;
    integrations += outcome.integrations;
    if (outcome.converged || outcome.evaluation.residual < best.evaluation.residual) best = outcome;
    return outcome.converged;
  };

  bool converged = false;
  double iterate_h = warm_horizontal_force_n_;  // the warm path's iterate
  double iterate_v = warm_vertical_force_n_;
  if (has_warm_start_) {
    // The first Newton step from the kept spans and derivatives, linearised in the moves of the
    // target height and of the wind: no integration.
    const double dh = h - warm_vertical_span_m_;
    const double du = wind - warm_wind_speed_m_s_;
    const double r_l = warm_span_[0] + warm_derivative_[0][2] * dh + warm_derivative_[0][3] * du - l;
    const double r_h = warm_span_[1] + warm_derivative_[1][2] * dh + warm_derivative_[1][3] * du - h;
    if (newton_step(warm_derivative_[0][0], warm_derivative_[0][1], warm_derivative_[1][0], warm_derivative_[1][1],
                    r_l, r_h, iterate_h, iterate_v)) {
      ++iterations;
    }
    // Chord steps: the kept derivatives (from an earlier solve nearby) with integrations without
    // derivatives, about a fifth of the cost of one with them. Between the right-hand sides of a
    // flight the moves are millimetres and the kept derivatives stay good for many solves; the
    // answer is accepted only on a measured residual within the tolerance.
    // The derivatives kept are the earlier solve's, moved with it (a chord).
    Evaluation chord_base{};
    for (int k = 0; k < kDirections; ++k) {
      chord_base.integration.horizontal.d[k] = warm_derivative_[0][k];
      chord_base.integration.vertical.d[k] = warm_derivative_[1][k];
    }
    for (int chord = 0; chord < kChordSteps && !converged; ++chord) {
      const Evaluation e = with_values_of(chord_base, integrate(m, iterate_h, iterate_v, h, q.v), l, h);
      ++integrations;
      if (!std::isfinite(e.residual)) break;
      if (e.residual <= tolerance) {
        best = NewtonOutcome{iterate_h, iterate_v, e, iterations, integrations, true};
        converged = true;
        break;
      }
      if (!newton_step(warm_derivative_[0][0], warm_derivative_[0][1], warm_derivative_[1][0], warm_derivative_[1][1],
                       e.r_l, e.r_h, iterate_h, iterate_v)) {
        break;
      }
      ++iterations;
    }
  }
  if (has_warm_start_ && !converged) {
    // The chord stalled (a large move, a wind ramp): fresh derivatives from the chord's iterate.
    // Then, usually, one integration with derivatives and one Newton step checked by an
    // integration without: the derivatives kept for the next solve are those of the first (a few
    // 1e-5 m away, far closer than the next move).
    const Evaluation first = evaluate(m, iterate_h, iterate_v, l, h, q);
    ++integrations;
    if (first.residual <= tolerance) {
      best = NewtonOutcome{iterate_h, iterate_v, first, iterations, integrations, true};
      converged = true;
    } else if (std::isfinite(first.residual)) {
      double next_h = iterate_h;
      double next_v = iterate_v;
      const Integration<Dual>& i = first.integration;
      if (newton_step(i.horizontal.d[0], i.horizontal.d[1], i.vertical.d[0], i.vertical.d[1], first.r_l, first.r_h,
                      next_h, next_v)) {
        const Evaluation check = with_values_of(first, integrate(m, next_h, next_v, h, q.v), l, h);
        ++iterations;
        ++integrations;
        if (check.residual <= tolerance) {
          best = NewtonOutcome{next_h, next_v, check, iterations, integrations, true};
          converged = true;
        }
      }
      if (!converged) {
        best = NewtonOutcome{iterate_h, iterate_v, first, iterations, integrations, false};
        converged = attempt(iterate_h, iterate_v, kWarmIterations);
      }
    }
  }
  if (!converged) {
    // Cold: the elastic catenary under a uniform load, the weight plus the drag of the straight
    // chord at mid-height, solved in the frame of that load and turned back (exact for a uniform
    // load; close for drag, whose variation along the tether is moderate).
    const double chord = std::sqrt(l * l + h * h);
    const Vector<double> chord_tension{l / chord, h / chord};
    Vector<double> load = drag_load(m, chord_tension, 1.0, 0.5 * h, q.v);
    load.z -= tether.weight_per_length_n_m;
    const double magnitude = std::hypot(load.x, load.z);
    if (std::isfinite(magnitude) && magnitude > 0.0) {
      const double down_x = load.x / magnitude;
      const double down_z = load.z / magnitude;
      const double across_x = -down_z;
      const double across_z = down_x;
      const double rotated_l = l * across_x + h * across_z;
      const double rotated_h = -(l * down_x + h * down_z);
      TetherSolver rotated(TetherProperties{length, magnitude, tether.axial_stiffness_n});
      const TetherSolution guess = rotated.solve(rotated_l, rotated_h);
      const double rotated_horizontal = rotated_l < 0.0 ? -guess.horizontal_force_n : guess.horizontal_force_n;
      const double h_force = rotated_horizontal * across_x - guess.vertical_force_n * down_x;
      const double v_force = rotated_horizontal * across_z - guess.vertical_force_n * down_z;
      if (h_force > 0.0 && v_force > 0.0) converged = attempt(h_force, v_force, kColdIterations);
    }
  }
  if (!converged) {
    // The zero-drag catenary at this position.
    const TetherSolution catenary = catenary_solver_.solve(l, h);
    converged = attempt(catenary.horizontal_force_n, catenary.vertical_force_n, kColdIterations);
  }
  if (!converged) {
    // Straight line stretched to the chord, carrying its own weight.
    const double chord = std::sqrt(l * l + h * h);
    const double tension = tether.axial_stiffness_n * std::max(chord / length - 1.0, 0.0) + weight;
    converged = attempt(tension * l / chord, tension * h / chord + 0.5 * weight, kColdIterations);
  }

  const Evaluation& e = best.evaluation;
  if (converged) {
    has_warm_start_ = true;
    warm_horizontal_force_n_ = best.horizontal_force;
    warm_vertical_force_n_ = best.vertical_force;
    warm_vertical_span_m_ = h;
    warm_wind_speed_m_s_ = wind;
    warm_span_[0] = e.integration.horizontal.v;
    warm_span_[1] = e.integration.vertical.v;
    for (int k = 0; k < kDirections; ++k) {
      warm_derivative_[0][k] = e.integration.horizontal.d[k];
      warm_derivative_[1][k] = e.integration.vertical.d[k];
    }
  }
  DragTetherSolution out{};
  const double h_force = best.horizontal_force;
  const double v_force = best.vertical_force;
  out.horizontal_force_n = h_force;
  out.vertical_force_n = v_force;
  out.tension_at_vehicle_n = std::sqrt(h_force * h_force + v_force * v_force);
  const bool evaluated = std::isfinite(e.residual);
  out.anchor_horizontal_force_n = evaluated ? e.integration.anchor_x : h_force;
  out.anchor_vertical_force_n = evaluated ? e.integration.anchor_z : 0.0;
  out.tension_at_anchor_n = std::hypot(out.anchor_horizontal_force_n, out.anchor_vertical_force_n);
  out.grounded_length_m = evaluated ? e.integration.grounded_length : 0.0;
  out.drag_horizontal_n = evaluated ? e.integration.drag_x : 0.0;
  out.drag_vertical_n = evaluated ? e.integration.drag_z : 0.0;
  out.iterations = iterations;
  out.integrations = integrations;
  out.converged = converged;
  out.residual_m = e.residual;
  out.closed_form = false;
  return out;
}

TetherStatics::TetherStatics(const AutogyroParameters& parameters, const WindShear* shear) {
  const TetherProperties tether = tether_properties(parameters);
  if (autogyro::core::has_air_load(parameters)) {
    drag_.emplace(tether, tether_air_load(parameters, air_density_at(parameters, 0.5 * parameters.tether_length),
                                          shear != nullptr ? *shear : WindShear{}));
  } else {
    catenary_.emplace(tether);
  }
}

TetherSolution TetherStatics::solve(double horizontal_position_m, double altitude_m, double mean_wind_m_s) noexcept {
  if (catenary_) return catenary_->solve(std::max(std::abs(horizontal_position_m), 1e-4), altitude_m);
  return drag_->solve(horizontal_position_m, altitude_m, mean_wind_m_s);
}

}  // namespace autogyro::core
