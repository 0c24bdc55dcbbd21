// The tether: a quasi-static elastic catenary from the ground anchor at the origin to the vehicle
// point C (model.md section 2.7; equations of MAP++ residual.c, wind-and-tether.md Appendix B).
//
// Geometry and sign conventions. x is downwind, z up; the anchor is at the origin and the ground
// is the plane z = 0. The "fairlead" is the vehicle end. The horizontal span l is |x_c| (the
// solver uses l = max(|x_c|, 1e-4 m)), the vertical span h is z_c. H > 0 and V are the horizontal
// and vertical components of the tether tension at the vehicle; the tether pulls the vehicle with
// F = (-H sgn x_c, -V). When V < w L the lowest L_B = L - V/w of the tether lies on the ground
// (frictionless: C_B = 0), straight from the anchor, and carries tension H.
//
//   No ground contact (V >= w L), V_a = V - w L:
//     l = (H/w) [asinh(V/H) - asinh(V_a/H)] + H L/EA
//     h = (H/w) [sqrt(1 + (V/H)^2) - sqrt(1 + (V_a/H)^2)] + (V L - w L^2/2)/EA
//   Partly on the ground (V < w L), L_B = L - V/w:
//     l = L_B + (H/w) asinh(V/H) + H L/EA
//     h = (H/w) [sqrt(1 + (V/H)^2) - 1] + V^2/(2 EA w)
//
// Both branches, and their first derivatives, agree at V = w L, so the spans are C^1 in (H, V)
// and the solved forces are C^1 in the position. The formulas are evaluated in forms free of
// cancellation (differences of square roots and of asinh are rewritten), which keeps full
// precision from a few newtons to hundreds of kilonewtons and for a nearly vertical tether.
//
// Units: SI throughout: metres, newtons, newtons per metre.
//
// Thread safety: TetherProperties, TetherSpan, TetherSpanJacobian and TetherSolution are plain
// values. catenary_span(), catenary_span_jacobian() and tether_properties() are pure functions,
// safe from any thread. A TetherSolver keeps a warm start and is mutated by solve(): use one per
// simulation (one per thread); sharing one between threads is a data race.
#pragma once

#include <array>

