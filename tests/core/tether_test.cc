// Tests of the elastic catenary tether (core/tether.h) against references built here, independently
// of the code under test: a quadrature of the cable equilibrium equations, the parametric (cosh/sinh)
// inelastic catenary, Hooke's law for a hanging or straight rope, and the work/energy balance.
#include "core/tether.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/parameters.h"

namespace autogyro::core {
namespace {

// The default tether of model.md 2.2: 1000 m, 0.01 kg/m, EA = 4e5 N.
constexpr double kLength = 1000.0;
constexpr double kWeightPerLength = 0.01 * 9.81;
constexpr double kStiffness = 4.0e5;
constexpr double kWeight = kWeightPerLength * kLength;  // w L = 98.1 N
constexpr double kTolerance = 1e-9 * kLength;

TetherProperties default_tether() { return {kLength, kWeightPerLength, kStiffness}; }

double relative_error(double value, double reference) {
  return std::abs(value - reference) / std::max(std::abs(reference), 1e-300);
}

bool all_finite(const TetherSolution& s) {
  return std::isfinite(s.horizontal_force_n) && std::isfinite(s.vertical_force_n) &&
         std::isfinite(s.tension_at_vehicle_n) && std::isfinite(s.tension_at_anchor_n) &&
         std::isfinite(s.grounded_length_m) && !std::isnan(s.residual_m);
}

// ---- Reference 1: quadrature of the cable equations ------------------------------------------------
// Along the unstretched arc length s from the anchor, the tension components are (H, v(s)) with
// v(s) = V - w (L - s) on the suspended part; the element stretches by T/EA, so
//   dx/ds = (H/T)(1 + T/EA),  dz/ds = (v/T)(1 + T/EA),  T = sqrt(H^2 + v^2).
// The part with v < 0 would be below the ground: it lies flat (dx/ds = 1 + H/EA, tension H).
// Potential energy: strain T^2/(2 EA) per unit s plus gravity w z(s) = w (L - s) z'(s) after
// integrating by parts. Composite 5-point Gauss-Legendre.
struct CableIntegrals {
  double horizontal_m;
  double vertical_m;
  double potential_energy_j;
};

CableIntegrals integrate_cable(const TetherProperties& tether, double h_force, double v_force, int panels = 400) {
  const double length = tether.unstretched_length_m;
  const double w = tether.weight_per_length_n_m;
  const double stiffness = tether.axial_stiffness_n;
  const double touchdown = std::max(length - v_force / w, 0.0);
  CableIntegrals sum{touchdown * (1.0 + h_force / stiffness), 0.0, h_force * h_force * touchdown / (2.0 * stiffness)};
  constexpr std::array<double, 5> nodes = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                                           0.9061798459386640};
  constexpr std::array<double, 5> weights = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                                             0.4786286704993665, 0.2369268850561891};
  const double panel = (length - touchdown) / panels;
  for (int k = 0; k < panels; ++k) {
    const double middle = touchdown + (k + 0.5) * panel;
    for (int n = 0; n < 5; ++n) {
      const double s = middle + 0.5 * panel * nodes[n];
      const double v = v_force - w * (length - s);
      const double tension = std::sqrt(h_force * h_force + v * v);
      const double dz = v / tension + v / stiffness;
      const double dx = h_force / tension + h_force / stiffness;
      const double weight = 0.5 * panel * weights[n];
      sum.horizontal_m += weight * dx;
      sum.vertical_m += weight * dz;
      sum.potential_energy_j += weight * (tension * tension / (2.0 * stiffness) + w * (length - s) * dz);
    }
  }
  return sum;
}

// ---- Reference 2: the equations of wind-and-tether.md Appendix B, typed as printed ---------------
TetherSpan appendix_b_span(const TetherProperties& t, double h_force, double v_force) {
  const double w = t.weight_per_length_n_m;
  const double lu = t.unstretched_length_m;
  const double ea = t.axial_stiffness_n;
  const double hh = h_force;
  const double vv = v_force;
  if (vv >= w * lu) {
    return {(hh / w) * (std::asinh(vv / hh) - std::asinh((vv - w * lu) / hh)) + hh * lu / ea,
            (hh / w) * (std::sqrt(1.0 + (vv / hh) * (vv / hh)) -
                        std::sqrt(1.0 + ((vv - w * lu) / hh) * ((vv - w * lu) / hh))) +
                (vv * lu - w * lu * lu / 2.0) / ea};
  }
  const double lb = lu - vv / w;
  return {lb + (hh / w) * std::asinh(vv / hh) + hh * lu / ea,
          (hh / w) * (std::sqrt(1.0 + (vv / hh) * (vv / hh)) - 1.0) + vv * vv / (2.0 * ea * w)};
}

std::vector<double> log_grid(double lowest, double highest, int count) {
  std::vector<double> values;
  for (int i = 0; i < count; ++i) values.push_back(lowest * std::pow(highest / lowest, double(i) / (count - 1)));
  return values;
}

