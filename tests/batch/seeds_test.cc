#include "batch/seeds.h"

#include <gtest/gtest.h>

#include <bit>
#include <set>

namespace autogyro::batch {
namespace {

TEST(Seeds, RunSeedsAreDistinctAcrossRunsAndJobs) {
  std::set<std::uint64_t> seen;
  for (std::uint64_t job = 0; job < 16; ++job) {
    for (std::uint64_t run = 0; run < 4096; ++run) seen.insert(derive_run_seed(job, run));
  }
  EXPECT_EQ(seen.size(), 16u * 4096u);
}

TEST(Seeds, DerivationIsAPureFunction) {
  static_assert(derive_run_seed(42, 7) == derive_run_seed(42, 7));
  EXPECT_NE(derive_run_seed(42, 7), derive_run_seed(43, 7));
  EXPECT_NE(derive_stream_seed(derive_run_seed(42, 7), 0), derive_stream_seed(derive_run_seed(42, 7), 1));
}

TEST(Seeds, NeighbouringInputsFlipAboutHalfTheBits) {
  // Avalanche: consecutive run indices must not give correlated seeds.
  double total_flips = 0;
  constexpr int kPairs = 2000;
  for (int run = 0; run < kPairs; ++run) {
    total_flips += std::popcount(derive_run_seed(1, run) ^ derive_run_seed(1, run + 1));
  }
  EXPECT_NEAR(total_flips / kPairs, 32.0, 1.0);
}

}  // namespace
}  // namespace autogyro::batch
