// The laws a report describes: each run's mode from its sampled parameters or the spec, and the
// seed law's statement of what it does not do.
#include "reports/law_notes.h"

#include <gtest/gtest.h>

namespace autogyro::reports {
namespace {

storage::RunRecord run_with(std::int64_t index, const std::string& parameters_json) {
  storage::RunRecord run;
  run.run_index = index;
  run.parameters_json = parameters_json;
  return run;
}

TEST(LawNotes, ModesComeFromTheSampledParametersElseTheSpecElseTheSeedsDefault) {
  const std::string spec = "[job]\nruns = 3\n[scenario.controller]\nmode = \"slope_seeking\"\n";
  const std::vector<storage::RunRecord> runs = {run_with(2, R"({"controller.mode": "map_schedule"})"), run_with(0, ""),
                                                run_with(1, R"({"controller": {"mode": "map_schedule"}})")};
  const std::vector<FlownLaw> laws = flown_laws(runs, spec);
  ASSERT_EQ(laws.size(), 2u);
  EXPECT_EQ(laws[0].mode, "slope_seeking");  // run 0, from the spec
  EXPECT_EQ(laws[0].runs, std::vector<std::int64_t>{0});
  EXPECT_EQ(laws[1].mode, "map_schedule");
  EXPECT_EQ(laws[1].runs, (std::vector<std::int64_t>{1, 2}));

  // A scenario file as spec, and a spec without a mode or not TOML at all.
  EXPECT_EQ(flown_laws({run_with(0, "")}, "[controller]\nmode = \"hold\"\n").front().mode, "hold");
  EXPECT_EQ(flown_laws({run_with(0, "")}, "[job]\nruns = 1\n").front().mode, "adaptive");
  EXPECT_EQ(flown_laws({run_with(0, "")}, "not = = toml").front().mode, "adaptive");
}

TEST(LawNotes, TheSeedLawsStatementSaysWhatItDoesNotDoAndHowToSeeIt) {
  const std::string adaptive = law_statement("adaptive");
  EXPECT_NE(adaptive.find("does not track the maximum altitude"), std::string::npos);
  EXPECT_NE(adaptive.find("rest point"), std::string::npos);
  EXPECT_NE(adaptive.find("examples/seed-paper.toml"), std::string::npos);
  for (const char* mode : {"map_schedule", "slope_seeking", "extremum_seeking", "hold", "pid_altitude"}) {
    EXPECT_EQ(law_statement(mode).find("see docs/controllers.md"), std::string::npos) << mode;  // each has its own text
  }
  EXPECT_NE(law_statement("future_mode").find("docs/controllers.md"), std::string::npos);
}

}  // namespace
}  // namespace autogyro::reports
