// core::ModelCache: values built once per key (also under concurrent callers), bounded with the
// least recently used dropped, failed builds not remembered, keys that change with the
// parameters, and the archive tier consulted before anything is computed.
#include "core/model_cache.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include "core/autogyro_model.h"
#include "core/parameters.h"

namespace autogyro::core {
namespace {

// A synthetic equilibrium surface (z peaks at 10 deg), so maps build in microseconds.
TrimPoint synthetic(double wind, double pitch) {
  TrimPoint point;
  point.wind_speed_m_s = wind;
  point.pitch_rad = pitch;
  point.feasible = true;
  point.z_m = 900.0 - 2000.0 * (pitch - 0.1745) * (pitch - 0.1745);
  point.advance_ratio = 0.3;
  point.tension_n = 1000.0;
  return point;
}

TrackingMapGrid small_grid() {
  TrackingMapGrid grid;
  grid.lowest_wind_m_s = 8;
  grid.highest_wind_m_s = 10;
  grid.pitch_step_rad = 0.05;
  return grid;
}

EquilibriumAt counting(std::atomic<int>& calls) {
  return [&calls](double wind, double pitch, double) {
    ++calls;
    return synthetic(wind, pitch);
  };
}

TEST(ModelCache, AMapIsBuiltOnceEvenWhenManyThreadsAskAtOnce) {
  ModelCache cache;
  std::atomic<int> calls{0};
  const EquilibriumAt equilibrium = counting(calls);
  std::vector<std::shared_ptr<const TrackingMap>> maps(8);
  std::vector<std::thread> threads;
  for (std::size_t k = 0; k < maps.size(); ++k) {
    threads.emplace_back([&, k] { maps[k] = cache.tracking_map("key", equilibrium, small_grid(), TrackingConstraints{}); });
  }
  for (std::thread& thread : threads) thread.join();
  const int one_build = calls.load();
  EXPECT_GT(one_build, 0);
  for (const auto& map : maps) EXPECT_EQ(map.get(), maps.front().get());
  // One build's worth of equilibria, not eight.
  const TrackingMap reference(equilibrium, small_grid(), TrackingConstraints{});
  EXPECT_EQ(calls.load(), 2 * one_build);
  EXPECT_EQ(cache.statistics().builds, 1);
  EXPECT_EQ(cache.statistics().hits, 7);
}

TEST(ModelCache, KeepsAtMostItsLimitDroppingTheLeastRecentlyUsed) {
  ModelCacheLimits limits;
  limits.tracking_maps = 2;
  ModelCache cache(limits);
  std::atomic<int> calls{0};
  const EquilibriumAt equilibrium = counting(calls);
  auto map = [&](const char* key) { return cache.tracking_map(key, equilibrium, small_grid(), TrackingConstraints{}); };
  const auto a = map("a");
  map("b");
  map("a");  // a is now the most recently used
  map("c");  // drops b
  EXPECT_EQ(cache.statistics().builds, 3);
  EXPECT_EQ(map("a").get(), a.get());
  EXPECT_EQ(cache.statistics().builds, 3);
  map("b");  // built again
  EXPECT_EQ(cache.statistics().builds, 4);
}

TEST(ModelCache, TheGridAndTheConstraintsArePartOfAMapsKey) {
  ModelCache cache;
  std::atomic<int> calls{0};
  const EquilibriumAt equilibrium = counting(calls);
  const auto a = cache.tracking_map("k", equilibrium, small_grid(), TrackingConstraints{});
  TrackingConstraints tighter;
  tighter.tension_limit_n = 1200;
  const auto b = cache.tracking_map("k", equilibrium, small_grid(), tighter);
  TrackingMapGrid finer = small_grid();
  finer.pitch_step_rad = 0.02;
  const auto c = cache.tracking_map("k", equilibrium, finer, TrackingConstraints{});
  EXPECT_NE(a.get(), b.get());
  EXPECT_NE(a.get(), c.get());
  EXPECT_EQ(cache.statistics().builds, 3);
}

TEST(ModelCache, AFailedBuildIsNotRememberedAndItsCallerGetsTheError) {
  ModelCache cache;
  const EquilibriumAt failing = [](double, double, double) -> TrimPoint { throw std::runtime_error("no trim"); };
  EXPECT_THROW(cache.tracking_map("k", failing, small_grid(), TrackingConstraints{}), std::runtime_error);
  std::atomic<int> calls{0};
  EXPECT_NE(cache.tracking_map("k", counting(calls), small_grid(), TrackingConstraints{}), nullptr);
  EXPECT_GT(calls.load(), 0);
}

TEST(ModelCache, AParameterThatMattersChangesTheKeyOfTheMaxima) {
  const AutogyroParameters base;
  EXPECT_EQ(ModelCache::maximum_key("full", base), ModelCache::maximum_key("full", base));
  EXPECT_NE(ModelCache::maximum_key("full", base), ModelCache::maximum_key("reduced", base));
  for (const auto& [name, value] : std::vector<std::pair<const char*, const char*>>{
           {"chord_m", "0.07"}, {"rotor_radius_m", "1.6"}, {"air_density_kg_m3", "1.2"}, {"tether_length_m", "900"},
           {"tether_mass_per_length_kg_m", "0.02"}, {"tether_axial_stiffness_n", "1e6"}}) {
    AutogyroParameters changed = base;
    set_parameter(changed, name, value);
    EXPECT_NE(ModelCache::maximum_key("full", base), ModelCache::maximum_key("full", changed)) << name;
  }
}

// An archive that holds one maximum and records what it is given.
class OneMaximumArchive : public MaximumArchive {
 public:
  std::optional<AltitudeMaximum> held;
  std::vector<AltitudeMaximum> stored;
  int finds = 0;
  std::optional<AltitudeMaximum> find(const std::string&, double wind) noexcept override {
    ++finds;
    if (held && held->wind_speed_m_s == wind) return held;
    return std::nullopt;
  }
  void store(const std::string&, const AltitudeMaximum& maximum) noexcept override { stored.push_back(maximum); }
};

TEST(ModelCache, AsksTheArchiveBeforeComputingAndThenRemembersTheAnswer) {
  OneMaximumArchive archive;
  archive.held = AltitudeMaximum{10.0, true, 0.1234, 876.5, 321.0, 1111.0, 0.25};
  ModelCache cache({}, &archive);
  const AutogyroModel model{AutogyroParameters{}};
  const AltitudeMaximum first = cache.altitude_maximum(model, 10.0);  // no trim is solved
  EXPECT_EQ(first.pitch_rad, 0.1234);
  EXPECT_EQ(first.altitude_m, 876.5);
  const AltitudeMaximum second = cache.altitude_maximum(model, 10.0);
  EXPECT_EQ(second.tension_n, 1111.0);
  EXPECT_EQ(archive.finds, 1);
  EXPECT_TRUE(archive.stored.empty());
  EXPECT_EQ(cache.statistics().archive_hits, 1);
  EXPECT_EQ(cache.statistics().hits, 1);
}

}  // namespace
}  // namespace autogyro::core
