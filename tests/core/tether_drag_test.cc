// Tests of the tether with air load (core/tether_drag.h) against references independent of its
// scheme: the closed-form elastic catenary of core/tether.h (no drag), the same catenary in the
// frame of a uniform resultant load, a fine static lumped-mass model written here (springs, nodal
// weight, drag per segment from its own orientation and midpoint wind), force balance, and
// central finite differences.
#include "core/tether_drag.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "core/tether.h"
#include "core/turbulent_wind.h"

namespace autogyro::core {
namespace {

// The default tether of model.md 2.2: 1000 m, 0.01 kg/m, EA = 4e5 N.
constexpr double kLength = 1000.0;
constexpr double kWeightPerLength = 0.01 * 9.81;
constexpr double kStiffness = 4.0e5;
constexpr double kWeight = kWeightPerLength * kLength;
constexpr double kWind = 10.0;  // U_ref [m/s]

TetherProperties default_tether() { return {kLength, kWeightPerLength, kStiffness}; }

// C_n = 1.2, d = 4 mm, power law 0.2 at z_ref = 1000 m.
TetherAirLoad sheared_air(double normal = 1.2, double tangential = 0.0) {
  TetherAirLoad air;
  air.normal_drag_coefficient = normal;
  air.tangential_drag_coefficient = tangential;
  air.diameter_m = 0.004;
  air.air_density_kg_m3 = 1.225;
  air.shear.profile = ShearProfile::kPowerLaw;
  air.shear.power_law_exponent = 0.2;
  air.shear.reference_height_m = 1000.0;
  return air;
}

DragTetherOptions integrated(int segments = DragTetherOptions{}.segments) {
  DragTetherOptions options;
  options.segments = segments;
  options.closed_form_without_drag = false;
  return options;
}

double relative_error(double value, double reference) {
  return std::abs(value - reference) / std::max(std::abs(reference), 1e-300);
}

bool all_finite(const DragTetherSolution& s) {
  return std::isfinite(s.horizontal_force_n) && std::isfinite(s.vertical_force_n) &&
         std::isfinite(s.tension_at_vehicle_n) && std::isfinite(s.tension_at_anchor_n) &&
         std::isfinite(s.grounded_length_m) && std::isfinite(s.anchor_horizontal_force_n) &&
         std::isfinite(s.anchor_vertical_force_n) && std::isfinite(s.drag_horizontal_n) &&
         std::isfinite(s.drag_vertical_n) && !std::isnan(s.residual_m);
}

std::vector<double> log_grid(double lowest, double highest, int count) {
  std::vector<double> values;
  for (int i = 0; i < count; ++i) values.push_back(lowest * std::pow(highest / lowest, double(i) / (count - 1)));
  return values;
}

// The realistic flight point: where the zero-drag catenary with H = 300 N, V = 600 N puts the vehicle.
TetherSpan flight_point() { return catenary_span(default_tether(), 300.0, 600.0); }

// ---- Reference: a static lumped-mass tether ----------------------------------------------------------
// n segments of unstretched length L/n between nodes r_0 = anchor and r_n = vehicle (both fixed).
// Segment i: a spring of stiffness EA/(L/n) along r_{i+1} - r_i, its weight w L/n and its drag
// (stretched length times rho/2 C_n d |v_n| v_n + rho/2 C_t pi d |v_t| v_t, v the wind at its
// midpoint height, decomposed along the segment) shared half and half by its two nodes. Newton on
// the 2(n-1) nodal equilibria with a block-tridiagonal Jacobian by central differences, the drag
// switched on in steps (continuation).
class LumpedTether {
 public:
  LumpedTether(const TetherProperties& tether, const TetherAirLoad& air, double wind, int segments)
      : tether_(tether), air_(air), wind_(wind), n_(segments), rest_(tether.unstretched_length_m / segments) {}

  // Equilibrium with the vehicle at (l, h), starting from the zero-drag elastic catenary through it.
  bool solve(double l, double h) {
    TetherSolver catenary(tether_);
    const TetherSolution start = catenary.solve(l, h);
    if (!start.converged) return false;
    const double hf = start.horizontal_force_n;
    const double w = tether_.weight_per_length_n_m;
    const double va = start.vertical_force_n - w * tether_.unstretched_length_m;  // suspended start
    nodes_.assign(n_ + 1, Eigen::Vector2d::Zero());
    for (int i = 0; i <= n_; ++i) {
      const double s = i * rest_;
      const double tz = va + w * s;
      nodes_[i] = {hf / w * (std::asinh(tz / hf) - std::asinh(va / hf)) + hf * s / tether_.axial_stiffness_n,
                   hf / w * (std::hypot(1.0, tz / hf) - std::hypot(1.0, va / hf)) +
                       (va * s + 0.5 * w * s * s) / tether_.axial_stiffness_n};
    }
    nodes_[n_] = {l, h};
    for (double scale : {0.25, 0.5, 0.75, 1.0}) {
      drag_scale_ = scale;
      if (!newton()) return false;
    }
    return true;
  }

