// The seed's adaptive estimator of the quadratic altitude-pitch curve (seed eqs. z_app .. max_beta,
// Algorithm 1; model.md 2.9):
//
//   z_c ~ -a beta^2 + b beta + c,   z_hat = -a_hat beta^2 + b_hat beta + c_hat,   e = z_c - z_hat
//   a_hat' = -(k1 e + sgn(e) 2 |e_amax| |beta| |beta'|) / beta^2
//   b_hat' =  (k2 e + sgn(e) |e_bmax| |beta'|) / beta
//   c_hat' =   k3 e
//   beta|zmax = b_hat / (2 a_hat)
//
// Algorithm 1 runs the law at each estimator sample in a fictitious inner time, with beta and beta'
// frozen, until |e| < 1e-5 m. Two implementations are offered:
//   - kClosedForm (default): the exact limit of that inner loop (model.md 2.9), one step;
//   - kIterate: the literal inner loop, forward Euler with a given inner step and iteration cap.
// beta is in radians, so a_hat is in m/rad^2 and b_hat in m/rad; 1/beta and 1/beta^2 are guarded
// by |beta| >= min_abs_pitch (0.5 deg by default).
//
// Thread safety: one estimator per simulation.
#pragma once

#include <string>

namespace autogyro::core {

enum class EstimatorMethod { kClosedForm, kIterate };

struct AdaptiveGains {
  double k1 = -0.0003;  // seed's final choice
  double k2 = -0.003;
  double k3 = 0.01;
  double e_amax = 0.0;  // bound on |a - a_hat| [m/rad^2]
  double e_bmax = 0.0;  // bound on |b - b_hat| [m/rad]
  EstimatorMethod method = EstimatorMethod::kClosedForm;
  double inner_step_s = 50.0;       // kIterate: inner Euler step (stable for k * step < 2)
  long max_inner_iterations = 1000000;
  double convergence_m = 1e-5;      // |e| below which Algorithm 1 stops
  double min_abs_pitch_rad = 0.008726646259971648;  // 0.5 deg
};

// @throws std::invalid_argument naming the field: non-finite gains, k = k1 + k2 + k3 <= 0 (the
// Lyapunov rate must be positive), negative bounds, a kIterate step with k * step >= 2 or <= 0.
void validate(const AdaptiveGains& gains);

struct QuadraticEstimate {
  double a = 0;  // m/rad^2
  double b = 0;  // m/rad
  double c = 0;  // m
  double altitude_at(double pitch_rad) const { return -a * pitch_rad * pitch_rad + b * pitch_rad + c; }
  bool concave() const { return a > 0; }
  double pitch_at_vertex() const { return b / (2 * a); }            // beta|zmax
  double vertex_altitude() const { return c + b * b / (4 * a); }    // z_hat at beta|zmax
};

// Fits the quadratic through three (beta, z) points exactly (e.g. equilibria around the maximum).
QuadraticEstimate fit_quadratic(const double pitch_rad[3], const double altitude_m[3]);

struct EstimatorUpdate {
  double error_before_m = 0;  // e on entry
  double error_after_m = 0;   // e after the update
  long inner_iterations = 0;  // 1 for the closed form
  bool converged = true;      // kIterate: false when the cap was hit
};

class AdaptiveEstimator {
 public:
  AdaptiveEstimator(const AdaptiveGains& gains, const QuadraticEstimate& initial);
  // One estimator sample with the measured altitude, pitch and pitch rate.
  EstimatorUpdate update(double altitude_m, double pitch_rad, double pitch_rate_rad_s);
  const QuadraticEstimate& estimate() const { return estimate_; }
  const AdaptiveGains& gains() const { return gains_; }

 private:
  AdaptiveGains gains_;
  QuadraticEstimate estimate_;
};

}  // namespace autogyro::core
