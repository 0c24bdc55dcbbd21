// The reduced-order model (default load table) against the full 13-DOF model:
//  - the table against the periodic blade-element solution between its nodes;
//  - equilibria against solve_trim (both quasi-static, same blade model) at 8, 10, 12 m/s over
//    beta = 4-20 deg, and the altitude maximum and its pitch;
//  - time-marched equilibria of both models with the PI hold;
//  - step responses: a wind step 8 -> 10 m/s (60 s cosine ramp) with the PI hold and with the
//    adaptive loop, and a pitch-reference step 10 -> 12 deg: altitude, drift, pitch and rotor
//    speed compared as RMS and peak differences, and the altitude's 63 % time.
// The reduced model lacks the blade flap dynamics (flap mode ~ -8 +- 26i 1/s, overdamped parts
// at -6 and -40 1/s) and the 4/rev loads; everything slower than ~1 rad/s (rotor speed 3-19 s,
// tether and pendulum modes of tens of seconds, the altitude response) is the same physics.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "core/closed_loop.h"
#include "core/reduced_order_model.h"

namespace autogyro::core {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

ModelCache& cache() {
  static ModelCache instance;
  return instance;
}

const ReducedOrderModel& reduced() {
  static const ReducedOrderModel model{AutogyroParameters{}, cache().rotor_load_table(AutogyroParameters{})};
  return model;
}

const AutogyroModel& full() {
  static const AutogyroModel model{AutogyroParameters{}};
  return model;
}

double relative(double a, double b) { return std::abs(a - b) / std::abs(b); }

TEST(ReducedOrderModelLong, TheTableIsBuiltOncePerParameterSet) {
  EXPECT_EQ(cache().rotor_load_table(AutogyroParameters{}).get(), &reduced().table());
  std::printf("default load table: %zu x %zu nodes, built in %.2f s\n", reduced().table().grid().advance_ratio.size(),
              reduced().table().grid().inflow_ratio.size(), reduced().table().build_time_s());
}

// Between nodes, along the autorotation line (lambda where C_Q ~ 0) and around it.
TEST(ReducedOrderModelLong, TheTableInterpolatesThePeriodicSolution) {
  const AutogyroParameters parameters;
  // Cell centres around the trim's lambda at mu = 0.07 (beta ~ 18 deg), 0.13 (9 deg), 0.23 (5 deg);
  // above lambda ~ 0.1 mu the retreating blade stalls (the 1 deg stall blend), which a 0.01 grid
  // resolves only coarsely, but the vehicle does not fly there.
  const struct { double mu, lambda; } points[] = {{0.0675, 0.0}, {0.0675, 0.005}, {0.0675, 0.015}, {0.1275, 0.0},
                                                  {0.1275, 0.005}, {0.1275, 0.015}, {0.2325, -0.005}, {0.2325, 0.005}};
  for (const auto& point : points) {
    const double mu = point.mu, lambda = point.lambda;
    const double weight = 0.006;
    const RotorCoefficients a = reduced().table().at(mu, lambda, weight);
    const RotorCoefficients b = RotorLoadTable::solve_point(parameters, mu, lambda, weight);
    // C_Q sets mu through dC_Q/dmu ~ 1e-3 at the trim: 3e-7 in C_Q is 3e-4 in mu.
    EXPECT_LT(std::abs(a.thrust - b.thrust), 2e-3 * std::abs(b.thrust)) << mu << " " << lambda;
    EXPECT_LT(std::abs(a.h_force - b.h_force), 1e-2 * std::abs(b.h_force)) << mu << " " << lambda;
    EXPECT_LT(std::abs(a.pitch_moment - b.pitch_moment), 1e-2 * std::abs(b.pitch_moment)) << mu << " " << lambda;
    EXPECT_LT(std::abs(a.torque - b.torque), 3e-7) << mu << " " << lambda;
    EXPECT_NEAR(a.coning_rad, b.coning_rad, 2e-4);
  }
}

// Both quasi-static with the same blade model: only the interpolation, the 4 deg azimuth step of
// the table (1 deg in solve_trim) and the dropped 1/rev blade weight differ.
TEST(ReducedOrderModelLong, EquilibriaMatchTheFullModelsTrim) {
  double worst[5] = {};
  for (double wind : {8.0, 10.0, 12.0}) {
    for (double pitch_deg = 4; pitch_deg <= 20.01; pitch_deg += 4) {
      const TrimPoint a = solve_reduced_trim(reduced(), wind, pitch_deg * kDeg);
      const TrimPoint b = solve_trim(full(), wind, pitch_deg * kDeg);
      ASSERT_EQ(a.feasible, b.feasible) << wind << " m/s, " << pitch_deg << " deg: " << a.reason << " / " << b.reason;
      if (!b.feasible) continue;
      const double differences[5] = {relative(a.advance_ratio, b.advance_ratio), relative(a.rotor_speed_rad_s, b.rotor_speed_rad_s),
                                     relative(a.z_m, b.z_m), relative(a.x_m, b.x_m), relative(a.tension_n, b.tension_n)};
      // At beta = 4 deg the vehicle sits on the steep low branch (z rises ~100 m per degree and the
      // tether partly lies on the ground): 1e-3 in the rotor forces is 1-4 % in z and tension there.
      const bool steep = pitch_deg < 5;
      const double tolerances[5] = {2e-3, 2e-3, steep ? 0.05 : 5e-3, steep ? 0.02 : 5e-3, steep ? 0.02 : 5e-3};
      std::printf("%4.1f m/s %4.1f deg: mu %.5f vs %.5f, z %.2f vs %.2f m, x %.2f vs %.2f m, T %.1f vs %.1f N\n", wind,
                  pitch_deg, a.advance_ratio, b.advance_ratio, a.z_m, b.z_m, a.x_m, b.x_m, a.tension_n, b.tension_n);
      for (int k = 0; k < 5; ++k) {
        if (!steep) worst[k] = std::max(worst[k], differences[k]);
        EXPECT_LT(differences[k], tolerances[k]) << "quantity " << k << " at " << wind << " m/s, " << pitch_deg << " deg";
      }
      EXPECT_NEAR(a.coning_rad, b.coning_rad, 0.05 * kDeg) << wind << " m/s, " << pitch_deg << " deg";
      EXPECT_NEAR(a.longitudinal_flap_rad, b.longitudinal_flap_rad, 0.05 * kDeg) << wind << " m/s, " << pitch_deg << " deg";
    }
  }
  std::printf("worst relative difference reduced vs solve_trim, beta 8-20 deg: mu %.2e, Omega %.2e, z %.2e, x %.2e, tension %.2e\n",
              worst[0], worst[1], worst[2], worst[3], worst[4]);
}

TEST(ReducedOrderModelLong, AltitudeMaximumMatchesTheFullModelAndMovesDownAsTheWindRises) {
  double previous = 1e9;
  for (double wind : {8.0, 10.0, 12.0}) {
    const AltitudeMaximum a = cache().altitude_maximum(reduced(), wind);
    const AltitudeMaximum b = cache().altitude_maximum(full(), wind);
    ASSERT_TRUE(a.found && b.found);
    std::printf("%4.1f m/s: beta|zmax reduced %.3f deg, full %.3f deg; z_max %.2f m vs %.2f m\n", wind,
                a.pitch_rad / kDeg, b.pitch_rad / kDeg, a.altitude_m, b.altitude_m);
    EXPECT_NEAR(a.pitch_rad, b.pitch_rad, 0.25 * kDeg) << wind;
    EXPECT_LT(relative(a.altitude_m, b.altitude_m), 2e-3) << wind;
    EXPECT_LT(a.pitch_rad, previous);
    previous = a.pitch_rad;
  }
}

struct Difference {
  double rms = 0, peak = 0;
};

Difference compare(const std::vector<TimeSample>& a, const std::vector<TimeSample>& b, double from_s,
                   double (*field)(const TimeSample&)) {
  Difference d;
  int n = 0;
  for (std::size_t k = 0; k < std::min(a.size(), b.size()); ++k) {
    if (a[k].time_s < from_s) continue;
    const double e = field(a[k]) - field(b[k]);
    d.rms += e * e;
    d.peak = std::max(d.peak, std::abs(e));
    ++n;
  }
  d.rms = std::sqrt(d.rms / std::max(n, 1));
  return d;
}

double altitude(const TimeSample& s) { return s.z_m; }
double drift(const TimeSample& s) { return s.x_m; }
double pitch(const TimeSample& s) { return s.pitch_rad; }
double rotor_speed(const TimeSample& s) { return 0.5 * (s.rotor_speed_rad_s[0] + s.rotor_speed_rad_s[1]); }

// The time after `from_s` at which z first covers 63 % of its change to the end of the record.
double rise_time(const std::vector<TimeSample>& samples, double from_s) {
  double start = NAN;
  for (const TimeSample& s : samples)
    if (s.time_s >= from_s) { start = s.z_m; break; }
  const double target = start + 0.632 * (samples.back().z_m - start);
  const bool rising = samples.back().z_m > start;
  for (const TimeSample& s : samples)
    if (s.time_s >= from_s && (rising ? s.z_m >= target : s.z_m <= target)) return s.time_s - from_s;
  return NAN;
}

ClosedLoopScenario wind_step_scenario(SupervisorMode mode, ModelFidelity fidelity) {
  ClosedLoopScenario scenario;
  scenario.fidelity = fidelity;
  scenario.duration_s = 700;
  scenario.wind.schedule = MeanWindSchedule::change(8.0, 10.0, 150.0, 60.0);
  scenario.wind.turbulence.model = TurbulenceModel::kNone;
  scenario.supervisor.mode = mode;
  scenario.supervisor.hold_pitch_rad = 10 * kDeg;
  scenario.supervisor.hold_until_s = 50;
  scenario.record_period_s = 1.0;
  return scenario;
}

void report(const char* what, const ClosedLoopRun& a, const ClosedLoopRun& b, double from_s) {
  const Difference z = compare(a.simulation.samples, b.simulation.samples, from_s, altitude);
  const Difference x = compare(a.simulation.samples, b.simulation.samples, from_s, drift);
  const Difference beta = compare(a.simulation.samples, b.simulation.samples, from_s, pitch);
  const Difference omega = compare(a.simulation.samples, b.simulation.samples, from_s, rotor_speed);
  std::printf("%s: reduced - full: z rms %.3f m peak %.3f m; x rms %.3f m peak %.3f m; beta rms %.4f deg peak %.4f deg; "
              "Omega rms %.4f peak %.4f rad/s; wall %.2f s vs %.2f s\n",
              what, z.rms, z.peak, x.rms, x.peak, beta.rms / kDeg, beta.peak / kDeg, omega.rms, omega.peak,
              a.simulation.wall_time_s, b.simulation.wall_time_s);
}

// The altitude rises by ~40 m over a few minutes (rotor speed and tether): the reduced model must
// follow it within 2 % of the change (0.8 m RMS), with the same 63 % time within 10 %.
TEST(ReducedOrderModelLong, WindStepWithThePiHoldFollowsTheFullModel) {
  const ClosedLoopRun a = run_closed_loop(wind_step_scenario(SupervisorMode::kHold, ModelFidelity::kReduced), cache());
  const ClosedLoopRun b = run_closed_loop(wind_step_scenario(SupervisorMode::kHold, ModelFidelity::kFull), cache());
  ASSERT_EQ(a.simulation.status, RunStatus::kCompleted) << a.simulation.reason;
  ASSERT_EQ(b.simulation.status, RunStatus::kCompleted) << b.simulation.reason;
  report("wind step 8->10 m/s, PI hold at 10 deg", a, b, 0);
  const double change = b.simulation.samples.back().z_m - b.simulation.samples[100].z_m;
  EXPECT_GT(change, 10.0);
  const Difference z = compare(a.simulation.samples, b.simulation.samples, 0, altitude);
  const Difference x = compare(a.simulation.samples, b.simulation.samples, 0, drift);
  const Difference beta = compare(a.simulation.samples, b.simulation.samples, 0, pitch);
  const Difference omega = compare(a.simulation.samples, b.simulation.samples, 0, rotor_speed);
  EXPECT_LT(z.rms, 0.02 * change);
  EXPECT_LT(z.peak, 0.05 * change);
  EXPECT_LT(x.rms, 0.02 * std::abs(b.simulation.samples.back().x_m - b.simulation.samples[100].x_m) + 0.5);
  EXPECT_LT(beta.peak, 0.2 * kDeg);  // the seed-literal PI holds both within its ~0.23 deg dead band
  EXPECT_LT(omega.rms, 0.01 * rotor_speed(b.simulation.samples.back()));
  const double rise_a = rise_time(a.simulation.samples, 120), rise_b = rise_time(b.simulation.samples, 120);
  std::printf("altitude 63 %% time after the ramp start: reduced %.1f s, full %.1f s\n", rise_a, rise_b);
  EXPECT_NEAR(rise_a, rise_b, 0.1 * rise_b);
}

// The adaptive loop closes at 50 s and moves beta to its estimate of beta|zmax through the step:
// the same controller on either model must take the same path (pitch within 0.3 deg RMS).
TEST(ReducedOrderModelLong, WindStepWithTheAdaptiveLoopFollowsTheFullModel) {
  const ClosedLoopRun a = run_closed_loop(wind_step_scenario(SupervisorMode::kAdaptive, ModelFidelity::kReduced), cache());
  const ClosedLoopRun b = run_closed_loop(wind_step_scenario(SupervisorMode::kAdaptive, ModelFidelity::kFull), cache());
  ASSERT_EQ(a.simulation.status, RunStatus::kCompleted) << a.simulation.reason;
  ASSERT_EQ(b.simulation.status, RunStatus::kCompleted) << b.simulation.reason;
  report("wind step 8->10 m/s, adaptive loop", a, b, 0);
  const Difference z = compare(a.simulation.samples, b.simulation.samples, 0, altitude);
  const Difference beta = compare(a.simulation.samples, b.simulation.samples, 0, pitch);
  EXPECT_LT(z.rms, 1.0);
  EXPECT_LT(beta.rms, 0.3 * kDeg);
  // The metrics are measured against each model's own maxima, which agree to 0.1 %.
  EXPECT_NEAR(a.metrics.values.at("level_2_altitude_deficit_mean_m"), b.metrics.values.at("level_2_altitude_deficit_mean_m"),
              1.0);
}

// A pitch-reference step 10 -> 12 deg at 10 m/s under the PI hold.
class StepReference final : public PitchReferenceSource {
 public:
  double pitch_reference(double time_s, const double*) override { return time_s < 50 ? 10 * kDeg : 12 * kDeg; }
};

TEST(ReducedOrderModelLong, PitchStepFollowsTheFullModel) {
  const ConstantWind wind(10.0);
  SimulationOptions options;
  options.duration_s = 400;
  options.record_period_s = 1.0;
  options.integrator = default_integrator_options(IntegratorMethod::kFixedStepRk4);
  options.integrator.fixed_step_s = 0.01;
  StepReference reference_a, reference_b;
  options.pitch_reference = &reference_a;
  ReducedOrderPlant plant(reduced(), wind);
  const SimulationResult a =
      simulate(plant, wind, reduced_initial_state(solve_reduced_trim(reduced(), 10.0, 10 * kDeg)), options);
  options.pitch_reference = &reference_b;
  const SimulationResult b = simulate(full(), wind, initial_state_from_trim(solve_trim(full(), 10.0, 10 * kDeg)), options);
  ASSERT_EQ(a.status, RunStatus::kCompleted) << a.reason;
  ASSERT_EQ(b.status, RunStatus::kCompleted) << b.reason;
  ClosedLoopRun ra, rb;
  ra.simulation = a;
  rb.simulation = b;
  report("pitch step 10->12 deg at 10 m/s", ra, rb, 0);
  const double change = b.samples.back().z_m - b.samples[40].z_m;
  const Difference z = compare(a.samples, b.samples, 0, altitude);
  const Difference beta = compare(a.samples, b.samples, 60, pitch);
  const Difference omega = compare(a.samples, b.samples, 0, rotor_speed);
  EXPECT_LT(z.rms, 0.03 * std::abs(change) + 0.2);
  EXPECT_LT(beta.peak, 0.1 * kDeg);  // after the pitch transient (10 s)
  EXPECT_LT(omega.rms, 0.01 * rotor_speed(b.samples.back()));
  const double rise_a = rise_time(a.samples, 50), rise_b = rise_time(b.samples, 50);
  std::printf("altitude 63 %% time after the pitch step: reduced %.1f s, full %.1f s (change %.2f m)\n", rise_a, rise_b,
              change);
  EXPECT_NEAR(rise_a, rise_b, 0.1 * rise_b + 2.0);
}

// The time-marched equilibria (PI hold, 400 s from trim) of both models at 8 and 12 m/s.
TEST(ReducedOrderModelLong, TimeMarchedEquilibriaMatchTheFullModel) {
  for (double wind_m_s : {8.0, 12.0}) {
    for (double pitch_deg : {8.0, 14.0}) {
      const ConstantWind wind(wind_m_s);
      SimulationOptions options;
      options.duration_s = 400;
      options.record_period_s = 0;
      options.integrator = default_integrator_options(IntegratorMethod::kFixedStepRk4);
      options.integrator.fixed_step_s = 0.01;
      ReducedOrderPlant plant(reduced(), wind);
      const TrimPoint start_a = solve_reduced_trim(reduced(), wind_m_s, pitch_deg * kDeg);
      const TrimPoint start_b = solve_trim(full(), wind_m_s, pitch_deg * kDeg);
      ASSERT_TRUE(start_a.feasible && start_b.feasible);
      const SimulationResult a = simulate(plant, wind, reduced_initial_state(start_a), options);
      const SimulationResult b = simulate(full(), wind, initial_state_from_trim(start_b), options);
      ASSERT_EQ(a.status, RunStatus::kCompleted) << a.reason;
      ASSERT_EQ(b.status, RunStatus::kCompleted) << b.reason;
      const double* ya = a.final_state.data();
      const double* yb = b.final_state.data();
      std::printf("%4.1f m/s, %4.1f deg: z %.3f vs %.3f m, x %.3f vs %.3f m, Omega_1 %.4f vs %.4f rad/s\n", wind_m_s,
                  pitch_deg, ya[kAltitude], yb[kAltitude], ya[kHorizontalPosition], yb[kHorizontalPosition],
                  ya[kCoordinateCount + azimuth_index(0)], yb[kCoordinateCount + azimuth_index(0)]);
      EXPECT_LT(relative(ya[kAltitude], yb[kAltitude]), 5e-3);
      EXPECT_LT(relative(ya[kHorizontalPosition], yb[kHorizontalPosition]), 5e-3);
      EXPECT_NEAR(ya[kPitch], yb[kPitch], 0.1 * kDeg);
      for (int rotor = 0; rotor < kRotorCount; ++rotor) {
        EXPECT_LT(relative(ya[kCoordinateCount + azimuth_index(rotor)], yb[kCoordinateCount + azimuth_index(rotor)]), 5e-3);
      }
    }
  }
}

}  // namespace
}  // namespace autogyro::core
