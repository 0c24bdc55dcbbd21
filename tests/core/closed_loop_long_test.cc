// The seed's closed-loop trends (section 4) on the model, in steady wind steps without turbulence:
// with k1, k2 < 0 the estimated beta|zmax moves to lower pitch as the wind rises, a_hat rises,
// b_hat falls and c_hat rises; with k1, k2 > 0 it moves up; rotor 1 is braked at steady state and
// the brakes stay within [-1, 0] N m and never act together.
#include <gtest/gtest.h>

#include <cmath>

#include "core/closed_loop.h"

namespace autogyro::core {
namespace {

ClosedLoopScenario stepped_scenario(double k1, double k2) {
  ClosedLoopScenario scenario;
  scenario.duration_s = 3600;
  scenario.wind.schedule.levels = {{0, 8}, {1500, 10}, {2500, 12}};
  scenario.wind.turbulence.model = TurbulenceModel::kNone;
  scenario.supervisor.hold_until_s = 300;
  scenario.supervisor.adaptive.k1 = k1;
  scenario.supervisor.adaptive.k2 = k2;
  scenario.record_period_s = 1.0;
  return scenario;
}

double sample_at(const ClosedLoopRun& run, double time_s, double TimeSample::*field) {
  for (const TimeSample& sample : run.simulation.samples)
    if (sample.time_s >= time_s) return sample.*field;
  return NAN;
}

TEST(ClosedLoop, NegativeGainsMoveTheEstimatedOptimumDownAsTheWindRises) {
  const ClosedLoopRun run = run_closed_loop(stepped_scenario(-0.0003, -0.003));
  ASSERT_EQ(run.simulation.status, RunStatus::kCompleted) << run.simulation.reason;
  const double at8 = sample_at(run, 1400, &TimeSample::pitch_at_max_rad);
  const double at10 = sample_at(run, 2400, &TimeSample::pitch_at_max_rad);
  const double at12 = sample_at(run, 3500, &TimeSample::pitch_at_max_rad);
  EXPECT_GT(at8, at10);
  EXPECT_GT(at10, at12);
  EXPECT_LT(sample_at(run, 1400, &TimeSample::a_hat), sample_at(run, 3500, &TimeSample::a_hat));
  EXPECT_GT(sample_at(run, 1400, &TimeSample::b_hat), sample_at(run, 3500, &TimeSample::b_hat));
  EXPECT_LT(sample_at(run, 1400, &TimeSample::c_hat), sample_at(run, 3500, &TimeSample::c_hat));
  // At 8 m/s, the level the estimate was fitted on, e_zmax approaches zero (seed Fig. 6(g)).
  EXPECT_LT(std::abs(run.metrics.values.at("level_1_e_zmax_end_m")), 2.0);
  // Integral action holds beta_r; the brakes are exclusive, within bounds, and rotor 1 brakes.
  double rotor_1_braking = 0;
  for (const TimeSample& s : run.simulation.samples) {
    EXPECT_LE(s.brake_torque_nm[0], 0.0);
    EXPECT_GE(s.brake_torque_nm[0], -1.0);
    EXPECT_LE(s.brake_torque_nm[1], 0.0);
    EXPECT_GE(s.brake_torque_nm[1], -1.0);
    EXPECT_TRUE(s.brake_torque_nm[0] == 0.0 || s.brake_torque_nm[1] == 0.0) << "t = " << s.time_s;
    if (s.time_s > 1000 && s.time_s < 1400) rotor_1_braking += s.brake_torque_nm[0];
  }
  EXPECT_LT(rotor_1_braking / 400, -0.1);
  EXPECT_LT(std::abs(sample_at(run, 1400, &TimeSample::pitch_rad) - sample_at(run, 1400, &TimeSample::pitch_reference_rad)),
            0.2 * 3.14159 / 180);
}

TEST(ClosedLoop, PositiveGainsMoveTheEstimatedOptimumUp) {
  const ClosedLoopRun run = run_closed_loop(stepped_scenario(0.0003, 0.003));
  ASSERT_EQ(run.simulation.status, RunStatus::kCompleted) << run.simulation.reason;
  EXPECT_LT(sample_at(run, 1400, &TimeSample::pitch_at_max_rad), sample_at(run, 3500, &TimeSample::pitch_at_max_rad));
}

TEST(ClosedLoop, ARunIsAPureFunctionOfItsScenarioAndSeed) {
  ClosedLoopScenario scenario = stepped_scenario(-0.0003, -0.003);
  scenario.duration_s = 400;
  scenario.wind.turbulence.model = TurbulenceModel::kIecKaimal;
  scenario.wind.turbulence.record_duration_s = 400;
  // a computes its maxima into a cache of its own; b and c take them from a cache b filled.
  ModelCache cache;
  const ClosedLoopRun a = run_closed_loop(scenario), b = run_closed_loop(scenario, cache);
  ASSERT_EQ(a.simulation.samples.size(), b.simulation.samples.size());
  for (std::size_t k = 0; k < a.simulation.samples.size(); ++k) {
    EXPECT_EQ(a.simulation.samples[k].z_m, b.simulation.samples[k].z_m);
    EXPECT_EQ(a.simulation.samples[k].a_hat, b.simulation.samples[k].a_hat);
  }
  scenario.wind.turbulence.seed = 2;
  const ClosedLoopRun c = run_closed_loop(scenario, cache);
  EXPECT_GT(cache.statistics().hits, 0);
  EXPECT_NE(a.simulation.samples.back().z_m, c.simulation.samples.back().z_m);
}

}  // namespace
}  // namespace autogyro::core

namespace autogyro::core {
namespace {

TEST(ClosedLoop, ThePidAltitudeBaselineTracksAReachableAltitudeLeftOfTheMaximum) {
  // The seed's earlier two-loop controller: stable for targets left of beta|zmax.
  ClosedLoopScenario scenario;
  scenario.duration_s = 2500;
  scenario.wind.schedule.levels = {{0, 10}};
  scenario.wind.turbulence.model = TurbulenceModel::kNone;
  scenario.supervisor.mode = SupervisorMode::kPidAltitude;
  scenario.supervisor.hold_pitch_rad = 8.5 * 3.141592653589793 / 180;
  scenario.supervisor.hold_until_s = 100;
  scenario.supervisor.pid.desired_altitude_m = 935.0;  // the equilibrium near beta = 7 deg at 10 m/s
  const ClosedLoopRun run = run_closed_loop(scenario);
  ASSERT_EQ(run.simulation.status, RunStatus::kCompleted) << run.simulation.reason;
  EXPECT_NEAR(run.simulation.samples.back().z_m, 935.0, 2.0);
  EXPECT_LT(run.simulation.samples.back().pitch_rad, 10 * 3.141592653589793 / 180);
}

}  // namespace
}  // namespace autogyro::core
