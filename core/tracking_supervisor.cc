#include "core/tracking_supervisor.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "core/units.h"

namespace autogyro::core {
namespace {

using autogyro::core::units::kDegree;

void refuse(const char* key, double value, const std::string& allowed) {
  throw std::invalid_argument(std::string(key) + " = " + std::to_string(value) + " is not allowed: expected " + allowed);
}

void require(bool ok, const char* key, double value, const char* allowed) {
  if (!ok) refuse(key, value, allowed);
}

}  // namespace

void validate(const TrackingOptions& o, TrackingLaw law) {
  auto finite = [](double v) { return std::isfinite(v); };
  require(o.wind_time_constant_s >= 0.1 && o.wind_time_constant_s <= 3600, "wind_time_constant_s", o.wind_time_constant_s, "[0.1, 3600] s");
  require(o.max_reference_rate_rad_s > 0 && o.max_reference_rate_rad_s <= kDegree, "max_reference_rate_deg_s",
          o.max_reference_rate_rad_s / kDegree, "(0, 1] deg/s");
  require(o.mu_margin >= 0 && o.mu_margin <= 0.1, "mu_margin", o.mu_margin, "[0, 0.1]");
  require(o.tension_margin_n >= 0 && o.tension_margin_n <= 1e5, "tension_margin_n", o.tension_margin_n, "[0, 1e5] N");
  require(o.authority_margin >= 0 && o.authority_margin < 1, "authority_margin", o.authority_margin, "[0, 1)");
  require(o.authority_time_constant_s >= 0.1 && o.authority_time_constant_s <= 3600, "authority_time_constant_s",
          o.authority_time_constant_s, "[0.1, 3600] s");
  require(finite(o.map_bias_rad) && std::abs(o.map_bias_rad) <= 10 * kDegree, "map_bias_deg", o.map_bias_rad / kDegree, "[-10, 10] deg");
  if (law == TrackingLaw::kMapSchedule) return;
  require(o.dither_amplitude_rad >= 0 && o.dither_amplitude_rad <= 3 * kDegree, "dither_amplitude_deg",
          o.dither_amplitude_rad / kDegree, "[0, 3] deg");
  if (law == TrackingLaw::kExtremumSeeking) {
    require(o.dither_amplitude_rad > 0, "dither_amplitude_deg", o.dither_amplitude_rad / kDegree, "(0, 3] deg for extremum seeking");
  }
  require(o.dither_period_s >= 5 && o.dither_period_s <= 3600, "dither_period_s", o.dither_period_s, "[5, 3600] s");
  require(o.gain_deg2_per_m_s > 0 && o.gain_deg2_per_m_s <= 10, "gain", o.gain_deg2_per_m_s, "(0, 10] (deg/s) per (m/deg)");
  require(o.warmup_s >= 0 && o.warmup_s <= 1e5, "warmup_s", o.warmup_s, "[0, 1e5] s");
  require(o.max_correction_rad > 0 && o.max_correction_rad <= 10 * kDegree, "max_correction_deg",
          o.max_correction_rad / kDegree, "(0, 10] deg");
  require(o.max_correction_rate_rad_s > 0 && o.max_correction_rate_rad_s <= kDegree, "max_correction_rate_deg_s",
          o.max_correction_rate_rad_s / kDegree, "(0, 1] deg/s");
  require(o.wind_gate_m_s > 0 && o.wind_gate_m_s <= 10, "wind_gate_m_s", o.wind_gate_m_s, "(0, 10] m/s");
  require(o.window_s >= 10 && o.window_s <= 1e5, "window_s", o.window_s, "[10, 1e5] s");
  require(o.response_time_s >= 0 && o.response_time_s <= 600, "response_time_s", o.response_time_s, "[0, 600] s");
  require(o.max_step_rad > 0 && o.max_step_rad <= 10 * kDegree, "max_step_deg", o.max_step_rad / kDegree, "(0, 10] deg");
  require(finite(o.phase_rad) && std::abs(o.phase_rad) <= 90 * kDegree, "phase_deg", o.phase_rad / kDegree, "[-90, 90] deg");
}

ExtremumGradient::ExtremumGradient(double amplitude_rad, double period_s, double phase_rad, double update_period_s)
    : amplitude_(amplitude_rad),
      omega_(2 * std::numbers::pi / period_s),
      phase_(phase_rad),
      dt_(update_period_s),
      highpass_tau_(period_s / std::numbers::pi),
      lowpass_tau_(period_s) {
  // The high-pass filter leads by atan(1 / (omega tau)) and passes omega tau / sqrt(1 + (omega tau)^2):
  // both are undone in update(), so phase_ is the plant's own lag at the dither frequency.
  const double omega_tau = omega_ * highpass_tau_;
  highpass_lead_ = std::atan(1.0 / omega_tau);
  highpass_gain_ = omega_tau / std::sqrt(1.0 + omega_tau * omega_tau);
}

double ExtremumGradient::dither(double time_s) const { return amplitude_ * std::sin(omega_ * time_s); }

void ExtremumGradient::update(double time_s, double output) { update(time_s, output, true); }

void ExtremumGradient::update(double time_s, double output, bool learn) {
  if (!started_) {
    started_ = true;
    output_mean_ = output;
  }
  output_mean_ += dt_ / highpass_tau_ * (output - output_mean_);
  const double high_passed = output - output_mean_;
  if (amplitude_ <= 0 || !learn) return;
  const double demodulated =
      high_passed * std::sin(omega_ * time_s - phase_ + highpass_lead_) * 2.0 / (amplitude_ * highpass_gain_);
  gradient_ += dt_ / lowpass_tau_ * (demodulated - gradient_);
}

ForgettingLeastSquares::ForgettingLeastSquares(double forgetting, double initial_covariance)
    : forgetting_(forgetting), maximum_trace_(3 * initial_covariance) {
  for (int i = 0; i < 3; ++i) covariance_[i][i] = initial_covariance;
}

void ForgettingLeastSquares::update(const std::array<double, 3>& x, double target) {
  std::array<double, 3> px{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) px[i] += covariance_[i][j] * x[j];
  double denominator = forgetting_;
  for (int i = 0; i < 3; ++i) denominator += x[i] * px[i];
  double error = target;
  for (int i = 0; i < 3; ++i) error -= theta_[i] * x[i];
  for (int i = 0; i < 3; ++i) theta_[i] += px[i] * error / denominator;
  // P = (P - P x x' P / denominator) / forgetting, kept symmetric and bounded (no wind-up).
  double trace = 0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) covariance_[i][j] = (covariance_[i][j] - px[i] * px[j] / denominator) / forgetting_;
    trace += covariance_[i][i];
  }
  if (trace > maximum_trace_) {
    for (auto& row : covariance_)
      for (double& p : row) p *= maximum_trace_ / trace;
  }
}

