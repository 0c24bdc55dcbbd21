// The tether with air load: a quasi-static elastic cable with distributed weight, aerodynamic drag
// in the mean wind, and frictionless ground contact (an extension of core/tether.h, whose elastic
// catenary it reduces to, bit for bit, without drag).
//
// Geometry and sign conventions, as core/tether.h. Planar: x downwind, z up, the anchor at the
// origin, the ground the plane z = 0; the vehicle end at (l, h), l = max(|x_c|, 1e-4 m). s is the
// unstretched arc length from the anchor (0) to the vehicle (L). T(s) = (Tx, Tz) is the tension
// vector, t = T/|T| the tangent (towards the vehicle), e = |T|/EA the strain. H = Tx(L) > 0 and
// V = Tz(L) are the components at the vehicle; the tether pulls the vehicle with
// F = (-H sgn x_c, -V), and pulls the anchor with T(0) (the "anchor tension vector").
//
// Equilibrium of an element (f: load per unit UNSTRETCHED length):
//   dr/ds = (1 + e) t,     dT/ds = -f,
//   f = (0, -w) + (1 + e) q(z) d [ C_n |t_z| t_z (t_z, -t_x) + C_t pi |t_x| t_x (t_x, t_z) ],
//   q(z) = rho/2 u(z) |u(z)|,  u(z) = U_ref shear.factor(z)  (the mean wind, along +x).
// The last line is normal drag rho/2 C_n d |v_n| v_n plus tangential drag rho/2 C_t pi d |v_t| v_t of
// the relative air velocity v = (u, 0) (the tether is static), v_t = (v.t) t, v_n = v - v_t, so
// v_n = u t_z (t_z, -t_x) and v_t = u t_x t. The drag is per unit STRETCHED length (the air sees the
// stretched cable; d is not reduced by the stretch), hence the factor (1 + e) per unstretched
// length. The density rho is constant along the tether (1000 m change it by ~10 %: not modelled).
// The wind is the mean wind at the tether's own height (shear.factor clamps below its minimum
// height); turbulence is not applied to the tether.
//
// Ground (frictionless, C_B = 0, as the catenary): where the vertical tension would go below zero
// the tether lies straight on the ground from the anchor, carries the touchdown's horizontal
// tension Tx_t (stretched by Tx_t/EA), and has no air load; the ground carries its weight.
//
// Scheme: piecewise-uniform-load elastic catenary segments. The tether is cut into N equal
// unstretched segments from the vehicle down. On each, the load is held at its value at the
// segment's midpoint, predicted by a half step with the previous midpoint's load extrapolated by
// its slope along the tether (the first segment uses the load at the vehicle). With a constant
// load f a segment is EXACTLY an elastic catenary in the frame of f: T is linear in s, and with
// p = T_top.f^, c = T.n^ (n^ = f^ turned +90 deg; c is constant), q = p + |f| ds,
//   r_top - r_bottom = n^ (c/|f|) [asinh(q/|c|) - asinh(p/|c|)] + f^ (|T_bottom| - |T_top|)/|f|
//                      + (T_top ds + f ds^2/2)/EA,
// evaluated in cancellation-free forms (log1p, sums of roots), plus a first-order correction for
// the bending of T by the load's slope f' (estimated from consecutive segments) inside the
// segment: -(ds^3/12) [(I - t t')/|T| + I/EA] f'. Hence:
//   - without drag (f = (0, -w) on every segment, f' = 0) the spans are the elastic catenary's for
//     any N, to rounding (4.6e-13 m over the test grid), and so are those of any uniform load;
//   - T_bottom = T_top + f ds exactly, so the force balance of the whole tether holds to rounding;
//   - with drag the scheme is second order in 1/N; the touchdown (Tz = 0) is found exactly inside
//     its segment (Tz is linear there), so the spans are continuous in (H, V, h) and the map is C1
//     up to small derivative jumps when the touchdown crosses a segment boundary;
//   - derivatives: forward-mode differentiation of the discrete scheme (exact to rounding) by H, V,
//     the vehicle height (the shear makes the load depend on absolute height) and U_ref, in the
//     same pass.
// Accuracy study (test DragTetherAccuracy; L = 1000 m, 0.01 kg/m, EA = 4e5 N, C_n = 1.2, d = 4 mm,
// power-law shear 0.2 at z_ref = 1000 m, 10 m/s; the vehicle where the H = 300 N, V = 600 N
// zero-drag catenary puts it, (480, 879) m), max relative error of H, V and |T(0)| against N = 4096:
//   N = 4: 3.5e-4, 8: 9.2e-5, 12: 6.2e-5, 16: 4.3e-5, 32: 1.6e-5, 64: 5.1e-6.
// Against the 400-segment lumped-mass model of the tests, N = 8: H 445.71 / 445.67 N,
// V 1062.31 / 1062.24 N, anchor (583.36, 892.18) / (582.94, 892.43) N (all within 1e-4 and 5e-4).
// Partly grounded, low-tension states are less accurate (H ~ 90 N, 250 m on the ground, 10 m/s:
// 3.6e-3 at N = 8, 1.6e-3 at N = 12): the load changes fast near the touchdown.
// N = 8 (the default) is chosen for speed: on the 2-core development VM a warm solve after a small
// move costs ~0.8 us with drag at the flight point (one integration without derivatives),
// ~0.16 us without drag (delegated); the forward map ~5.8 us (bench/tether_drag_bench.cc).
//
// Units: SI throughout: metres, newtons, newtons per metre, m/s, kg/m^3.
//
// Thread safety: TetherAirLoad, DragTetherOptions, DragTetherSpan and DragTetherSolution are plain
// values; drag_tether_span() and validate_air_load() are pure functions (WindShear::factor is
// pure), safe from any thread. A DragTetherSolver keeps a warm start and is mutated by solve(): one
// per simulation (one per thread); sharing one between threads is a data race.
#pragma once

