// Maximum-altitude tracking laws (issue 11): outer loops that set the pitch reference beta_r for
// the PI braking law so that the vehicle flies at the constrained maximum altitude (the highest
// free-rotor equilibrium with mu >= mu_min and the tether tension within its limit), as the wind
// changes. Beside the seed's adaptive law (core/pitch_supervisor.h, kept as the reproduction):
//
//   map_schedule      beta_r = beta_c(V_hat) + map_bias from the equilibrium map of the parameters
//                     flown (core/tracking_map.h); V_hat from the free rotor's speed and beta,
//                     V = mu(beta) Omega R / cos(beta), low-pass filtered.
//   slope_seeking     a recursive least-squares fit, with forgetting, of the altitude on the lagged
//                     pitch and the one-period mean wind, z ~ c0 + g beta_f + h V_mean, whose slope
//                     g = dz/dbeta drives a correction up the slope; a small dither keeps the fit
//                     excited. Without the wind term a wind step reads as a slope.
//   extremum_seeking  perturbation-based: a dither A sin(w t) on beta_r, the altitude high-pass
//                     filtered, demodulated by sin(w t - phase), low-pass filtered to a gradient,
//                     integrated into the correction.
// The seeking laws' correction is added to the map's beta_c(V_mean) (feedforward = kMap, default:
// bounded by max_correction, at most max_correction_rate) or, model-free (kNone), to the hold pitch
// at the reference's rate limit. V_mean is V_hat's moving average over one dither period (V_hat
// swings with the dither); learning pauses while |V_hat - V_mean| > wind_gate and one period after.
// Measured reasons and figures: docs/controllers.md.
//
// Protections for every tracking law: a rate limit on beta_r (no jump when the loop closes); the
// map's constraint pitch (mu_min + mu_margin, tension_limit - tension_margin) at V_hat (map
// schedule) or V_mean (seeking laws, whose reference, dither included, is clipped at it); a brake-authority bound learned in flight (when the low-passed differential
// brake torque stays within authority_margin of the torque range, the reference may not move further
// in the direction that needs more of it; when that is rotor 2, raising beta, the reference is also
// walked back down; when it is rotor 1, lowering beta, it only stops falling, since walking it up
// would raise the tension); the safe range [min, max]_reference.
// Before hold_until_s the reference is the hold pitch (plus the dither for the seeking laws, so
// their estimates learn while the seed's timeline holds).
//
// Angles in radians inside; keys in degrees at the user's edge (jobs/scenario_file.cc).
// Thread safety: one supervisor per simulation (it holds filters and estimates); the map is shared
// read-only.
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <vector>

#include "core/simulation.h"
#include "core/tracking_map.h"

namespace autogyro::core {

enum class TrackingLaw { kMapSchedule, kSlopeSeeking, kExtremumSeeking };

// What the seeking laws add their correction to: kMap, the map's constrained maximum at the wind
// estimate (feed-forward: the model-free part only corrects the map's error); kNone, nothing (the
// law is model-free and starts from the hold pitch).
enum class SeekingFeedforward { kMap, kNone };

struct TrackingOptions {
  // Shared
  double wind_time_constant_s = 20.0;         // low-pass of the rotor-speed wind estimate
  double max_reference_rate_rad_s = 0.0008726646259971648;  // 0.05 deg/s
  double mu_margin = 0.003;                   // the centre stays where mu >= mu_min + margin
  double tension_margin_n = 50.0;
  double authority_margin = 0.2;              // fraction of the torque range kept in reserve
  double authority_time_constant_s = 20.0;    // low-pass of the differential brake torque
  // map_schedule
  double map_bias_rad = 0.0;                  // a deliberate map error, for robustness studies
  // Build the map (core/closed_loop.h) from the flown parameters with the tether's air load left
  // out: the map error of a controller designed on the seed's catenary flying a real tether
  // (scenario key controller.tracking.map_tether = "without_air_load"; default "flown").
  bool map_without_tether_air_load = false;
  // slope_seeking and extremum_seeking
  double dither_amplitude_rad = 0.005235987755982988;   // 0.3 deg
  double dither_period_s = 300.0;             // well beyond the altitude's ~60 s time constant
  double gain_deg2_per_m_s = 0.01;            // reference rate [deg/s] per slope [m/deg]
  double warmup_s = 0.0;                      // after hold_until_s before the centre moves
  SeekingFeedforward feedforward = SeekingFeedforward::kMap;
  double max_correction_rad = 0.05235987755982988;  // 3 deg: |correction| bound (feedforward map)
  double max_correction_rate_rad_s = 3.490658503988659e-05;  // 0.002 deg/s (feedforward map)
  double wind_gate_m_s = 0.3;                 // learning pauses while |V_hat - its one-period mean|
                                              // exceeds this, and for one dither period after
  // slope_seeking
  double window_s = 300.0;                    // RLS forgetting time
  double response_time_s = 25.0;              // lag of the pitch regressor (measured best, calm)
  double max_step_rad = 0.03490658503988659;  // 2 deg: |centre - lagged pitch| bound
  // extremum_seeking
  double phase_rad = 0.5235987755982988;      // 30 deg: the demodulation lag at the dither period (the
                                              // high-pass filter's lead is undone inside); measured
                                              // best in calm flights (docs/controllers.md)
};

// @throws std::invalid_argument naming the key (as written in scenario files) and the range.
void validate(const TrackingOptions& options, TrackingLaw law);

// The demodulating gradient estimator of extremum seeking on its own (for tests): feed the
// measured output at each update; gradient() estimates dJ/du [J units per rad] of a static map.
class ExtremumGradient {
 public:
  ExtremumGradient(double amplitude_rad, double period_s, double phase_rad, double update_period_s);
  // The dither to add at time t.
  double dither(double time_s) const;
  // One update with the output measured at time t.
  void update(double time_s, double output);
  double gradient() const { return gradient_; }
  // Forget the gradient (the high-pass state stays); updates with learn = false keep it frozen.
  void reset_gradient() { gradient_ = 0; }
  void update(double time_s, double output, bool learn);

