// The series BLOB encoding: little-endian IEEE-754 float64, no header (one BLOB per stored
// series channel, sample_count values).
//
// Thread safety: pure functions.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

namespace autogyro::storage {

std::vector<unsigned char> encode_f64le(const std::vector<double>& samples);
// @throws StorageError naming `what` if bytes.size() != 8 * sample_count.
std::vector<double> decode_f64le(const std::vector<unsigned char>& bytes, std::int64_t sample_count,
                                 std::string_view what);

}  // namespace autogyro::storage
