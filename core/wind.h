// Wind seen by the vehicle: the air velocity at a time and height, and its mean speed (the part a
// controller's equilibrium map is indexed by). Turbulent fields come with the closed-loop work;
// constant wind lives here because the plant, trim and equilibrium need it.
//
// Thread safety: implementations are immutable after construction; velocity_m_s() is const and
// may be called from any thread.
#pragma once

#include "core/autogyro_model.h"

namespace autogyro::core {

struct WindShear;  // core/turbulent_wind.h

class WindField {
 public:
  virtual ~WindField() = default;
  // Air velocity in the inertial frame (X downwind, Z up) at time t and altitude z.
  virtual Vector3 velocity_m_s(double time_s, double altitude_m) const noexcept = 0;
  // The mean horizontal speed at time t (without turbulence), used to look up equilibria.
  virtual double mean_speed_m_s(double time_s) const noexcept = 0;
  // The mean wind's profile with height, mean_speed_m_s(t) times its factor(z) (what the tether's
  // air load sees, core/tether_drag.h); null: uniform with height.
  virtual const WindShear* mean_wind_shear() const noexcept { return nullptr; }
};

// Uniform steady wind along +X.
class ConstantWind final : public WindField {
 public:
  explicit ConstantWind(double speed_m_s) : speed_m_s_(speed_m_s) {}
  Vector3 velocity_m_s(double, double) const noexcept override { return {speed_m_s_, 0.0, 0.0}; }
  double mean_speed_m_s(double) const noexcept override { return speed_m_s_; }

 private:
  double speed_m_s_;
};

}  // namespace autogyro::core
