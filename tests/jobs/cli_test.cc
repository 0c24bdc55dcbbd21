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
