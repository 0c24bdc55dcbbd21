// The rotor load table's patch sum (core/node_patch.h): its AVX2 build gives the baseline build's
// bits, and both give the sum it documents.
#include "core/node_patch.h"

#include <gtest/gtest.h>

#include <random>
#include <vector>

namespace autogyro::core::node_patch {
namespace {

struct Patch {
  std::size_t row_stride = 7;  // nodes per row of the table the patch lies in
  std::vector<double> nodes;
  double w_row[4], w_column[4];
};

Patch random_patch(std::mt19937_64& random) {
  std::uniform_real_distribution<double> value(-1.0, 1.0);
  Patch patch;
  patch.nodes.resize(4 * patch.row_stride * kNodeSize);
  for (double& v : patch.nodes) v = value(random) * (1.0 + 1e3 * value(random) * value(random));
  for (int k = 0; k < 4; ++k) {
    patch.w_row[k] = value(random);
    patch.w_column[k] = value(random);
  }
  return patch;
}

TEST(NodePatch, TheSumIsTheDocumentedOne) {
  std::mt19937_64 random(7);
  const Patch patch = random_patch(random);
  double out[kNodeSize];
  contract(patch.nodes.data(), patch.row_stride, patch.w_row, patch.w_column, true, out, Path::kBaseline);
  for (int c = 0; c < kNodeSize; ++c) {
    double expected = 0.0;
    for (int a = 0; a < 4; ++a) {
      double along_row = 0.0;
      for (int b = 0; b < 4; ++b) along_row += patch.w_column[b] * patch.nodes[(a * patch.row_stride + b) * kNodeSize + c];
      expected += patch.w_row[a] * along_row;
    }
    EXPECT_EQ(out[c], expected) << "channel " << c;
  }
  // Without the flap harmonics only the load channels are written.
  double loads[kNodeSize];
  for (double& v : loads) v = -7.0;
  contract(patch.nodes.data(), patch.row_stride, patch.w_row, patch.w_column, false, loads, Path::kBaseline);
  for (int c = 0; c < kLoadChannels; ++c) EXPECT_EQ(loads[c], out[c]) << "channel " << c;
  for (int c = kLoadChannels; c < kNodeSize; ++c) EXPECT_EQ(loads[c], -7.0) << "channel " << c;
}

TEST(NodePatch, TheAvx2BuildGivesTheBaselineBits) {
  if (fastest_path() != Path::kAvx2) GTEST_SKIP() << "this processor has no AVX2: only the baseline build runs here";
  std::mt19937_64 random(2026);
  for (int trial = 0; trial < 1000; ++trial) {
    const Patch patch = random_patch(random);
    for (const bool all : {true, false}) {
      double baseline[kNodeSize] = {}, avx2[kNodeSize] = {};
      contract(patch.nodes.data(), patch.row_stride, patch.w_row, patch.w_column, all, baseline, Path::kBaseline);
      contract(patch.nodes.data(), patch.row_stride, patch.w_row, patch.w_column, all, avx2, Path::kAvx2);
      for (int c = 0; c < kNodeSize; ++c) ASSERT_EQ(avx2[c], baseline[c]) << "trial " << trial << ", channel " << c;
    }
  }
}

}  // namespace
}  // namespace autogyro::core::node_patch
