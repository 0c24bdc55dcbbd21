// The weighted sum at the heart of a rotor load table lookup (core/rotor_load_table.h): over the
// 4 x 4 patch of table nodes that carry weight at a point,
//   out[c] = sum_a w_row[a] (((w_column[0] n(a,0)[c] + w_column[1] n(a,1)[c]) + w_column[2] n(a,2)[c])
//                            + w_column[3] n(a,3)[c]),   a = 0..3 in order, c < channels,
// row by row, so each channel's chain of dependent additions is four long, not sixteen.
//
// Two builds of the same sum: the baseline (x86-64-v2, 128-bit SSE, by Eigen arrays) and AVX2
// (256-bit, by the compiler's vectoriser), chosen by the processor. Both perform the same
// multiplications and additions in the same order, with no fused multiply-add, so they give the
// same bits (tests/core/node_patch_test.cc): a result does not depend on the machine.
//
// Thread safety: pure functions of their arguments.
#pragma once

#include <cstddef>

namespace autogyro::core::node_patch {

// A node holds kNodeSize doubles; the first kLoadChannels of them are the loads (see
// RotorLoadTable), all kNodeSize are summed when the flap harmonics are wanted too.
inline constexpr int kNodeSize = 22;
inline constexpr int kLoadChannels = 16;

enum class Path { kBaseline, kAvx2 };
// kAvx2 when the processor has AVX2, else kBaseline.
Path fastest_path() noexcept;

// `first` is node (0, 0) of the patch; node (a, b) starts at first + (a * row_stride + b) *
// kNodeSize. Sums kNodeSize channels if all_channels, else kLoadChannels, into out. `path` must be
// one the processor has (kBaseline always is).
void contract(const double* first, std::size_t row_stride, const double w_row[4], const double w_column[4],
              bool all_channels, double* out, Path path) noexcept;

}  // namespace autogyro::core::node_patch
