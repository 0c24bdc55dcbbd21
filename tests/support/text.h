// Text helpers for tests: a file's text, and how often a string occurs in another.
//
// Thread safety: pure functions.
#pragma once

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace autogyro::test_support {

// The text of a file ("" when it cannot be read).
inline std::string file_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// Non-overlapping occurrences of `what` in `text`.
inline std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t count = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + what.size())) ++count;
  return count;
}

}  // namespace autogyro::test_support
