#include "core/pitch_supervisor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "core/units.h"

namespace autogyro::core {

bool is_tracking_mode(SupervisorMode mode) {
  return mode == SupervisorMode::kMapSchedule || mode == SupervisorMode::kSlopeSeeking ||
         mode == SupervisorMode::kExtremumSeeking;
}

TrackingLaw tracking_law(SupervisorMode mode) {
  return mode == SupervisorMode::kMapSchedule    ? TrackingLaw::kMapSchedule
         : mode == SupervisorMode::kSlopeSeeking ? TrackingLaw::kSlopeSeeking
                                                 : TrackingLaw::kExtremumSeeking;
}

const char* to_string(SupervisorMode mode) {
  switch (mode) {
    case SupervisorMode::kHold: return "hold";
    case SupervisorMode::kAdaptive: return "adaptive";
    case SupervisorMode::kPidAltitude: return "pid_altitude";
    case SupervisorMode::kMapSchedule: return "map_schedule";
    case SupervisorMode::kSlopeSeeking: return "slope_seeking";
    case SupervisorMode::kExtremumSeeking: return "extremum_seeking";
  }
  return "unknown";
}

void validate(const SupervisorOptions& options, double controller_period_s) {
  auto refuse = [](const char* field, double value, const std::string& allowed) {
    throw std::invalid_argument(std::string(field) + " = " + std::to_string(value) + " is not allowed: expected " + allowed);
  };
  if (!(options.estimator_period_s >= controller_period_s)) {
    refuse("estimator_period_s", options.estimator_period_s, "a period >= the PI period " + std::to_string(controller_period_s));
  }
  if (!(options.hold_until_s >= 0)) refuse("hold_until_s", options.hold_until_s, "a time >= 0");
  if (!(options.min_reference_rad < options.max_reference_rad)) {
    refuse("min_pitch_reference_deg", units::degrees_from_radians(options.min_reference_rad), "below max_pitch_reference_deg");
  }
  if (options.mode == SupervisorMode::kAdaptive) validate(options.adaptive);
  if (is_tracking_mode(options.mode)) validate(options.tracking, tracking_law(options.mode));
}

PitchSupervisor::PitchSupervisor(const SupervisorOptions& options, double controller_period_s)
    : options_(options),
      controller_period_s_(controller_period_s),
      estimator_every_(std::max(1L, std::lround(options.estimator_period_s / controller_period_s))),
      estimator_(options.adaptive, options.initial_estimate),
      reference_(options.hold_pitch_rad) {
  validate(options_, controller_period_s_);
}

double PitchSupervisor::pitch_reference(double time_s, const double* state) {
  const double altitude = state[kAltitude];
  const double pitch = state[kPitch];
  const double pitch_rate = state[kCoordinateCount + kPitch];
  const bool estimator_sample = calls_ % estimator_every_ == 0;
  ++calls_;
  if (options_.mode == SupervisorMode::kAdaptive && estimator_sample) {
    const EstimatorUpdate update = estimator_.update(altitude, pitch, pitch_rate);
    last_error_ = update.error_before_m;
    ++updates_;
    iterations_ += update.inner_iterations;
    if (!update.converged) ++non_converged_;
  }
  if (time_s < options_.hold_until_s) {
    reference_ = options_.hold_pitch_rad;
    return reference_;
  }
  switch (options_.mode) {
    case SupervisorMode::kHold:
    case SupervisorMode::kMapSchedule:  // flown by TrackingSupervisor; held if given here
    case SupervisorMode::kSlopeSeeking:
    case SupervisorMode::kExtremumSeeking:
      reference_ = options_.hold_pitch_rad;
      break;
    case SupervisorMode::kAdaptive:
      if (estimator_sample) {
        const QuadraticEstimate& estimate = estimator_.estimate();
        if (estimate.concave() && std::isfinite(estimate.pitch_at_vertex())) {
          reference_ = std::clamp(estimate.pitch_at_vertex(), options_.min_reference_rad, options_.max_reference_rad);
        } else {
          ++non_concave_;  // keep the last reference
        }
      }
      break;
    case SupervisorMode::kPidAltitude: {
      const PidAltitudeGains& pid = options_.pid;
      const double error = pid.desired_altitude_m - altitude;
      const double error_rate = -state[kCoordinateCount + kAltitude];
      if (!pid_started_) {
        // Bumpless transfer: start the integral where the reference continues from the hold.
        pid_started_ = true;
        if (pid.integral_rad_per_m_s != 0.0) {
          pid_integral_ = (reference_ - pid.proportional_rad_per_m * error - pid.derivative_rad_s_per_m * error_rate) /
                          pid.integral_rad_per_m_s;
        }
      }
      const double candidate_integral = pid_integral_ + error * controller_period_s_;
      const double raw = pid.proportional_rad_per_m * error + pid.integral_rad_per_m_s * candidate_integral +
                         pid.derivative_rad_s_per_m * error_rate;
      const double clamped = std::clamp(raw, options_.min_reference_rad, options_.max_reference_rad);
      if (clamped == raw) pid_integral_ = candidate_integral;  // conditional integration
      reference_ = clamped;
      break;
    }
  }
  return reference_;
}

void PitchSupervisor::annotate(TimeSample& sample) const {
  if (options_.mode != SupervisorMode::kAdaptive) return;
  const QuadraticEstimate& estimate = estimator_.estimate();
  sample.a_hat = estimate.a;
  sample.b_hat = estimate.b;
  sample.c_hat = estimate.c;
  sample.pitch_at_max_rad = estimate.concave() ? estimate.pitch_at_vertex() : std::numeric_limits<double>::quiet_NaN();
  sample.estimator_error_m = last_error_;
}

}  // namespace autogyro::core
