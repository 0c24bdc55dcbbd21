// Campaign specs: what a valid spec means, and the messages for bad ones (each names the file,
// the key, the value and what is allowed).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>

#include "jobs/campaign_spec.h"
#include "jobs/scenario_file.h"
#include "storage/digest.h"
#include "jobs/cli.h"
#include "jobs/scenario_file.h"

namespace autogyro::jobs {
namespace {

const std::string kValid = R"(
[campaign]
name = "k-tuning"
seed = 42
algorithm = "LN_BOBYQA"
max_evaluations = [20, 10]
stages = [4, 8]
validation_seeds = 8
initial_step = 0.15

[scenario]
name = "short"
duration_s = 1800.0
[scenario.wind]
speeds_m_s = [8.0, 10.0]
change_times_s = [900.0]
[scenario.controller]
hold_until_s = 300.0
[scenario.controller.pi]
kp2 = 100

[[variable]]
key = "k1"
lower = -0.003
upper = 0.001

[[variable]]
key = "k3"
lower = 0.002
upper = 0.1
scale = "log"
initial = 0.02

[[variable]]
key = "kp2"
lower = 20
upper = 400

[[variable]]
key = "max_pitch_reference_deg"
lower = 12
upper = 18

[objective]
metric = "level_2_altitude_deficit_mean_m"
statistic = "cvar"
alpha = 0.75

[[constraint]]
metric = "tension_max_n"
statistic = "p99"
limit = 1500.0
in_sample_margin = 0.03

[[constraint]]
metric = "failure_rate"
limit = 0.1
)";

// The message of parsing `text`, or "" if it parsed.
std::string message_of(const std::string& text) {
  try {
    parse_campaign_spec(text, "bad.toml");
  } catch (const SpecError& error) {
    return error.what();
  }
  return "";
}

// kValid with `from` replaced by `to` (which must occur).
std::string edited(const std::string& from, const std::string& to) {
  std::string text = kValid;
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

void expect_refused(const std::string& text, const std::vector<std::string>& fragments) {
  const std::string message = message_of(text);
  ASSERT_FALSE(message.empty()) << "accepted:\n" << text;
  if (std::getenv("SHOW_MESSAGES")) std::printf("%s\n", message.c_str());
  EXPECT_EQ(message.rfind("bad.toml", 0), 0u) << message;
  for (const std::string& fragment : fragments) EXPECT_NE(message.find(fragment), std::string::npos) << fragment << " in: " << message;
}

TEST(TuneSpec, AValidSpecReadsEverySection) {
  const CampaignSpec spec = parse_campaign_spec(kValid, "good.toml");
  EXPECT_EQ(spec.name, "k-tuning");
  EXPECT_EQ(spec.seed, 42u);
  EXPECT_EQ(spec.algorithm, "LN_BOBYQA");
  EXPECT_EQ(spec.max_evaluations, (std::vector<std::int64_t>{20, 10}));
  EXPECT_EQ(spec.stages, (std::vector<std::int64_t>{4, 8}));
  EXPECT_EQ(spec.validation_seeds, 8);
  EXPECT_EQ(spec.hash.size(), 64u);
  ASSERT_EQ(spec.variables.size(), 4u);
  EXPECT_EQ(spec.variables[0].scenario_key, "controller.adaptive.k1");
  EXPECT_DOUBLE_EQ(spec.variables[0].initial, -0.0003);  // the scenario's (the seed's) value
  EXPECT_EQ(spec.variables[1].scale, VariableScale::kLog);
  EXPECT_DOUBLE_EQ(spec.variables[1].initial, 0.02);
  EXPECT_DOUBLE_EQ(spec.variables[2].initial, 100.0);
  EXPECT_NEAR(spec.variables[3].initial, 16.0, 1e-12);
  EXPECT_EQ(spec.objective.describe(), "cvar(0.75) of level_2_altitude_deficit_mean_m");
  ASSERT_EQ(spec.constraints.size(), 2u);
  EXPECT_EQ(spec.constraints[0].name(), "tension_max_n p99");
  EXPECT_DOUBLE_EQ(spec.constraints[0].effective_limit(true), 1455.0);
  EXPECT_DOUBLE_EQ(spec.constraints[0].effective_limit(false), 1500.0);
  EXPECT_DOUBLE_EQ(spec.constraints[0].scaled(1500.0, false), 0.0);
  EXPECT_DOUBLE_EQ(spec.constraints[0].failure_value, 15000.0);
  EXPECT_TRUE(spec.constraints[1].failure_rate());
  EXPECT_DOUBLE_EQ(spec.constraints[1].scaled(0.15), 0.5);
  // The seed paper's gains as the reference.
  const std::vector<double> reference = reference_point(spec);
  EXPECT_DOUBLE_EQ(reference[0], -0.0003);
  EXPECT_DOUBLE_EQ(reference[1], 0.01);
  EXPECT_DOUBLE_EQ(reference[2], 100.0);
  EXPECT_NEAR(reference[3], 16.0, 1e-12);
}

// [campaign] fidelity = "reduced": training seeds fly the reduced-order model, the validation
// seeds the full one; the default flies the full model everywhere.
// The campaign's identity is the parsed spec: comments, white space, key and table order and the
// spelling of a number leave it alone; every value changes it. The text hash stays the raw text's.
TEST(TuneSpec, TheHashIsOfTheParsedSpecNotOfItsText) {
  const CampaignSpec spec = parse_campaign_spec(kValid, "good.toml");
  EXPECT_EQ(spec.text_hash, storage::sha256_hex(kValid));
  EXPECT_NE(spec.hash, spec.text_hash);
  auto hash_of = [](const std::string& text) { return parse_campaign_spec(text, "edited.toml").hash; };
  // Same campaign.
  EXPECT_EQ(hash_of("# a comment line\n" + kValid), spec.hash);
  EXPECT_EQ(hash_of(edited("seed = 42", "seed   =   42   # the campaign seed")), spec.hash);
  EXPECT_EQ(hash_of(edited("name = \"k-tuning\"\nseed = 42", "seed = 42\nname = \"k-tuning\"")), spec.hash);  // key order
  EXPECT_EQ(hash_of(edited("limit = 1500.0", "limit = 1500")), spec.hash);  // the same number
  EXPECT_EQ(hash_of(edited("[objective]\nmetric = \"level_2_altitude_deficit_mean_m\"\nstatistic = \"cvar\"\nalpha = 0.75\n", "") +
                    "\n[objective]\nalpha = 0.75\nstatistic = \"cvar\"\nmetric = \"level_2_altitude_deficit_mean_m\"\n"),
            spec.hash);  // table order
  EXPECT_EQ(storage::sha256_hex(canonical_campaign_text(parse_toml(kValid, "good.toml"))), spec.hash);
  // Another campaign.
  EXPECT_NE(hash_of(edited("seed = 42", "seed = 43")), spec.hash);
  EXPECT_NE(hash_of(edited("limit = 1500.0", "limit = 1500.5")), spec.hash);
  EXPECT_NE(hash_of(edited("stages = [4, 8]", "stages = [8, 4]")), spec.hash);  // arrays keep their order
  EXPECT_NE(hash_of(edited("name = \"short\"", "name = \"Short\"")), spec.hash);
  EXPECT_NE(hash_of(edited("initial_step = 0.15", "initial_step = 0.15000000000000002")), spec.hash);  // one ulp
}

TEST(TuneSpec, ReducedFidelityTrainsOnTheReducedModelAndValidatesOnTheFullModel) {
  const std::vector<double> point = {-0.001, 0.05, 250.0, 14.5};
  const CampaignSpec full = parse_campaign_spec(kValid, "good.toml");
  EXPECT_EQ(full.fidelity, core::ModelFidelity::kFull);
  EXPECT_EQ(scenario_for_point(full, point, training_seeds(full, 4)[0]).fidelity, core::ModelFidelity::kFull);
  std::string text = kValid;
  text.replace(text.find("seed = 42"), 9, "seed = 42\nfidelity = \"reduced\"");
  const CampaignSpec reduced = parse_campaign_spec(text, "reduced.toml");
  EXPECT_EQ(reduced.fidelity, core::ModelFidelity::kReduced);
  for (std::uint64_t seed : training_seeds(reduced, 8))
    EXPECT_EQ(scenario_for_point(reduced, point, seed).fidelity, core::ModelFidelity::kReduced);
  for (std::uint64_t seed : validation_seeds(reduced))
    EXPECT_EQ(scenario_for_point(reduced, point, seed).fidelity, core::ModelFidelity::kFull);
  std::string bad = kValid;
  bad.replace(bad.find("seed = 42"), 9, "seed = 42\nfidelity = \"fast\"");
  try {
    parse_campaign_spec(bad, "bad.toml");
    FAIL() << "no throw";
  } catch (const SpecError& error) {
    EXPECT_NE(std::string(error.what()).find("campaign.fidelity = \"fast\""), std::string::npos) << error.what();
  }
}

TEST(TuneSpec, TheExampleCampaignsParse) {
  const CampaignSpec example = load_campaign_spec_file(AUTOGYRO_SOURCE_DIR "/examples/tuning-campaign.toml");
  EXPECT_EQ(example.fidelity, core::ModelFidelity::kFull);
  EXPECT_EQ(example.stages, (std::vector<std::int64_t>{4, 8}));
  // The seed's whole flight, tuned on the reduced-order model: the scenario is the seed's.
  const CampaignSpec seed = load_campaign_spec_file(AUTOGYRO_SOURCE_DIR "/examples/tuning-seed-flight-reduced.toml");
  EXPECT_EQ(seed.fidelity, core::ModelFidelity::kReduced);
  const core::ClosedLoopScenario flight = load_scenario_file(AUTOGYRO_SOURCE_DIR "/examples/seed-paper.toml");
  EXPECT_EQ(seed.base.duration_s, flight.duration_s);
  EXPECT_EQ(seed.base.wind.schedule.levels.size(), 3u);
  EXPECT_EQ(seed.base.braking.proportional_nm_per_rad, flight.braking.proportional_nm_per_rad);
  EXPECT_EQ(seed.base.supervisor.hold_until_s, flight.supervisor.hold_until_s);
  EXPECT_EQ(seed.base.parameters.chord, flight.parameters.chord);
  // A tracking law's keys tuned: the map schedule's margin and wind filter.
  const CampaignSpec map = load_campaign_spec_file(AUTOGYRO_SOURCE_DIR "/examples/tuning-map-schedule.toml");
  EXPECT_EQ(map.base.supervisor.mode, core::SupervisorMode::kMapSchedule);
  ASSERT_EQ(map.variables.size(), 2u);
  EXPECT_EQ(map.variables[0].scenario_key, "controller.tracking.mu_margin");
  EXPECT_EQ(map.variables[1].initial, 20.0);
}

TEST(TuneSpec, TrackingKeysNeedATrackingMode) {
  const std::string text = std::string(kValid);
  try {
    std::string edited = text;
    const std::string from = "key = \"k1\"\nlower = -0.003\nupper = 0.001";
    ASSERT_NE(edited.find(from), std::string::npos);
    edited.replace(edited.find(from), from.size(), "key = \"mu_margin\"\nlower = 0.0\nupper = 0.01");
    parse_campaign_spec(edited, "tracking.toml");
    ADD_FAILURE() << "a tracking key was accepted for the adaptive mode";
  } catch (const SpecError& error) {
    EXPECT_NE(std::string(error.what()).find("mu_margin needs [scenario.controller] mode = \"map_schedule\""), std::string::npos)
        << error.what();
  }
}

TEST(TuneSpec, TheEstimatorPeriodIsAVariableOfTheAdaptiveAndTheTrackingModesOnly) {
  // The tracking laws update at estimator_period_s too (core/closed_loop.cc), so a campaign over a
  // tracking law may tune it; hold does not use it.
  auto with_mode = [](const std::string& mode) {
    std::string edited = kValid;
    const std::string from = "key = \"k1\"\nlower = -0.003\nupper = 0.001";
    edited.replace(edited.find(from), from.size(), "key = \"estimator_period_s\"\nlower = 0.1\nupper = 1.0");
    const std::string k3 = "[[variable]]\nkey = \"k3\"";
    const std::size_t at = edited.find(k3);
    edited.erase(at, edited.find("[[variable]]", at + 1) - at);
    edited.replace(edited.find("hold_until_s = 300.0"), 20, "hold_until_s = 300.0\nmode = \"" + mode + "\"");
    return edited;
  };
  EXPECT_NO_THROW(parse_campaign_spec(with_mode("adaptive"), "adaptive.toml"));
  EXPECT_NO_THROW(parse_campaign_spec(with_mode("map_schedule"), "map.toml"));
  try {
    parse_campaign_spec(with_mode("hold"), "hold.toml");
    ADD_FAILURE() << "estimator_period_s was accepted for mode = hold";
  } catch (const SpecError& error) {
    EXPECT_NE(std::string(error.what()).find("estimator_period_s needs [scenario.controller] mode = \"adaptive\", \"map_schedule\""),
              std::string::npos)
        << error.what();
  }
}

TEST(TuneSpec, APointIsWrittenIntoTheScenarioAndValidated) {
  const CampaignSpec spec = parse_campaign_spec(kValid, "good.toml");
  const std::vector<double> point = {-0.001, 0.05, 250.0, 14.5};
  const core::ClosedLoopScenario scenario = scenario_for_point(spec, point, 7);
  EXPECT_EQ(scenario.supervisor.adaptive.k1, -0.001);
  EXPECT_EQ(scenario.supervisor.adaptive.k3, 0.05);
  EXPECT_EQ(scenario.supervisor.adaptive.k2, -0.003);  // not a variable: the scenario's
  EXPECT_EQ(scenario.braking.proportional_nm_per_rad, 250.0);
  EXPECT_NEAR(scenario.supervisor.max_reference_rad, 14.5 * std::numbers::pi / 180, 1e-15);
  EXPECT_EQ(scenario.duration_s, 1800.0);
  EXPECT_NE(scenario.wind.turbulence.seed, scenario_for_point(spec, point, 8).wind.turbulence.seed);
  EXPECT_EQ(point_key(spec, point), "k1=-0x1.0624dd2f1a9fcp-10;k3=0x1.999999999999ap-5;kp2=0x1.f4p+7;max_pitch_reference_deg=0x1.dp+3");
  EXPECT_EQ(point_json(spec, point), R"({"k1":-0.001,"k3":0.05,"kp2":250.0,"max_pitch_reference_deg":14.5})");
  // k1 + k2 + k3 <= 0 is refused by the scenario's own validation.
  try {
    scenario_for_point(spec, {-0.003, 0.002, 100, 16}, 7);
    FAIL() << "an unstable estimator was accepted";
  } catch (const SpecError& error) {
    EXPECT_NE(std::string(error.what()).find("k1 + k2 + k3 > 0"), std::string::npos) << error.what();
  }
}

TEST(TuneSpec, UnitCoordinatesMapTheBoundsAndLogScalesExactly) {
  const CampaignSpec spec = parse_campaign_spec(kValid, "good.toml");
  const DecisionVariable& k3 = spec.variables[1];
  EXPECT_EQ(k3.from_unit(0.0), 0.002);
  EXPECT_EQ(k3.from_unit(1.0), 0.1);
  EXPECT_NEAR(k3.from_unit(0.5), std::sqrt(0.002 * 0.1), 1e-15);
  EXPECT_NEAR(k3.to_unit(k3.from_unit(0.3)), 0.3, 1e-12);
  DecisionVariable negative{"k2", "controller.adaptive.k2", -0.03, -0.0003, -0.003, VariableScale::kLog};
  EXPECT_NEAR(negative.to_unit(-0.003), 0.5, 1e-12);
  EXPECT_NEAR(negative.from_unit(0.5), -0.003, 1e-15);
  EXPECT_EQ(negative.from_unit(-0.1), -0.03);
}

TEST(TuneSpec, SeedSetsAreNestedAcrossStagesAndValidationSeedsAreFresh) {
  const CampaignSpec spec = parse_campaign_spec(kValid, "good.toml");
  const auto four = training_seeds(spec, 4), eight = training_seeds(spec, 8);
  EXPECT_EQ(std::vector<std::uint64_t>(eight.begin(), eight.begin() + 4), four);
  const auto fresh = validation_seeds(spec);
  ASSERT_EQ(fresh.size(), 8u);
  std::set<std::uint64_t> all(eight.begin(), eight.end());
  for (std::uint64_t seed : fresh) EXPECT_TRUE(all.insert(seed).second) << seed;
  EXPECT_EQ(validation_seeds(spec), fresh);  // a pure function of the campaign seed
}

TEST(TuneSpec, BadSpecsAreRefusedWithTheKeyTheValueAndWhatIsAllowed) {
  // 1. An unknown algorithm lists the supported ones.
  expect_refused(edited("algorithm = \"LN_BOBYQA\"", "algorithm = \"LN_MAGIC\""),
                 {"campaign.algorithm = \"LN_MAGIC\"", "\"LN_COBYLA\"", "\"AUGLAG\"", "\"G_MLSL_LDS\""});
  // 2. AUGLAG and MLSL need a local algorithm ...
  expect_refused(edited("algorithm = \"LN_BOBYQA\"", "algorithm = \"AUGLAG\""),
                 {"campaign.local_algorithm = missing", "local algorithm for AUGLAG"});
  // 3. ... which must be local; and the others take none.
  expect_refused(edited("algorithm = \"LN_BOBYQA\"", "algorithm = \"G_MLSL_LDS\"\nlocal_algorithm = \"GN_ISRES\""),
                 {"campaign.local_algorithm = \"GN_ISRES\"", "a local algorithm"});
  expect_refused(edited("algorithm = \"LN_BOBYQA\"", "algorithm = \"LN_BOBYQA\"\nlocal_algorithm = \"LN_COBYLA\""),
                 {"campaign.local_algorithm = \"LN_COBYLA\"", "only G_MLSL_LDS, AUGLAG, AUGLAG_EQ"});
  // 4. An unknown variable lists the tunable ones.
  expect_refused(edited("key = \"kp2\"", "key = \"kd2\""), {"variable[2].key = \"kd2\"", "\"k1\"", "\"ki2\"", "\"pi_period_s\""});
  // 5. An empty or inverted range.
  expect_refused(edited("lower = 20\nupper = 400", "lower = 400\nupper = 20"), {"variable[2].upper = 20", "above lower = 400"});
  // 6. A bound outside the scenario key's own range.
  expect_refused(edited("lower = 12\nupper = 18", "lower = 12\nupper = 48"), {"variable[3].upper = 48", "[0.5, 40]"});
  // 7. A log scale across zero.
  expect_refused(edited("upper = 0.001\n", "upper = 0.001\nscale = \"log\"\n"), {"variable[0].scale = \"log\"", "one sign"});
  // 8. A start outside the bounds (also the scenario's value when no initial is given).
  expect_refused(edited("initial = 0.02", "initial = 0.5"), {"variable[1].initial = 0.5", "within [lower, upper]"});
  expect_refused(edited("lower = 20\nupper = 400", "lower = 200\nupper = 400"),
                 {"variable[2].initial = 100 (the scenario's value)", "[200, 400]"});
  // 9. A percentile without p, a CVaR level of 1.
  expect_refused(edited("statistic = \"cvar\"\nalpha = 0.75", "statistic = \"percentile\""), {"objective.p = missing", "(0, 100]"});
  expect_refused(edited("alpha = 0.75", "alpha = 1.0"), {"objective.alpha = 1", "[0, 1)"});
  // 10. An unknown metric lists the known ones; braking is explained as a model property.
  expect_refused(edited("metric = \"tension_max_n\"", "metric = \"tension_peak_n\""),
                 {"constraint[0].metric = \"tension_peak_n\"", "tension_max_n", "level_K_"});
  expect_refused(edited("metric = \"tension_max_n\"", "metric = \"braking_within_bounds\""),
                 {"constraint[0].metric", "property of the model", "brake_saturation_fraction"});
  expect_refused(edited("metric = \"level_2_altitude_deficit_mean_m\"", "metric = \"level_3_altitude_deficit_mean_m\""),
                 {"objective.metric = \"level_3_altitude_deficit_mean_m\"", "K = 1..2"});
  // 11. A failure rate limit outside [0, 1]; a constraint without a statistic.
  expect_refused(edited("limit = 0.1", "limit = 1.5"), {"constraint[1].limit = 1.5", "[0, 1]"});
  expect_refused(edited("statistic = \"p99\"\n", ""), {"constraint[0].statistic = missing"});
  // 12. Per-stage evaluations that do not match the stages; empty stages.
  expect_refused(edited("max_evaluations = [20, 10]", "max_evaluations = [20, 10, 5]"),
                 {"campaign.max_evaluations = 3 values", "one per stage (2 stages)"});
  expect_refused(edited("stages = [4, 8]", "stages = []"), {"campaign.stages = []", "at least one stage"});
  expect_refused(edited("stages = [4, 8]", "stages = [4, 0]"), {"campaign.stages[1] = 0", "[1, 100000]"});
  // 13. Typos are unknown keys.
  expect_refused(edited("initial_step = 0.15", "inital_step = 0.15"), {"unknown key 'campaign.inital_step'", "initial_step"});
  // 14. A variable twice; a variable the controller mode does not use.
  expect_refused(edited("key = \"kp2\"\nlower = 20\nupper = 400", "key = \"k3\"\nlower = 0.002\nupper = 0.1"),
                 {"variable[2].key = \"k3\"", "each variable once"});
  expect_refused(edited("hold_until_s = 300.0", "hold_until_s = 300.0\nmode = \"hold\""),
                 {"variable[0].key = \"k1\"", "mode = \"adaptive\""});
  // 15. A start that makes the scenario invalid; a bad [scenario].
  expect_refused(edited("initial = 0.02", "initial = 0.002\n[[variable]]\nkey = \"k2\"\nlower = -0.01\nupper = 0.0\ninitial = -0.009"),
                 {"the initial point makes the scenario invalid", "k1 + k2 + k3 > 0"});
  expect_refused(edited("duration_s = 1800.0", "duration_s = -5.0"), {"duration_s = -5"});
  // 16. No variables at all; not TOML.
  const std::string no_variables = kValid.substr(0, kValid.find("[[variable]]"));
  expect_refused(no_variables, {"variable = missing", "[[variable]]"});
  expect_refused("[campaign\nname = 1", {"bad.toml:1:"});
}

TEST(TuneSpec, TheCliRefusesABadSpecWithExitCodeTwo) {
  const std::string path = testing::TempDir() + "bad-campaign.toml";
  std::ofstream(path) << edited("algorithm = \"LN_BOBYQA\"", "algorithm = \"LN_MAGIC\"");
  std::ostringstream out, err;
  EXPECT_EQ(run_cli({"tune", path, "--db", testing::TempDir() + "never.db"}, out, err), 2);
  EXPECT_NE(err.str().find("campaign.algorithm = \"LN_MAGIC\""), std::string::npos) << err.str();
  std::ostringstream help_out, help_err;
  EXPECT_EQ(run_cli({"tune", "--help"}, help_out, help_err), 0);
  for (const char* option : {"--db", "--threads", "campaign"}) {
    EXPECT_NE(help_out.str().find(option), std::string::npos) << option << " in " << help_out.str();
  }
}

}  // namespace
}  // namespace autogyro::jobs
