// The maximum-altitude tracking laws' parts against independent references: the wind estimate
// against the trim's own mean wind, the map's maxima against find_altitude_maximum, the extremum
// seeker's demodulated gradient against a known quadratic, the least-squares fit against the
// coefficients it was fed, and the pitch-control-lost flag on a synthetic flight.
#include "core/tracking_supervisor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/altitude_maximum.h"
#include "core/model_cache.h"
#include "core/run_metrics.h"

namespace autogyro::core {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

const AutogyroModel& model() {
  static const AutogyroModel instance{AutogyroParameters{}};
  return instance;
}

ModelCache& cache() {
  static ModelCache instance;
  return instance;
}

std::shared_ptr<const TrackingMap> small_map() {
  TrackingMapGrid grid;
  grid.lowest_wind_m_s = 8;
  grid.highest_wind_m_s = 12;
  grid.wind_step_m_s = 2;
  grid.lowest_pitch_rad = 6 * kDegree;
  grid.highest_pitch_rad = 16 * kDegree;
  grid.pitch_step_rad = 1 * kDegree;
  return cache().tracking_map(
      "test|" + parameters_fingerprint(model().parameters()),
      [](double wind, double pitch, double guess) {
        TrimOptions options;
        options.advance_ratio_guess = guess;
        return solve_trim(model(), wind, pitch, options);
      },
      grid, TrackingConstraints{});
}

TEST(TrackingMap, WindFromTheRotorIsWithinOnePercentAtEquilibria) {
  const auto map = small_map();
  for (double wind : {8.0, 9.0, 10.5, 12.0}) {
    for (double beta_deg : {7.3, 9.0, 11.6, 14.2}) {
      const TrimPoint point = solve_trim(model(), wind, beta_deg * kDegree);
      ASSERT_TRUE(point.feasible) << wind << " m/s, " << beta_deg << " deg";
      const double estimate =
          map->wind_from_rotor(point.pitch_rad, point.rotor_speed_rad_s, model().parameters().rotor_radius, 10.0);
      EXPECT_NEAR(estimate / wind, 1.0, 0.01) << wind << " m/s, " << beta_deg << " deg";
    }
  }
}

TEST(TrackingMap, MaximaAgreeWithTheGoldenSectionSearch) {
  const auto map = small_map();
  for (double wind : {8.0, 10.0, 12.0}) {
    const AltitudeMaximum top = cache().altitude_maximum(model(), wind);
    ASSERT_TRUE(top.found);
    EXPECT_NEAR(map->best_pitch(wind) / kDegree, top.pitch_rad / kDegree, 0.15) << wind << " m/s";
  }
  // At 8 m/s the maximum sits at mu = 0.098 < 0.1: the constrained maximum is where mu = 0.1.
  const TrimPoint constrained = find_constrained_maximum(
      [](double pitch) { return solve_trim(model(), 8.0, pitch); }, cache().altitude_maximum(model(), 8.0).pitch_rad,
      2 * kDegree, TrackingConstraints{});
  ASSERT_TRUE(constrained.feasible);
  EXPECT_NEAR(constrained.advance_ratio, 0.1, 2e-4);
  EXPECT_NEAR(map->constrained_pitch(8.0) / kDegree, constrained.pitch_rad / kDegree, 0.1);
  // Not binding at 10 and 12 m/s.
  EXPECT_DOUBLE_EQ(map->constrained_pitch(10.0), map->best_pitch(10.0));
}

TEST(TrackingSupervisor, MapScheduleSettlesOnTheMapsConstrainedMaximumWithoutAJump) {
  const auto map = small_map();
  TrackingContext context;
  context.map = map;
  context.hold_until_s = 10.0;
  TrackingOptions options;
  options.mu_margin = 0.0;
  TrackingSupervisor supervisor(TrackingLaw::kMapSchedule, options, context, 0.01);
  const TrimPoint point = solve_trim(model(), 10.0, 9.0 * kDegree);
  std::array<double, kStateCount> state = initial_state_from_trim(point);
  double last = context.hold_pitch_rad;
  double reference = last;
  for (int k = 0; k < 20000; ++k) {  // 200 s at the equilibrium's measurements
    reference = supervisor.pitch_reference(k * 0.01, state.data());
    EXPECT_LE(std::abs(reference - last), options.max_reference_rate_rad_s * 0.1 + 1e-12);
    last = reference;
  }
  EXPECT_NEAR(supervisor.wind_estimate_m_s(), 10.0, 0.1);
  EXPECT_NEAR(reference, map->constrained_pitch(supervisor.wind_estimate_m_s()), 1e-9);
  EXPECT_NEAR(reference / kDegree, 9.82, 0.2);
}

TEST(TrackingSupervisor, ASaturatedLoweringBrakeStopsTheReferenceFallingWithoutRaisingIt) {
  // Held at 12 deg in 10 m/s the map asks for 9.8 deg, but rotor 1 (which lowers beta) is saturated
  // throughout: the reference may stop falling, and must never rise above where it started.
  const auto map = small_map();
  TrackingContext context;
  context.map = map;
  context.hold_until_s = 10.0;
  context.hold_pitch_rad = 12.0 * kDegree;
  TrackingOptions options;
  TrackingSupervisor supervisor(TrackingLaw::kMapSchedule, options, context, 0.01);
  const TrimPoint point = solve_trim(model(), 10.0, 12.0 * kDegree);
  std::array<double, kStateCount> state = initial_state_from_trim(point);
  double previous = context.hold_pitch_rad, lowest = previous;
  for (int k = 0; k < 60000; ++k) {  // 600 s
    supervisor.observe_brakes({context.torque_min_nm, 0.0});
    const double reference = supervisor.pitch_reference(k * 0.01, state.data());
    EXPECT_LE(reference, previous + 1e-12) << "t = " << k * 0.01 << " s";
    previous = reference;
    lowest = std::min(lowest, reference);
  }
  // It fell until the low-passed brake crossed the authority threshold (about 32 s at 0.05 deg/s),
  // then held, well above the map's 9.8 deg.
  EXPECT_LT(lowest, context.hold_pitch_rad - 0.5 * kDegree);
  EXPECT_GT(lowest, map->constrained_pitch(10.0) + 0.5 * kDegree);
}

TEST(ExtremumGradient, DemodulatedGradientHasTheRightSignAndSize) {
  // A static map J(u) = 100 - 2000 (u - 0.2)^2 [m, rad]: dJ/du = -4000 (u - 0.2).
  for (double centre : {0.15, 0.25}) {
    ExtremumGradient seeker(0.5 * kDegree, 300.0, 0.0, 0.1);
    for (int k = 0; k < 30000; ++k) {  // 10 periods
      const double t = k * 0.1;
      const double u = centre + seeker.dither(t);
      seeker.update(t, 100 - 2000 * (u - 0.2) * (u - 0.2));
    }
    const double expected = -4000 * (centre - 0.2);
    EXPECT_NEAR(seeker.gradient() / expected, 1.0, 0.1) << "centre " << centre;
  }
}

TEST(ForgettingLeastSquares, RecoversTheCoefficientsOfALinearModel) {
  ForgettingLeastSquares fit(1.0 - 0.1 / 300.0, 1e4);
  for (int k = 0; k < 20000; ++k) {
    const double x1 = std::sin(0.01 * k), x2 = std::cos(0.0037 * k) + 0.5;
    fit.update({1.0, x1, x2}, 900 + 3 * x1 - 20 * x2);
  }
  EXPECT_NEAR(fit.coefficients()[0], 900, 1e-6);
  EXPECT_NEAR(fit.coefficients()[1], 3, 1e-6);
  EXPECT_NEAR(fit.coefficients()[2], -20, 1e-6);
}

TEST(TrackingOptions, OutOfRangeValuesAreRefusedNamingTheKey) {
  auto message = [](TrackingOptions options, TrackingLaw law) {
    try {
      validate(options, law);
    } catch (const std::invalid_argument& error) {
      return std::string(error.what());
    }
    return std::string();
  };
  TrackingOptions o;
  o.max_reference_rate_rad_s = 0;
  EXPECT_NE(message(o, TrackingLaw::kMapSchedule).find("max_reference_rate_deg_s"), std::string::npos);
  o = {};
  o.map_bias_rad = 20 * kDegree;
  EXPECT_NE(message(o, TrackingLaw::kMapSchedule).find("map_bias_deg = 20"), std::string::npos);
  o = {};
  o.dither_amplitude_rad = 0;
  EXPECT_NE(message(o, TrackingLaw::kExtremumSeeking).find("dither_amplitude_deg"), std::string::npos);
  EXPECT_EQ(message(o, TrackingLaw::kSlopeSeeking), "");
  o = {};
  o.window_s = 1;
  EXPECT_NE(message(o, TrackingLaw::kSlopeSeeking).find("window_s"), std::string::npos);
  o = {};
  o.max_correction_rad = 0;
  EXPECT_NE(message(o, TrackingLaw::kSlopeSeeking).find("max_correction_deg = 0"), std::string::npos);
  EXPECT_EQ(message(o, TrackingLaw::kMapSchedule), "");
  o = {};
  o.max_correction_rate_rad_s = 2 * kDegree;
  EXPECT_NE(message(o, TrackingLaw::kExtremumSeeking).find("max_correction_rate_deg_s = 2"), std::string::npos);
  o = {};
  o.wind_gate_m_s = -1;
  EXPECT_NE(message(o, TrackingLaw::kExtremumSeeking).find("wind_gate_m_s = -1"), std::string::npos);
}

TEST(TrackingSupervisor, SeekingLawsWithTheMapFeedForwardStartFromTheMapAndStayInsideTheirBounds) {
  // At a held equilibrium (10 m/s, 9 deg) the altitude does not answer the dither, so neither the
  // slope nor the gradient moves the correction: the centre is the map's beta_c at the one-period
  // mean wind, and the reference stays within the dither of it, rate-limited, never above the bound.
  const auto map = small_map();
  for (TrackingLaw law : {TrackingLaw::kSlopeSeeking, TrackingLaw::kExtremumSeeking}) {
    TrackingContext context;
    context.map = map;
    context.hold_until_s = 10.0;
    TrackingOptions options;
    options.mu_margin = 0.0;
    TrackingSupervisor supervisor(law, options, context, 0.01);
    const TrimPoint point = solve_trim(model(), 10.0, 9.0 * kDegree);
    std::array<double, kStateCount> state = initial_state_from_trim(point);
    double last = context.hold_pitch_rad;
    const double dither_rate = options.dither_amplitude_rad * 2 * std::numbers::pi / options.dither_period_s;
    for (int k = 0; k < 60000; ++k) {  // 600 s
      const double reference = supervisor.pitch_reference(k * 0.01, state.data());
      EXPECT_LE(std::abs(reference - last), (options.max_reference_rate_rad_s + dither_rate) * 0.1 + 1e-12);
      last = reference;
      if (k * 0.01 > 400) {
        EXPECT_NEAR(reference, map->constrained_pitch(10.0), options.dither_amplitude_rad + 0.002) << k;
      }
    }
    TimeSample sample{};
    supervisor.annotate(sample);
    EXPECT_NEAR(sample.pitch_at_max_rad, map->constrained_pitch(supervisor.wind_estimate_m_s()), 0.2 * kDegree);
  }
}

TEST(RunMetrics, PitchControlLostIsAFailureWithItsReason) {
  SimulationResult run;
  for (int k = 0; k <= 2000; ++k) {
    TimeSample s{};
    s.time_s = k;
    s.z_m = 900;
    s.pitch_reference_rad = 10 * kDegree;
    s.pitch_rad = (k >= 1300 && k < 1500 ? 15 : 10) * kDegree;  // 200 s off by 5 deg
    s.advance_ratio = {0.12, 0.12};
    s.mean_wind_m_s = 10;
    run.samples.push_back(s);
  }
  MetricsOptions options;
  std::vector<AltitudeMaximum> maxima(run.samples.size());
  RunMetrics metrics = compute_run_metrics_with_maxima(run, {{0, 2001, 10}}, maxima, options);
  ASSERT_TRUE(metrics.failed());
  EXPECT_NE(metrics.failure_reasons.front().find("pitch control lost"), std::string::npos);
  EXPECT_DOUBLE_EQ(metrics.values["failed_pitch_control_lost"], 1.0);
  options.pitch_lost_time_s = 250;
  EXPECT_FALSE(compute_run_metrics_with_maxima(run, {{0, 2001, 10}}, maxima, options).failed());
}

}  // namespace
}  // namespace autogyro::core