// ---- The forward map ------------------------------------------------------------------------------

TEST(TetherCatenary, SpanMatchesQuadratureOfTheCableEquations) {
  const TetherProperties tether = default_tether();
  int checked = 0;
  for (double h_force : log_grid(5.0, 20000.0, 9)) {
    for (double v_force : log_grid(0.1 * kWeight, 30.0 * kWeight, 11)) {
      const TetherSpan span = catenary_span(tether, h_force, v_force);
      const CableIntegrals reference = integrate_cable(tether, h_force, v_force);
      EXPECT_LT(relative_error(span.horizontal_m, reference.horizontal_m), 1e-10) << h_force << " " << v_force;
      EXPECT_LT(std::abs(span.vertical_m - reference.vertical_m), 1e-10 * kLength) << h_force << " " << v_force;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 99);
}

TEST(TetherCatenary, SpanMatchesTheAppendixBEquationsAsPrinted) {
  for (const TetherProperties tether : {default_tether(), TetherProperties{100.0, 0.5, 1e7}}) {
    const double weight = tether.weight_per_length_n_m * tether.unstretched_length_m;
    for (double h_force : log_grid(1.0, 50000.0, 15)) {
      for (double v_force : log_grid(0.01 * weight, 100.0 * weight, 21)) {
        const TetherSpan span = catenary_span(tether, h_force, v_force);
        const TetherSpan printed = appendix_b_span(tether, h_force, v_force);
        const double scale = tether.unstretched_length_m;
        EXPECT_NEAR(span.horizontal_m, printed.horizontal_m, 1e-11 * scale) << h_force << " " << v_force;
        EXPECT_NEAR(span.vertical_m, printed.vertical_m, 1e-11 * scale) << h_force << " " << v_force;
      }
    }
  }
}

// The inelastic catenary in its parametric form: z = a [cosh((x - x_v)/a) - cosh(x_v/a)], a = H/w,
// with the lowest point at x_v <= 0 (fully suspended), or lying on the ground up to the touchdown
// x_t and z = a [cosh((x - x_t)/a) - 1] beyond it. Arc lengths and slopes from sinh.
struct InelasticCase {
  double h_force;
  double length;
  double horizontal_m;
  double vertical_m;
  double v_force;
};

InelasticCase suspended_case(double w, double h_force, double horizontal_m, double vertex_x) {
  const double a = h_force / w;
  return {h_force, a * (std::sinh((horizontal_m - vertex_x) / a) - std::sinh(-vertex_x / a)), horizontal_m,
          a * (std::cosh((horizontal_m - vertex_x) / a) - std::cosh(-vertex_x / a)),
          h_force * std::sinh((horizontal_m - vertex_x) / a)};
}

InelasticCase grounded_case(double w, double h_force, double horizontal_m, double touchdown_x) {
  const double a = h_force / w;
  const double suspended = a * std::sinh((horizontal_m - touchdown_x) / a);
  return {h_force, touchdown_x + suspended, horizontal_m, a * (std::cosh((horizontal_m - touchdown_x) / a) - 1.0),
          w * suspended};
}

TEST(TetherCatenary, VeryStiffTetherReproducesTheParametricInelasticCatenary) {
  const double w = kWeightPerLength;
  std::vector<InelasticCase> cases;
  for (double h_force : {20.0, 100.0, 400.0, 2000.0}) {
    const double a = h_force / w;
    for (double vertex : {0.0, 0.05, 0.3, 1.5}) cases.push_back(suspended_case(w, h_force, 700.0, -vertex * a));
    for (double touchdown_x : {1.0, 100.0, 400.0}) cases.push_back(grounded_case(w, h_force, 600.0, touchdown_x));
  }
  // The forward map: the elastic spans differ from the inelastic ones by the stretch, < T L/EA.
  for (const double stiffness : {1e9, 1e12}) {
    for (const InelasticCase& c : cases) {
      if (stiffness < 1e10 && std::hypot(c.h_force, c.v_force) > 500.0) continue;  // keep T/EA < 5e-7
      const TetherProperties tether{c.length, w, stiffness};
      const TetherSpan span = catenary_span(tether, c.h_force, c.v_force);
      EXPECT_LT(relative_error(span.horizontal_m, c.horizontal_m), 1e-6) << c.h_force << " L=" << c.length;
      EXPECT_LT(relative_error(span.vertical_m, c.vertical_m), 1e-6) << c.h_force << " L=" << c.length;
    }
  }
  // The inverse: near the taut limit the forces amplify a stretch of T L/EA by the ratio of the
  // axial to the sag stiffness (about 1e4 for the 2 kN cases), so the solver is checked at EA = 1e15.
  for (const InelasticCase& c : cases) {
    TetherSolver solver(TetherProperties{c.length, w, 1e15});
    const TetherSolution solution = solver.solve(c.horizontal_m, c.vertical_m);
    ASSERT_TRUE(solution.converged) << c.h_force << " L=" << c.length;
    EXPECT_LT(relative_error(solution.horizontal_force_n, c.h_force), 1e-6) << c.h_force << " L=" << c.length;
    EXPECT_LT(relative_error(solution.vertical_force_n, c.v_force), 1e-6) << c.h_force << " L=" << c.length;
    if (std::abs(c.v_force - w * c.length) > 1e-6 * c.v_force) {  // vertex = 0 sits on the switch
      EXPECT_EQ(solution.grounded_length_m > 0.0, c.v_force < w * c.length) << c.h_force << " L=" << c.length;
    }
  }
}

TEST(TetherCatenary, TheSuspendedCableRelationsHoldForAVeryStiffTether) {
  // l = (H/w)[asinh(V/H) - asinh((V-wL)/H)], h = (H/w)[sqrt(1+(V/H)^2) - sqrt(1+((V-wL)/H)^2)].
  const TetherProperties tether{kLength, kWeightPerLength, 1e12};
  for (double h_force : {10.0, 300.0, 5000.0}) {
    for (double v_force : {kWeight, 1.5 * kWeight, 10.0 * kWeight}) {
      const double a = h_force / kWeightPerLength;
      const double l = a * (std::asinh(v_force / h_force) - std::asinh((v_force - kWeight) / h_force));
      const double h = a * (std::hypot(1.0, v_force / h_force) - std::hypot(1.0, (v_force - kWeight) / h_force));
      const TetherSpan span = catenary_span(tether, h_force, v_force);
      EXPECT_LT(relative_error(span.horizontal_m, l), 1e-6);
      EXPECT_LT(relative_error(span.vertical_m, h), 1e-6);
    }
  }
}

TEST(TetherCatenary, ContinuousAcrossTheGroundContactSwitch) {
  const TetherProperties tether = default_tether();
  for (double h_force : {1.0, 30.0, 500.0, 20000.0}) {
    const TetherSpan below = catenary_span(tether, h_force, kWeight * (1.0 - 1e-9));
    const TetherSpan at = catenary_span(tether, h_force, kWeight);
    const TetherSpan above = catenary_span(tether, h_force, kWeight * (1.0 + 1e-9));
    EXPECT_LT(relative_error(below.horizontal_m, above.horizontal_m), 1e-6);
    EXPECT_LT(relative_error(below.vertical_m, above.vertical_m), 1e-6);
    EXPECT_LT(relative_error(at.vertical_m, below.vertical_m), 1e-6);
    // Slopes too (C^1): one-sided differences on each side agree with each other.
    const double dv = 1e-6 * h_force;  // the curvature jumps at the switch on the scale of H
    const TetherSpan far_below = catenary_span(tether, h_force, kWeight - dv);
    const TetherSpan far_above = catenary_span(tether, h_force, kWeight + dv);
    const double slope_below = (at.vertical_m - far_below.vertical_m) / dv;
    const double slope_above = (far_above.vertical_m - at.vertical_m) / dv;
    EXPECT_LT(relative_error(slope_below, slope_above), 1e-3) << h_force;
    const TetherSpanJacobian j_below = catenary_span_jacobian(tether, h_force, kWeight * (1.0 - 1e-12));
    const TetherSpanJacobian j_above = catenary_span_jacobian(tether, h_force, kWeight * (1.0 + 1e-12));
    EXPECT_LT(relative_error(j_below.horizontal_by_horizontal_force, j_above.horizontal_by_horizontal_force), 1e-6);
    EXPECT_LT(relative_error(j_below.horizontal_by_vertical_force, j_above.horizontal_by_vertical_force), 1e-6);
    EXPECT_LT(relative_error(j_below.vertical_by_vertical_force, j_above.vertical_by_vertical_force), 1e-6);
  }
}

TEST(TetherCatenary, JacobianMatchesFiniteDifferencesAndIsSymmetricPositiveDefinite) {
  const TetherProperties tether = default_tether();
  for (double h_force : log_grid(0.5, 20000.0, 12)) {
    for (double v_force : log_grid(0.05 * kWeight, 50.0 * kWeight, 15)) {
      const TetherSpanJacobian j = catenary_span_jacobian(tether, h_force, v_force);
      const double dh = 1e-5 * h_force;
      const double dv = 1e-5 * v_force;
      const TetherSpan hp = catenary_span(tether, h_force + dh, v_force);
      const TetherSpan hm = catenary_span(tether, h_force - dh, v_force);
      const TetherSpan vp = catenary_span(tether, h_force, v_force + dv);
      const TetherSpan vm = catenary_span(tether, h_force, v_force - dv);
      const double scale = std::max({std::abs(j.horizontal_by_horizontal_force), std::abs(j.vertical_by_vertical_force),
                                     std::abs(j.horizontal_by_vertical_force)});
      const double tolerance = 1e-6 * scale;
      EXPECT_NEAR(j.horizontal_by_horizontal_force, (hp.horizontal_m - hm.horizontal_m) / (2 * dh), tolerance);
      EXPECT_NEAR(j.vertical_by_horizontal_force, (hp.vertical_m - hm.vertical_m) / (2 * dh), tolerance);
      EXPECT_NEAR(j.horizontal_by_vertical_force, (vp.horizontal_m - vm.horizontal_m) / (2 * dv), tolerance);
      EXPECT_NEAR(j.vertical_by_vertical_force, (vp.vertical_m - vm.vertical_m) / (2 * dv), tolerance);
      EXPECT_DOUBLE_EQ(j.horizontal_by_vertical_force, j.vertical_by_horizontal_force);
      EXPECT_GT(j.horizontal_by_horizontal_force, 0.0);
      EXPECT_GT(j.horizontal_by_horizontal_force * j.vertical_by_vertical_force -
                    j.horizontal_by_vertical_force * j.vertical_by_horizontal_force,
                0.0)
          << h_force << " " << v_force;
    }
  }
}

TEST(TetherCatenary, OutsideTheDomainGivesNaN) {
  const TetherProperties tether = default_tether();
  EXPECT_TRUE(std::isnan(catenary_span(tether, 0.0, 50.0).horizontal_m));
  EXPECT_TRUE(std::isnan(catenary_span(tether, -1.0, 50.0).vertical_m));
  EXPECT_TRUE(std::isnan(catenary_span(tether, 10.0, -1.0).horizontal_m));
  EXPECT_TRUE(std::isnan(catenary_span_jacobian(tether, 10.0, std::numeric_limits<double>::infinity())
                             .vertical_by_vertical_force));
  // V = 0: the whole tether lies straight on the ground, stretched by H.
  const TetherSpan flat = catenary_span(tether, 4000.0, 0.0);
  EXPECT_DOUBLE_EQ(flat.horizontal_m, kLength * (1.0 + 4000.0 / kStiffness));
  EXPECT_DOUBLE_EQ(flat.vertical_m, 0.0);
}

TEST(TetherCatenary, PropertiesFromTheParameterSet) {
  const TetherProperties tether = tether_properties(AutogyroParameters{});
  EXPECT_DOUBLE_EQ(tether.unstretched_length_m, 1000.0);
  EXPECT_DOUBLE_EQ(tether.weight_per_length_n_m, 0.01 * 9.81);
  EXPECT_DOUBLE_EQ(tether.axial_stiffness_n, 4.0e5);
}

// ---- The inverse problem ---------------------------------------------------------------------------

TEST(TetherSolver, RejectsInvalidProperties) {
  EXPECT_THROW(TetherSolver(TetherProperties{0.0, 0.1, 1e5}), std::invalid_argument);
  EXPECT_THROW(TetherSolver(TetherProperties{1000.0, -0.1, 1e5}), std::invalid_argument);
  try {
    TetherSolver solver(TetherProperties{1000.0, 0.1, std::numeric_limits<double>::quiet_NaN()});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("axial_stiffness_n"), std::string::npos) << error.what();
  }
}

