#include "core/rotor_load_table.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

#include "core/autogyro_model.h"
#include "core/node_patch.h"
#include "core/periodic_blade.h"

namespace autogyro::core {
namespace {

constexpr double kReferenceRotorSpeed = 20.0;  // rad/s; the coefficients do not depend on it

constexpr double kReferenceWeight = 0.015;     // g / (Omega^2 R) of the second layer; the third at twice it

// The blade model with the weight parameter G = g_n / (Omega^2 R) at the reference speed (the shaft
// is vertical in the periodic solution, so gravity acts along -z_F).
AutogyroParameters with_weight(const AutogyroParameters& parameters, double weight) {
  AutogyroParameters copy = parameters;
  copy.gravity = weight * kReferenceRotorSpeed * kReferenceRotorSpeed * parameters.rotor_radius;
  return copy;
}

// One blade of a rotor on a vertical shaft at rest, at constant speed, in the air (mu, 0, lambda)
// Omega R; warm-started from the last solved point.
class PeriodicBlade {
 public:
  PeriodicBlade(const AutogyroModel& model, int azimuth_steps) : model_(model), steps_(azimuth_steps) {}

  RotorCoefficients solve(double advance_ratio, double inflow_ratio) {
    const AutogyroParameters& p = model_.parameters();
    const double tip_speed = kReferenceRotorSpeed * p.rotor_radius;
    wind_ = Vector3(advance_ratio * tip_speed, 0.0, inflow_ratio * tip_speed);
    // Newton on the periodic orbit: the one-revolution map theta -> Phi(theta) is nearly linear, so
    // (Phi' - I) by finite differences converges in two or three steps.
    Sums sums{};
    const double flap_step = 1e-6, rate_step = 1e-6 * kReferenceRotorSpeed;
    for (int iteration = 0; iteration < 20; ++iteration) {
      double end_flap = 0, end_rate = 0;
      sums = one_revolution(flap_, flap_rate_, end_flap, end_rate, true);
      const double r0 = end_flap - flap_, r1 = end_rate - flap_rate_;
      if (std::abs(r0) < 1e-12 && std::abs(r1) < 1e-10 * kReferenceRotorSpeed) break;
      double f_flap = 0, f_rate = 0, g_flap = 0, g_rate = 0;
      one_revolution(flap_ + flap_step, flap_rate_, f_flap, f_rate, false);
      one_revolution(flap_, flap_rate_ + rate_step, g_flap, g_rate, false);
      // J = dPhi/dx - I, columns from the perturbed revolutions.
      const double j00 = (f_flap - end_flap) / flap_step - 1.0, j10 = (f_rate - end_rate) / flap_step;
      const double j01 = (g_flap - end_flap) / rate_step, j11 = (g_rate - end_rate) / rate_step - 1.0;
      const double determinant = j00 * j11 - j01 * j10;
      if (!(std::abs(determinant) > 1e-14) || !std::isfinite(determinant)) {
        flap_ = end_flap;  // fall back to marching
        flap_rate_ = end_rate;
        continue;
      }
      flap_ -= (j11 * r0 - j01 * r1) / determinant;
      flap_rate_ -= (-j10 * r0 + j00 * r1) / determinant;
      if (!std::isfinite(flap_) || std::abs(flap_) > 1.0) {  // diverged: restart from a plain cone
        flap_ = 0.05;
        flap_rate_ = 0.0;
      }
    }
    const double density = p.air_density;
    const double force_scale = density * std::numbers::pi * p.rotor_radius * p.rotor_radius * tip_speed * tip_speed;
    const double moment_scale = force_scale * p.rotor_radius;
    const double blades = kBladesPerRotor;
    const double n = steps_;
    RotorCoefficients c;
    c.thrust = blades * sums.thrust_n / n / force_scale;
    c.h_force = blades * sums.h_force_n / n / force_scale;
    c.torque = blades * sums.shaft_torque_nm / n / moment_scale;
    // Q_beta of rotor 1's blades about C minus the moment of the hub force at r_A - r_C = (-l/2, 0, d).
    const double hub_force_moment = p.mast_height * c.h_force * force_scale + 0.5 * p.hub_separation * c.thrust * force_scale;
    c.pitch_moment = (blades * sums.pitch_moment_nm / n - hub_force_moment) / moment_scale;
    c.coning_rad = sums.flap_rad / n;
    c.longitudinal_flap_rad = -2.0 * sums.flap_cos_rad / n;
    c.lateral_flap_rad = -2.0 * sums.flap_sin_rad / n;
    return c;
  }

