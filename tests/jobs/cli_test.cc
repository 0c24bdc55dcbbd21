#include "jobs/cli.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <sstream>

namespace autogyro::jobs {
namespace {

struct CliOutcome {
  int exit_code;
  std::string out;
  std::string err;
};

CliOutcome run(std::vector<std::string> arguments) {
  std::ostringstream out, err;
  const int code = run_cli(arguments, out, err);
  return {code, out.str(), err.str()};
}

TEST(Cli, VersionNamesEveryLibrary) {
  const CliOutcome outcome = run({"--version"});
  EXPECT_EQ(outcome.exit_code, 0);
  for (const char* expected : {"autogyro ", "git ", "SUNDIALS 6.4.1", "NLopt 2.7.1", "SQLite 3.", "Eigen 3.4"}) {
    EXPECT_NE(outcome.out.find(expected), std::string::npos) << expected << " in\n" << outcome.out;
  }
}

TEST(Cli, HelpListsTheSubcommands) {
  const CliOutcome outcome = run({"--help"});
  EXPECT_EQ(outcome.exit_code, 0);
  for (const char* command : {"equilibrium", "simulate", "run", "submit", "worker", "status", "tune", "report",
                              "regress", "replay"}) {
    EXPECT_NE(outcome.out.find(command), std::string::npos) << command;
  }
}

TEST(Cli, UnknownCommandsAndOptionsExitTwoWithAMessage) {
  const CliOutcome command = run({"fly"});
  EXPECT_EQ(command.exit_code, 2);
  EXPECT_NE(command.err.find("fly"), std::string::npos) << command.err;
  const CliOutcome option = run({"--colour"});
  EXPECT_EQ(option.exit_code, 2);
  EXPECT_NE(option.err.find("--colour"), std::string::npos) << option.err;
  EXPECT_EQ(run({}).exit_code, 2);
}

TEST(Cli, TheInstalledExecutableBehavesTheSame) {
  FILE* pipe = popen(AUTOGYRO_BINARY_DIR "/jobs/autogyro --version", "r");
  ASSERT_NE(pipe, nullptr);
  char buffer[4096];
  std::string text;
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) text += buffer;
  EXPECT_EQ(pclose(pipe), 0);
  EXPECT_NE(text.find("SUNDIALS 6.4.1"), std::string::npos) << text;
}

}  // namespace
}  // namespace autogyro::jobs

namespace autogyro::jobs {
namespace {

TEST(CliEquilibrium, WritesOneRowPerPointAndTheMaximumTable) {
  const std::string csv = ::testing::TempDir() + "/equilibrium.csv";
  const CliOutcome outcome = run({"equilibrium", "--wind", "10", "--beta", "2:12:2", "--csv", csv});
  ASSERT_EQ(outcome.exit_code, 0) << outcome.err;
  EXPECT_NE(outcome.out.find("beta_zmax_deg"), std::string::npos) << outcome.out;
  std::FILE* file = std::fopen(csv.c_str(), "r");
  ASSERT_NE(file, nullptr);
  char line[4096];
  std::vector<std::string> lines;
  while (std::fgets(line, sizeof line, file) != nullptr) lines.emplace_back(line);
  std::fclose(file);
  ASSERT_EQ(lines.size(), 7u);  // header + 6 points
  EXPECT_EQ(lines[0].rfind("wind_m_s,beta_deg,feasible,mu,rotor_speed_rad_s", 0), 0u) << lines[0];
  // beta = 2 deg cannot carry the weight at 10 m/s: a row with feasible = 0 and the reason.
  EXPECT_EQ(lines[1].rfind("10,2,0,", 0), 0u) << lines[1];
  EXPECT_NE(lines[1].find("weight"), std::string::npos) << lines[1];
  EXPECT_EQ(lines[5].rfind("10,10,1,", 0), 0u) << lines[5];
}

// With the tether's air load: the maxima with and without it, and the map without it beside the
// flown one's file (docs/tether.md).
TEST(CliEquilibrium, WithTetherDragPrintsBothMaximaAndWritesTheMapWithoutIt) {
  const std::string csv = ::testing::TempDir() + "/equilibrium-drag.csv";
  const CliOutcome outcome =
      run({"equilibrium", "--wind", "10", "--beta", "10:14:2", "--set", "tether_drag_coefficient=1.2", "--csv", csv});
  ASSERT_EQ(outcome.exit_code, 0) << outcome.err;
  EXPECT_NE(outcome.out.find("with drag"), std::string::npos) << outcome.out;
  EXPECT_NE(outcome.out.find("without drag"), std::string::npos) << outcome.out;
  auto altitude_at_12 = [](const std::string& path) {
    std::FILE* file = std::fopen(path.c_str(), "r");
    EXPECT_NE(file, nullptr) << path;
    if (file == nullptr) return 0.0;
    char line[4096];
    double z = 0.0;
    while (std::fgets(line, sizeof line, file) != nullptr) {
      const std::string text(line);
      if (text.rfind("10,12,1,", 0) != 0) continue;
      // z_m is the 12th column.
      std::size_t position = 0;
      for (int column = 0; column < 11; ++column) position = text.find(',', position) + 1;
      z = std::stod(text.substr(position));
    }
    std::fclose(file);
    return z;
  };
  const double wet = altitude_at_12(csv);
  const double dry = altitude_at_12(::testing::TempDir() + "/equilibrium-drag-without-air-load.csv");
  EXPECT_GT(wet, 800.0);
  EXPECT_GT(dry, wet + 20.0);  // the air load bows the tether: lower at the same pitch
}

TEST(CliEquilibrium, BadInputNamesTheFieldAndExitsTwo) {
  struct Case {
    std::vector<std::string> arguments;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {{"equilibrium", "--wind", "-3"}, "--wind: -3"},
      {{"equilibrium", "--wind", "8,x"}, "'x' is not a finite number"},
      {{"equilibrium", "--beta", "20:2:1"}, "inverted"},
      {{"equilibrium", "--beta", "2:20:0"}, "step must be > 0"},
      {{"equilibrium", "--beta", "95"}, "--beta: 95 deg"},
      {{"equilibrium", "--set", "chord_m=-1"}, "chord_m"},
      {{"equilibrium", "--set", "wingspan_m=3"}, "unknown parameter 'wingspan_m'"},
      {{"equilibrium", "--method", "guess"}, "--method"},
      {{"equilibrium", "--csv", "/nonexistent-dir/x.csv"}, "cannot write"},
  };
  for (const Case& c : cases) {
    const CliOutcome outcome = run(c.arguments);
    EXPECT_EQ(outcome.exit_code, 2) << c.expected;
    EXPECT_NE(outcome.err.find(c.expected), std::string::npos) << "expected '" << c.expected << "' in: " << outcome.err;
  }
}

TEST(CliEquilibrium, SetChangesTheModel) {
  const CliOutcome base = run({"equilibrium", "--wind", "10", "--beta", "10"});
  const CliOutcome wide = run({"equilibrium", "--wind", "10", "--beta", "10", "--set", "chord_m=0.3048"});
  ASSERT_EQ(base.exit_code, 0);
  ASSERT_EQ(wide.exit_code, 0) << wide.err;
  EXPECT_NE(base.out.substr(base.out.find('\n')), wide.out.substr(wide.out.find('\n')));
  EXPECT_NE(wide.out.find("chord 0.3048 m"), std::string::npos) << wide.out;
}

}  // namespace
}  // namespace autogyro::jobs