TEST(TetherSolver, ResidualsBelowToleranceOverTheReachableGrid) {
  const TetherProperties tether = default_tether();
  TetherSolver cold(tether);
  TetherSolver warm(tether);  // marched along the grid, warm-started from its neighbour
  int solved = 0;
  for (double l = 300.0; l <= 995.0 + 1e-9; l += 5.0) {
    for (double h = 50.0; h <= 990.0 + 1e-9; h += 5.0) {
      if (l + h < kLength + 1.0) continue;  // slack: the excess would have to pile up on the ground
      cold.reset();
      for (TetherSolver* solver : {&cold, &warm}) {
        const TetherSolution s = solver->solve(l, h);
        ASSERT_TRUE(s.converged) << "l=" << l << " h=" << h;
        ASSERT_LE(s.residual_m, kTolerance) << "l=" << l << " h=" << h;
        // The residual, recomputed from the printed equations.
        const TetherSpan printed = appendix_b_span(tether, s.horizontal_force_n, s.vertical_force_n);
        ASSERT_NEAR(printed.horizontal_m, l, kTolerance + 1e-11 * kLength) << "l=" << l << " h=" << h;
        ASSERT_NEAR(printed.vertical_m, h, kTolerance + 1e-11 * kLength) << "l=" << l << " h=" << h;
        ASSERT_GT(s.horizontal_force_n, 0.0);
        ASSERT_GT(s.vertical_force_n, 0.0);
      }
      ++solved;
    }
  }
  EXPECT_GT(solved, 15000);
}

