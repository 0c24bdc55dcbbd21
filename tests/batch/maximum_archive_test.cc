// batch::StoredMaximumArchive: maxima round-trip through the results file bit for bit, under the
// build revision; a build from a modified tree shares nothing, and no file is ever created.
#include "batch/maximum_archive.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "storage/results_store.h"

namespace autogyro::batch {
namespace {

namespace fs = std::filesystem;

fs::path fresh_database(const std::string& name) {
  const fs::path path = fs::temp_directory_path() / ("autogyro-archive-" + name + ".db");
  fs::remove(path);
  storage::ResultsStore store(path.string());  // creates the schema
  return path;
}

core::AltitudeMaximum awkward_maximum() {
  core::AltitudeMaximum maximum;
  maximum.wind_speed_m_s = 10.0;
  maximum.found = true;
  maximum.pitch_rad = std::nextafter(0.17, 1.0);  // bits no short decimal gives back
  maximum.altitude_m = 812.0 / 3.0;
  maximum.drift_m = std::sqrt(2.0) * 300.0;
  maximum.tension_n = 1234.5678901234567;
  maximum.advance_ratio = 1.0 / 7.0;
  return maximum;
}

TEST(MaximumArchive, AMaximumComesBackBitForBitUnderItsKeyAndRevision) {
  const fs::path path = fresh_database("roundtrip");
  const core::AltitudeMaximum maximum = awkward_maximum();
  {
    auto archive = StoredMaximumArchive::open(path.string(), "abc1234");
    ASSERT_NE(archive, nullptr);
    EXPECT_FALSE(archive->find("full|p", 10.0).has_value());
    archive->store("full|p", maximum);
  }
  auto archive = StoredMaximumArchive::open(path.string(), "abc1234");  // another connection, as another worker
  ASSERT_NE(archive, nullptr);
  const auto found = archive->find("full|p", 10.0);
  ASSERT_TRUE(found.has_value());
  EXPECT_EQ(found->found, true);
  EXPECT_EQ(found->wind_speed_m_s, maximum.wind_speed_m_s);
  EXPECT_EQ(found->pitch_rad, maximum.pitch_rad);
  EXPECT_EQ(found->altitude_m, maximum.altitude_m);
  EXPECT_EQ(found->drift_m, maximum.drift_m);
  EXPECT_EQ(found->tension_n, maximum.tension_n);
  EXPECT_EQ(found->advance_ratio, maximum.advance_ratio);
  EXPECT_FALSE(archive->find("full|p", 12.0).has_value());     // the wind is part of the key
  EXPECT_FALSE(archive->find("reduced|p", 10.0).has_value());  // and the fidelity and parameters
  EXPECT_EQ(archive->errors(), 0);
  // Another build does not read this build's maxima.
  auto other_build = StoredMaximumArchive::open(path.string(), "def5678");
  ASSERT_NE(other_build, nullptr);
  EXPECT_FALSE(other_build->find("full|p", 10.0).has_value());
  fs::remove(path);
}

TEST(MaximumArchive, AModifiedTreesBuildOrAMissingFileGivesNoArchive) {
  const fs::path path = fresh_database("dirty");
  EXPECT_EQ(StoredMaximumArchive::open(path.string(), "abc1234-dirty"), nullptr);
  EXPECT_EQ(StoredMaximumArchive::open(path.string(), "unknown"), nullptr);
  EXPECT_EQ(StoredMaximumArchive::open(path.string(), ""), nullptr);
  const fs::path missing = fs::temp_directory_path() / "autogyro-archive-missing.db";
  fs::remove(missing);
  EXPECT_EQ(StoredMaximumArchive::open(missing.string(), "abc1234"), nullptr);
  EXPECT_FALSE(fs::exists(missing));
  fs::remove(path);
}

}  // namespace
}  // namespace autogyro::batch
