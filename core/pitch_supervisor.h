// The outer loop that sets the pitch reference beta_r for the PI braking law, with the seed's
// timeline: hold beta_r = hold_pitch until hold_until_s, then
//   - kAdaptive: beta_r = beta|zmax = b_hat / (2 a_hat) from the adaptive estimator (seed Fig. 5),
//     clamped to the safe range; the estimator runs from t = 0 at its own sample period;
//   - kPidAltitude: the earlier two-loop controller's outer loop (seed eq. PID_control),
//     beta_r = K_p e_z + K_i int(e_z) + K_d e_z', e_z = z_d - z_c, clamped with anti-windup, the
//     integral started so that beta_r continues from the hold pitch (bumpless transfer);
//   - kHold: keep holding.
// Angles in radians, altitudes in metres.
//
// Thread safety: one supervisor per simulation (it holds the estimator and the PID integral).
#pragma once

#include <cstdint>

#include "core/adaptive_estimator.h"
#include "core/simulation.h"
#include "core/tracking_supervisor.h"

namespace autogyro::core {

// kMapSchedule, kSlopeSeeking, kExtremumSeeking are the maximum-altitude tracking laws of
// core/tracking_supervisor.h (flown by a TrackingSupervisor, not by this class).
enum class SupervisorMode { kHold, kAdaptive, kPidAltitude, kMapSchedule, kSlopeSeeking, kExtremumSeeking };
bool is_tracking_mode(SupervisorMode mode);
TrackingLaw tracking_law(SupervisorMode mode);  // @pre is_tracking_mode(mode)
const char* to_string(SupervisorMode mode);

struct PidAltitudeGains {
  double proportional_rad_per_m = 5e-4;   // K_p (the seed gives no values: baseline defaults)
  double integral_rad_per_m_s = 2e-5;     // K_i
  double derivative_rad_s_per_m = 0.0;    // K_d
  double desired_altitude_m = 900.0;      // z_d
};

struct SupervisorOptions {
  SupervisorMode mode = SupervisorMode::kAdaptive;
  double hold_pitch_rad = 0.14835298641951802;  // 8.5 deg
  double hold_until_s = 1200.0;
  double estimator_period_s = 0.1;
  AdaptiveGains adaptive;
  QuadraticEstimate initial_estimate;          // fit to the 8 m/s equilibrium curve when a == 0
  double min_reference_rad = 0.06981317007977318;   // 4 deg: safe range of beta_r
  double max_reference_rad = 0.2792526803190927;    // 16 deg
  PidAltitudeGains pid;
  TrackingOptions tracking;                    // the tracking modes' keys
};

// @throws std::invalid_argument naming the field (periods, an inverted safe range, the gains).
void validate(const SupervisorOptions& options, double controller_period_s);

class PitchSupervisor final : public PitchReferenceSource {
 public:
  // controller_period_s: the PI sample period at which pitch_reference() is called.
  PitchSupervisor(const SupervisorOptions& options, double controller_period_s);

  double pitch_reference(double time_s, const double* state) override;
  void annotate(TimeSample& sample) const override;

  const QuadraticEstimate& estimate() const { return estimator_.estimate(); }
  long estimator_updates() const { return updates_; }
  long estimator_iterations() const { return iterations_; }
  long estimator_non_converged() const { return non_converged_; }
  long non_concave_samples() const { return non_concave_; }  // b_hat/(2 a_hat) unusable (a_hat <= 0)

 private:
  SupervisorOptions options_;
  double controller_period_s_;
  long estimator_every_;
  long calls_ = 0;
  AdaptiveEstimator estimator_;
  double last_error_ = 0.0;
  double reference_;
  double pid_integral_ = 0.0;
  bool pid_started_ = false;
  long updates_ = 0, iterations_ = 0, non_converged_ = 0, non_concave_ = 0;
};

}  // namespace autogyro::core