TEST(TetherSolver, RecoversTheForcesOfTheForwardMap) {
  const TetherProperties tether = default_tether();
  TetherSolver solver(tether);
  for (double h_force : log_grid(10.0, 20000.0, 25)) {
    for (double v_force : log_grid(0.1 * kWeight, 30.0 * kWeight, 25)) {
      const TetherSpan span = catenary_span(tether, h_force, v_force);
      solver.reset();
      const TetherSolution s = solver.solve(span.horizontal_m, span.vertical_m);
      ASSERT_TRUE(s.converged) << h_force << " " << v_force;
      EXPECT_LT(relative_error(s.horizontal_force_n, h_force), 1e-7) << h_force << " " << v_force;
      EXPECT_LT(relative_error(s.vertical_force_n, v_force), 1e-7) << h_force << " " << v_force;
    }
  }
}

TEST(TetherSolver, ReportsTensionsAndGroundedLength) {
  const TetherProperties tether = default_tether();
  TetherSolver solver(tether);
  // Partly grounded: V = 40 N holds 40/w m up, the rest lies on the ground.
  const TetherSpan low = catenary_span(tether, 25.0, 40.0);
  const TetherSolution grounded = solver.solve(low.horizontal_m, low.vertical_m);
  ASSERT_TRUE(grounded.converged);
  EXPECT_NEAR(grounded.grounded_length_m, kLength - 40.0 / kWeightPerLength, 1e-6);
  EXPECT_NEAR(grounded.tension_at_vehicle_n, std::hypot(25.0, 40.0), 1e-6);
  EXPECT_NEAR(grounded.tension_at_anchor_n, 25.0, 1e-6);
  // Fully suspended.
  const TetherSpan high = catenary_span(tether, 300.0, 400.0);
  const TetherSolution suspended = solver.solve(high.horizontal_m, high.vertical_m);
  ASSERT_TRUE(suspended.converged);
  EXPECT_EQ(suspended.grounded_length_m, 0.0);
  EXPECT_NEAR(suspended.tension_at_vehicle_n, 500.0, 1e-6);
  EXPECT_NEAR(suspended.tension_at_anchor_n, std::hypot(300.0, 400.0 - kWeight), 1e-6);
}

