#include "storage/series_codec.h"

#include <bit>
#include <cstring>
#include <string>

#include "storage/database.h"

namespace autogyro::storage {

std::vector<unsigned char> encode_f64le(const std::vector<double>& samples) {
  std::vector<unsigned char> bytes(samples.size() * sizeof(double));
  if constexpr (std::endian::native == std::endian::little) {
    if (!samples.empty()) std::memcpy(bytes.data(), samples.data(), bytes.size());
  } else {
    for (std::size_t k = 0; k < samples.size(); ++k) {
      const auto bits = std::bit_cast<std::uint64_t>(samples[k]);
      for (int b = 0; b < 8; ++b) bytes[8 * k + b] = static_cast<unsigned char>(bits >> (8 * b));
    }
  }
  return bytes;
}

std::vector<double> decode_f64le(const std::vector<unsigned char>& bytes, std::int64_t sample_count,
                                 std::string_view what) {
  if (sample_count < 0 || bytes.size() != static_cast<std::size_t>(sample_count) * sizeof(double)) {
    throw StorageError(std::string(what) + ": series BLOB has " + std::to_string(bytes.size()) +
                       " bytes, expected 8 * sample_count = 8 * " + std::to_string(sample_count));
  }
  std::vector<double> samples(static_cast<std::size_t>(sample_count));
  if constexpr (std::endian::native == std::endian::little) {
    if (!samples.empty()) std::memcpy(samples.data(), bytes.data(), bytes.size());
  } else {
    for (std::size_t k = 0; k < samples.size(); ++k) {
      std::uint64_t bits = 0;
      for (int b = 0; b < 8; ++b) bits |= std::uint64_t{bytes[8 * k + b]} << (8 * b);
      samples[k] = std::bit_cast<double>(bits);
    }
  }
  return samples;
}

}  // namespace autogyro::storage
