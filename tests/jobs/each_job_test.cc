// A paired job end to end: `autogyro run` of a spec with distribution = "each" over controller.mode
// stores one run per mode at every design point on one seed with the mode as a string, `replay`
// reproduces a string-valued run, and `report` leads with the side-by-side tables.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "jobs/cli.h"
#include "storage/results_store.h"
#include "tests/reports/report_test_database.h"

namespace autogyro::jobs {
namespace {

namespace fs = std::filesystem;

const char* kPairedSpec = R"([job]
name = "paired modes"
runs = 4
seed = 5
sampling = "latin_hypercube"
[scenario]
duration_s = 300
fidelity = "reduced"
[scenario.wind]
speeds_m_s = [8, 10]
change_times_s = [150]
ramp_s = 20
[scenario.wind.turbulence]
model = "kaimal"
intensity = 0.05
[scenario.controller]
hold_until_s = 60
[[vary]]
key = "controller.mode"
distribution = "each"
values = ["adaptive", "hold"]
[[vary]]
key = "wind.turbulence.intensity"
distribution = "uniform"
low = 0.03
high = 0.06
[record]
series_period_s = 10
)";

int run(const std::vector<std::string>& arguments, std::string& out, std::string& err) {
  std::ostringstream o, e;
  const int code = run_cli(arguments, o, e);
  out = o.str();
  err = e.str();
  return code;
}

TEST(EachJob, RunStoresPairedRunsReplayReproducesAndReportComparesThem) {
  const fs::path directory = fs::temp_directory_path() / ("autogyro-each-job-" + std::to_string(::getpid()));
  fs::remove_all(directory);
  fs::create_directories(directory);
  const std::string spec = (directory / "paired.toml").string(), database = (directory / "results.db").string();
  std::ofstream(spec) << kPairedSpec;
  std::string out, err;
  ASSERT_EQ(run({"run", spec, "--db", database, "--threads", "2", "--accept-failures"}, out, err), 0) << err << out;

  std::vector<storage::RunRecord> runs;
  {
    storage::ResultsReader reader(database);
    runs = reader.runs(1);
  }
  ASSERT_EQ(runs.size(), 4u);
  for (std::size_t r = 0; r < 4; ++r) {
    const nlohmann::json values = nlohmann::json::parse(runs[r].parameters_json);
    EXPECT_EQ(values.at("controller.mode"), r % 2 == 0 ? "adaptive" : "hold") << runs[r].parameters_json;
    const nlohmann::json partner = nlohmann::json::parse(runs[r - r % 2].parameters_json);
    EXPECT_EQ(runs[r].seed, runs[r - r % 2].seed);
    EXPECT_EQ(values.at("wind.turbulence.intensity"), partner.at("wind.turbulence.intensity"));
  }
  EXPECT_NE(runs[0].seed, runs[2].seed);

  const std::string replay = (directory / "replay").string();
  EXPECT_EQ(run({"replay", "1", "3", "--db", database, "--out", replay}, out, err), 0) << err << out;
  EXPECT_NE(out.find("reproduced exactly"), std::string::npos) << out;

  const std::string page = (directory / "report.html").string();
  ASSERT_EQ(run({"report", "1", "--db", database, "--out", page}, out, err), 0) << err;
  const std::string html = reports::testing::read_text(page);
  const auto side = html.find("<section id=\"side-by-side\">");
  ASSERT_NE(side, std::string::npos);
  EXPECT_LT(side, html.find("<section id=\"provenance\">"));
  const std::string table = reports::testing::read_text((directory / "report-side-by-side.csv").string());
  EXPECT_NE(table.find("runs,,adaptive,2,2"), std::string::npos) << table;
  EXPECT_NE(table.find("runs,,hold,2,2"), std::string::npos) << table;
  EXPECT_NE(table.find("level_1_altitude_deficit_mean_m,m,hold,,2,"), std::string::npos) << table;
  const std::string differences = reports::testing::read_text((directory / "report-side-by-side-differences.csv").string());
  EXPECT_NE(differences.find("level_2_altitude_deficit_mean_m,m,hold,adaptive,2,"), std::string::npos) << differences;
  if (!::testing::Test::HasFailure()) fs::remove_all(directory);
}

}  // namespace
}  // namespace autogyro::jobs
