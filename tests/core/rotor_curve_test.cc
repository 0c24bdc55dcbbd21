// Tests of the rotor curve the full model's maxima are found on (core/altitude_maximum.h), its
// key (rotor_fingerprint, core/trim.h) and its sharing through the model cache: what is cached
// depends on the rotor and not on the tether, a flight whose tether differs reuses the trims and
// gets the numbers it would have computed alone, and the maximum found on the curve agrees with an
// independent golden-section search on fine trims.
#include "core/altitude_maximum.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include "core/model_cache.h"
#include "core/parameters.h"
#include "core/trim.h"

namespace autogyro::core {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

bool is_tether_only(const std::string& name) {
  return name == "tether_mass_per_length_kg_m" || name == "tether_axial_stiffness_n" || name == "tether_diameter_m" ||
         name == "tether_drag_coefficient" || name == "tether_tangential_drag_coefficient";
}

// A parameter changed to another allowed value: numbers by 10 % up, or down where up is not
// allowed, or from 0 to 0.5 (integers by one), choices to the other one.
AutogyroParameters changed(const AutogyroParameters& base, const std::string& name) {
  AutogyroParameters result = base;
  if (name == "inflow_model") {
    set_parameter(result, name, "pitt_peters");
  } else if (name == "atmosphere") {
    set_parameter(result, name, "isa");
  } else if (name == "elements_per_blade") {
    set_parameter(result, name, get_parameter(base, name) + 1.0);
  } else {
    const double value = get_parameter(base, name);
    try {
      set_parameter(result, name, value == 0.0 ? 0.5 : value * 1.1);
    } catch (const ParameterError&) {
      set_parameter(result, name, value * 0.9);
    }
  }
  return result;
}

TEST(RotorFingerprint, EveryParameterButTheTethersChangesIt) {
  const AutogyroParameters base;
  const std::string key = rotor_fingerprint(base);
  EXPECT_EQ(key, rotor_fingerprint(AutogyroParameters{}));
  for (const ParameterInfo& info : parameter_catalogue()) {
    const AutogyroParameters other = changed(base, info.name);
    if (is_tether_only(info.name) || info.name == "tether_length_m") {
      // The trim takes the density at half the tether length, which is constant by default.
      EXPECT_EQ(rotor_fingerprint(other), key) << info.name;
    } else {
      EXPECT_NE(rotor_fingerprint(other), key) << info.name;
    }
    // The maxima's key is the whole parameter set's.
    EXPECT_NE(ModelCache::maximum_key("full", other), ModelCache::maximum_key("full", base)) << info.name;
  }
}

TEST(RotorFingerprint, TheTetherLengthChangesItInTheIsaAtmosphere) {
  AutogyroParameters isa;
  set_parameter(isa, "atmosphere", "isa");
  AutogyroParameters longer = isa;
  longer.tether_length = 1200.0;
  EXPECT_NE(rotor_fingerprint(isa), rotor_fingerprint(longer));
  AutogyroParameters heavier = isa;
  heavier.tether_mass_per_length = 0.02;
  EXPECT_EQ(rotor_fingerprint(isa), rotor_fingerprint(heavier));
}

AutogyroParameters heavier_stiffer_tether() {
  AutogyroParameters p;
  p.tether_mass_per_length = 0.013;
  p.tether_axial_stiffness = 3.2e5;
  return p;
}

TEST(RotorPitchCurve, APointDoesNotDependOnWhatWasAskedBefore) {
  const AutogyroParameters p;
  RotorPitchCurve upward(p, 10.0), downward(p, 10.0);
  const std::vector<int> points{9, 10, 11, 20, 21};
  for (int k : points) upward.fine(k);
  for (auto k = points.rbegin(); k != points.rend(); ++k) downward.fine(*k);
  for (int k : points) {
    const TrimPoint a = upward.fine(k), b = downward.fine(k);
    EXPECT_EQ(a.thrust_n, b.thrust_n) << k;
    EXPECT_EQ(a.h_force_n, b.h_force_n) << k;
    EXPECT_EQ(a.rotor_speed_rad_s, b.rotor_speed_rad_s) << k;
    EXPECT_EQ(a.flap_rad, b.flap_rad) << k;
  }
}

TEST(RotorPitchCurve, AFlightWithAnotherTetherReusesTheTrimsAndGetsItsOwnMaximumBitForBit) {
  const AutogyroModel seed{AutogyroParameters{}};
  const AutogyroModel other{heavier_stiffer_tether()};
  ModelCache cache;
  const AltitudeMaximum seed_top = cache.altitude_maximum(seed, 10.0);
  const int trims_before = cache.rotor_curve(seed.parameters(), 10.0)->coarse_solved() +
                           cache.rotor_curve(seed.parameters(), 10.0)->fine_solved();
  const AltitudeMaximum other_top = cache.altitude_maximum(other, 10.0);
  const auto curve = cache.rotor_curve(other.parameters(), 10.0);
  EXPECT_EQ(cache.statistics().rotor_curves, 1);  // one curve for both tethers
  // The other tether's maximum lies near the seed's: at most a few new grid points.
  EXPECT_LE(curve->coarse_solved() + curve->fine_solved() - trims_before, 4);
  // ... and the numbers are those of a search of its own.
  const AltitudeMaximum alone = find_altitude_maximum(other, 10.0);
  EXPECT_EQ(other_top.pitch_rad, alone.pitch_rad);
  EXPECT_EQ(other_top.altitude_m, alone.altitude_m);
  EXPECT_EQ(other_top.tension_n, alone.tension_n);
  EXPECT_EQ(other_top.advance_ratio, alone.advance_ratio);
  // A heavier tether hangs lower and needs more pitch for its maximum (more lift to carry).
  EXPECT_LT(other_top.altitude_m, seed_top.altitude_m);
  EXPECT_GT(other_top.pitch_rad, seed_top.pitch_rad);
}

TEST(RotorPitchCurve, ThreadsSharingACurveGetTheSerialNumbers) {
  const AutogyroParameters tethers[2] = {AutogyroParameters{}, heavier_stiffer_tether()};
  AltitudeMaximum serial[2];
  for (int i = 0; i < 2; ++i) serial[i] = find_altitude_maximum(AutogyroModel(tethers[i]), 12.0);
  ModelCache cache;
  AltitudeMaximum parallel[2];
  std::vector<std::thread> threads;
  for (int i = 0; i < 2; ++i) {
    threads.emplace_back([&, i] { parallel[i] = cache.altitude_maximum(AutogyroModel(tethers[i]), 12.0); });
  }
  for (std::thread& thread : threads) thread.join();
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(parallel[i].pitch_rad, serial[i].pitch_rad) << i;
    EXPECT_EQ(parallel[i].altitude_m, serial[i].altitude_m) << i;
  }
}

