// The registry of outputs (core/outputs.h) against what a flight and a worker really produce: every
// metric a flight stores is in the registry and every registry metric is stored (in each
// controller mode, full and reduced model), and the stored series channels are the registry's, in
// its order and with its units. Quick tier (short flights).
#include "core/outputs.h"

#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "batch/run_execution.h"
#include "core/closed_loop.h"
#include "core/model_cache.h"

namespace autogyro::core {
namespace {

ClosedLoopScenario short_flight(SupervisorMode mode, ModelFidelity fidelity) {
  ClosedLoopScenario scenario;
  scenario.duration_s = 120;
  scenario.wind.schedule.levels = {{0, 10}, {80, 11}};
  scenario.wind.turbulence.model = TurbulenceModel::kNone;
  scenario.supervisor.mode = mode;
  scenario.supervisor.hold_until_s = 20;
  scenario.fidelity = fidelity;
  scenario.record_period_s = 1.0;
  return scenario;
}

TEST(OutputsRegistry, AFlightStoresExactlyTheRegistrysMetrics) {
  ModelCache cache;
  for (const ModelFidelity fidelity : {ModelFidelity::kFull, ModelFidelity::kReduced}) {
    for (const SupervisorMode mode : {SupervisorMode::kAdaptive, SupervisorMode::kHold, SupervisorMode::kMapSchedule,
                                      SupervisorMode::kSlopeSeeking, SupervisorMode::kExtremumSeeking}) {
      const ClosedLoopRun run = run_closed_loop(short_flight(mode, fidelity), cache);
      std::set<std::string> produced, expected;
      for (const auto& [name, value] : run.metrics.values) {
        produced.insert(name);
        EXPECT_TRUE(find_metric(name).has_value()) << name << " is stored but not in the registry of outputs";
      }
      for (const OutputInfo& info : metric_catalogue()) {
        if (info.kind == OutputKind::kRunMetric && (info.every_flight || fidelity == ModelFidelity::kReduced)) {
          expected.insert(info.name);
        }
        if (info.kind == OutputKind::kLevelMetric) {
          for (std::size_t level = 1; level <= run.levels.size(); ++level) {
            expected.insert("level_" + std::to_string(level) + "_" + info.name);
          }
        }
      }
      EXPECT_EQ(produced, expected) << to_string(mode) << ", " << to_string(fidelity);
    }
  }
}

TEST(OutputsRegistry, StoredSeriesChannelsAreTheRegistrysInItsOrderWithItsUnits) {
  const auto& stored = batch::series_channels();
  const auto& registry = series_catalogue();
  ASSERT_EQ(stored.size(), registry.size());
  for (std::size_t k = 0; k < stored.size(); ++k) {
    EXPECT_EQ(stored[k].first, registry[k].name);
    EXPECT_EQ(stored[k].second, registry[k].unit);
  }
}

TEST(OutputsRegistry, LevelMetricsAreFoundByLevelAndOtherNamesAreNot) {
  int level = 0;
  const auto z_max = find_metric("level_12_z_max_m", &level);
  ASSERT_TRUE(z_max.has_value());
  EXPECT_EQ(level, 12);
  EXPECT_EQ(z_max->unit, "m");
  EXPECT_EQ(z_max->better, Better::kHigher);
  EXPECT_EQ(find_metric("tension_max_n")->better, Better::kLower);
  for (const char* name : {"level_0_z_max_m", "level_x_z_max_m", "level_1_", "z_max_m", "level_1_tension_max_n", "nope"}) {
    EXPECT_FALSE(find_metric(name).has_value()) << name;
  }
  EXPECT_EQ(metric_unit("energy_harvested_j"), "J");
}

// The table in docs/results-schema.md between the <!-- outputs-registry --> markers, as the
// registry gives it.
std::string registry_table() {
  std::string text = "| name | kind | unit | better | meaning |\n|---|---|---|---|---|\n";
  for (const std::vector<OutputInfo>* catalogue : {&metric_catalogue(), &series_catalogue(), &solver_catalogue()}) {
    for (const OutputInfo& info : *catalogue) {
      const std::string name = info.kind == OutputKind::kLevelMetric ? "level_K_" + info.name : info.name;
      text += "| `" + name + "` | " + to_string(info.kind) + " | " + info.unit + " | " + to_string(info.better) + " | " +
              info.label + (info.label == info.description ? "" : ": " + info.description) + " |\n";
    }
  }
  return text;
}

TEST(OutputsRegistry, TheResultsSchemaDocumentListsTheRegistry) {
  std::ifstream in(std::string(AUTOGYRO_SOURCE_DIR) + "/docs/results-schema.md");
  std::stringstream text;
  text << in.rdbuf();
  const std::string doc = text.str();
  const std::string marker = "<!-- outputs-registry -->\n";
  const std::size_t begin = doc.find(marker);
  ASSERT_NE(begin, std::string::npos) << "docs/results-schema.md has no " << marker;
  const std::size_t end = doc.find(marker, begin + marker.size());
  ASSERT_NE(end, std::string::npos);
  EXPECT_EQ(doc.substr(begin + marker.size(), end - begin - marker.size()), registry_table())
      << "paste the expected table between the markers";
}

}  // namespace
}  // namespace autogyro::core