#include <optional>

#include "core/parameters.h"
#include "core/tether.h"
#include "core/turbulent_wind.h"

namespace autogyro::core {

// The air load's parameters (the reference wind speed is given per call: it changes in a flight).
struct TetherAirLoad {
  double normal_drag_coefficient = 0.0;      // C_n [-], finite and >= 0 (a round cable ~1-1.2)
  double tangential_drag_coefficient = 0.0;  // C_t [-], finite and >= 0 (per wetted area pi d)
  double diameter_m = 0.004;                 // d [m], finite and > 0
  double air_density_kg_m3 = 1.225;          // rho [kg/m^3], finite and > 0, constant along the tether
  WindShear shear;                           // u(z) = U_ref shear.factor(z); validated by shear.validate()
};

// @throws std::invalid_argument naming the field (TetherAirLoad.<field> or shear.<field>), the
// value and what is allowed.
void validate_air_load(const TetherAirLoad& air_load);

// True when the parameters give the tether an air load (tether_drag_coefficient > 0 or
// tether_tangential_drag_coefficient > 0); false keeps the seed's catenary everywhere.
bool has_air_load(const AutogyroParameters& parameters);

// The same parameters with the tether's air load left out (both coefficients 0): the seed's
// catenary, for the maps and curves "without drag" beside the flown tether's.
AutogyroParameters without_air_load(const AutogyroParameters& parameters);

// The air load of the parameters' tether (C_n, C_t, d_t) in air of this density and this shear.
TetherAirLoad tether_air_load(const AutogyroParameters& parameters, double air_density_kg_m3,
                              const WindShear& shear = {});

// Numerics and test hooks.
struct DragTetherOptions {
  // N, the number of segments; [1, 100000]. 8: see the accuracy study above (cost ~ N).
  int segments = 8;
  // With no drag (C_n = C_t = 0 or U_ref = 0) use core/tether.h's closed form (catenary_span,
  // TetherSolver): results bit-identical to today's. false: integrate anyway (tests).
  bool closed_form_without_drag = true;
  // Test hook: replace the drag by this uniform load per unit unstretched length [N/m] (the weight
  // stays), regardless of the wind. For checks against a rotated catenary.
  bool replace_drag_by_uniform_load = false;
  double uniform_load_horizontal_n_m = 0.0;
  double uniform_load_vertical_n_m = 0.0;
};

// @throws std::invalid_argument naming the field if segments is out of range or a uniform load is
// not finite.
void validate_drag_tether_options(const DragTetherOptions& options);

// Outcome of the forward map.
struct DragTetherSpan {
  double horizontal_m;               // l [m]
  double vertical_m;                 // h [m]
  TetherSpanJacobian jacobian;       // d(l, h)/d(H, V) [m/N] (not symmetric with drag: not conservative)
  double anchor_horizontal_force_n;  // Tx(0) [N]: the tether pulls the anchor with (Tx(0), Tz(0))
  double anchor_vertical_force_n;    // Tz(0) [N], 0 when part of the tether is on the ground
  double grounded_length_m;          // unstretched length on the ground [m]
  double drag_horizontal_n;          // resultant air force on the tether, x [N]
  double drag_vertical_n;            // resultant air force on the tether, z [N]
  // Force balance: (H, V) - anchor + (0, -w L) + drag + (0, w grounded_length) = 0 (the last term is
  // the ground's reaction), to rounding.
  bool converged;  // the inner solve for the vehicle height (the shear's load depends on it)
};

// The forward map (forces known, position wanted), for the quasi-static trim: the spans of the
// tether whose vehicle end carries H = horizontal_force_n and V = vertical_force_n in the wind
// U_ref = reference_wind_speed_m_s along +x (signed: for a vehicle upwind of the anchor pass
// -U_ref, the frame being mirrored). The load depends on the absolute height, which here is the
// unknown h: h is found by Newton on h = vertical_span(H, V; vehicle at h) (2-4 integrations, a
// few 1e-14 L), and the Jacobian includes that dependence (implicit function theorem).
// Without drag and with options.closed_form_without_drag: catenary_span() and
// catenary_span_jacobian() exactly. Domain: H > 0, V >= 0, finite; else every field NaN and
// converged = false. Does not validate the parameters (the solver's constructor does).
// Pure; never throws; no allocation.
DragTetherSpan drag_tether_span(const TetherProperties& properties, const TetherAirLoad& air_load,
                                double reference_wind_speed_m_s, double horizontal_force_n, double vertical_force_n,
                                const DragTetherOptions& options = {});

// Outcome of the inverse problem: everything TetherSolution reports (tension_at_anchor_n is
// |T(0)|; residual_m and converged as there, with the tolerance 1e-9 L), plus the anchor tension
// vector and the drag resultant. Every field finite for finite input of sane magnitude.
struct DragTetherSolution : TetherSolution {
  double anchor_horizontal_force_n;  // Tx(0) [N], in the tether's frame (multiply by sgn x_c)
  double anchor_vertical_force_n;    // Tz(0) [N]
  double drag_horizontal_n;          // air force on the tether, x [N] (tether's frame: times sgn x_c)
  double drag_vertical_n;            // air force on the tether, z [N]
  int integrations;                  // integrations of the tether (the cost; 0 when closed_form)
  // (iterations counts Newton steps, the warm start's first step from the kept derivatives too.)
  bool closed_form;                  // true: solved by the embedded TetherSolver (no drag)
};

// Solves the inverse problem: the forces (H, V) at the vehicle whose tether, integrated down from
// the vehicle at (l, h), ends at the anchor. Newton (shooting on the top tension) with the
// scheme's exact Jacobian, a backtracking line search on |residual|^2 and H, V kept positive by a
// fraction-to-the-boundary rule, as TetherSolver.
//   1. Warm start: the last converged solution's spans and their derivatives with respect to
//      (H, V, h, U_ref) are kept, so the first Newton step to the new target (a move of mm, a wind
//      ramp) costs no integration. Then up to two chord steps: an integration without
//      derivatives (about a fifth of the cost of one with them) checks the residual, and if it
//      misses the tolerance a Newton step with the kept derivatives follows. Between a flight's
//      right-hand sides one such integration is usually all a solve costs; the derivatives kept
//      are then an earlier solve's, which is harmless (a chord method: only the measured residual
//      decides convergence). If the chord stalls (a large move), one integration with
//      derivatives refreshes them, and a Newton step checked by an integration without follows.
//      No polishing step: the forces are accurate to the tolerance times the tangent stiffness.
//   2. Cold (after construction, reset(), or a failed warm start): from the elastic catenary under
//      the uniform load "weight + drag of the straight chord at mid-height", solved in the frame of
//      that load by a TetherSolver and turned back (exact for a uniform load); then the zero-drag
//      catenary (the embedded TetherSolver); then a straight stretched line.
// Iterations are capped (25 warm, 60 per cold attempt); non-convergence is reported
// (converged = false, residual_m, the best forces found), never thrown.
//   - No drag (C_n = C_t = 0 or U_ref = 0, closed_form_without_drag): delegated to the embedded
//     TetherSolver, bit-identical to it (closed_form = true; the drag-path warm start is kept).
//   - h <= 0: the tether can only lie on the ground, where it has no air load: delegated too.
//   - x_c < 0 (vehicle upwind of the anchor): solved in the mirrored frame with the wind reversed.
//   - With drag, a vehicle nearly above or upwind of the anchor, or low and far downwind, may need
//     H <= 0 (the drag blows the tether downwind past the vehicle; e.g. (900, 150) m in 10 m/s):
//     outside this model, converged = false. Upwind low-tension states (H < ~200 N) are not found
//     reliably from cold; very low, mostly grounded states in strong wind can have a second root.
//   - Non-finite input: converged = false, residual_m = +inf, the warm start kept.
// No heap allocation; no exceptions out of solve(); one solver per simulation.
class DragTetherSolver {
 public:
  // @throws std::invalid_argument if a property is not finite and > 0, or the air load or options
  // are invalid (the message names the field, the value and what is allowed).
  DragTetherSolver(const TetherProperties& properties, const TetherAirLoad& air_load,
                   const DragTetherOptions& options = {});

