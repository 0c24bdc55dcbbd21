// Failure reasons grouped by kind, for the job page's verdict and its failure-reason table.
//
// A failed run stores its reason as text ("mu outside [0.1, 0.5] for 46 s (longer than 30 s)"),
// and runs that fail the same way usually differ only in a number or two (the 46 s). Reasons whose
// text is the same once every number is blanked form one group; the group is shown as the text
// with each number that differs between its reasons replaced by its range ("for 42–46 s"), the
// numbers they share (the limits) kept as they are.
//
// Thread safety: pure functions.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace autogyro::reports {

struct FailureReasonGroup {
  std::string text;                 // the reason, with the differing numbers as ranges
  std::vector<std::int64_t> runs;   // run indices, in the order given (one entry per reason given)
};

// `reasons`: (reason, run index) pairs, e.g. one per failed run (or per part of a run's reason).
// Returns the groups, most runs first (ties: the first seen first).
std::vector<FailureReasonGroup> group_failure_reasons(const std::vector<std::pair<std::string, std::int64_t>>& reasons);

}  // namespace autogyro::reports
