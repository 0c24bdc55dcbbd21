// The accuracy of the production integrator settings against a tight-tolerance reference run:
// the settings whose speed bench/plant_bench.cc reports must keep the altitude within 0.1 m over
// 600 s of closed-loop flight (PI hold, 10 m/s, beta 10 deg, from trim).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/simulation.h"
#include "core/trim.h"

namespace autogyro::core {
namespace {

SimulationResult fly(const AutogyroModel& model, const TrimPoint& trim, const IntegratorOptions& integrator) {
  const ConstantWind wind(10.0);
  SimulationOptions options;
  options.duration_s = 600.0;
  options.record_period_s = 1.0;
  options.integrator = integrator;
  return simulate(model, wind, initial_state_from_trim(trim), options);
}

double worst_altitude_difference(const SimulationResult& a, const SimulationResult& b) {
  double worst = 0;
  for (std::size_t k = 0; k < std::min(a.samples.size(), b.samples.size()); ++k) {
    worst = std::max(worst, std::abs(a.samples[k].z_m - b.samples[k].z_m));
  }
  return worst;
}

TEST(IntegratorAccuracy, ProductionSettingsTrackATightReferenceOver600s) {
  const AutogyroModel model{AutogyroParameters{}};
  const TrimPoint trim = solve_trim(model, 10.0, 10.0 * std::numbers::pi / 180.0);
  IntegratorOptions tight = default_integrator_options(IntegratorMethod::kAdaptiveRungeKutta);
  tight.relative_tolerance = 1e-10;
  for (double& atol : tight.absolute_tolerances) atol *= 1e-4;
  tight.use_verner = true;
  const SimulationResult reference = fly(model, trim, tight);
  ASSERT_EQ(reference.status, RunStatus::kCompleted) << reference.reason;

  IntegratorOptions rk4 = default_integrator_options(IntegratorMethod::kFixedStepRk4);
  rk4.fixed_step_s = 0.01;
  const SimulationResult fixed = fly(model, trim, rk4);
  ASSERT_EQ(fixed.status, RunStatus::kCompleted) << fixed.reason;
  EXPECT_LT(worst_altitude_difference(fixed, reference), 0.1);

  const SimulationResult adaptive = fly(model, trim, default_integrator_options());
  ASSERT_EQ(adaptive.status, RunStatus::kCompleted) << adaptive.reason;
  EXPECT_LT(worst_altitude_difference(adaptive, reference), 0.1);

  const SimulationResult bdf = fly(model, trim, default_integrator_options(IntegratorMethod::kBdf));
  ASSERT_EQ(bdf.status, RunStatus::kCompleted) << bdf.reason;
  EXPECT_LT(worst_altitude_difference(bdf, reference), 0.1);
  std::printf("altitude error vs reference over 600 s: rk4 10 ms %.2e m, dp5 1e-6 %.2e m, bdf %.2e m\n",
              worst_altitude_difference(fixed, reference), worst_altitude_difference(adaptive, reference),
              worst_altitude_difference(bdf, reference));
}

}  // namespace
}  // namespace autogyro::core