namespace autogyro::jobs {
namespace {

TEST(CliSimulate, WritesTheTimeSeriesAndMetrics) {
  const std::string dir = ::testing::TempDir() + "/simulate-short";
  const std::string scenario = ::testing::TempDir() + "/short.toml";
  {
    std::FILE* file = std::fopen(scenario.c_str(), "w");
    ASSERT_NE(file, nullptr);
    std::fputs("name = \"short\"\nduration_s = 60\n[wind]\nspeeds_m_s = [10]\nchange_times_s = []\n"
               "[wind.turbulence]\nintensity = 0.05\nseed = 7\n[controller]\nhold_pitch_deg = 10\nhold_until_s = 30\n",
               file);
    std::fclose(file);
  }
  const CliOutcome outcome = run({"simulate", scenario, "--out", dir});
  ASSERT_EQ(outcome.exit_code, 0) << outcome.err << outcome.out;
  std::FILE* csv = std::fopen((dir + "/timeseries.csv").c_str(), "r");
  ASSERT_NE(csv, nullptr);
  char header[2048];
  ASSERT_NE(std::fgets(header, sizeof header, csv), nullptr);
  int rows = 0;
  char line[4096];
  while (std::fgets(line, sizeof line, csv) != nullptr) ++rows;
  std::fclose(csv);
  for (const char* column : {"t_s", "x_m", "z_m", "beta_deg", "beta_ref_deg", "rotor_speed_1_rad_s", "rotor_speed_2_rad_s",
                             "mu_1", "mu_2", "thrust_1_n", "thrust_2_n", "tension_n", "u_1_n_m", "u_2_n_m", "a_hat", "b_hat",
                             "c_hat", "beta_zmax_deg", "e_zmax_m", "wind_m_s"}) {
    EXPECT_NE(std::string(header).find(column), std::string::npos) << column;
  }
  EXPECT_EQ(rows, 61);  // 0..60 s at the default 1 s record period
  std::FILE* json = std::fopen((dir + "/metrics.json").c_str(), "r");
  ASSERT_NE(json, nullptr);
  std::string text;
  while (std::fgets(line, sizeof line, json) != nullptr) text += line;
  std::fclose(json);
  for (const char* key : {"\"e_zmax_rms_m\"", "\"tension_max_n\"", "\"tension_p99_n\"", "\"energy_harvested_j\"",
                          "\"brake_saturation_fraction\"", "\"mu_min\"", "\"level_1_altitude_deficit_mean_m\"",
                          "\"pitch_tracking_rms_deg\"", "\"time_above_tension_limit_s\"", "\"SUNDIALS\""}) {
    EXPECT_NE(text.find(key), std::string::npos) << key;
  }
}

TEST(CliSimulate, BadScenarioExitsTwoAndNamesTheKey) {
  const std::string scenario = ::testing::TempDir() + "/bad.toml";
  std::FILE* file = std::fopen(scenario.c_str(), "w");
  std::fputs("[controller.pi]\nkp2 = \"high\"\n", file);
  std::fclose(file);
  const CliOutcome outcome = run({"simulate", scenario, "--out", ::testing::TempDir() + "/bad-out"});
  EXPECT_EQ(outcome.exit_code, 2);
  EXPECT_NE(outcome.err.find("controller.pi.kp2"), std::string::npos) << outcome.err;
  EXPECT_EQ(run({"simulate", "/nonexistent.toml", "--out", "/tmp/x"}).exit_code, 2);
}

}  // namespace
}  // namespace autogyro::jobs