TEST(TetherSolver, SolvedForcesAreContinuousAcrossTheGroundContactSwitch) {
  const TetherProperties tether = default_tether();
  TetherSolver solver(tether);
  for (double h_force : {5.0, 60.0, 800.0}) {
    const TetherSpan at = catenary_span(tether, h_force, kWeight);
    const double dz = 1e-9 * kLength;
    const TetherSolution below = solver.solve(at.horizontal_m, at.vertical_m - dz);
    const TetherSolution above = solver.solve(at.horizontal_m, at.vertical_m + dz);
    solver.reset();
    const TetherSolution exact = solver.solve(at.horizontal_m, at.vertical_m);
    ASSERT_TRUE(below.converged && above.converged && exact.converged);
    EXPECT_GT(below.grounded_length_m, 0.0) << "the switch was not crossed";
    EXPECT_EQ(above.grounded_length_m, 0.0) << "the switch was not crossed";
    EXPECT_LT(relative_error(below.horizontal_force_n, above.horizontal_force_n), 1e-6) << h_force;
    EXPECT_LT(relative_error(below.vertical_force_n, above.vertical_force_n), 1e-6) << h_force;
    // Over a larger step the change is the linear one, K dz, with K from the analytic Jacobian.
    const double step = 1e-5 * kLength;
    const TetherSolution far_below = solver.solve(at.horizontal_m, at.vertical_m - step);
    const TetherSolution far_above = solver.solve(at.horizontal_m, at.vertical_m + step);
    const TetherSpanJacobian j = catenary_span_jacobian(tether, h_force, kWeight);
    const double determinant = j.horizontal_by_horizontal_force * j.vertical_by_vertical_force -
                               j.horizontal_by_vertical_force * j.vertical_by_horizontal_force;
    const double k_vh = j.horizontal_by_horizontal_force / determinant;  // dV/dh
    const double k_hh = -j.horizontal_by_vertical_force / determinant;   // dH/dh
    EXPECT_NEAR(far_above.vertical_force_n - far_below.vertical_force_n, 2.0 * step * k_vh,
                1e-3 * std::abs(2.0 * step * k_vh)) << h_force;
    EXPECT_NEAR(far_above.horizontal_force_n - far_below.horizontal_force_n, 2.0 * step * k_hh,
                1e-3 * std::abs(2.0 * step * k_hh)) << h_force;
    EXPECT_LT(relative_error(exact.horizontal_force_n, h_force), 1e-9);
    EXPECT_LT(relative_error(exact.vertical_force_n, kWeight), 1e-9);
  }
}