// The reference: golden section on fine trims, each started from the last one solved, to 1e-7 rad
// inside +-0.5 deg of the curve's answer (an independent path through the same trim).
TEST(RotorPitchCurve, TheMaximumAgreesWithAGoldenSectionOnFineTrims) {
  const AutogyroModel model{AutogyroParameters{}};
  for (double wind : {8.0, 12.0}) {
    const AltitudeMaximum top = find_altitude_maximum(model, wind);
    ASSERT_TRUE(top.found);
    TrimContinuation trims(model, wind);
    auto altitude = [&](double pitch) { return trims.solve(pitch).z_m; };
    double low = top.pitch_rad - 0.5 * kDegree, high = top.pitch_rad + 0.5 * kDegree;
    const double ratio = (std::sqrt(5.0) - 1.0) / 2.0;
    double x1 = high - ratio * (high - low), x2 = low + ratio * (high - low);
    double f1 = altitude(x1), f2 = altitude(x2);
    while (high - low > 1e-7) {
      if (f1 < f2) { low = x1; x1 = x2; f1 = f2; x2 = low + ratio * (high - low); f2 = altitude(x2); }
      else { high = x2; x2 = x1; f2 = f1; x1 = high - ratio * (high - low); f1 = altitude(x1); }
    }
    const TrimPoint reference = trims.solve(0.5 * (low + high));
    // The old 1e-4 rad golden section on fine trims was off by up to 3e-5 rad and 2 um.
    EXPECT_NEAR(top.pitch_rad, reference.pitch_rad, 5e-6) << wind;
    EXPECT_NEAR(top.altitude_m, reference.z_m, 5e-6) << wind;
    // Tension and mu change by about 1e-5 relative over that 5e-6 rad of pitch (dT/dbeta ~ 5000 N/rad).
    EXPECT_NEAR(top.tension_n, reference.tension_n, 2e-5 * reference.tension_n) << wind;
    EXPECT_NEAR(top.advance_ratio, reference.advance_ratio, 2e-5 * reference.advance_ratio) << wind;
  }
}

}  // namespace
}  // namespace autogyro::core
