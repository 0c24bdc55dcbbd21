#include "core/adaptive_estimator.h"

#include <cmath>
#include <stdexcept>

namespace autogyro::core {
namespace {

[[noreturn]] void refuse(const char* field, double value, const std::string& allowed) {
  throw std::invalid_argument(std::string(field) + " = " + std::to_string(value) + " is not allowed: expected " + allowed);
}

double sign(double value) { return value > 0 ? 1.0 : (value < 0 ? -1.0 : 0.0); }

}  // namespace

void validate(const AdaptiveGains& gains) {
  for (auto [name, value] : {std::pair{"k1", gains.k1}, {"k2", gains.k2}, {"k3", gains.k3}}) {
    if (!std::isfinite(value)) refuse(name, value, "a finite number");
  }
  const double k = gains.k1 + gains.k2 + gains.k3;
  if (!(k > 0)) refuse("k3", gains.k3, "k1 + k2 + k3 > 0 (the Lyapunov rate k must be positive)");
  if (!(gains.e_amax >= 0) || !std::isfinite(gains.e_amax)) refuse("e_amax", gains.e_amax, "a finite bound >= 0");
  if (!(gains.e_bmax >= 0) || !std::isfinite(gains.e_bmax)) refuse("e_bmax", gains.e_bmax, "a finite bound >= 0");
  if (!(gains.convergence_m > 0)) refuse("convergence_m", gains.convergence_m, "a tolerance > 0");
  if (!(gains.min_abs_pitch_rad > 0)) refuse("min_abs_pitch_deg", gains.min_abs_pitch_rad, "an angle > 0");
  if (gains.method == EstimatorMethod::kIterate) {
    if (!(gains.inner_step_s > 0) || !(k * gains.inner_step_s < 2)) {
      refuse("inner_step_s", gains.inner_step_s, "a step with 0 < (k1 + k2 + k3) * step < 2");
    }
    if (gains.max_inner_iterations < 1) refuse("max_inner_iterations", static_cast<double>(gains.max_inner_iterations), ">= 1");
  }
}

QuadraticEstimate fit_quadratic(const double pitch_rad[3], const double altitude_m[3]) {
  // Lagrange form of the interpolating parabola z = p2 beta^2 + p1 beta + p0; a = -p2.
  const double x0 = pitch_rad[0], x1 = pitch_rad[1], x2 = pitch_rad[2];
  const double d0 = altitude_m[0] / ((x0 - x1) * (x0 - x2));
  const double d1 = altitude_m[1] / ((x1 - x0) * (x1 - x2));
  const double d2 = altitude_m[2] / ((x2 - x0) * (x2 - x1));
  const double p2 = d0 + d1 + d2;
  const double p1 = -(d0 * (x1 + x2) + d1 * (x0 + x2) + d2 * (x0 + x1));
  const double p0 = d0 * x1 * x2 + d1 * x0 * x2 + d2 * x0 * x1;
  return {-p2, p1, p0};
}

AdaptiveEstimator::AdaptiveEstimator(const AdaptiveGains& gains, const QuadraticEstimate& initial)
    : gains_(gains), estimate_(initial) {
  validate(gains_);
}

EstimatorUpdate AdaptiveEstimator::update(double altitude_m, double pitch_rad, double pitch_rate_rad_s) {
  EstimatorUpdate result;
  // Guard 1/beta near beta = 0, keeping the sign.
  const double beta = std::abs(pitch_rad) < gains_.min_abs_pitch_rad ? std::copysign(gains_.min_abs_pitch_rad, pitch_rad == 0 ? 1.0 : pitch_rad)
                                                                     : pitch_rad;
  const double k1 = gains_.k1, k2 = gains_.k2, k3 = gains_.k3, k = k1 + k2 + k3;
  const double force_a = 2.0 * gains_.e_amax * std::abs(beta) * std::abs(pitch_rate_rad_s);
  const double force_b = gains_.e_bmax * std::abs(pitch_rate_rad_s);
  const double force = force_a + force_b;
  const double error = altitude_m - estimate_.altitude_at(beta);
  result.error_before_m = error;
  if (std::abs(error) < gains_.convergence_m) {
    result.error_after_m = error;
    result.inner_iterations = 0;
    return result;
  }

  if (gains_.method == EstimatorMethod::kClosedForm) {
    // Exact limit of the inner loop: the error decays as e' = -(k e + s F) until it reaches zero.
    const double s = sign(error);
    double integral_of_error = error / k;  // E = integral of e over the inner time
    double inner_time = 0.0;               // tau*: when e reaches zero (only matters with F > 0)
    if (force > 0) {
      const double log_term = std::log1p(k * std::abs(error) / force);
      inner_time = log_term / k;
      integral_of_error = error / k - s * (force / (k * k)) * log_term;
    }
    estimate_.a += -(k1 * integral_of_error + s * force_a * inner_time) / (beta * beta);
    estimate_.b += (k2 * integral_of_error + s * force_b * inner_time) / beta;
    estimate_.c += k3 * integral_of_error;
    result.inner_iterations = 1;
  } else {
    // The literal Algorithm 1: forward Euler on the adaptation law in inner time, beta frozen.
    const double h = gains_.inner_step_s;
    double e = error;
    long iteration = 0;
    while (std::abs(e) >= gains_.convergence_m && iteration < gains_.max_inner_iterations) {
      const double s = sign(e);
      estimate_.a += -h * (k1 * e + s * force_a) / (beta * beta);
      estimate_.b += h * (k2 * e + s * force_b) / beta;
      estimate_.c += h * k3 * e;
      e = altitude_m - estimate_.altitude_at(beta);
      ++iteration;
    }
    result.inner_iterations = iteration;
    result.converged = std::abs(e) < gains_.convergence_m;
  }
  result.error_after_m = altitude_m - estimate_.altitude_at(beta);
  return result;
}

}  // namespace autogyro::core