TEST(TetherSolver, HighTensionGivesAStraightLineStretchedByHookesLaw) {
  const TetherProperties tether = default_tether();
  TetherSolver solver(tether);
  for (double elevation : {0.2, 0.7, 1.2}) {
    for (double strain : {0.02, 0.05, 0.1}) {  // 8, 20 and 40 kN
      const double chord = kLength * (1.0 + strain);
      const TetherSolution s = solver.solve(chord * std::cos(elevation), chord * std::sin(elevation));
      ASSERT_TRUE(s.converged);
      const double mean_tension = 0.5 * (s.tension_at_vehicle_n + s.tension_at_anchor_n);
      EXPECT_LT(relative_error(chord, kLength * (1.0 + mean_tension / kStiffness)), 1e-4)
          << elevation << " " << strain;
      EXPECT_LT(relative_error(mean_tension, kStiffness * strain), 2e-3) << elevation << " " << strain;
      // Along the chord: the mean of the end forces points along it.
      EXPECT_NEAR(std::atan2(s.vertical_force_n - 0.5 * kWeight, s.horizontal_force_n), elevation, 1e-4);
    }
  }
}

TEST(TetherSolver, NearlyVerticalTetherAboveTheAnchor) {
  const TetherProperties tether = default_tether();
  TetherSolver solver(tether);
  for (double stretch : {0.5, 1.0, 10.0}) {
    const double h = kLength + stretch;
    const TetherSolution s = solver.solve(0.0, h);  // l = max(|0|, 1e-4 m)
    ASSERT_TRUE(s.converged) << stretch;
    // A hanging rope: the tension grows by w per metre from T_a at the anchor, and the stretch is
    // (T_a L + w L^2/2)/EA, so the pull at the top is V = EA (h - L)/L + w L/2.
    const double pull_at_anchor = kStiffness * stretch / kLength - 0.5 * kWeight;
    EXPECT_LT(relative_error(s.vertical_force_n, pull_at_anchor + kWeight), 1e-8) << stretch;
    EXPECT_LT(relative_error(s.tension_at_anchor_n, pull_at_anchor), 1e-8) << stretch;
    EXPECT_EQ(s.grounded_length_m, 0.0);
    // Small H: a lateral offset x = (H/w) ln(V/V_a) + H L/EA of a tension-weighted vertical rope.
    const double expected_h_force =
        1e-4 / (std::log(s.vertical_force_n / pull_at_anchor) / kWeightPerLength + kLength / kStiffness);
    // (l = 1e-4 m is resolved to the solver's absolute tolerance, hence 1e-4 relative.)
    EXPECT_LT(relative_error(s.horizontal_force_n, expected_h_force), 1e-4) << stretch;
    EXPECT_LT(s.horizontal_force_n, 1e-2);
  }
  // A short offset from the vertical: the same Hooke's law along the chord.
  const double chord = std::hypot(0.5, kLength + 1.0);
  const TetherSolution offset = solver.solve(0.5, kLength + 1.0);
  ASSERT_TRUE(offset.converged);
  EXPECT_LT(relative_error(offset.tension_at_vehicle_n, kStiffness * (chord - kLength) / kLength + 0.5 * kWeight), 1e-6);
}

TEST(TetherSolver, WarmStartConvergesInAtMostThreeIterationsAfterASmallMove) {
  const TetherProperties tether = default_tether();
  const std::vector<std::pair<double, double>> positions = {
      {700.0, 600.0}, {900.0, 150.0}, {960.0, 60.0}, {400.0, 880.0}, {760.0, 660.0}, {1000.0, 300.0}};
  for (const auto& [l, h] : positions) {
    TetherSolver solver(tether);
    const TetherSolution first = solver.solve(l, h);
    ASSERT_TRUE(first.converged);
    // One integrator step of a few millimetres, then a few more.
    for (int step = 1; step <= 20; ++step) {
      const TetherSolution next = solver.solve(l + 0.003 * step, h - 0.002 * step);
      ASSERT_TRUE(next.converged) << l << " " << h;
      EXPECT_LE(next.iterations, 3) << l << " " << h << " step " << step;
    }
    // The same point again costs nothing.
    const TetherSolution again = solver.solve(l + 0.06, h - 0.04);
    EXPECT_LE(again.iterations, 1);
    // Cold and warm agree.
    TetherSolver cold_solver(tether);
    const TetherSolution cold = cold_solver.solve(l + 0.06, h - 0.04);
    ASSERT_TRUE(cold.converged);
    EXPECT_GT(cold.iterations, again.iterations);
    EXPECT_LT(relative_error(cold.horizontal_force_n, again.horizontal_force_n), 1e-9);
    EXPECT_LT(relative_error(cold.vertical_force_n, again.vertical_force_n), 1e-9);
  }
}

