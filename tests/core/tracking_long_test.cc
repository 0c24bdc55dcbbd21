// The tracking laws' no-turbulence flights of the seed's schedule (8 -> 10 -> 12 m/s, 3000 s each,
// hold at 8.5 deg until 1200 s) on the reduced-order model: the settled-window mean deficit below
// the constrained maximum (mu >= 0.1, tension <= 1500 N) at every level, and no lost pitch control.
// The full model's figures are in docs/controllers.md.
#include <gtest/gtest.h>

#include <cstdio>

#include "core/closed_loop.h"

namespace autogyro::core {
namespace {

ClosedLoopScenario calm_seed_schedule(SupervisorMode mode) {
  ClosedLoopScenario scenario;
  scenario.fidelity = ModelFidelity::kReduced;
  scenario.duration_s = 9000;
  scenario.wind.schedule.levels = {{0, 8}, {3000, 10}, {6000, 12}};
  scenario.wind.turbulence.model = TurbulenceModel::kNone;
  scenario.supervisor.mode = mode;
  scenario.supervisor.tracking.mu_margin = 0.0;  // no turbulence: aim at the constraint itself
  scenario.record_period_s = 1.0;
  return scenario;
}

void expect_settled_deficits_below(const ClosedLoopRun& run, double bound_m) {
  ASSERT_EQ(run.simulation.status, RunStatus::kCompleted) << run.simulation.reason;
  EXPECT_FALSE(run.metrics.failed()) << run.metrics.failure_reasons.front();
  for (int level = 1; level <= 3; ++level) {
    const double deficit = run.metrics.values.at("level_" + std::to_string(level) + "_constrained_deficit_mean_m");
    std::printf("level %d: settled deficit below the constrained maximum %.3f m\n", level, deficit);
    EXPECT_LE(deficit, bound_m) << "level " << level;
  }
  EXPECT_EQ(run.metrics.values.at("failed_pitch_control_lost"), 0.0);
}

TEST(TrackingLong, MapScheduleReachesTheConstrainedMaximumAtEveryLevel) {
  expect_settled_deficits_below(run_closed_loop(calm_seed_schedule(SupervisorMode::kMapSchedule)), 1.0);
}

TEST(TrackingLong, SlopeSeekingReachesTheConstrainedMaximumAtEveryLevel) {
  expect_settled_deficits_below(run_closed_loop(calm_seed_schedule(SupervisorMode::kSlopeSeeking)), 1.0);
}

TEST(TrackingLong, ExtremumSeekingReachesTheConstrainedMaximumAtEveryLevel) {
  expect_settled_deficits_below(run_closed_loop(calm_seed_schedule(SupervisorMode::kExtremumSeeking)), 1.5);
}

TEST(TrackingLong, ModelFreeSlopeSeekingClimbsFromTheHoldPitchWithoutLosingTheVehicle) {
  // Without the map's feed-forward the law starts from the hold pitch (8.5 deg) and must find the
  // maxima itself; docs/controllers.md gives its (larger) deficits. Here: it completes, keeps pitch
  // control and ends each level nearer the maximum than the hold pitch is.
  ClosedLoopScenario scenario = calm_seed_schedule(SupervisorMode::kSlopeSeeking);
  scenario.supervisor.tracking.feedforward = SeekingFeedforward::kNone;
  const ClosedLoopRun run = run_closed_loop(scenario);
  ASSERT_EQ(run.simulation.status, RunStatus::kCompleted) << run.simulation.reason;
  EXPECT_EQ(run.metrics.values.at("failed_pitch_control_lost"), 0.0);
  for (int level = 1; level <= 3; ++level) {
    const double deficit = run.metrics.values.at("level_" + std::to_string(level) + "_constrained_deficit_mean_m");
    std::printf("model-free slope seeking, level %d: settled deficit %.3f m\n", level, deficit);
    EXPECT_LT(deficit, 10.0) << "level " << level;
  }
}

}  // namespace
}  // namespace autogyro::core
