#include "core/tether.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "core/parameters.h"

namespace autogyro::core {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

constexpr double kMinimumHorizontalSpanM = 1e-4;          // l = max(|x|, 1e-4) (model.md 2.7)
constexpr double kToleranceRelative = 1e-9;               // |residual| < 1e-9 L
constexpr double kPolishBelowRelative = 1e-12;            // no polishing step below 1e-12 L
constexpr double kGuessHorizontalForceFloorN = 1e-3;      // cold-start clamp (MAP++)
constexpr double kIterateHorizontalForceFloorN = 1e-9;    // iterates never go below this
constexpr double kBoundaryFraction = 0.1;                 // a step may shrink H or V to 1/10, no more
constexpr double kArmijoSlope = 1e-4;                     // sufficient decrease of |r|^2
constexpr int kMaximumHalvings = 40;
constexpr int kWarmIterations = 25;
constexpr int kColdIterations = 60;

// Spans and flexibility at (H, V); d h/d H equals d l/d V. Requires H > 0, V >= 0.
struct Evaluation {
  double horizontal_m;
  double vertical_m;
  double dl_dh;  // d l / d H
  double dl_dv;  // d l / d V = d h / d H
  double dh_dv;  // d h / d V
};

Evaluation evaluate(const TetherProperties& tether, double horizontal_force, double vertical_force) {
  const double w = tether.weight_per_length_n_m;
  const double length = tether.unstretched_length_m;
  const double compliance = length / tether.axial_stiffness_n;  // L/EA [m/N]
  const double weight = w * length;                              // w L [N]
  const double h_force = horizontal_force;
  const double v_force = vertical_force;
  const double root_top = std::sqrt(h_force * h_force + v_force * v_force);
  Evaluation e{};
  if (v_force >= weight) {
    // Fully suspended. v_anchor >= 0, so every sum below is of non-negative terms.
    const double v_anchor = v_force - weight;
    const double root_anchor = std::sqrt(h_force * h_force + v_anchor * v_anchor);
    // (sqrt(H^2+V^2) - sqrt(H^2+V_a^2)) / (w L)
    const double mean_sine = (v_force + v_anchor) / (root_top + root_anchor);
    // asinh(V/H) - asinh(V_a/H) = log((V + root_top) / (V_a + root_anchor))
    const double asinh_difference = std::log1p(weight * (1.0 + mean_sine) / (v_anchor + root_anchor));
    // 1 - V/sqrt(H^2+V^2) and 1 - V_a/sqrt(H^2+V_a^2), without cancellation
    const double cosine_gap_top = h_force * h_force / (root_top * (root_top + v_force));
    const double cosine_gap_anchor = h_force * h_force / (root_anchor * (root_anchor + v_anchor));
    e.horizontal_m = h_force / w * asinh_difference + h_force * compliance;
    e.vertical_m = length * mean_sine + (v_force - 0.5 * weight) * compliance;
    e.dl_dh = (asinh_difference + cosine_gap_top - cosine_gap_anchor) / w + compliance;
    e.dl_dv = -h_force * length * mean_sine / (root_top * root_anchor);
    e.dh_dv = (cosine_gap_anchor - cosine_gap_top) / w + compliance;
  } else {
    // L_B = L - V/w on the ground, V/w suspended with its lowest point at the touchdown.
    const double asinh_ratio = std::asinh(v_force / h_force);
    const double grounded_length = length - v_force / w;
    const double rise = v_force * v_force / (w * (root_top + h_force));  // (sqrt(H^2+V^2) - H)/w
    e.horizontal_m = grounded_length + h_force / w * asinh_ratio + h_force * compliance;
    e.vertical_m = rise + v_force * v_force * compliance / (2.0 * weight);
    e.dl_dh = (asinh_ratio - v_force / root_top) / w + compliance;
    e.dl_dv = -rise / root_top;
    e.dh_dv = v_force / (w * root_top) + v_force * compliance / weight;
  }
  return e;
}

bool in_domain(double horizontal_force, double vertical_force) {
  return std::isfinite(horizontal_force) && std::isfinite(vertical_force) && horizontal_force > 0.0 &&
         vertical_force >= 0.0;
}

struct NewtonOutcome {
  double horizontal_force;
  double vertical_force;
  double residual;
  int iterations;
  bool converged;
  Evaluation evaluation;  // at (horizontal_force, vertical_force)
};

double max_abs(double a, double b) { return std::max(std::abs(a), std::abs(b)); }

// Damped Newton on r(H, V) = span(H, V) - target, backtracking on |r|^2. The Newton direction is a
// descent direction of |r|^2 wherever the Jacobian is regular, so the line search always has a
// step to find unless the iterate is pinned at the H floor (unreachable, slack positions).
// `known`, if given, is evaluate() at the initial forces (a warm start's last evaluation); it is
// used only if the forces need no clamping, so the iterates are the same as without it.
NewtonOutcome newton(const TetherProperties& tether, double target_l, double target_h, double initial_h_force,
                     double initial_v_force, int maximum_iterations, double tolerance, double polish_below,
                     const Evaluation* known = nullptr) {
  double h_force = std::max(initial_h_force, kIterateHorizontalForceFloorN);
  double v_force = std::max(initial_v_force, 1e-12 * tether.weight_per_length_n_m * tether.unstretched_length_m);
  if (!std::isfinite(h_force) || !std::isfinite(v_force)) {
    return {kGuessHorizontalForceFloorN, 0.0, kInf, 0, false, {}};
  }
  Evaluation e = known != nullptr && h_force == initial_h_force && v_force == initial_v_force
                     ? *known
                     : evaluate(tether, h_force, v_force);
  double r_l = e.horizontal_m - target_l;
  double r_h = e.vertical_m - target_h;
  double residual = max_abs(r_l, r_h);
  int iterations = 0;
  bool converged = false;
  while (std::isfinite(residual)) {
    const double determinant = e.dl_dh * e.dh_dv - e.dl_dv * e.dl_dv;
    if (!std::isfinite(determinant) || determinant == 0.0) break;
    const double step_h = (e.dl_dv * r_h - e.dh_dv * r_l) / determinant;
    const double step_v = (e.dl_dv * r_l - e.dl_dh * r_h) / determinant;

    if (residual <= tolerance) {
      converged = true;
      // One polishing step: quadratic convergence takes the residual from ~tolerance to rounding,
      // which the forces of a nearly flat or nearly vertical tether need. Kept only if no worse.
      if (residual > polish_below && iterations < maximum_iterations) {
        const double polished_h = h_force + step_h;
        const double polished_v = v_force + step_v;
        if (polished_h > kIterateHorizontalForceFloorN && polished_v > 0.0) {
          const Evaluation p = evaluate(tether, polished_h, polished_v);
          const double polished_residual = max_abs(p.horizontal_m - target_l, p.vertical_m - target_h);
          ++iterations;
          if (polished_residual <= residual) {
            h_force = polished_h;
            v_force = polished_v;
            residual = polished_residual;
            e = p;
          }
        }
      }
      break;
    }
    if (iterations >= maximum_iterations) break;

    // Fraction to the boundary: H and V stay positive, H above its floor.
    double step = 1.0;
    const double h_lowest = std::max(kBoundaryFraction * h_force, kIterateHorizontalForceFloorN);
    if (h_force + step_h < h_lowest) step = std::min(step, (h_lowest - h_force) / step_h);
    const double v_lowest = kBoundaryFraction * v_force;
    if (v_force + step_v < v_lowest) step = std::min(step, (v_lowest - v_force) / step_v);
    if (!(step > 0.0)) break;  // pinned at the H floor: no physical solution in reach

    const double merit = r_l * r_l + r_h * r_h;
    bool accepted = false;
    for (int halving = 0; halving < kMaximumHalvings; ++halving) {
      const double trial_h = h_force + step * step_h;
      const double trial_v = v_force + step * step_v;
      const Evaluation t = evaluate(tether, trial_h, trial_v);
      const double trial_r_l = t.horizontal_m - target_l;
      const double trial_r_h = t.vertical_m - target_h;
      const double trial_merit = trial_r_l * trial_r_l + trial_r_h * trial_r_h;
      if (trial_merit <= (1.0 - 2.0 * kArmijoSlope * step) * merit) {
        h_force = trial_h;
        v_force = trial_v;
        e = t;
        r_l = trial_r_l;
        r_h = trial_r_h;
        residual = max_abs(r_l, r_h);
        accepted = true;
        break;
      }
      step *= 0.5;
    }
    ++iterations;
    if (!accepted) break;
  }
  if (!std::isfinite(residual)) residual = kInf;
  return {h_force, v_force, residual, iterations, converged, e};
}

TetherSolution make_solution(const TetherProperties& tether, double h_force, double v_force, int iterations,
                             bool converged, double residual) {
  const double weight = tether.weight_per_length_n_m * tether.unstretched_length_m;
  const double v_anchor = std::max(v_force - weight, 0.0);
  TetherSolution solution{};
  solution.horizontal_force_n = h_force;
  solution.vertical_force_n = v_force;
  solution.tension_at_vehicle_n = std::sqrt(h_force * h_force + v_force * v_force);
  solution.tension_at_anchor_n = std::sqrt(h_force * h_force + v_anchor * v_anchor);
  solution.grounded_length_m =
      std::max(tether.unstretched_length_m - v_force / tether.weight_per_length_n_m, 0.0);
  solution.iterations = iterations;
  solution.converged = converged;
  solution.residual_m = residual;
  return solution;
}

void check_property(const char* name, double value) {
  if (std::isfinite(value) && value > 0.0) return;
  std::ostringstream message;
  message.precision(15);
  message << "TetherProperties." << name << " = " << value << " is not allowed: must be finite and in (0, inf)";
  throw std::invalid_argument(message.str());
}

}  // namespace

