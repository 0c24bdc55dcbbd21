#include "jobs/cli_checks.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <limits>

#include "batch/batch_executor.h"

namespace autogyro::jobs {
namespace {

// At most 40 characters of what was typed, with control characters shown as '?'.
std::string shown(const std::string& text) {
  std::string shown = text.substr(0, 40);
  for (char& c : shown) {
    if (std::iscntrl(static_cast<unsigned char>(c))) c = '?';
  }
  if (text.size() > 40) shown += fmt::format("... ({} characters)", text.size());
  return shown;
}

}  // namespace

std::string whole_number_problem(const std::string& text, const std::string& what, std::int64_t lowest,
                                 std::int64_t highest) {
  std::int64_t value = 0;
  const char* begin = text.data();
  const char* end = begin + text.size();
  if (!text.empty() && *begin == '+') ++begin;
  const auto [stop, error] = std::from_chars(begin, end, value);
  const bool whole = !text.empty() && begin != end && stop == end && error == std::errc();
  if (whole && value >= lowest && value <= highest) return {};
  const bool digits_only = !text.empty() && std::all_of(text.begin() + (text[0] == '-' || text[0] == '+'), text.end(),
                                                        [](unsigned char c) { return std::isdigit(c) != 0; });
  const char* problem = (digits_only && text.size() > 1) || whole ? "is out of range" : "is not a whole number";
  return fmt::format("'{}' {}: expected {}, a whole number from {} to {}", shown(text), problem, what, lowest, highest);
}

CLI::Validator thread_count_check() {
  const int highest = batch::max_thread_count();
  return CLI::Validator(
      [highest](std::string& text) {
        return whole_number_problem(text, fmt::format("a thread count (0: one per core)"), 0, highest);
      },
      fmt::format("0..{}", highest), "THREADS");
}

CLI::Validator whole_number_check(const std::string& what, std::int64_t lowest) {
  return CLI::Validator(
      [what, lowest](std::string& text) {
        return whole_number_problem(text, what, lowest, std::numeric_limits<std::int64_t>::max());
      },
      "", "WHOLE");
}

}  // namespace autogyro::jobs
