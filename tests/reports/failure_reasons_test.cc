// Failure reasons grouped by kind (reports/failure_reasons.h).
#include "reports/failure_reasons.h"

#include <gtest/gtest.h>

namespace autogyro::reports {
namespace {

TEST(FailureReasons, ReasonsThatDifferOnlyInTheirNumbersFormOneGroupWithTheRanges) {
  const auto groups = group_failure_reasons({
      {"mu outside [0.1, 0.5] for 46 s (longer than 30 s)", 0},
      {"pitch control lost at 2400 s", 3},
      {"mu outside [0.1, 0.5] for 42 s (longer than 30 s)", 2},
      {"mu outside [0.1, 0.5] for 46 s (longer than 30 s)", 7},
  });
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_EQ(groups[0].text, "mu outside [0.1, 0.5] for 42\u201346 s (longer than 30 s)");  // the limits kept
  EXPECT_EQ(groups[0].runs, (std::vector<std::int64_t>{0, 2, 7}));
  EXPECT_EQ(groups[1].text, "pitch control lost at 2400 s");
  EXPECT_EQ(groups[1].runs, (std::vector<std::int64_t>{3}));
}

TEST(FailureReasons, DigitsInsideNamesAndNegativeNumbersAreReadRight) {
  const auto groups = group_failure_reasons({
      {"rotor_2 speed -3.5 rad/s below 1 rad/s", 1},
      {"rotor_2 speed -1e-3 rad/s below 1 rad/s", 4},
      {"rotor_1 speed -2 rad/s below 1 rad/s", 5},
  });
  ASSERT_EQ(groups.size(), 2u);
  EXPECT_EQ(groups[0].text, "rotor_2 speed -3.5\u2013-1e-3 rad/s below 1 rad/s");
  EXPECT_EQ(groups[1].text, "rotor_1 speed -2 rad/s below 1 rad/s");
}

TEST(FailureReasons, DifferentTextsStayApartAndTiesKeepTheirOrder) {
  const auto groups = group_failure_reasons({{"b", 1}, {"a", 2}, {"(no reason stored)", 3}});
  ASSERT_EQ(groups.size(), 3u);
  EXPECT_EQ(groups[0].text, "b");
  EXPECT_EQ(groups[1].text, "a");
  EXPECT_EQ(groups[2].text, "(no reason stored)");
  EXPECT_TRUE(group_failure_reasons({}).empty());
}

}  // namespace
}  // namespace autogyro::reports
