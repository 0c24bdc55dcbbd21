// Checks of command-line values shared by every subcommand, so that one rule holds everywhere:
// a thread count, a job id and a run index are refused (exit 2) with the text the user typed and
// the real allowed range.
#pragma once

#include <cstdint>
#include <string>

namespace CLI {
class Validator;
}

namespace autogyro::jobs {

// --threads: a whole number 0..batch::max_thread_count() (batch/batch_executor.h: max(256, 4 x
// the hardware threads); 0 means one thread per core).
CLI::Validator thread_count_check();

// A whole number lowest..INT64_MAX; `what` names it in the message ("a job id", "a run index").
// The text typed is checked before conversion, so an out-of-range number is never clamped.
CLI::Validator whole_number_check(const std::string& what, std::int64_t lowest);

// The message for `text` as a value of `option` that must be a whole number in lowest..highest,
// or "" when it is one.
std::string whole_number_problem(const std::string& text, const std::string& what, std::int64_t lowest,
                                 std::int64_t highest);

}  // namespace autogyro::jobs
