// Rotor-averaged (quasi-static flapping) loads of one rotor as nondimensional coefficients against
// the advance ratio mu and the inflow ratio lambda, tabulated once per parameter set from the
// periodic blade-element solution of the full model's blade (same elements, polars, hinge offset
// and flap dynamics as core/autogyro_model.h), and interpolated C^1 at run time.
//
// Table point (mu, lambda): the shaft is vertical and at rest, the rotor turns at a constant
// reference speed Omega_ref, the hub-relative air is (mu, 0, lambda) Omega_ref R in shaft axes
// (in-plane along x_F, through-flow up the shaft, the induced velocity included in lambda), and
// the flap angle of a blade is integrated (RK4, `azimuth_steps` per revolution) until periodic.
// The loads averaged over that revolution, summed over the rotor's blades, are
//   C_T = T / (rho pi R^2 (Omega R)^2)          thrust along z_F
//   C_H = H / (rho pi R^2 (Omega R)^2)          in-plane force along x_F (downwind of the disc)
//   C_Q = Q / (rho pi R^2 (Omega R)^2 R)        aerodynamic shaft torque (positive drives the rotor)
//   C_M = M / (rho pi R^2 (Omega R)^2 R)        pitching moment about the hub, about +Y (the
//                                               direction of +beta): the tilt of the flapping
//                                               blades' aerodynamic forces about the hub
// and the flap harmonics a0, a1, b1 [rad] (model.md 2.10 signs). Over one periodic revolution the
// blades' mean inertial force and moment vanish (their momentum is periodic), so these mean
// aerodynamic loads are exactly what the rotor passes to the frame on average.
//
// Scaling: the periodic flap solution in azimuth depends only on (mu, lambda), the Lock number,
// the geometry and the blade-weight parameter G = g cos(beta) / (Omega^2 R) (3e-3 to 5e-2 in flight:
// at low rotor speed the weight lowers the coning by 1-3 deg). The table holds each coefficient as
// a quadratic in G through periodic solutions at G = 0, 0.015 and 0.03 (gravity along -z_F):
// C(mu, lambda, G) = C_0 + G C_1 + G^2 C_2. The 1/rev part of the weight (g sin(beta) cos(psi)) is dropped. The
// coefficients are tabulated at the ground air density; loads scale with the local density, the
// flap response keeps the ground Lock number (exact for the default constant atmosphere, an
// approximation with ISA).
//
// Interpolation: tensor-product cubic Hermite with three-point finite-difference slopes on the
// (non-uniform) grid: C^1 in (mu, lambda), exact at the nodes. Queries outside the grid are
// clamped to its edge (counted by the caller through contains()). Each axis holds, per interval,
// the four nodes' cardinal weights as cubics in the interval's coordinate and a uniform index of
// its intervals, so a lookup neither searches nor divides; the sum over the 4 x 4 nodes is
// core/node_patch.h's.
//
// Thread safety: a RotorLoadTable is immutable after construction; at() is const, allocation-free
// and may be called from any number of threads. Flights share tables through core::ModelCache.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "core/node_patch.h"
#include "core/parameters.h"

namespace autogyro::core {

struct RotorCoefficients {
  double thrust = 0;        // C_T
  double h_force = 0;       // C_H
  double torque = 0;        // C_Q
  double pitch_moment = 0;  // C_M
  double coning_rad = 0;             // a0
  double longitudinal_flap_rad = 0;  // a1
  double lateral_flap_rad = 0;       // b1
};

struct RotorLoadGrid {
  std::vector<double> advance_ratio;  // strictly increasing, >= 4 nodes, > 0
  std::vector<double> inflow_ratio;   // strictly increasing, >= 4 nodes
  int azimuth_steps = 90;             // RK4 steps per revolution of the periodic solution (4 deg)
};

// mu 0.02-0.60 (every 0.015 where the vehicle flies, 0.06-0.35), lambda -0.05-0.12 every 0.01.
RotorLoadGrid default_rotor_load_grid();

class RotorLoadTable {
 public:
  // Builds the table (a few seconds for the default grid on one core; bench/reduced_model_bench.cc).
  // @throws ParameterError for invalid parameters; std::invalid_argument naming the grid field
  //         for a grid with too few or unordered nodes or azimuth_steps < 36.
  explicit RotorLoadTable(const AutogyroParameters& parameters, const RotorLoadGrid& grid = default_rotor_load_grid());

  // Interpolated coefficients at (mu, lambda) (clamped to the grid) and blade-weight parameter
  // G = g cos(beta) / (Omega^2 R). Without flap harmonics a1 and b1 are left 0 (the right-hand
  // side needs only the loads and the coning: a quarter less work). Never throws, no allocation.
  RotorCoefficients at(double advance_ratio, double inflow_ratio, double weight = 0.0,
                       bool with_flap_harmonics = true) const noexcept;
  bool contains(double advance_ratio, double inflow_ratio) const noexcept;

  // The periodic blade-element solution at one point, not interpolated (what a node holds).
  static RotorCoefficients solve_point(const AutogyroParameters& parameters, double advance_ratio, double inflow_ratio,
                                       double weight = 0.0, int azimuth_steps = 90);

  const RotorLoadGrid& grid() const { return grid_; }
  double build_time_s() const { return build_time_s_; }

 private:
  // Per node: C_T, C_H, C_Q, C_M, a0 at G = 0, their slopes and their curvatures in G (15) and a
  // zero (a whole number of SIMD pairs: kLoadChannels), then a1, b1 at G = 0, their slopes and
  // curvatures (6).
  static constexpr int kLoadChannels = node_patch::kLoadChannels;
  static constexpr int kChannels = node_patch::kNodeSize;

  // One axis: x -> the first of the four nodes that carry weight and their cardinal weights.
  class HermiteAxis {
   public:
    HermiteAxis() = default;
    explicit HermiteAxis(const std::vector<double>& nodes);  // >= 4 strictly increasing nodes
    // x is clamped to the nodes' range.
    void weights(double x, int& base, double weight[4]) const noexcept;

   private:
    struct Interval {
      double origin = 0, inverse_width = 0;
      int base = 0;
      std::array<std::array<double, 4>, 4> weight_polynomial{};  // [node - base][power of t]
    };
    std::vector<double> nodes_;
    std::vector<Interval> intervals_;
    std::vector<int> interval_at_cell_;  // the interval holding each uniform cell's left edge
    double cell_inverse_width_ = 0;
  };

  RotorLoadGrid grid_;
  HermiteAxis advance_axis_, inflow_axis_;
  node_patch::Path patch_path_ = node_patch::Path::kBaseline;
  std::vector<double> values_;  // node (i_mu, i_lambda) at [(i_mu * n_lambda + i_lambda) * kChannels]
  double build_time_s_ = 0;
};

}  // namespace autogyro::core