TetherProperties tether_properties(const AutogyroParameters& parameters) {
  return {parameters.tether_length, parameters.tether_mass_per_length * parameters.gravity,
          parameters.tether_axial_stiffness};
}

TetherSpan catenary_span(const TetherProperties& properties, double horizontal_force_n, double vertical_force_n) {
  if (!in_domain(horizontal_force_n, vertical_force_n)) return {kNaN, kNaN};
  const Evaluation e = evaluate(properties, horizontal_force_n, vertical_force_n);
  return {e.horizontal_m, e.vertical_m};
}

TetherSpanJacobian catenary_span_jacobian(const TetherProperties& properties, double horizontal_force_n,
                                          double vertical_force_n) {
  if (!in_domain(horizontal_force_n, vertical_force_n)) return {kNaN, kNaN, kNaN, kNaN};
  const Evaluation e = evaluate(properties, horizontal_force_n, vertical_force_n);
  return {e.dl_dh, e.dl_dv, e.dl_dv, e.dh_dv};
}

TetherSolver::TetherSolver(const TetherProperties& properties) : properties_(properties) {
  check_property("unstretched_length_m", properties.unstretched_length_m);
  check_property("weight_per_length_n_m", properties.weight_per_length_n_m);
  check_property("axial_stiffness_n", properties.axial_stiffness_n);
}

