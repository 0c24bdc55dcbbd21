#include "core/node_patch.h"

#include <Eigen/Core>

namespace autogyro::core::node_patch {
namespace {

// The baseline build: Eigen's fixed-size arrays over the channels (SSE2 pairs; GCC's own
// vectorisation of the loop below is slower here).
template <int Channels>
void sum_baseline(const double* first, std::size_t row_stride, const double* w_row, const double* w_column,
                  double* out) {
  using Channel = Eigen::Array<double, Channels, 1>;
  Channel sum = Channel::Zero();
  for (std::size_t a = 0; a < 4; ++a) {
    const double* n0 = first + a * row_stride * kNodeSize;
    const Channel along_row = w_column[0] * Eigen::Map<const Channel>(n0) +
                              w_column[1] * Eigen::Map<const Channel>(n0 + kNodeSize) +
                              w_column[2] * Eigen::Map<const Channel>(n0 + 2 * kNodeSize) +
                              w_column[3] * Eigen::Map<const Channel>(n0 + 3 * kNodeSize);
    sum += w_row[a] * along_row;
  }
  Eigen::Map<Channel> result(out);
  result = sum;
}

// The AVX2 build, without FMA: the same products and sums in the same order, which GCC
// vectorises four channels at a time (Eigen's packets are fixed when it is compiled, at SSE2).
template <int Channels>
__attribute__((target("avx2"))) void sum_avx2(const double* first, std::size_t row_stride, const double* w_row,
                                               const double* w_column, double* out) {
  double sum[Channels] = {};
  for (std::size_t a = 0; a < 4; ++a) {
    const double* n0 = first + a * row_stride * kNodeSize;
    const double* n1 = n0 + kNodeSize;
    const double* n2 = n1 + kNodeSize;
    const double* n3 = n2 + kNodeSize;
    for (int c = 0; c < Channels; ++c) {
      sum[c] += w_row[a] * (((w_column[0] * n0[c] + w_column[1] * n1[c]) + w_column[2] * n2[c]) + w_column[3] * n3[c]);
    }
  }
  for (int c = 0; c < Channels; ++c) out[c] = sum[c];
}

}  // namespace

Path fastest_path() noexcept {
  static const Path path = __builtin_cpu_supports("avx2") ? Path::kAvx2 : Path::kBaseline;
  return path;
}

void contract(const double* first, std::size_t row_stride, const double w_row[4], const double w_column[4],
              bool all_channels, double* out, Path path) noexcept {
  if (path == Path::kAvx2) {
    if (all_channels) {
      sum_avx2<kNodeSize>(first, row_stride, w_row, w_column, out);
    } else {
      sum_avx2<kLoadChannels>(first, row_stride, w_row, w_column, out);
    }
  } else if (all_channels) {
    sum_baseline<kNodeSize>(first, row_stride, w_row, w_column, out);
  } else {
    sum_baseline<kLoadChannels>(first, row_stride, w_row, w_column, out);
  }
}

}  // namespace autogyro::core::node_patch