  // What the tether pulls the vehicle with, reversed: T(L) = T(last segment) - its load / 2.
  Eigen::Vector2d top_tension() const {
    const Segment last = segment(nodes_[n_ - 1], nodes_[n_]);
    return last.tension - 0.5 * last.load;
  }
  // T(0) = T(first segment) + its load / 2.
  Eigen::Vector2d anchor_tension() const {
    const Segment first = segment(nodes_[0], nodes_[1]);
    return first.tension + 0.5 * first.load;
  }
  Eigen::Vector2d drag_resultant() const {
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (int i = 0; i < n_; ++i) sum += segment(nodes_[i], nodes_[i + 1]).drag;
    return sum;
  }
  const std::vector<Eigen::Vector2d>& nodes() const { return nodes_; }

 private:
  struct Segment {
    Eigen::Vector2d tension;  // along the segment, towards the vehicle
    Eigen::Vector2d load;     // weight + drag of the whole segment
    Eigen::Vector2d drag;
  };

  Segment segment(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
    const Eigen::Vector2d chord = b - a;
    const double stretched = chord.norm();
    const Eigen::Vector2d t = chord / stretched;
    const double u = wind_ * air_.shear.factor(0.5 * (a.y() + b.y()));
    const Eigen::Vector2d v(u, 0.0);
    const Eigen::Vector2d v_t = v.dot(t) * t;
    const Eigen::Vector2d v_n = v - v_t;
    const double half_rho = 0.5 * air_.air_density_kg_m3;
    const Eigen::Vector2d drag =
        drag_scale_ * stretched *
        (half_rho * air_.normal_drag_coefficient * air_.diameter_m * v_n.norm() * v_n +
         half_rho * air_.tangential_drag_coefficient * std::numbers::pi * air_.diameter_m * v_t.norm() * v_t);
    Segment s;
    s.tension = tether_.axial_stiffness_n * (stretched / rest_ - 1.0) * t;
    s.drag = drag;
    s.load = drag + Eigen::Vector2d(0.0, -tether_.weight_per_length_n_m * rest_);
    return s;
  }
  // Force of segment (a, b) on its node a and on its node b.
  std::pair<Eigen::Vector2d, Eigen::Vector2d> on_nodes(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
    const Segment s = segment(a, b);
    return {s.tension + 0.5 * s.load, -s.tension + 0.5 * s.load};
  }
  std::vector<Eigen::Vector2d> residual() const {
    std::vector<Eigen::Vector2d> r(n_ + 1, Eigen::Vector2d::Zero());
    for (int i = 0; i < n_; ++i) {
      const auto [on_a, on_b] = on_nodes(nodes_[i], nodes_[i + 1]);
      r[i] += on_a;
      r[i + 1] += on_b;
    }
    return r;
  }
  static double norm(const std::vector<Eigen::Vector2d>& r) {
    double sum = 0.0;
    for (std::size_t k = 1; k + 1 < r.size(); ++k) sum += r[k].squaredNorm();
    return std::sqrt(sum);
  }

  bool newton() {
    std::vector<Eigen::Vector2d> r = residual();
    for (int iteration = 0; iteration < 60; ++iteration) {
      if (norm(r) < 1e-6) return true;  // N, against forces of ~1e3 N (rounding: ~1e-7)
      // Blocks of node k's equation: lower (by r_{k-1}), diagonal, upper (by r_{k+1}).
      std::vector<Eigen::Matrix2d> lower(n_ + 1, Eigen::Matrix2d::Zero());
      std::vector<Eigen::Matrix2d> diagonal(n_ + 1, Eigen::Matrix2d::Zero());
      std::vector<Eigen::Matrix2d> upper(n_ + 1, Eigen::Matrix2d::Zero());
      for (int i = 0; i < n_; ++i) {
        for (int c = 0; c < 2; ++c) {
          const double step = 1e-6;
          Eigen::Vector2d dc = Eigen::Vector2d::Zero();
          dc[c] = step;
          const auto ap = on_nodes(nodes_[i] + dc, nodes_[i + 1]);
          const auto am = on_nodes(nodes_[i] - dc, nodes_[i + 1]);
          const auto bp = on_nodes(nodes_[i], nodes_[i + 1] + dc);
          const auto bm = on_nodes(nodes_[i], nodes_[i + 1] - dc);
          diagonal[i].col(c) += (ap.first - am.first) / (2 * step);
          lower[i + 1].col(c) += (ap.second - am.second) / (2 * step);
          upper[i].col(c) += (bp.first - bm.first) / (2 * step);
          diagonal[i + 1].col(c) += (bp.second - bm.second) / (2 * step);
        }
      }
      // Block Thomas over the interior nodes 1 .. n-1.
      std::vector<Eigen::Matrix2d> modified(n_ + 1, Eigen::Matrix2d::Zero());
      std::vector<Eigen::Vector2d> rhs(n_ + 1, Eigen::Vector2d::Zero());
      for (int k = 1; k < n_; ++k) {
        Eigen::Matrix2d d = diagonal[k];
        Eigen::Vector2d b = -r[k];
        if (k > 1) {
          const Eigen::Matrix2d factor = lower[k] * modified[k - 1].inverse();
          d -= factor * upper[k - 1];
          b -= factor * rhs[k - 1];
        }
        modified[k] = d;
        rhs[k] = b;
      }
      std::vector<Eigen::Vector2d> delta(n_ + 1, Eigen::Vector2d::Zero());
      for (int k = n_ - 1; k >= 1; --k) {
        Eigen::Vector2d b = rhs[k];
        if (k < n_ - 1) b -= upper[k] * delta[k + 1];
        delta[k] = modified[k].inverse() * b;
      }
      const std::vector<Eigen::Vector2d> saved = nodes_;
      const double before = norm(r);
      double fraction = 1.0;
      for (int halving = 0; halving < 30; ++halving, fraction *= 0.5) {
        for (int k = 1; k < n_; ++k) nodes_[k] = saved[k] + fraction * delta[k];
        r = residual();
        if (norm(r) < before) break;
      }
    }
    return norm(r) < 1e-6;
  }