TrackingSupervisor::TrackingSupervisor(TrackingLaw law, const TrackingOptions& options, const TrackingContext& context,
                                       double controller_period_s)
    : law_(law),
      options_(options),
      context_(context),
      update_every_(std::max(1L, std::lround(context.update_period_s / controller_period_s))),
      dt_(static_cast<double>(update_every_) * controller_period_s),
      fit_(1.0 - std::min(0.5, dt_ / options.window_s), 100.0),
      gradient_(options.dither_amplitude_rad, options.dither_period_s, options.phase_rad, dt_) {
  validate(options_, law_);
  if (!context_.map) throw std::invalid_argument("tracking supervisor: no equilibrium map");
  if (law_ != TrackingLaw::kMapSchedule) {
    wind_history_.assign(static_cast<std::size_t>(std::max(1L, std::lround(options_.dither_period_s / dt_))), 0.0);
  }
  reference_ = centre_ = context_.hold_pitch_rad;
  authority_high_ = context_.max_reference_rad;
  authority_low_ = context_.min_reference_rad;
}

void TrackingSupervisor::observe_brakes(const std::array<double, kRotorCount>& torque_nm) {
  // Sampled with the updates and low-passed there (see update()).
  last_brake_difference_sample_ = torque_nm[0] - torque_nm[1];
}