void TetherSolver::reset() { has_warm_start_ = false; }

TetherSolution TetherSolver::solve(double horizontal_span_m, double vertical_span_m) {
  const TetherProperties& tether = properties_;
  const double length = tether.unstretched_length_m;
  const double w = tether.weight_per_length_n_m;
  const double stiffness = tether.axial_stiffness_n;
  const double tolerance = kToleranceRelative * length;
  const double polish_below = kPolishBelowRelative * length;

  if (!std::isfinite(horizontal_span_m) || !std::isfinite(vertical_span_m)) {
    return make_solution(tether, kGuessHorizontalForceFloorN, 0.0, 0, false, kInf);
  }
  const double l = std::max(std::abs(horizontal_span_m), kMinimumHorizontalSpanM);
  const double h = vertical_span_m;

  if (!(h > 0.0)) {
    // At or below the anchor: only a taut tether lying straight on the ground (h = 0, l > L) is
    // physical. Report it, or the nearest such state as not converged.
    const double h_force = std::max(stiffness * (l / length - 1.0), kIterateHorizontalForceFloorN);
    const Evaluation e = evaluate(tether, h_force, 0.0);
    const double residual = max_abs(e.horizontal_m - l, e.vertical_m - h);
    return make_solution(tether, h_force, 0.0, 0, h == 0.0 && residual <= tolerance, residual);
  }

  NewtonOutcome best{kGuessHorizontalForceFloorN, 0.0, kInf, 0, false, {}};
  int iterations = 0;
  const auto attempt = [&](double h_force, double v_force, int maximum_iterations, const Evaluation* known = nullptr) {
    const NewtonOutcome outcome =
        newton(tether, l, h, h_force, v_force, maximum_iterations, tolerance, polish_below, known);
    iterations += outcome.iterations;
    if (outcome.converged || outcome.residual < best.residual) best = outcome;
    return outcome.converged;
  };

  // The warm start's spans and flexibilities are those of the last solution: not evaluated again.
  const Evaluation warm{warm_evaluation_[0], warm_evaluation_[1], warm_evaluation_[2], warm_evaluation_[3],
                        warm_evaluation_[4]};
  bool converged =
      has_warm_start_ && attempt(warm_horizontal_force_n_, warm_vertical_force_n_, kWarmIterations, &warm);
  if (!converged) {
    // Peyrot-Goulois guess (MAP++ set_line_initial_guess, model.md 2.7).
    const double chord = std::sqrt(l * l + h * h);
    double lambda = 0.2;
    if (l <= 0.01) {
      lambda = 1e6;
    } else if (chord < length) {
      lambda = std::sqrt(3.0 * ((length * length - h * h) / (l * l) - 1.0));
    }
    const double h_force = std::max(std::abs(w * l / (2.0 * lambda)), kGuessHorizontalForceFloorN);
    const double v_force = 0.5 * w * (h / std::tanh(lambda) + length);
    converged = attempt(h_force, v_force, kColdIterations);
  }
  if (!converged) {
    // Straight line stretched to the chord, carrying its own weight.
    const double chord = std::sqrt(l * l + h * h);
    const double tension = stiffness * std::max(chord / length - 1.0, 0.0) + w * length;
    converged = attempt(tension * l / chord, tension * h / chord + 0.5 * w * length, kColdIterations);
  }
  if (!converged) {
    // Slack: a hanging length h above a grounded remainder, with a small horizontal pull.
    converged = attempt(std::max(1e-2 * w * l, kGuessHorizontalForceFloorN), w * h, kColdIterations);
  }

  if (converged) {
    has_warm_start_ = true;
    warm_horizontal_force_n_ = best.horizontal_force;
    warm_vertical_force_n_ = best.vertical_force;
    const Evaluation& e = best.evaluation;
    warm_evaluation_ = {e.horizontal_m, e.vertical_m, e.dl_dh, e.dl_dv, e.dh_dv};
  }
  return make_solution(tether, best.horizontal_force, best.vertical_force, iterations, converged, best.residual);
}

}  // namespace autogyro::core