  DragTetherSolution solve(double horizontal_span_m, double vertical_span_m, double reference_wind_speed_m_s);

  // Forgets both warm starts: the next solve() starts cold.
  void reset();

  const TetherProperties& properties() const { return catenary_solver_.properties(); }
  const TetherAirLoad& air_load() const { return air_load_; }
  const DragTetherOptions& options() const { return options_; }

 private:
  TetherAirLoad air_load_;
  DragTetherOptions options_;
  TetherSolver catenary_solver_;  // the closed form, and the cold start with drag
  // Warm start of the drag path: the last converged forces, the target and wind they were solved
  // for, and the spans there with their derivatives by (H, V, h, U_ref).
  bool has_warm_start_ = false;
  double warm_horizontal_force_n_ = 0.0;
  double warm_vertical_force_n_ = 0.0;
  double warm_vertical_span_m_ = 0.0;
  double warm_wind_speed_m_s_ = 0.0;
  double warm_span_[2] = {0.0, 0.0};
  double warm_derivative_[2][4] = {{0.0, 0.0, 0.0, 0.0}, {0.0, 0.0, 0.0, 0.0}};
};

// The tether as a plant sees it (core/plant.h, core/reduced_order_model.h): the elastic catenary
// (TetherSolver, the seed's tether, bit for bit) when the parameters have no air load, else a
// DragTetherSolver in the mean wind's profile (`shear`, null: uniform) and the density at half the
// tether length (as the trim). One per plant (it keeps the solvers' warm starts); no allocation in
// solve(); never throws from solve().
class TetherStatics {
 public:
  // @throws std::invalid_argument (or ParameterError) for invalid tether or air-load parameters.
  TetherStatics(const AutogyroParameters& parameters, const WindShear* shear);

  // The tether's pull on a vehicle at (x, z) [m] (x signed: the vehicle pulled with
  // (-H sgn x, -V)), in a mean wind of `mean_wind_m_s` at the shear's reference height.
  TetherSolution solve(double horizontal_position_m, double altitude_m, double mean_wind_m_s) noexcept;

  bool has_air_load() const { return drag_.has_value(); }

 private:
  std::optional<TetherSolver> catenary_;
  std::optional<DragTetherSolver> drag_;
};

}  // namespace autogyro::core
