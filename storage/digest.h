// SHA-256 digests: of spec texts (a job's and a campaign's identity) and of cache keys.
//
// Thread safety: pure.
#pragma once

#include <string>

namespace autogyro::storage {

// SHA-256 of a text, as 64 lower-case hex digits.
std::string sha256_hex(const std::string& text);

}  // namespace autogyro::storage
