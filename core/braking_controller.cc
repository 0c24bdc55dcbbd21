#include "core/braking_controller.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace autogyro::core {

void validate(const BrakingGains& gains) {
  auto refuse = [](const char* field, double value, const char* allowed) {
    throw std::invalid_argument(std::string(field) + " = " + std::to_string(value) + " is not allowed: expected " +
                                allowed);
  };
  if (!std::isfinite(gains.proportional_nm_per_rad)) refuse("kp2", gains.proportional_nm_per_rad, "a finite number");
  if (!std::isfinite(gains.integral_nm_per_rad_s)) refuse("ki2", gains.integral_nm_per_rad_s, "a finite number");
  if (!(gains.torque_max_nm <= 0.0)) refuse("torque_max_nm", gains.torque_max_nm, "a value <= 0 (brakes only brake)");
  if (!(gains.torque_min_nm < gains.torque_max_nm)) refuse("torque_min_nm", gains.torque_min_nm, "a value below torque_max_nm");
}

BrakingController::BrakingController(const BrakingGains& gains) : gains_(gains) { validate(gains_); }

BrakeCommand BrakingController::update(double pitch_reference_rad, double pitch_rad, double period_s) {
  const double error = pitch_reference_rad - pitch_rad;
  const double low = gains_.torque_min_nm;
  const double high = gains_.torque_max_nm;

  // Which output is active, and with which sign it follows u_raw.
  auto raw_of = [&](double integral) {
    return gains_.proportional_nm_per_rad * error + gains_.integral_nm_per_rad_s * integral;
  };
  auto active_rotor = [&](double raw) {
    if (gains_.law == BrakingLaw::kSeed) return pitch_rad >= pitch_reference_rad ? 0 : 1;
    return raw <= 0.0 ? 0 : 1;
  };

  // Conditional integration: integrate unless the active output is clamped and the error drives
  // it further into the clamp.
  const double candidate = integral_ + error * period_s;
  const double raw_before = raw_of(integral_);
  const int rotor_before = active_rotor(raw_before);
  const double sign = rotor_before == 0 ? 1.0 : -1.0;
  const double output_before = sign * raw_before;
  const double push = sign * gains_.integral_nm_per_rad_s * error;
  const bool beyond_low = output_before < low && push < 0.0;
  const bool beyond_high = output_before > high && push > 0.0;
  if (!(beyond_low || beyond_high)) integral_ = candidate;

  const double raw = raw_of(integral_);
  const int rotor = active_rotor(raw);
  const double output = rotor == 0 ? raw : -raw;
  BrakeCommand command;
  command.torque_nm[rotor] = std::clamp(output, low, high);
  command.torque_nm[1 - rotor] = 0.0;
  command.saturated = output <= low || output >= high;
  return command;
}

}  // namespace autogyro::core