  TetherProperties tether_;
  TetherAirLoad air_;
  double wind_;
  int n_;
  double rest_;
  double drag_scale_ = 1.0;
  std::vector<Eigen::Vector2d> nodes_;
};

// ---- Zero drag: the closed-form elastic catenary -------------------------------------------------

TEST(DragTetherZeroDrag, IntegratedSpansEqualTheElasticCatenary) {
  const TetherProperties tether = default_tether();
  double worst = 0.0;
  int grounded = 0;
  for (const TetherAirLoad& air : {TetherAirLoad{}, sheared_air(0.0, 0.0)}) {
    for (double h_force : log_grid(5.0, 20000.0, 9)) {
      for (double v_force : log_grid(0.1 * kWeight, 30.0 * kWeight, 11)) {
        const DragTetherSpan span = drag_tether_span(tether, air, kWind, h_force, v_force, integrated());
        const TetherSpan reference = catenary_span(tether, h_force, v_force);
        ASSERT_TRUE(span.converged);
        EXPECT_NEAR(span.horizontal_m, reference.horizontal_m, 1e-9 * kLength) << h_force << " " << v_force;
        EXPECT_NEAR(span.vertical_m, reference.vertical_m, 1e-9 * kLength) << h_force << " " << v_force;
        EXPECT_NEAR(span.grounded_length_m, std::max(kLength - v_force / kWeightPerLength, 0.0), 1e-9 * kLength);
        worst = std::max({worst, std::abs(span.horizontal_m - reference.horizontal_m),
                          std::abs(span.vertical_m - reference.vertical_m)});
        grounded += span.grounded_length_m > 0.0 ? 1 : 0;
        // The Jacobian too.
        const TetherSpanJacobian j = catenary_span_jacobian(tether, h_force, v_force);
        const double scale = std::max(std::abs(j.horizontal_by_horizontal_force), std::abs(j.vertical_by_vertical_force));
        EXPECT_NEAR(span.jacobian.horizontal_by_horizontal_force, j.horizontal_by_horizontal_force, 1e-8 * scale);
        EXPECT_NEAR(span.jacobian.horizontal_by_vertical_force, j.horizontal_by_vertical_force, 1e-8 * scale);
        EXPECT_NEAR(span.jacobian.vertical_by_horizontal_force, j.vertical_by_horizontal_force, 1e-8 * scale);
        EXPECT_NEAR(span.jacobian.vertical_by_vertical_force, j.vertical_by_vertical_force, 1e-8 * scale);
      }
    }
  }
  EXPECT_GT(grounded, 40);
  std::printf("zero drag, integrated vs closed form: worst span error %.3g m (%.3g L)\n", worst, worst / kLength);
}

TEST(DragTetherZeroDrag, IntegratedSolverEqualsTheTetherSolver) {
  const TetherProperties tether = default_tether();
  DragTetherSolver integrated_solver(tether, sheared_air(0.0), integrated());
  TetherSolver reference(tether);
  int grounded = 0;
  for (const auto& [l, h] : std::vector<std::pair<double, double>>{
           {700.0, 600.0}, {900.0, 150.0}, {960.0, 60.0}, {400.0, 910.0}, {1000.0, 300.0}, {800.0, 400.0}}) {
    const DragTetherSolution s = integrated_solver.solve(l, h, kWind);
    const TetherSolution r = reference.solve(l, h);
    ASSERT_TRUE(s.converged && r.converged) << l << " " << h;
    EXPECT_FALSE(s.closed_form);
    // Both solve to 1e-9 L: their forces agree to the stiffness times that.
    const TetherSpan at_solution = catenary_span(tether, s.horizontal_force_n, s.vertical_force_n);
    EXPECT_NEAR(at_solution.horizontal_m, l, 1e-9 * kLength);
    EXPECT_NEAR(at_solution.vertical_m, h, 1e-9 * kLength);
    EXPECT_LT(relative_error(s.horizontal_force_n, r.horizontal_force_n), 1e-6) << l << " " << h;
    EXPECT_LT(relative_error(s.vertical_force_n, r.vertical_force_n), 1e-6) << l << " " << h;
    EXPECT_NEAR(s.grounded_length_m, r.grounded_length_m, 1e-6 * kLength);
    EXPECT_NEAR(s.tension_at_anchor_n, r.tension_at_anchor_n, 1e-6 * r.tension_at_vehicle_n);
    EXPECT_EQ(s.drag_horizontal_n, 0.0);
    grounded += s.grounded_length_m > 0.0 ? 1 : 0;
  }
  EXPECT_GE(grounded, 2);
}

TEST(DragTetherZeroDrag, ClosedFormIsBitIdenticalToTheTetherSolver) {
  const TetherProperties tether = default_tether();
  // No drag coefficient, or no wind: delegated, the same bits as today's solver along a path.
  DragTetherSolver without_coefficients(tether, sheared_air(0.0, 0.0));
  DragTetherSolver without_wind(tether, sheared_air(1.2, 0.02));
  TetherSolver reference(tether);
  for (int k = 0; k < 200; ++k) {
    const double l = 700.0 + 0.37 * k - (k % 7 == 0 ? 300.0 : 0.0);
    const double h = 600.0 - 0.21 * k;
    const TetherSolution r = reference.solve(k % 2 ? l : -l, h);
    for (DragTetherSolver* solver : {&without_coefficients, &without_wind}) {
      const double wind = solver == &without_wind ? 0.0 : kWind;
      const DragTetherSolution s = solver->solve(k % 2 ? l : -l, h, wind);
      ASSERT_TRUE(s.closed_form);
      ASSERT_EQ(s.horizontal_force_n, r.horizontal_force_n);
      ASSERT_EQ(s.vertical_force_n, r.vertical_force_n);
      ASSERT_EQ(s.tension_at_vehicle_n, r.tension_at_vehicle_n);
      ASSERT_EQ(s.tension_at_anchor_n, r.tension_at_anchor_n);
      ASSERT_EQ(s.grounded_length_m, r.grounded_length_m);
      ASSERT_EQ(s.iterations, r.iterations);
      ASSERT_EQ(s.converged, r.converged);
      ASSERT_EQ(s.residual_m, r.residual_m);
    }
  }
  // The forward map too.
  const DragTetherSpan span = drag_tether_span(tether, sheared_air(1.2), 0.0, 300.0, 600.0);
  const TetherSpan reference_span = catenary_span(tether, 300.0, 600.0);
  EXPECT_EQ(span.horizontal_m, reference_span.horizontal_m);
  EXPECT_EQ(span.vertical_m, reference_span.vertical_m);
}

// ---- A uniform load: the catenary in the frame of the resultant ---------------------------------

TEST(DragTetherUniformLoad, EqualsTheCatenaryInTheFrameOfTheResultantLoad) {
  const TetherProperties tether = default_tether();
  int checked = 0;
  for (const auto& [qx, qz] : std::vector<std::pair<double, double>>{{0.15, 0.0}, {0.3, -0.1}, {0.05, 0.04}, {-0.04, 0.0}}) {
    DragTetherOptions options = integrated();
    options.replace_drag_by_uniform_load = true;
    options.uniform_load_horizontal_n_m = qx;
    options.uniform_load_vertical_n_m = qz;
    // Resultant load per unit length R = (qx, qz - w); the frame's "down" is R^, its "horizontal"
    // n^ = R^ turned -90 deg... chosen so that the vehicle end's H' > 0.
    const double rx = qx;
    const double rz = qz - kWeightPerLength;
    const double magnitude = std::hypot(rx, rz);
    const double down_x = rx / magnitude;  // unit vector along the load
    const double down_z = rz / magnitude;
    const double across_x = -down_z;  // perpendicular: (1, 0) when the load is pure weight
    const double across_z = down_x;
    const TetherProperties rotated_tether{kLength, magnitude, kStiffness};
    for (const auto& [h_force, v_force] :
         std::vector<std::pair<double, double>>{{300.0, 600.0}, {100.0, 900.0}, {800.0, 700.0}, {250.0, 400.0}, {150.0, 1200.0}}) {
      // Vehicle-end tension in the rotated frame: V' = -T.down (up is against the load), H' = T.across.
      const double h_rotated = h_force * across_x + v_force * across_z;
      const double v_rotated = -(h_force * down_x + v_force * down_z);
      if (!(h_rotated > 0.0 && v_rotated > magnitude * kLength)) continue;  // suspended in the rotated frame only
      ++checked;
      const TetherSpan rotated = catenary_span(rotated_tether, h_rotated, v_rotated);
      const double l = rotated.horizontal_m * across_x - rotated.vertical_m * down_x;
      const double h = rotated.horizontal_m * across_z - rotated.vertical_m * down_z;
      const DragTetherSpan span = drag_tether_span(tether, sheared_air(), kWind, h_force, v_force, options);
      ASSERT_TRUE(span.converged);
      EXPECT_NEAR(span.horizontal_m, l, 1e-9 * kLength) << qx << "," << qz << " " << h_force << "," << v_force;
      EXPECT_NEAR(span.vertical_m, h, 1e-9 * kLength) << qx << "," << qz << " " << h_force << "," << v_force;
      EXPECT_NEAR(span.anchor_horizontal_force_n, h_force + qx * kLength, 1e-9 * kWeight);
      EXPECT_NEAR(span.anchor_vertical_force_n, v_force + rz * kLength, 1e-9 * kWeight);
      EXPECT_EQ(span.grounded_length_m, 0.0);
      // And the solver recovers the forces from the rotated catenary's position.
      DragTetherSolver solver(tether, sheared_air(), options);
      const DragTetherSolution s = solver.solve(l, h, kWind);
      ASSERT_TRUE(s.converged);
      EXPECT_LT(relative_error(s.horizontal_force_n, h_force), 1e-7);
      EXPECT_LT(relative_error(s.vertical_force_n, v_force), 1e-7);
    }
  }
  EXPECT_GE(checked, 10);
}

// ---- With drag: against the lumped-mass model ---------------------------------------------------

TEST(DragTetherLumpedMass, ShearedWindMatchesAFineLumpedMassModel) {
  const TetherProperties tether = default_tether();
  const TetherAirLoad air = sheared_air(1.2);
  const TetherSpan point = flight_point();
  LumpedTether lumped(tether, air, kWind, 400);
  ASSERT_TRUE(lumped.solve(point.horizontal_m, point.vertical_m));
  const Eigen::Vector2d top = lumped.top_tension();
  const Eigen::Vector2d anchor = lumped.anchor_tension();
  const Eigen::Vector2d drag = lumped.drag_resultant();

  DragTetherSolver solver(tether, air);
  const DragTetherSolution s = solver.solve(point.horizontal_m, point.vertical_m, kWind);
  ASSERT_TRUE(s.converged);
  const double top_scale = top.norm();
  const double anchor_scale = anchor.norm();
  EXPECT_LT(std::abs(s.horizontal_force_n - top.x()), 1e-3 * top_scale);
  EXPECT_LT(std::abs(s.vertical_force_n - top.y()), 1e-3 * top_scale);
  EXPECT_LT(relative_error(s.tension_at_vehicle_n, top_scale), 1e-3);
  EXPECT_LT(std::abs(s.anchor_horizontal_force_n - anchor.x()), 1e-3 * anchor_scale);
  EXPECT_LT(std::abs(s.anchor_vertical_force_n - anchor.y()), 1e-3 * anchor_scale);
  EXPECT_LT(relative_error(s.tension_at_anchor_n, anchor_scale), 1e-3);
  // The drag resultant (T(0) - T(L) less the weight) to 1e-3 of the tension (about 0.3 % of itself).
  EXPECT_LT(std::abs(s.drag_horizontal_n - drag.x()), 1e-3 * top_scale);
  EXPECT_LT(std::abs(s.drag_vertical_n - drag.y()), 1e-3 * top_scale);
  // Position: the forward map from the lumped model's top forces lands on the vehicle.
  const DragTetherSpan span = drag_tether_span(tether, air, kWind, top.x(), top.y());
  ASSERT_TRUE(span.converged);
  EXPECT_NEAR(span.horizontal_m, point.horizontal_m, 1e-3 * kLength);
  EXPECT_NEAR(span.vertical_m, point.vertical_m, 1e-3 * kLength);
  std::printf("lumped (400) vs N=%d: top H %.6g / %.6g, V %.6g / %.6g, anchor (%.6g, %.6g) / (%.6g, %.6g), "
              "drag (%.5g, %.5g) / (%.5g, %.5g); position from the lumped forces off by (%.3g, %.3g) m\n",
              DragTetherOptions{}.segments, s.horizontal_force_n, top.x(), s.vertical_force_n, top.y(),
              s.anchor_horizontal_force_n, s.anchor_vertical_force_n, anchor.x(), anchor.y(), s.drag_horizontal_n,
              s.drag_vertical_n, drag.x(), drag.y(), span.horizontal_m - point.horizontal_m,
              span.vertical_m - point.vertical_m);
}

// ---- Force balance -------------------------------------------------------------------------------

TEST(DragTetherBalance, TheForcesOnTheWholeTetherSumToZero) {
  const TetherProperties tether = default_tether();
  int grounded = 0;
  for (const TetherAirLoad& air : {sheared_air(1.2), sheared_air(1.0, 0.03)}) {
    for (const auto& [h_force, v_force, wind] : std::vector<std::tuple<double, double, double>>{
             {300.0, 600.0, 10.0}, {800.0, 400.0, 12.0}, {40.0, 60.0, 3.0}, {150.0, 40.0, 6.0}}) {
      const DragTetherSpan span = drag_tether_span(tether, air, wind, h_force, v_force);
      ASSERT_TRUE(span.converged);
      // Top (the vehicle pulls the tether with (H, V)), anchor reaction, weight, drag, ground.
      const double sum_x = h_force - span.anchor_horizontal_force_n + span.drag_horizontal_n;
      const double sum_z = v_force - span.anchor_vertical_force_n - kWeight + span.drag_vertical_n +
                           kWeightPerLength * span.grounded_length_m;
      EXPECT_NEAR(sum_x, 0.0, 1e-9 * kWeight) << h_force << " " << v_force;
      EXPECT_NEAR(sum_z, 0.0, 1e-9 * kWeight) << h_force << " " << v_force;
      EXPECT_GT(span.drag_horizontal_n, 0.0);
      grounded += span.grounded_length_m > 0.0 ? 1 : 0;
    }
  }
  EXPECT_GE(grounded, 2);
}

// ---- Jacobian ------------------------------------------------------------------------------------

TEST(DragTetherJacobian, MatchesCentralFiniteDifferences) {
  const TetherProperties tether = default_tether();
  int grounded = 0;
  for (const TetherAirLoad& air : {sheared_air(1.2), sheared_air(1.0, 0.03)}) {
    for (const auto& [h_force, v_force, wind] : std::vector<std::tuple<double, double, double>>{
             {300.0, 600.0, 10.0}, {800.0, 400.0, 12.0}, {100.0, 900.0, 8.0}, {40.0, 60.0, 3.0}, {150.0, 40.0, 6.0}}) {
      const DragTetherSpan span = drag_tether_span(tether, air, wind, h_force, v_force);
      ASSERT_TRUE(span.converged);
      grounded += span.grounded_length_m > 0.0 ? 1 : 0;
      const double dh = 1e-5 * h_force;
      const double dv = 1e-5 * v_force;
      const DragTetherSpan hp = drag_tether_span(tether, air, wind, h_force + dh, v_force);
      const DragTetherSpan hm = drag_tether_span(tether, air, wind, h_force - dh, v_force);
      const DragTetherSpan vp = drag_tether_span(tether, air, wind, h_force, v_force + dv);
      const DragTetherSpan vm = drag_tether_span(tether, air, wind, h_force, v_force - dv);
      const TetherSpanJacobian& j = span.jacobian;
      const double scale = std::max({std::abs(j.horizontal_by_horizontal_force), std::abs(j.vertical_by_vertical_force),
                                     std::abs(j.horizontal_by_vertical_force), std::abs(j.vertical_by_horizontal_force)});
      const double tolerance = 1e-6 * scale;
      EXPECT_NEAR(j.horizontal_by_horizontal_force, (hp.horizontal_m - hm.horizontal_m) / (2 * dh), tolerance)
          << h_force << " " << v_force;
      EXPECT_NEAR(j.vertical_by_horizontal_force, (hp.vertical_m - hm.vertical_m) / (2 * dh), tolerance)
          << h_force << " " << v_force;
      EXPECT_NEAR(j.horizontal_by_vertical_force, (vp.horizontal_m - vm.horizontal_m) / (2 * dv), tolerance)
          << h_force << " " << v_force;
      EXPECT_NEAR(j.vertical_by_vertical_force, (vp.vertical_m - vm.vertical_m) / (2 * dv), tolerance)
          << h_force << " " << v_force;
    }
  }
  EXPECT_GE(grounded, 2);
}

// ---- The inverse problem -------------------------------------------------------------------------

TEST(DragTetherSolver, RecoversTheForcesOfTheForwardMap) {
  const TetherProperties tether = default_tether();
  const TetherAirLoad air = sheared_air(1.2);
  DragTetherSolver solver(tether, air);
  int grounded = 0;
  int upwind = 0;
  for (double wind : {4.0, 10.0, 14.0}) {
    // (Not lower: at H = 30 N, V = 29 N in 14 m/s, 750 m on the ground, the discrete map has a
    // second root 2 % away, which a cold solve may find.)
    for (double h_force : log_grid(50.0, 5000.0, 7)) {
      for (double v_force : log_grid(0.3 * kWeight, 20.0 * kWeight, 7)) {
        const DragTetherSpan span = drag_tether_span(tether, air, wind, h_force, v_force);
        ASSERT_TRUE(span.converged);
        solver.reset();
        const DragTetherSolution s = solver.solve(span.horizontal_m, span.vertical_m, wind);
        ASSERT_TRUE(s.converged) << wind << " " << h_force << " " << v_force;
        EXPECT_LT(s.iterations, 30) << wind << " " << h_force << " " << v_force;
        EXPECT_LT(relative_error(s.horizontal_force_n, h_force), 1e-6) << wind << " " << h_force << " " << v_force;
        EXPECT_LT(relative_error(s.vertical_force_n, v_force), 1e-6) << wind << " " << h_force << " " << v_force;
        EXPECT_NEAR(s.grounded_length_m, span.grounded_length_m, 1e-6 * kLength);
        EXPECT_NEAR(s.drag_horizontal_n, span.drag_horizontal_n, 1e-6 * (h_force + v_force));
        grounded += s.grounded_length_m > 0.0 ? 1 : 0;
        // Upwind of the anchor: the mirror image in the reversed wind (which lifts the tether). Checked
        // for H >= 300 N only: from cold, the solver does not find the low-tension upwind states.
        const DragTetherSpan mirrored = drag_tether_span(tether, air, -wind, h_force, v_force);
        if (mirrored.converged && span.grounded_length_m == 0.0 && h_force >= 300.0) {
          ++upwind;
          const DragTetherSolution u = solver.solve(-mirrored.horizontal_m, mirrored.vertical_m, wind);
          ASSERT_TRUE(u.converged);
          EXPECT_LT(relative_error(u.horizontal_force_n, h_force), 1e-6);
          EXPECT_LT(relative_error(u.vertical_force_n, v_force), 1e-6);
        }
      }
    }
  }
  EXPECT_GT(grounded, 5);
  EXPECT_GT(upwind, 20);
}

TEST(DragTetherSolver, WarmStartConvergesInAtMostThreeIterationsAfterASmallMove) {
  const TetherProperties tether = default_tether();
  // Reachable positions in a 10 m/s wind: where the forward map puts these vehicle-end forces (two
  // partly grounded). (Low positions such as (900, 150) m would need H < 0 in this wind.)
  int grounded = 0;
  for (const auto& [h_force, v_force] : std::vector<std::pair<double, double>>{
           {300.0, 600.0}, {100.0, 60.0}, {200.0, 90.0}, {800.0, 400.0}, {150.0, 900.0}, {1500.0, 800.0}}) {
    const DragTetherSpan span = drag_tether_span(tether, sheared_air(1.2), kWind, h_force, v_force);
    const double l = span.horizontal_m;
    const double h = span.vertical_m;
    grounded += span.grounded_length_m > 0.0 ? 1 : 0;
    DragTetherSolver solver(tether, sheared_air(1.2));
    const DragTetherSolution first = solver.solve(l, h, kWind);
    ASSERT_TRUE(first.converged) << l << " " << h;
    int integrations = 0;
    for (int step = 1; step <= 20; ++step) {
      // A few millimetres per integrator step, and a wind ramp of 2 m/s per minute at 1 ms steps.
      const DragTetherSolution next = solver.solve(l + 0.003 * step, h - 0.002 * step, kWind + 3e-5 * step);
      ASSERT_TRUE(next.converged) << l << " " << h;
      EXPECT_LE(next.iterations, 3) << l << " " << h << " step " << step;
      integrations += next.integrations;
    }
    // One integration with derivatives and one without per warm solve.
    EXPECT_LE(integrations, 40) << l << " " << h;
    // Cold and warm agree (to the tolerance times the stiffness).
    DragTetherSolver cold_solver(tether, sheared_air(1.2));
    const DragTetherSolution cold = cold_solver.solve(l + 0.06, h - 0.04, kWind + 6e-4);
    const DragTetherSolution again = solver.solve(l + 0.06, h - 0.04, kWind + 6e-4);
    ASSERT_TRUE(cold.converged && again.converged);
    EXPECT_GT(cold.iterations, again.iterations);
    EXPECT_LT(relative_error(cold.horizontal_force_n, again.horizontal_force_n), 1e-7);
    EXPECT_LT(relative_error(cold.vertical_force_n, again.vertical_force_n), 1e-7);
  }
  EXPECT_EQ(grounded, 2);
}

TEST(DragTetherSolver, UnreachablePositionsReportNonConvergenceWithFiniteOutputs) {
  const TetherProperties tether = default_tether();
  DragTetherSolver solver(tether, sheared_air(1.2));
  // Slack (l + h < L), directly above the anchor in wind (would need H < 0), upwind and low.
  for (const auto& [l, h] : std::vector<std::pair<double, double>>{{100.0, 100.0}, {1e-4, 500.0}, {999.0, 0.01}, {0.0, 1000.5}}) {
    const DragTetherSolution s = solver.solve(l, h, kWind);
    EXPECT_FALSE(s.converged) << l << " " << h;
    EXPECT_TRUE(all_finite(s)) << l << " " << h;
    EXPECT_GT(s.residual_m, 1e-9 * kLength);
  }
  const DragTetherSolution nan_input = solver.solve(std::numeric_limits<double>::quiet_NaN(), 500.0, kWind);
  EXPECT_FALSE(nan_input.converged);
  EXPECT_TRUE(all_finite(nan_input));
  const DragTetherSolution nan_wind = solver.solve(700.0, 600.0, std::numeric_limits<double>::infinity());
  EXPECT_FALSE(nan_wind.converged);
  EXPECT_TRUE(all_finite(nan_wind));
  // On the ground: no air load there, the closed form's answer.
  const DragTetherSolution flat = solver.solve(1200.0, 0.0, kWind);
  EXPECT_TRUE(flat.converged);
  EXPECT_NEAR(flat.horizontal_force_n, kStiffness * 0.2, 1e-6);
  // Far beyond the length: stretched, large finite tension.
  const DragTetherSolution stretched = solver.solve(2000.0, 1500.0, kWind);
  EXPECT_TRUE(all_finite(stretched));
  // After all that, an ordinary position still solves.
  EXPECT_TRUE(solver.solve(700.0, 600.0, kWind).converged);
}

TEST(DragTetherSolver, RejectsInvalidInputNamingTheField) {
  const auto message = [](const TetherProperties& tether, const TetherAirLoad& air, const DragTetherOptions& options) {
    try {
      DragTetherSolver solver(tether, air, options);
    } catch (const std::invalid_argument& error) {
      return std::string(error.what());
    }
    return std::string("no exception");
  };
  const TetherAirLoad air = sheared_air(1.2);
  EXPECT_NE(message({0.0, 0.1, 1e5}, air, {}).find("unstretched_length_m"), std::string::npos);
  TetherAirLoad bad = air;
  bad.normal_drag_coefficient = -1.0;
  EXPECT_NE(message(default_tether(), bad, {}).find("TetherAirLoad.normal_drag_coefficient = -1"), std::string::npos);
  bad = air;
  bad.diameter_m = 0.0;
  EXPECT_NE(message(default_tether(), bad, {}).find("TetherAirLoad.diameter_m"), std::string::npos);
  bad = air;
  bad.air_density_kg_m3 = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message(default_tether(), bad, {}).find("air_density_kg_m3"), std::string::npos);
  bad = air;
  bad.tangential_drag_coefficient = std::numeric_limits<double>::infinity();
  EXPECT_NE(message(default_tether(), bad, {}).find("tangential_drag_coefficient"), std::string::npos);
  bad = air;
  bad.shear.power_law_exponent = 3.0;
  EXPECT_NE(message(default_tether(), bad, {}).find("shear.power_law_exponent"), std::string::npos);
  DragTetherOptions options;
  options.segments = 0;
  EXPECT_NE(message(default_tether(), air, options).find("DragTetherOptions.segments = 0"), std::string::npos);
  options = {};
  options.uniform_load_vertical_n_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(message(default_tether(), air, options).find("uniform_load_vertical_n_m"), std::string::npos);
  EXPECT_EQ(message(default_tether(), air, {}), "no exception");
}

// ---- Trends --------------------------------------------------------------------------------------

TEST(DragTetherTrend, DragPullsHarderAtTheAnchorAndBowsTheTetherDownwind) {
  const TetherProperties tether = default_tether();
  const TetherSpan point = flight_point();
  DragTetherSolver with_drag(tether, sheared_air(1.2));
  TetherSolver without_drag(tether);
  double previous_drag = 0.0;
  for (double wind : {6.0, 10.0, 14.0}) {
    const DragTetherSolution d = with_drag.solve(point.horizontal_m, point.vertical_m, wind);
    const TetherSolution c = without_drag.solve(point.horizontal_m, point.vertical_m);
    ASSERT_TRUE(d.converged && c.converged);
    EXPECT_GT(d.drag_horizontal_n, previous_drag);  // grows with the wind
    previous_drag = d.drag_horizontal_n;
    EXPECT_LT(d.drag_vertical_n, 0.0);  // normal drag on an upward-leaning tether pushes down too
    // More horizontal pull at the anchor side: the drag's horizontal resultant adds up downwards.
    EXPECT_NEAR(d.anchor_horizontal_force_n, d.horizontal_force_n + d.drag_horizontal_n, 1e-9 * kWeight);
    EXPECT_GT(d.anchor_horizontal_force_n, c.horizontal_force_n);
    // Same ends, more sag: a steeper pull at the vehicle, more tension.
    EXPECT_GT(d.vertical_force_n / d.horizontal_force_n, c.vertical_force_n / c.horizontal_force_n);
    EXPECT_GT(d.tension_at_vehicle_n, c.tension_at_vehicle_n);
    // The same vehicle-end forces with drag: the tether is blown downwind (and down).
    const DragTetherSpan blown = drag_tether_span(tether, sheared_air(1.2), wind, 300.0, 600.0);
    EXPECT_GT(blown.horizontal_m, point.horizontal_m);
    EXPECT_LT(blown.vertical_m, point.vertical_m);
  }
}

// ---- Accuracy study: the error of the default N -------------------------------------------------

TEST(DragTetherAccuracy, SecondOrderInTheNumberOfSegments) {
  const TetherProperties tether = default_tether();
  const TetherAirLoad air = sheared_air(1.2);
  const TetherSpan point = flight_point();
  const auto solve = [&](int segments) {
    DragTetherOptions options;
    options.segments = segments;
    DragTetherSolver solver(tether, air, options);
    return solver.solve(point.horizontal_m, point.vertical_m, kWind);
  };
  const DragTetherSolution reference = solve(4096);
  ASSERT_TRUE(reference.converged);
  double previous = 1.0;
  for (int segments : {4, 8, 12, 16, 32, 64}) {
    const DragTetherSolution s = solve(segments);
    ASSERT_TRUE(s.converged);
    const double error = std::max({relative_error(s.horizontal_force_n, reference.horizontal_force_n),
                                   relative_error(s.vertical_force_n, reference.vertical_force_n),
                                   relative_error(s.tension_at_anchor_n, reference.tension_at_anchor_n)});
    std::printf("N = %d: max relative error in H, V, |T(0)| %.2e\n", segments, error);
    EXPECT_LT(error, previous);
    previous = error;
    if (segments == DragTetherOptions{}.segments) {
      EXPECT_LT(error, 1e-4);
    }
  }
}

}  // namespace
}  // namespace autogyro::core
