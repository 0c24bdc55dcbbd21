#include "core/adaptive_estimator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/pitch_supervisor.h"

namespace autogyro::core {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;

const QuadraticEstimate kInitial{30000.0, 7000.0, 500.0};  // vertex near 6.7 deg

TEST(AdaptiveEstimator, ClosedFormMatchesTheLiteralInnerLoop) {
  // Without the sgn terms the literal loop converges; it must land where the closed form does.
  for (double k_sign : {1.0, -1.0}) {
    AdaptiveGains closed;
    closed.k1 = k_sign * 0.0003;
    closed.k2 = k_sign * 0.003;
    AdaptiveGains iterated = closed;
    iterated.method = EstimatorMethod::kIterate;
    iterated.inner_step_s = 0.05;
    iterated.convergence_m = 1e-9;
    AdaptiveEstimator a(closed, kInitial), b(iterated, kInitial);
    for (int sample = 0; sample < 20; ++sample) {
      const double pitch = (8 + 0.1 * sample) * kDegree, rate = 0.002 * (sample % 3), altitude = 930 + sample;
      const EstimatorUpdate ua = a.update(altitude, pitch, rate);
      const EstimatorUpdate ub = b.update(altitude, pitch, rate);
      ASSERT_TRUE(ub.converged);
      EXPECT_NEAR(ua.error_after_m, 0.0, 1e-8);
      EXPECT_GT(ub.inner_iterations, 10);
    }
    // Euler with a small inner step approaches the exact limit to first order in the step.
    EXPECT_NEAR(a.estimate().a / b.estimate().a, 1.0, 2e-3) << k_sign;
    EXPECT_NEAR(a.estimate().b / b.estimate().b, 1.0, 2e-3);
    EXPECT_NEAR(a.estimate().c / b.estimate().c, 1.0, 2e-3);
  }
}

TEST(AdaptiveEstimator, ClosedFormWithSignTermsMatchesAFineIntegration) {
  // With e_amax, e_bmax > 0 and beta' != 0 a discrete loop chatters on the sgn terms; the closed
  // form is the exact limit of the inner ODE, integrated here finely up to the zero of e.
  AdaptiveGains gains;
  gains.e_amax = 5000;
  gains.e_bmax = 50;
  const double pitch = 9 * kDegree, rate = 0.003, altitude = kInitial.altitude_at(pitch) + 4.0;
  AdaptiveEstimator estimator(gains, kInitial);
  estimator.update(altitude, pitch, rate);
  QuadraticEstimate fine = kInitial;
  const double fa = 2 * gains.e_amax * pitch * rate, fb = gains.e_bmax * rate, h = 1e-3;
  double e = altitude - fine.altitude_at(pitch);
  while (true) {
    const QuadraticEstimate before = fine;
    const double e_before = e;
    fine.a += -h * (gains.k1 * e + fa) / (pitch * pitch);
    fine.b += h * (gains.k2 * e + fb) / pitch;
    fine.c += h * gains.k3 * e;
    e = altitude - fine.altitude_at(pitch);
    if (e <= 0) {  // interpolate to the crossing
      const double w = e_before / (e_before - e);
      fine.a = before.a + w * (fine.a - before.a);
      fine.b = before.b + w * (fine.b - before.b);
      fine.c = before.c + w * (fine.c - before.c);
      break;
    }
  }
  EXPECT_NEAR(estimator.estimate().a / fine.a, 1.0, 1e-5);
  EXPECT_NEAR(estimator.estimate().b / fine.b, 1.0, 1e-5);
  EXPECT_NEAR(estimator.estimate().c / fine.c, 1.0, 1e-5);
  EXPECT_NEAR(estimator.estimate().altitude_at(pitch), altitude, 1e-8);
}

TEST(AdaptiveEstimator, UpdateRatiosFollowTheGains) {
  // With e_amax = e_bmax = 0: -da beta^2 : db beta : dc = k1 : k2 : k3 (model.md 2.9).
  AdaptiveGains gains;
  AdaptiveEstimator estimator(gains, kInitial);
  const double pitch = 9 * kDegree;
  estimator.update(kInitial.altitude_at(pitch) + 3.0, pitch, 0.0);
  const double da = estimator.estimate().a - kInitial.a, db = estimator.estimate().b - kInitial.b,
               dc = estimator.estimate().c - kInitial.c;
  const double k = gains.k1 + gains.k2 + gains.k3;
  EXPECT_NEAR(-da * pitch * pitch, gains.k1 / k * 3.0, 1e-9);
  EXPECT_NEAR(db * pitch, gains.k2 / k * 3.0, 1e-9);
  EXPECT_NEAR(dc, gains.k3 / k * 3.0, 1e-9);
  // The seed's negative k1, k2: a rise in altitude raises a_hat and lowers b_hat, so beta|zmax falls.
  EXPECT_GT(da, 0);
  EXPECT_LT(db, 0);
  EXPECT_LT(estimator.estimate().pitch_at_vertex(), kInitial.pitch_at_vertex());
}

TEST(AdaptiveEstimator, GuardsSmallPitch) {
  AdaptiveEstimator estimator(AdaptiveGains{}, kInitial);
  const EstimatorUpdate update = estimator.update(600.0, 0.0, 0.0);
  EXPECT_TRUE(std::isfinite(estimator.estimate().a));
  EXPECT_TRUE(std::isfinite(estimator.estimate().b));
  EXPECT_NEAR(update.error_after_m, 600.0 - estimator.estimate().altitude_at(0.5 * kDegree), 1e-9);
}

TEST(AdaptiveEstimator, FitQuadraticIsExact) {
  const double pitch[3] = {8 * kDegree, 10 * kDegree, 12 * kDegree};
  double altitude[3];
  for (int k = 0; k < 3; ++k) altitude[k] = kInitial.altitude_at(pitch[k]);
  const QuadraticEstimate fit = fit_quadratic(pitch, altitude);
  EXPECT_NEAR(fit.a / kInitial.a, 1, 1e-9);
  EXPECT_NEAR(fit.b / kInitial.b, 1, 1e-9);
  EXPECT_NEAR(fit.c / kInitial.c, 1, 1e-9);
}

TEST(AdaptiveEstimator, BadGainsAreRefusedByName) {
  AdaptiveGains gains;
  gains.k3 = 0.001;  // k = -0.0023 < 0
  try {
    validate(gains);
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("k1 + k2 + k3 > 0"), std::string::npos) << error.what();
  }
  gains = AdaptiveGains{};
  gains.method = EstimatorMethod::kIterate;
  gains.inner_step_s = 1000;  // k * h = 6.7 > 2: unstable
  EXPECT_THROW(validate(gains), std::invalid_argument);
}

TEST(PitchSupervisor, HoldsUntilTheTimelineThenFollowsTheVertexWithinTheSafeRange) {
  SupervisorOptions options;
  options.initial_estimate = kInitial;
  options.estimator_period_s = 0.1;
  options.hold_until_s = 1.0;
  options.max_reference_rad = 6 * kDegree;
  PitchSupervisor supervisor(options, 0.01);
  double state[kStateCount] = {};
  state[kAltitude] = kInitial.altitude_at(8.5 * kDegree);
  state[kPitch] = 8.5 * kDegree;
  EXPECT_DOUBLE_EQ(supervisor.pitch_reference(0.0, state), 8.5 * kDegree);
  EXPECT_DOUBLE_EQ(supervisor.pitch_reference(0.5, state), 8.5 * kDegree);
  double reference = 0;
  for (int k = 0; k < 20; ++k) reference = supervisor.pitch_reference(1.0 + 0.01 * k, state);
  EXPECT_NEAR(reference, 6 * kDegree, 1e-12);  // vertex 6.7 deg clamped to the 6 deg ceiling
  EXPECT_GT(supervisor.estimator_updates(), 1);
}

}  // namespace
}  // namespace autogyro::core
