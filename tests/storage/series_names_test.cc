// Legacy series names: a file written before issue 14's renames ("wind_mps", "u_1_nm") reads under
// the current names ("wind_m_s", "u_1_n_m") through ResultsReader, for replay and the reports.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "storage/results_store.h"
#include "storage/series_names.h"

namespace autogyro::storage {
namespace {

namespace fs = std::filesystem;

std::string fresh_path(const std::string& name) {
  const fs::path path = fs::temp_directory_path() / ("autogyro-series-names-" + std::to_string(::getpid()) + "-" + name);
  for (const std::string suffix : {"", "-wal", "-shm"}) fs::remove(path.string() + suffix);
  return path.string();
}

TEST(SeriesNames, EveryLegacyNameHasOneCurrentNameInTheUnitSpellingOfIssue14) {
  for (const auto& [legacy, current] : legacy_series_names()) {
    EXPECT_EQ(current_series_name(legacy), current);
    EXPECT_EQ(legacy_series_name(current), legacy);
    EXPECT_EQ(current_series_name(current), current);
    EXPECT_EQ(current.find("_mps"), std::string::npos) << current;
    EXPECT_FALSE(current.ends_with("_nm")) << current;
  }
  EXPECT_EQ(current_series_name("wind_mps"), "wind_m_s");
  EXPECT_EQ(current_series_name("u_2_nm"), "u_2_n_m");
  EXPECT_EQ(current_series_name("z_m"), "z_m");
  EXPECT_FALSE(legacy_series_name("z_m").has_value());
}

TEST(SeriesNames, AStoredLegacyChannelReadsUnderItsCurrentName) {
  const std::string path = fresh_path("legacy.db");
  {
    ResultsStore store(path);
    JobRecord job;
    job.name = "old file";
    job.spec_text = "[job]\n";
    job.spec_hash = "h";
    const std::int64_t id = store.create_job(job, 1, {{7, ""}});
    const std::optional<ClaimedRun> claim = store.claim_next_run("w", 60.0, id);
    ASSERT_TRUE(claim.has_value());
    RunResultRecord result = result_for(*claim);
    // As an autogyro before the renames wrote them.
    result.series = {{"wind_mps", "m/s", 0.0, 5.0, {9.5, 10.25, 11.0}},
                     {"u_1_nm", "N m", 0.0, 5.0, {-0.5, 0.0, -1.0}},
                     {"z_m", "m", 0.0, 5.0, {900.0, 901.0, 902.0}}};
    ASSERT_EQ(store.store_results({result}), std::vector<ResultOutcome>{ResultOutcome::kStored});
  }
  ResultsReader reader(path);
  EXPECT_EQ(reader.series_channels(1, 0), (std::vector<std::string>{"u_1_n_m", "wind_m_s", "z_m"}));
  const std::optional<SeriesRecord> wind = reader.series(1, 0, "wind_m_s");
  ASSERT_TRUE(wind.has_value());
  EXPECT_EQ(wind->channel, "wind_m_s");
  EXPECT_EQ(wind->unit, "m/s");
  EXPECT_EQ(wind->samples, (std::vector<double>{9.5, 10.25, 11.0}));
  const std::optional<SeriesRecord> torque = reader.series(1, 0, "u_1_n_m");
  ASSERT_TRUE(torque.has_value());
  EXPECT_EQ(torque->samples, (std::vector<double>{-0.5, 0.0, -1.0}));
  EXPECT_FALSE(reader.series(1, 0, "u_2_n_m").has_value());
  // The legacy name itself still finds the stored series (scripts written against old files).
  EXPECT_TRUE(reader.series(1, 0, "wind_mps").has_value());

  std::vector<std::string> visited;
  reader.for_each_series(1, std::nullopt, [&](std::int64_t run, const SeriesRecord& series) {
    EXPECT_EQ(run, 0);
    visited.push_back(series.channel);
  });
  EXPECT_EQ(visited, (std::vector<std::string>{"u_1_n_m", "wind_m_s", "z_m"}));
}

TEST(SeriesNames, ForEachSeriesVisitsOneRunOrAllInRunAndChannelOrder) {
  const std::string path = fresh_path("runs.db");
  {
    ResultsStore store(path);
    JobRecord job;
    job.name = "two runs";
    job.spec_text = "[job]\n";
    job.spec_hash = "h";
    const std::int64_t id = store.create_job(job, 2, {{1, ""}, {2, ""}});
    std::vector<RunResultRecord> results;
    for (const ClaimedRun& claim : store.claim_runs("w", 60.0, 2, id)) {
      RunResultRecord result = result_for(claim);
      const double x = static_cast<double>(claim.run_index);
      result.series = {{"z_m", "m", 1.0, 0.5, {x, x + 1}}, {"beta_deg", "deg", 1.0, 0.5, {x}}};
      results.push_back(result);
    }
    store.store_results(results);
  }
  ResultsReader reader(path);
  std::vector<std::string> all;
  reader.for_each_series(1, std::nullopt, [&](std::int64_t run, const SeriesRecord& s) {
    all.push_back(std::to_string(run) + ":" + s.channel + ":" + std::to_string(s.samples.size()));
  });
  EXPECT_EQ(all, (std::vector<std::string>{"0:beta_deg:1", "0:z_m:2", "1:beta_deg:1", "1:z_m:2"}));
  std::vector<std::string> one;
  reader.for_each_series(1, 1, [&](std::int64_t run, const SeriesRecord& s) { one.push_back(std::to_string(run) + ":" + s.channel); });
  EXPECT_EQ(one, (std::vector<std::string>{"1:beta_deg", "1:z_m"}));
}

}  // namespace
}  // namespace autogyro::storage
