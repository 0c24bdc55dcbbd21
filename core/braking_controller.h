// The inner pitch loop: the seed's PI braking law (eq. PI_control), sampled with zero-order hold.
//
//   e = beta_r - beta,  I = integral of e dt,  u_raw = K_p2 e + K_i2 I
//   seed law:          beta >= beta_r: u1 = sat(u_raw), u2 = 0;   beta < beta_r: u1 = 0, u2 = sat(-u_raw)
//   command_sign law:  u_raw <= 0: u1 = sat(u_raw), u2 = 0;       u_raw > 0:     u1 = 0, u2 = sat(-u_raw)
//   sat = clamp to [torque_min, torque_max] = [-1, 0] N m by default, so u1, u2 <= 0 and never both
//   non-zero. Anti-windup by conditional integration: the integral is frozen while the active
//   output is clamped and the error pushes it further into the clamp (model.md 2.9).
// The seed law switches on the sign of beta - beta_r and so chatters at the set point when a
// steady brake torque is needed; command_sign is continuous there. Both are offered.
// Angles in radians, so K_p2 is in N m / rad.
//
// Thread safety: one controller per simulation (it holds the integral).
#pragma once

#include <array>
#include <string>

namespace autogyro::core {

enum class BrakingLaw { kSeed, kCommandSign };

struct BrakingGains {
  double proportional_nm_per_rad = 100.0;     // K_p2
  double integral_nm_per_rad_s = 0.5;         // K_i2
  double torque_min_nm = -1.0;
  double torque_max_nm = 0.0;
  BrakingLaw law = BrakingLaw::kSeed;
};

// @throws std::invalid_argument naming the field if gains are non-finite or torque_min > torque_max
//         or torque_max > 0 (brakes only brake).
void validate(const BrakingGains& gains);

struct BrakeCommand {
  std::array<double, 2> torque_nm{};  // u1 (rotor 1, upwind), u2 (rotor 2)
  bool saturated = false;             // the active output sits on a bound
};

class BrakingController {
 public:
  explicit BrakingController(const BrakingGains& gains);
  // One sample: integrates the error over the previous hold of length `period_s` and returns the
  // torques to hold until the next sample.
  BrakeCommand update(double pitch_reference_rad, double pitch_rad, double period_s);
  void reset(double integral_rad_s = 0.0) { integral_ = integral_rad_s; }
  double integral_rad_s() const { return integral_; }
  const BrakingGains& gains() const { return gains_; }

 private:
  BrakingGains gains_;
  double integral_ = 0.0;
};

}  // namespace autogyro::core