TEST(TetherSolver, ColdStartAndResetConvergeFromScratch) {
  const TetherProperties tether = default_tether();
  TetherSolver solver(tether);
  // A warm start from a very different state must not hurt either.
  ASSERT_TRUE(solver.solve(300.0, 950.0).converged);
  for (const auto& [l, h] : std::vector<std::pair<double, double>>{
           {950.0, 100.0}, {500.0, 500.5}, {1e-4, 1000.5}, {1020.0, 5.0}, {600.0, 800.0}, {50.0, 990.0}}) {
    const TetherSolution from_far = solver.solve(l, h);
    solver.reset();
    const TetherSolution cold = solver.solve(l, h);
    ASSERT_TRUE(from_far.converged && cold.converged) << l << " " << h;
    EXPECT_LT(cold.iterations, 60) << l << " " << h;
    EXPECT_LT(relative_error(cold.horizontal_force_n, from_far.horizontal_force_n), 1e-8) << l << " " << h;
    EXPECT_LT(relative_error(cold.vertical_force_n, from_far.vertical_force_n), 1e-8) << l << " " << h;
  }
}

TEST(TetherSolver, UnreachableAndDegenerateGeometriesStayFinite) {
  const TetherProperties tether = default_tether();
  TetherSolver solver(tether);
  // Far beyond the unstretched length: reached by stretching, with a large tension.
  for (const auto& [l, h] : std::vector<std::pair<double, double>>{{3000.0, 100.0}, {2000.0, 1500.0}, {1e5, 1e5}}) {
    const TetherSolution s = solver.solve(l, h);
    EXPECT_TRUE(all_finite(s)) << l << " " << h;
    if (s.converged) {
      const double strain = std::hypot(l, h) / kLength - 1.0;
      EXPECT_GT(s.tension_at_vehicle_n, 0.99 * kStiffness * strain) << l << " " << h;
    }
  }
  // Slack (l + h < L): the tether would have to pile up. No physical solution, still finite.
  for (const auto& [l, h] : std::vector<std::pair<double, double>>{{100.0, 100.0}, {1e-4, 500.0}, {999.0, 0.01}}) {
    const TetherSolution s = solver.solve(l, h);
    EXPECT_FALSE(s.converged) << l << " " << h;
    EXPECT_TRUE(all_finite(s)) << l << " " << h;
    EXPECT_GT(s.residual_m, kTolerance);
  }
  // At or below the anchor height.
  const TetherSolution on_ground_taut = solver.solve(1200.0, 0.0);
  EXPECT_TRUE(on_ground_taut.converged);
  EXPECT_NEAR(on_ground_taut.horizontal_force_n, kStiffness * 0.2, 1e-6);
  EXPECT_EQ(on_ground_taut.vertical_force_n, 0.0);
  EXPECT_EQ(on_ground_taut.grounded_length_m, kLength);
  for (const auto& [l, h] :
       std::vector<std::pair<double, double>>{{500.0, 0.0}, {800.0, -10.0}, {0.0, 0.0}, {1200.0, -1.0}}) {
    const TetherSolution s = solver.solve(l, h);
    EXPECT_FALSE(s.converged) << l << " " << h;
    EXPECT_TRUE(all_finite(s)) << l << " " << h;
  }
  const TetherSolution nan_input = solver.solve(std::numeric_limits<double>::quiet_NaN(), 500.0);
  EXPECT_FALSE(nan_input.converged);
  EXPECT_TRUE(all_finite(nan_input));
  // After all that, an ordinary position still solves.
  const TetherSolution ordinary = solver.solve(700.0, 600.0);
  EXPECT_TRUE(ordinary.converged);
}

TEST(TetherSolver, StiffnessByFiniteDifferencesIsTheInverseOfTheAnalyticJacobian) {
  const TetherProperties tether = default_tether();
  TetherSolver solver(tether);
  const double step = 1e-2;  // [m]
  for (const auto& [l, h] : std::vector<std::pair<double, double>>{
           {700.0, 600.0}, {900.0, 150.0}, {960.0, 60.0}, {400.0, 910.0}, {780.0, 660.0}, {600.0, 500.0}}) {
    const TetherSolution centre = solver.solve(l, h);
    ASSERT_TRUE(centre.converged);
    const TetherSolution lp = solver.solve(l + step, h);
    const TetherSolution lm = solver.solve(l - step, h);
    const TetherSolution hp = solver.solve(l, h + step);
    const TetherSolution hm = solver.solve(l, h - step);
    ASSERT_TRUE(lp.converged && lm.converged && hp.converged && hm.converged);
    // K = d(H, V)/d(l, h) by central differences.
    const double k_hl = (lp.horizontal_force_n - lm.horizontal_force_n) / (2 * step);
    const double k_vl = (lp.vertical_force_n - lm.vertical_force_n) / (2 * step);
    const double k_hh = (hp.horizontal_force_n - hm.horizontal_force_n) / (2 * step);
    const double k_vh = (hp.vertical_force_n - hm.vertical_force_n) / (2 * step);
    // The inverse of the flexibility d(l, h)/d(H, V).
    const TetherSpanJacobian j = catenary_span_jacobian(tether, centre.horizontal_force_n, centre.vertical_force_n);
    const double determinant = j.horizontal_by_horizontal_force * j.vertical_by_vertical_force -
                               j.horizontal_by_vertical_force * j.vertical_by_horizontal_force;
    const double inverse_hl = j.vertical_by_vertical_force / determinant;
    const double inverse_hh = -j.horizontal_by_vertical_force / determinant;
    const double inverse_vl = -j.vertical_by_horizontal_force / determinant;
    const double inverse_vh = j.horizontal_by_horizontal_force / determinant;
    const double scale = std::max({std::abs(inverse_hl), std::abs(inverse_hh), std::abs(inverse_vh)});
    EXPECT_NEAR(k_hl, inverse_hl, 1e-5 * scale) << l << " " << h;
    EXPECT_NEAR(k_hh, inverse_hh, 1e-5 * scale) << l << " " << h;
    EXPECT_NEAR(k_vl, inverse_vl, 1e-5 * scale) << l << " " << h;
    EXPECT_NEAR(k_vh, inverse_vh, 1e-5 * scale) << l << " " << h;
    // A force that derives from a potential has a symmetric stiffness.
    EXPECT_NEAR(k_hh, k_vl, 1e-5 * scale) << l << " " << h;
  }
}