 private:
  using Sums = BladeRevolutionSums;

  // One revolution from (theta, rate) on the vertical shaft at the reference speed.
  Sums one_revolution(double theta, double rate, double& end_theta, double& end_rate, bool with_sums) const {
    const BladeAirflow air{0.0, kReferenceRotorSpeed, 0.0, wind_, model_.parameters().air_density};
    Sums sums;
    end_theta = theta;
    end_rate = rate;
    revolve_blade(model_, air, steps_, end_theta, end_rate, with_sums ? &sums : nullptr);
    return sums;
  }

  const AutogyroModel& model_;
  int steps_;
  Vector3 wind_ = Vector3::Zero();
  double flap_ = 0.05;
  double flap_rate_ = 0.0;
};

void check_axis(const std::vector<double>& nodes, const char* field) {
  bool ordered = nodes.size() >= 4;
  for (std::size_t k = 1; ordered && k < nodes.size(); ++k) ordered = nodes[k] > nodes[k - 1];
  for (double node : nodes) ordered = ordered && std::isfinite(node);
  if (!ordered) {
    throw std::invalid_argument(std::string("RotorLoadGrid.") + field + " has " + std::to_string(nodes.size()) +
                                " nodes or is not strictly increasing: expected at least 4 finite, increasing nodes");
  }
}

// The cubic Hermite basis on [0, 1], coefficients of t^0..t^3: value at the left node (h00), at
// the right node (h01), slope at the left node (h10) and at the right node (h11).
constexpr std::array<double, 4> kH00 = {1, 0, -3, 2}, kH01 = {0, 0, 3, -2}, kH10 = {0, 1, -2, 1}, kH11 = {0, 0, -1, 1};

}  // namespace

RotorLoadTable::HermiteAxis::HermiteAxis(const std::vector<double>& nodes) : nodes_(nodes) {
  const int n = static_cast<int>(nodes_.size());
  // The slope at node j as weights on three nodes (one-sided at the ends): slope(j) = sum w f.
  auto slope_stencil = [&](int j, int& first, double w[3]) {
    if (j == 0) {
      const double h1 = nodes_[1] - nodes_[0], h2 = nodes_[2] - nodes_[1];
      first = 0;
      w[0] = -(2 * h1 + h2) / (h1 * (h1 + h2));
      w[1] = (h1 + h2) / (h1 * h2);
      w[2] = -h1 / (h2 * (h1 + h2));
    } else if (j == n - 1) {
      const double h1 = nodes_[n - 2] - nodes_[n - 3], h2 = nodes_[n - 1] - nodes_[n - 2];
      first = n - 3;
      w[0] = h2 / (h1 * (h1 + h2));
      w[1] = -(h1 + h2) / (h1 * h2);
      w[2] = (2 * h2 + h1) / (h2 * (h1 + h2));
    } else {
      const double hl = nodes_[j] - nodes_[j - 1], hr = nodes_[j + 1] - nodes_[j];
      first = j - 1;
      w[0] = -hr / (hl * (hl + hr));
      w[1] = (hr - hl) / (hl * hr);
      w[2] = hl / (hr * (hl + hr));
    }
  };
  double smallest = nodes_.back() - nodes_.front();
  for (int k = 0; k + 1 < n; ++k) {
    Interval interval;
    const double width = nodes_[k + 1] - nodes_[k];
    smallest = std::min(smallest, width);
    interval.origin = nodes_[k];
    interval.inverse_width = 1.0 / width;
    interval.base = std::clamp(k - 1, 0, n - 4);
    auto add = [&](int node, const std::array<double, 4>& basis, double scale) {
      for (int power = 0; power < 4; ++power) interval.weight_polynomial[node - interval.base][power] += scale * basis[power];
    };
    add(k, kH00, 1.0);
    add(k + 1, kH01, 1.0);
    for (const auto& [j, basis] : {std::pair{k, kH10}, std::pair{k + 1, kH11}}) {
      int first = 0;
      double w[3];
      slope_stencil(j, first, w);
      for (int m = 0; m < 3; ++m) add(first + m, basis, width * w[m]);
    }
    intervals_.push_back(interval);
  }
  // Cells half the narrowest interval wide: a lookup starts at most one interval off.
  const double range = nodes_.back() - nodes_.front();
  const int cells = static_cast<int>(std::min(4096.0, std::ceil(2.0 * range / smallest)));
  cell_inverse_width_ = cells / range;
  interval_at_cell_.resize(static_cast<std::size_t>(cells));
  int k = 0;
  for (int cell = 0; cell < cells; ++cell) {
    const double left = nodes_.front() + cell / cell_inverse_width_;
    while (k < n - 2 && left >= nodes_[k + 1]) ++k;
    interval_at_cell_[static_cast<std::size_t>(cell)] = k;
  }
}

inline void RotorLoadTable::HermiteAxis::weights(double x, int& base, double weight[4]) const noexcept {
  const int n = static_cast<int>(nodes_.size());
  x = std::clamp(x, nodes_.front(), nodes_.back());
  const int cell = std::min(static_cast<int>((x - nodes_.front()) * cell_inverse_width_),
                            static_cast<int>(interval_at_cell_.size()) - 1);
  int k = interval_at_cell_[static_cast<std::size_t>(cell)];
  // The interval with nodes[k] <= x < nodes[k + 1] (the last one for x at the end).
  while (k > 0 && x < nodes_[k]) --k;
  while (k < n - 2 && x >= nodes_[k + 1]) ++k;
  const Interval& interval = intervals_[static_cast<std::size_t>(k)];
  const double t = (x - interval.origin) * interval.inverse_width;
  base = interval.base;
  for (int j = 0; j < 4; ++j) {
    const auto& c = interval.weight_polynomial[j];
    weight[j] = ((c[3] * t + c[2]) * t + c[1]) * t + c[0];
  }
}

RotorLoadGrid default_rotor_load_grid() {
  RotorLoadGrid grid;
  for (int k = 2; k < 6; ++k) grid.advance_ratio.push_back(0.01 * k);
  for (int k = 0; k < 20; ++k) grid.advance_ratio.push_back(0.06 + 0.015 * k);
  for (int k = 0; k <= 5; ++k) grid.advance_ratio.push_back(0.35 + 0.05 * k);
  for (int k = -5; k <= 12; ++k) grid.inflow_ratio.push_back(0.01 * k);
  return grid;
}

RotorCoefficients RotorLoadTable::solve_point(const AutogyroParameters& parameters, double advance_ratio,
                                              double inflow_ratio, double weight, int azimuth_steps) {
  const AutogyroModel model(with_weight(parameters, weight));
  PeriodicBlade blade(model, azimuth_steps);
  return blade.solve(advance_ratio, inflow_ratio);
}

RotorLoadTable::RotorLoadTable(const AutogyroParameters& parameters, const RotorLoadGrid& grid) : grid_(grid) {
  const auto start = std::chrono::steady_clock::now();
  check_axis(grid_.advance_ratio, "advance_ratio");
  check_axis(grid_.inflow_ratio, "inflow_ratio");
  patch_path_ = node_patch::fastest_path();
  advance_axis_ = HermiteAxis(grid_.advance_ratio);
  inflow_axis_ = HermiteAxis(grid_.inflow_ratio);
  if (!(grid_.advance_ratio.front() > 0)) {
    throw std::invalid_argument("RotorLoadGrid.advance_ratio starts at " + std::to_string(grid_.advance_ratio.front()) +
                                ": expected mu > 0");
  }
  if (grid_.azimuth_steps < 36) {
    throw std::invalid_argument("RotorLoadGrid.azimuth_steps = " + std::to_string(grid_.azimuth_steps) +
                                " is too coarse: expected >= 36");
  }
  const AutogyroModel weightless(with_weight(parameters, 0.0));
  const AutogyroModel weighted(with_weight(parameters, kReferenceWeight));
  const AutogyroModel heavier(with_weight(parameters, 2.0 * kReferenceWeight));
  PeriodicBlade blade(weightless, grid_.azimuth_steps), heavy_blade(weighted, grid_.azimuth_steps),
      heavier_blade(heavier, grid_.azimuth_steps);
  const std::size_t n_mu = grid_.advance_ratio.size(), n_lambda = grid_.inflow_ratio.size();
  values_.assign(n_mu * n_lambda * kChannels, 0.0);
  // Snake order: each point warm-starts from its neighbour.
  for (std::size_t i = 0; i < n_mu; ++i) {
    for (std::size_t step = 0; step < n_lambda; ++step) {
      const std::size_t j = i % 2 == 0 ? step : n_lambda - 1 - step;
      const RotorCoefficients c = blade.solve(grid_.advance_ratio[i], grid_.inflow_ratio[j]);
      const RotorCoefficients h = heavy_blade.solve(grid_.advance_ratio[i], grid_.inflow_ratio[j]);
      const RotorCoefficients k = heavier_blade.solve(grid_.advance_ratio[i], grid_.inflow_ratio[j]);
      // The quadratic in G through G = 0, a, 2a.
      const double a = kReferenceWeight;
      const std::array<double, 7> c0 = {c.thrust, c.h_force, c.torque, c.pitch_moment, c.coning_rad,
                                        c.longitudinal_flap_rad, c.lateral_flap_rad};
      const std::array<double, 7> c1 = {h.thrust, h.h_force, h.torque, h.pitch_moment, h.coning_rad,
                                        h.longitudinal_flap_rad, h.lateral_flap_rad};
      const std::array<double, 7> c2 = {k.thrust, k.h_force, k.torque, k.pitch_moment, k.coning_rad,
                                        k.longitudinal_flap_rad, k.lateral_flap_rad};
      double* node = &values_[(i * n_lambda + j) * kChannels];
      for (int coefficient = 0; coefficient < 7; ++coefficient) {
        // The loads and the coning first (kLoadChannels), then the flap harmonics.
        const int group = coefficient < 5 ? 5 : 2, first = coefficient < 5 ? 0 : kLoadChannels;
        const int index = coefficient < 5 ? coefficient : coefficient - 5;
        node[first + index] = c0[coefficient];
        node[first + group + index] = (4 * c1[coefficient] - 3 * c0[coefficient] - c2[coefficient]) / (2 * a);
        node[first + 2 * group + index] = (c2[coefficient] - 2 * c1[coefficient] + c0[coefficient]) / (2 * a * a);
      }
    }
  }
  build_time_s_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

bool RotorLoadTable::contains(double advance_ratio, double inflow_ratio) const noexcept {
  return advance_ratio >= grid_.advance_ratio.front() && advance_ratio <= grid_.advance_ratio.back() &&
         inflow_ratio >= grid_.inflow_ratio.front() && inflow_ratio <= grid_.inflow_ratio.back();
}

RotorCoefficients RotorLoadTable::at(double advance_ratio, double inflow_ratio, double weight,
                                     bool with_flap_harmonics) const noexcept {
  int base_mu = 0, base_lambda = 0;
  double w_mu[4], w_lambda[4];
  advance_axis_.weights(advance_ratio, base_mu, w_mu);
  inflow_axis_.weights(inflow_ratio, base_lambda, w_lambda);
  const std::size_t n_lambda = grid_.inflow_ratio.size();
  double out[kChannels] = {};
  node_patch::contract(&values_[(base_mu * n_lambda + base_lambda) * kChannels], n_lambda, w_mu, w_lambda,
                       with_flap_harmonics, out, patch_path_);
  // C = C_0 + G (C_1 + G C_2) per coefficient.
  auto in_weight = [&](int first, int group, int index) {
    return out[first + index] + weight * (out[first + group + index] + weight * out[first + 2 * group + index]);
  };
  RotorCoefficients c;
  c.thrust = in_weight(0, 5, 0);
  c.h_force = in_weight(0, 5, 1);
  c.torque = in_weight(0, 5, 2);
  c.pitch_moment = in_weight(0, 5, 3);
  c.coning_rad = in_weight(0, 5, 4);
  if (with_flap_harmonics) {
    c.longitudinal_flap_rad = in_weight(kLoadChannels, 2, 0);
    c.lateral_flap_rad = in_weight(kLoadChannels, 2, 1);
  }
  return c;
}

}  // namespace autogyro::core