namespace autogyro::core {

struct AutogyroParameters;

// The tether as the catenary sees it. All three must be finite and > 0 (TetherSolver checks).
struct TetherProperties {
  double unstretched_length_m;   // L: unstretched length [m]
  double weight_per_length_n_m;  // w = mu_t g: weight per unit unstretched length [N/m]
  double axial_stiffness_n;      // EA [N]
};

// L = tether_length, w = tether_mass_per_length * gravity, EA = tether_axial_stiffness.
// Does not validate; TetherSolver's constructor does.
TetherProperties tether_properties(const AutogyroParameters& parameters);

// Horizontal and vertical spans from the anchor to the vehicle [m].
struct TetherSpan {
  double horizontal_m;  // l
  double vertical_m;    // h
};

// The forward map (forces known, position wanted), used by the quasi-static trim: the spans of the
// elastic catenary whose vehicle end carries the tension components H = horizontal_force_n and
// V = vertical_force_n. The no-contact equations are used when V >= w L, the ground-contact ones
// (C_B = 0) when V < w L; the map is continuous, with continuous derivatives, across V = w L.
// Domain: H > 0 and V >= 0, both finite, and valid properties; outside it both spans are quiet
// NaN (V < 0 would mean more than the whole tether on the ground). V = 0 gives the tether lying
// straight on the ground: l = L (1 + H/EA), h = 0.
// Pure; never throws; no allocation.
TetherSpan catenary_span(const TetherProperties& properties, double horizontal_force_n,
                         double vertical_force_n);

// The analytic derivative of catenary_span() with respect to (H, V) [m/N], the tether's
// flexibility matrix. It is symmetric (d l/d V = d h/d H: the spans derive from the complementary
// energy) and positive definite on the domain; its inverse is the tangent stiffness
// d(H, V)/d(l, h) of the tether [N/m]. Same domain as catenary_span(); NaN outside it.
struct TetherSpanJacobian {
  double horizontal_by_horizontal_force;  // d l / d H
  double horizontal_by_vertical_force;    // d l / d V
  double vertical_by_horizontal_force;    // d h / d H
  double vertical_by_vertical_force;      // d h / d V
};
TetherSpanJacobian catenary_span_jacobian(const TetherProperties& properties, double horizontal_force_n,
                                          double vertical_force_n);

// Outcome of the inverse problem (position known, forces wanted). Every field is finite for any
// finite input of sane magnitude (spans below ~1e100 m; beyond, the tensions may overflow to inf);
// residual_m is +inf for a non-finite input. Never NaN.
struct TetherSolution {
  double horizontal_force_n;    // H at the vehicle [N], > 0
  double vertical_force_n;      // V at the vehicle [N], >= 0
  double tension_at_vehicle_n;  // sqrt(H^2 + V^2) [N]
  double tension_at_anchor_n;   // sqrt(H^2 + max(V - w L, 0)^2) [N]
  double grounded_length_m;     // L_B = max(L - V/w, 0): unstretched length lying on the ground [m]
  int iterations;               // Newton steps taken, over all attempts (warm, cold, fallbacks)
  bool converged;               // residual_m <= 1e-9 L; false: the forces are only the best found
  double residual_m;            // max(|l(H,V) - l|, |h(H,V) - h|) at the returned forces [m]
};

// Solves the inverse catenary: the forces (H, V) whose spans equal the vehicle position, by Newton
// with the analytic Jacobian and a backtracking line search on |residual|^2, H and V kept positive
// by a fraction-to-the-boundary rule.
//   1. Warm start from the last converged solution (1-3 steps after the small moves of an
//      integrator step); a converged iterate gets one polishing step, so the forces are usually
//      accurate to rounding, well inside the tolerance.
//   2. If that fails, or after construction or reset(): the Peyrot-Goulois cold-start guess of
//      MAP++ (model.md 2.7) with H clamped to >= 1e-3 N.
//   3. If that fails too: a straight-stretched-line guess and a slack hanging-line guess.
// The tolerance is |residual| < 1e-9 L on both spans. The iteration count is capped (no hang);
// non-convergence is reported (converged = false, residual_m), never thrown or hidden.
//
// Inputs: the horizontal span is used as l = max(|horizontal_span_m|, 1e-4 m). Reachable positions
// are those with l + h > L (roughly; less leaves slack that would have to pile up on the ground,
// which this model cannot represent: converged = false, H at its floor) and h > 0. A position far
// beyond the unstretched length is reached by stretching (finite, large tension). For h <= 0 the
// only physical state is the tether lying straight and taut on the ground (h = 0, l > L: V = 0,
// H = EA (l/L - 1)); anything else returns converged = false with V = 0 and finite forces.
// Non-finite input: converged = false, residual_m = +inf, the warm start is kept.
//
// The converged H may be far below 1e-3 N when the vehicle is almost straight above the anchor
// (l = 1e-4 m, h > L gives H ~ 1e-5 N); the iterates are kept above 1e-9 N.
//
// No heap allocation; one TetherSolver per simulation (see thread safety above).
class TetherSolver {
 public:
  // @throws std::invalid_argument if a property is not finite and > 0 (the message names it).
  explicit TetherSolver(const TetherProperties& properties);

  TetherSolution solve(double horizontal_span_m, double vertical_span_m);

  // Forgets the warm start: the next solve() starts cold.
  void reset();

  const TetherProperties& properties() const { return properties_; }

 private:
  TetherProperties properties_;
  bool has_warm_start_ = false;
  double warm_horizontal_force_n_ = 0.0;
  double warm_vertical_force_n_ = 0.0;
  std::array<double, 5> warm_evaluation_{};  // spans and flexibilities at the warm forces
};

}  // namespace autogyro::core