TEST(TetherSolver, WorkDoneOnTheTetherEqualsTheChangeOfItsPotentialEnergy) {
  // Quasi-static and conservative (frictionless ground): moving the vehicle end from A to B does work
  // integral of (H dl + V dh) on the tether, which is stored as strain and gravitational energy.
  const TetherProperties tether = default_tether();
  TetherSolver solver(tether);
  struct Path {
    double l0, h0, l1, h1;
  };
  for (const Path& path : {Path{700.0, 600.0, 760.0, 640.0}, Path{950.0, 90.0, 780.0, 600.0},  // crosses V = wL
                           Path{500.0, 700.0, 300.0, 950.0}}) {
    constexpr int intervals = 800;  // Simpson's rule over the straight path (error ~1e-9 relative)
    double work = 0.0;
    TetherSolution a{};
    TetherSolution b{};
    for (int k = 0; k <= intervals; ++k) {
      const double t = double(k) / intervals;
      const TetherSolution s = solver.solve(path.l0 + t * (path.l1 - path.l0), path.h0 + t * (path.h1 - path.h0));
      ASSERT_TRUE(s.converged);
      const double power = s.horizontal_force_n * (path.l1 - path.l0) + s.vertical_force_n * (path.h1 - path.h0);
      const double simpson = (k == 0 || k == intervals) ? 1.0 : (k % 2 == 1 ? 4.0 : 2.0);
      work += simpson * power / (3.0 * intervals);
      if (k == 0) a = s;
      if (k == intervals) b = s;
    }
    const CableIntegrals start = integrate_cable(tether, a.horizontal_force_n, a.vertical_force_n, 2000);
    const CableIntegrals end = integrate_cable(tether, b.horizontal_force_n, b.vertical_force_n, 2000);
    // The quadrature places the ends where the solver says (the energy belongs to that state).
    EXPECT_NEAR(start.horizontal_m, path.l0, 1e-6);
    EXPECT_NEAR(end.vertical_m, path.h1, 1e-6);
    const double energy_change = end.potential_energy_j - start.potential_energy_j;
    EXPECT_NEAR(work, energy_change, 1e-7 * std::abs(energy_change))
        << path.l0 << "," << path.h0 << " -> " << path.l1 << "," << path.h1;
    if (path.l0 == 950.0) {
      EXPECT_TRUE(a.grounded_length_m > 0.0 && b.grounded_length_m == 0.0) << "the path must cross V = w L";
    }
  }
}

TEST(TetherSolver, OtherTetherStiffnessesAndLengths) {
  // The parameter ranges of model.md 2.2 (EA 1e5-1e7, mu_t 0.005-0.05) and a short stiff tether.
  for (const TetherProperties tether : {TetherProperties{1000.0, 0.005 * 9.81, 1e5}, TetherProperties{1000.0, 0.05 * 9.81, 1e7},
                                        TetherProperties{100.0, 0.01 * 9.81, 1e9}}) {
    TetherSolver solver(tether);
    const double length = tether.unstretched_length_m;
    for (double fl = 0.05; fl <= 1.1; fl += 0.05) {
      for (double fh = 0.05; fh <= 1.1; fh += 0.05) {
        if (fl + fh < 1.001) continue;
        solver.reset();
        const TetherSolution s = solver.solve(fl * length, fh * length);
        ASSERT_TRUE(s.converged) << fl << " " << fh << " EA=" << tether.axial_stiffness_n;
        const TetherSpan span = catenary_span(tether, s.horizontal_force_n, s.vertical_force_n);
        EXPECT_NEAR(span.horizontal_m, fl * length, 1e-9 * length);
        EXPECT_NEAR(span.vertical_m, fh * length, 1e-9 * length);
      }
    }
  }
}

}  // namespace
}  // namespace autogyro::core
