#include "jobs/scenario_file.h"

#include <gtest/gtest.h>

#include <numbers>

namespace autogyro::jobs {
namespace {

core::ClosedLoopScenario parse(const std::string& text) {
  const toml::table table = parse_toml(text, "test.toml");
  TableReader reader(table, "", "test.toml");
  core::ClosedLoopScenario scenario = read_scenario(reader);
  reader.finish();
  return scenario;
}

std::string error_of(const std::string& text) {
  try {
    parse(text);
  } catch (const SpecError& error) {
    return error.what();
  }
  return "";
}

TEST(ScenarioFile, TheSeedExampleParsesToTheSeedsValues) {
  const core::ClosedLoopScenario scenario = load_scenario_file(AUTOGYRO_SOURCE_DIR "/examples/seed-paper.toml");
  EXPECT_EQ(scenario.name, "seed-paper");
  EXPECT_DOUBLE_EQ(scenario.duration_s, 9000);
  EXPECT_DOUBLE_EQ(scenario.parameters.tether_length, 1000);
  EXPECT_DOUBLE_EQ(scenario.braking.proportional_nm_per_rad, 100);
  EXPECT_DOUBLE_EQ(scenario.braking.integral_nm_per_rad_s, 0.5);
  EXPECT_DOUBLE_EQ(scenario.supervisor.adaptive.k1, -0.0003);
  EXPECT_DOUBLE_EQ(scenario.supervisor.adaptive.k2, -0.003);
  EXPECT_DOUBLE_EQ(scenario.supervisor.adaptive.k3, 0.01);
  EXPECT_NEAR(scenario.supervisor.hold_pitch_rad, 8.5 * std::numbers::pi / 180, 1e-15);
  EXPECT_DOUBLE_EQ(scenario.supervisor.hold_until_s, 1200);
  ASSERT_EQ(scenario.wind.schedule.levels.size(), 3u);
  EXPECT_DOUBLE_EQ(scenario.wind.schedule.levels[2].speed_m_s, 12);
  EXPECT_DOUBLE_EQ(scenario.wind.schedule.levels[2].start_s, 6000);
  EXPECT_EQ(scenario.wind.turbulence.iec_class, core::IecTurbulenceClass::kSpecifiedIntensity);
  const core::ClosedLoopScenario positive = load_scenario_file(AUTOGYRO_SOURCE_DIR "/examples/seed-paper-positive-gains.toml");
  EXPECT_GT(positive.supervisor.adaptive.k1, 0);
  EXPECT_GT(positive.supervisor.adaptive.k2, 0);
}

TEST(ScenarioFile, TrackingExamplesParseToTheirModes) {
  EXPECT_EQ(load_scenario_file(AUTOGYRO_SOURCE_DIR "/examples/tracking-map-schedule.toml").supervisor.mode,
            core::SupervisorMode::kMapSchedule);
  EXPECT_EQ(load_scenario_file(AUTOGYRO_SOURCE_DIR "/examples/tracking-slope.toml").supervisor.mode,
            core::SupervisorMode::kSlopeSeeking);
  const core::ClosedLoopScenario extremum = load_scenario_file(AUTOGYRO_SOURCE_DIR "/examples/tracking-extremum.toml");
  EXPECT_EQ(extremum.supervisor.mode, core::SupervisorMode::kExtremumSeeking);
  EXPECT_NEAR(extremum.supervisor.tracking.dither_amplitude_rad, 0.3 * std::numbers::pi / 180, 1e-15);
  EXPECT_EQ(extremum.supervisor.tracking.feedforward, core::SeekingFeedforward::kMap);
}

TEST(ScenarioFile, DefaultsAreTheSeedScenario) {
  const core::ClosedLoopScenario scenario = parse("");
  EXPECT_EQ(scenario.supervisor.mode, core::SupervisorMode::kAdaptive);
  EXPECT_EQ(scenario.integrator.method, core::IntegratorMethod::kFixedStepRk4);
  EXPECT_DOUBLE_EQ(scenario.integrator.fixed_step_s, 0.01);
  EXPECT_EQ(scenario.fidelity, core::ModelFidelity::kFull);
}

TEST(ScenarioFile, FidelityChoosesTheReducedOrderModel) {
  EXPECT_EQ(parse("fidelity = \"reduced\"").fidelity, core::ModelFidelity::kReduced);
  EXPECT_EQ(parse("fidelity = \"full\"").fidelity, core::ModelFidelity::kFull);
}

TEST(ScenarioFile, BadScenariosNameTheKeyTheValueAndWhatIsAllowed) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"duratoin_s = 10", "unknown key 'duratoin_s'"},
      {"duration_s = -5", "duration_s = -5 is not allowed"},
      {"duration_s = \"long\"", "not a string"},
      {"duration_s = 1e9", "duration_s = 1000000000"},
      {"fidelity = \"medium\"", "fidelity = \"medium\" is not allowed: expected one of \"full\", \"reduced\""},
      {"fidelity = 1", "fidelity"},
      {"[model]\nchord_m = -0.1", "chord_m"},
      {"[model]\nwing_m = 1", "unknown parameter 'wing_m'"},
      {"[model]\nrotor_radius_m = 0.01", "hub_radius_m"},
      {"[wind]\nspeeds_m_s = [8, 10]\nchange_times_s = []", "one time fewer than speeds_m_s"},
      {"[wind]\nspeeds_m_s = [8, -1]\nchange_times_s = [100]", "wind.speeds_m_s[1] = -1"},
      {"[wind]\nspeeds_m_s = [8, 9, 10]\nchange_times_s = [500, 100]", "increasing times"},
      {"[wind.turbulence]\nmodel = \"mann\"", "\"kaimal\""},
      {"[wind.turbulence]\nclass = \"D\"", "wind.turbulence.class = \"D\""},
      {"[wind.turbulence]\nclass = \"A\"\nintensity = 0.1", "either class or intensity"},
      {"[wind.turbulence]\nseed = -3", "wind.turbulence.seed = -3"},
      {"[wind.shear]\nprofile = \"power\"\nexponent = 2", "wind.shear.exponent = 2"},
      {"[controller]\nmode = \"fuzzy\"", "controller.mode"},
      {"[wind]\nspeeds_m_s = []", "wind.speeds_m_s = [] is not allowed"},
      {"[controller]\npi_period_s = 1e-9", "controller.pi_period_s = 1e-09 is not allowed"},
      {"[controller]\nmode = \"map_schedule\"\n[controller.tracking]\nmap_bias_deg = 20", "controller.tracking.map_bias_deg = 20"},
      {"[controller]\nmode = \"slope_seeking\"\n[controller.tracking]\nwindow_s = 1", "controller.tracking.window_s = 1"},
      {"[controller]\nmode = \"extremum_seeking\"\n[controller.tracking]\ndither_amplitude_deg = 0", "dither_amplitude_deg = 0"},
      {"[controller]\nmode = \"extremum_seeking\"\n[controller.tracking]\ngain = 0", "controller.tracking.gain = 0"},
      {"[controller]\nmode = \"map_schedule\"\n[controller.tracking]\nmax_reference_rate_deg_s = 2", "max_reference_rate_deg_s = 2"},
      {"[controller]\nmode = \"slope_seeking\"\n[controller.tracking]\nfeedforward = \"table\"", "controller.tracking.feedforward"},
      {"[controller]\nmode = \"slope_seeking\"\n[controller.tracking]\nmax_correction_deg = 0", "controller.tracking.max_correction_deg = 0"},
      {"[controller]\nmode = \"extremum_seeking\"\n[controller.tracking]\nmax_correction_rate_deg_s = 3",
       "controller.tracking.max_correction_rate_deg_s = 3"},
      {"[controller]\nmode = \"extremum_seeking\"\n[controller.tracking]\nwind_gate_m_s = 0", "controller.tracking.wind_gate_m_s = 0"},
      {"[controller.tracking]\nwobble = 1", "unknown key"},
      {"[controller]\nmode = \"map_schedule\"\n[controller.tracking]\nmap_tether = \"wet\"", "controller.tracking.map_tether"},
      {"[model]\ntether_drag_coefficient = 4", "tether_drag_coefficient"},
      {"[controller]\nmin_pitch_reference_deg = 10\nmax_pitch_reference_deg = 5", "above min_pitch_reference_deg"},
      {"[controller.pi]\ntorque_max_nm = 1", "controller.pi.torque_max_nm = 1"},
      {"[controller.adaptive]\nk1 = 0\nk2 = 0\nk3 = -1", "k1 + k2 + k3 > 0"},
      {"[controller.adaptive]\ninitial = \"given\"\na_hat = 1", "a_hat, b_hat and c_hat"},
      {"[controller.adaptive]\nb_hat = 3", "initial = \"given\""},
      {"[controller.adaptive]\nspeed = 3", "unknown key 'controller.adaptive.speed'"},
      {"[integrator]\nmethod = \"euler\"", "integrator.method"},
      {"[integrator]\nstep_s = 0", "integrator.step_s = 0"},
      {"[record]\nperiod_s = 0.001", "record.period_s"},
      {"[metrics]\nmu_min = 0.6\nmu_max = 0.5", "above mu_min"},
      {"controller = 3", "a table [controller]"},
      {"duration_s = 10\n[wind\n", "test.toml:2"},
  };
  for (const auto& [text, expected] : cases) {
    const std::string message = error_of(text);
    EXPECT_NE(message.find(expected), std::string::npos) << "spec:\n" << text << "\nmessage: " << message;
    EXPECT_EQ(message.rfind("test.toml", 0), 0u) << message;
  }
}

}  // namespace
}  // namespace autogyro::jobs
