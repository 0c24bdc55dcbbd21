// Progress lines: the 0 % line, the set-up excluded from the rate and the ETA, --quiet.
#include "batch/progress.h"

#include <gtest/gtest.h>

#include <sstream>
#include <string>
#include <vector>

namespace autogyro::batch {
namespace {

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream stream(text);
  for (std::string line; std::getline(stream, line);) lines.push_back(line);
  return lines;
}

// A reporter writing plain lines to `out` on a clock the test moves.
struct Fixture {
  std::ostringstream out;
  double now = 1000.0;
  ProgressOptions options(const std::string& setup = "") {
    ProgressOptions o;
    o.setup = setup;
    o.clock = [this] { return now; };
    o.terminal = false;
    return o;
  }
};

TEST(Progress, StartsWithAZeroPercentLineThatNamesTheSetUp) {
  Fixture f;
  ProgressReporter progress(f.out, "worker", 10, "runs", f.options(kReferenceSetup));
  const std::vector<std::string> lines = lines_of(f.out.str());
  ASSERT_EQ(lines.size(), 1u) << f.out.str();
  EXPECT_EQ(lines[0], std::string("worker:   0% 0/10 runs, ETA ?, ") + kReferenceSetup);
}

TEST(Progress, TheEtaCountsOnlyTheWorkAfterTheSetUp) {
  Fixture f;
  ProgressReporter progress(f.out, "worker", 11, "runs", f.options("computing reference equilibria ..."));
  f.now += 100;  // set-up: 100 s before the first run completes
  progress.update(1);
  f.now += 10;   // then one run per 10 s: 9 runs left, 90 s
  progress.update(2);
  const std::vector<std::string> lines = lines_of(f.out.str());
  ASSERT_EQ(lines.size(), 3u) << f.out.str();
  EXPECT_EQ(lines[1], "worker:   9% 1/11 runs, ETA ?, set-up 1m40s") << "the first update ends the set-up and says how long it took";
  // Counting the set-up the rate would be 2 runs / 110 s and the ETA 8m15s.
  EXPECT_EQ(lines[2], "worker:  18% 2/11 runs, 0.1 runs/s, ETA 1m30s");
  f.now += 5;
  progress.finish("0 failed");
  EXPECT_EQ(lines_of(f.out.str()).back(), "worker: done, 2 runs in 1m55s (set-up 1m40s), 0 failed");
}

TEST(Progress, RunsEndingTogetherAfterTheSetUpGiveNoRateYet) {
  Fixture f;
  ProgressReporter progress(f.out, "worker", 16, "runs", f.options("computing reference equilibria ..."));
  f.now += 30;    // set-up 30 s; the first two runs, started together, end together
  progress.update(1);
  f.now += 0.5;   // without the wait this would be 2 runs/s and an ETA of 7 s
  progress.update(2);
  f.now += 39.5;  // then 2 more runs (3 in the 40 s since the set-up ended): 0.075 runs/s
  progress.update(4);
  const std::vector<std::string> lines = lines_of(f.out.str());
  ASSERT_EQ(lines.size(), 4u) << f.out.str();
  EXPECT_EQ(lines[2], "worker:  12% 2/16 runs, ETA ?");
  EXPECT_EQ(lines[3], "worker:  25% 4/16 runs, 0.075 runs/s, ETA 2m40s");
}

TEST(Progress, PlainLinesComeEveryTenPercent) {
  Fixture f;
  ProgressReporter progress(f.out, "simulate x", 100, "s simulated", f.options());
  for (int k = 0; k <= 100; ++k) {
    f.now += 1;
    progress.update(k);
  }
  // 0 % at construction, the first update (0 % again: it ends the set-up), then 10 %, 20 %, ... 100 %.
  EXPECT_EQ(lines_of(f.out.str()).size(), 12u) << f.out.str();
  EXPECT_NE(lines_of(f.out.str()).back().find("100% 100/100 s simulated, 1 s simulated/s, ETA 0s"), std::string::npos)
      << f.out.str();
}

TEST(Progress, QuietSilencesReportersCreatedAfterwards) {
  Fixture f;
  set_progress_quiet(true);
  {
    ProgressReporter progress(f.out, "worker", 4, "runs", f.options(kReferenceSetup));
    progress.update(2);
    progress.finish();
  }
  set_progress_quiet(false);
  EXPECT_EQ(f.out.str(), "");
  ProgressReporter loud(f.out, "worker", 4, "runs", f.options());
  EXPECT_NE(f.out.str(), "");
}

TEST(Progress, TheBarRedrawsInPlaceOnATerminal) {
  Fixture f;
  ProgressOptions options = f.options(kReferenceSetup);
  options.terminal = true;
  ProgressReporter progress(f.out, "w", 2, "runs", options);
  EXPECT_EQ(f.out.str().rfind("\rw [......", 0), 0u) << f.out.str();
  EXPECT_NE(f.out.str().find(kReferenceSetup), std::string::npos);
  EXPECT_EQ(f.out.str().find('\n'), std::string::npos) << "a bar, not lines";
}

TEST(Progress, AFlightNamesTheTrueMaximaAfterItsLastStep) {
  EXPECT_EQ(flight_stage(50, 100), "");
  EXPECT_EQ(flight_stage(98, 100), "");
  EXPECT_NE(flight_stage(99, 100).find("true maxima"), std::string::npos);
}

TEST(Progress, DurationsAndNumbers) {
  EXPECT_EQ(format_duration(42.4), "42s");
  EXPECT_EQ(format_duration(185), "3m05s");
  EXPECT_EQ(format_duration(3720), "1h02m");
  EXPECT_EQ(format_duration(-1), "?");
  EXPECT_EQ(progress_numbers(4, 10, "runs", 2.0, 3.0), " 40% 4/10 runs, 2 runs/s, ETA 3s");
}

}  // namespace
}  // namespace autogyro::batch