 private:
  double amplitude_, omega_, phase_, dt_;
  double highpass_tau_, lowpass_tau_;
  double highpass_lead_, highpass_gain_;
  double output_mean_ = 0, gradient_ = 0;
  bool started_ = false;
};

// Recursive least squares with exponential forgetting over 3 regressors (for slope seeking).
class ForgettingLeastSquares {
 public:
  ForgettingLeastSquares(double forgetting, double initial_covariance);
  void update(const std::array<double, 3>& regressor, double target);
  const std::array<double, 3>& coefficients() const { return theta_; }

 private:
  double forgetting_;
  double maximum_trace_;   // the covariance's trace is held below this (no wind-up of unexcited directions)
  std::array<double, 3> theta_{};
  std::array<std::array<double, 3>, 3> covariance_{};
};

struct TrackingContext {
  std::shared_ptr<const TrackingMap> map;
  double rotor_radius_m = 3.048;
  double torque_min_nm = -1.0;                 // brake range (u <= 0)
  double hold_pitch_rad = 0.14835298641951802;
  double hold_until_s = 1200.0;
  double min_reference_rad = 0.06981317007977318;
  double max_reference_rad = 0.2792526803190927;
  double update_period_s = 0.1;                // the estimator period
};

class TrackingSupervisor final : public PitchReferenceSource {
 public:
  TrackingSupervisor(TrackingLaw law, const TrackingOptions& options, const TrackingContext& context,
                     double controller_period_s);

  double pitch_reference(double time_s, const double* state) override;
  void observe_brakes(const std::array<double, kRotorCount>& torque_nm) override;
  void annotate(TimeSample& sample) const override;

  double wind_estimate_m_s() const { return wind_estimate_; }

 private:
  void update(double time_s, const double* state);
  TrackingLaw law_;
  TrackingOptions options_;
  TrackingContext context_;
  long update_every_;
  long calls_ = 0;
  double dt_;
  bool started_ = false;
  double wind_estimate_ = 0;
  double centre_ = 0;        // the reference without dither
  double reference_ = 0;     // the rate-limited reference sent to the PI loop
  double lagged_pitch_ = 0;
  double brake_difference_ = 0;   // low-passed u1 - u2 [N m]
  double last_brake_difference_sample_ = 0;
  double authority_high_ = 0, authority_low_ = 0;
  double pitch_origin_ = 0, wind_origin_ = 0;
  // One dither period's moving average of V_hat: the slope fit's wind regressor (it holds no
  // dither-frequency part, so the fit cannot trade the slope for a wind coefficient) and the
  // reference of the learning gate. Sized once at construction.
  std::vector<double> wind_history_;
  std::size_t wind_history_next_ = 0, wind_history_count_ = 0;
  double wind_history_sum_ = 0, wind_period_mean_ = 0;
  double correction_ = 0;         // the seeking laws' integrated correction (feedforward map)
  double gate_hold_s_ = 0;        // learning resumes when this reaches 0
  ForgettingLeastSquares fit_;
  ExtremumGradient gradient_;
};

}  // namespace autogyro::core
