// Units at the user's edge. Inside, every quantity is SI (angles in radians); degrees appear only
// where a person reads or writes them (scenario keys *_deg, reports, messages), converted here.
//
// Thread safety: constants and pure functions.
#pragma once

#include <numbers>

namespace autogyro::core::units {

inline constexpr double kDegree = std::numbers::pi / 180.0;  // radians per degree

constexpr double radians_from_degrees(double degrees) { return degrees * kDegree; }
constexpr double degrees_from_radians(double radians) { return radians / kDegree; }

}  // namespace autogyro::core::units