void TrackingSupervisor::update(double time_s, const double* state) {
  const double pitch = state[kPitch];
  const double altitude = state[kAltitude];
  const double free_rotor_speed =
      std::max(state[kCoordinateCount + azimuth_index(0)], state[kCoordinateCount + azimuth_index(1)]);
  const TrackingMap& map = *context_.map;
  if (!started_) {
    started_ = true;
    const double guess = 0.5 * (map.grid().lowest_wind_m_s + map.grid().highest_wind_m_s);
    wind_estimate_ = map.wind_from_rotor(pitch, free_rotor_speed, context_.rotor_radius_m, guess);
    lagged_pitch_ = pitch;
    pitch_origin_ = pitch;
    wind_origin_ = wind_estimate_;
  }
  const double measured_wind = map.wind_from_rotor(pitch, free_rotor_speed, context_.rotor_radius_m, wind_estimate_);
  if (std::isfinite(measured_wind)) wind_estimate_ += dt_ / options_.wind_time_constant_s * (measured_wind - wind_estimate_);
  bool gate_closed_now = false;  // V_hat has left V_mean at this update
  if (!wind_history_.empty()) {
    // The moving sum is recomputed once per pass through the buffer, so rounding cannot accumulate.
    wind_history_sum_ += wind_estimate_ - wind_history_[wind_history_next_];
    wind_history_[wind_history_next_] = wind_estimate_;
    wind_history_next_ = (wind_history_next_ + 1) % wind_history_.size();
    wind_history_count_ = std::min(wind_history_count_ + 1, wind_history_.size());
    if (wind_history_next_ == 0) {
      wind_history_sum_ = 0;
      for (double v : wind_history_) wind_history_sum_ += v;
    }
    wind_period_mean_ = wind_history_sum_ / static_cast<double>(wind_history_count_);
    if (std::abs(wind_estimate_ - wind_period_mean_) > options_.wind_gate_m_s) {
      gate_hold_s_ = options_.dither_period_s;
      gate_closed_now = true;
    } else {
      gate_hold_s_ = std::max(0.0, gate_hold_s_ - dt_);
    }
  }
  lagged_pitch_ += options_.response_time_s > 0 ? std::min(1.0, dt_ / options_.response_time_s) * (pitch - lagged_pitch_)
                                                : pitch - lagged_pitch_;
  brake_difference_ += dt_ / options_.authority_time_constant_s * (last_brake_difference_sample_ - brake_difference_);

  const bool loop_closed = time_s >= context_.hold_until_s;
  const double rate_step = options_.max_reference_rate_rad_s * dt_;

  // Brake authority: u1 - u2 > 0 is rotor 2 braking (raises beta), < 0 rotor 1 (lowers beta).
  const double threshold = (1.0 - options_.authority_margin) * std::abs(context_.torque_min_nm);
  if (loop_closed && brake_difference_ > threshold) {
    authority_high_ = std::min(authority_high_, reference_) - rate_step;
  } else {
    authority_high_ = std::min(context_.max_reference_rad, authority_high_ + 0.2 * rate_step);
  }
  // Rotor 1 saturated (lowering beta): the reference stops falling, but is not pushed up. Pushing it
  // up would ratchet beta_r, and with it the tension, above the maximum whenever gusts saturate the
  // brake (docs/controllers.md: seed 8 on the second rotor).
  if (loop_closed && brake_difference_ < -threshold) {
    authority_low_ = std::max(authority_low_, reference_);
  } else {
    authority_low_ = std::max(context_.min_reference_rad, authority_low_ - 0.2 * rate_step);
  }

  // The seeking laws judge the constraint at the one-period mean wind (V_hat swings with their dither).
  const double constraint_wind = law_ == TrackingLaw::kMapSchedule ? wind_estimate_ : wind_period_mean_;
  const double constraint = map.constraint_pitch(constraint_wind, options_.mu_margin, options_.tension_margin_n);
  double high = std::min({context_.max_reference_rad, authority_high_, constraint});
  double low = std::max(context_.min_reference_rad, authority_low_);
  if (low > high) low = high;

  // A seeking law's centre may rise one dither amplitude above the bound: its reference is clipped at
  // the bound (below), so at an active constraint the reference sits on it instead of a clipped
  // sinusoid's mean A / pi below it.
  const double centre_high = high + options_.dither_amplitude_rad;
  double dither = 0.0;
  switch (law_) {
    case TrackingLaw::kMapSchedule:
      if (loop_closed) centre_ = map.constrained_pitch(wind_estimate_) + options_.map_bias_rad;
      break;
    case TrackingLaw::kSlopeSeeking:
    case TrackingLaw::kExtremumSeeking: {
      const bool learning = loop_closed && time_s >= context_.hold_until_s + options_.warmup_s && gate_hold_s_ <= 0;
      double slope_m_per_rad = 0;
      if (law_ == TrackingLaw::kSlopeSeeking) {
        fit_.update({1.0, (lagged_pitch_ - pitch_origin_) / kDegree, wind_period_mean_ - wind_origin_}, altitude);
        slope_m_per_rad = fit_.coefficients()[1] / kDegree;
        dither = options_.dither_amplitude_rad * std::sin(2 * std::numbers::pi * time_s / options_.dither_period_s);
      } else {
        if (gate_closed_now) gradient_.reset_gradient();
        gradient_.update(time_s, altitude, gate_hold_s_ <= 0);
        slope_m_per_rad = gradient_.gradient();
        dither = gradient_.dither(time_s);
      }
      // With the map's feed-forward the law only corrects the map, slowly: time-scale separation from
      // the altitude's response to the dither (docs/controllers.md).
      const double rate_bound = options_.feedforward == SeekingFeedforward::kMap ? options_.max_correction_rate_rad_s
                                                                                 : options_.max_reference_rate_rad_s;
      const double rate =
          learning ? std::clamp(options_.gain_deg2_per_m_s * slope_m_per_rad * kDegree * kDegree, -rate_bound, rate_bound)
                   : 0.0;
      if (options_.feedforward == SeekingFeedforward::kMap) {
        correction_ = std::clamp(correction_ + rate * dt_, -options_.max_correction_rad, options_.max_correction_rad);
        if (loop_closed) {
          // The one-period mean wind: V_hat itself swings with the dither (the rotor speed lags beta).
          const double base = map.constrained_pitch(wind_period_mean_) + options_.map_bias_rad;
          // Anti-windup: the correction is what survives the bounds, measured back from the centre.
          centre_ = std::clamp(base + correction_, low, centre_high);
          correction_ = centre_ - base;
        }
      } else if (learning) {
        centre_ += rate * dt_;
        if (law_ == TrackingLaw::kSlopeSeeking) {
          centre_ = std::clamp(centre_, lagged_pitch_ - options_.max_step_rad, lagged_pitch_ + options_.max_step_rad);
        }
      }
      break;
    }
  }
  if (!loop_closed) centre_ = context_.hold_pitch_rad;
  centre_ = std::clamp(centre_, low, law_ == TrackingLaw::kMapSchedule ? high : centre_high);
  // The reference: the centre plus the dither, rate-limited (the dither's own rate counts too).
  // Once the loop is closed the dither is clipped at the upper bound too, so that the constraint
  // (mu, tension, brake authority) holds for the reference itself, not only for its centre.
  const double target = loop_closed ? std::clamp(centre_ + dither, context_.min_reference_rad, high)
                                    : context_.hold_pitch_rad + dither;
  const double dither_rate = options_.dither_amplitude_rad * 2 * std::numbers::pi / options_.dither_period_s * dt_;
  const double limit = rate_step + (law_ == TrackingLaw::kMapSchedule ? 0.0 : dither_rate);
  reference_ += std::clamp(target - reference_, -limit, limit);
}

double TrackingSupervisor::pitch_reference(double time_s, const double* state) {
  if (calls_++ % update_every_ == 0) update(time_s, state);
  return reference_;
}

void TrackingSupervisor::annotate(TimeSample& sample) const {
  sample.pitch_at_max_rad = centre_;  // the law's estimate of where the constrained maximum is
}

}  // namespace autogyro::core
