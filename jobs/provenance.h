// What a result was computed with: program version and commit, library versions, host, threads.
// Stored with every job and shown by `autogyro --version` and in reports.
//
// Thread safety: pure functions (they read the libraries' own version queries).
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace autogyro::jobs {

// ("SUNDIALS", "6.4.1"), ("NLopt", "2.7.1"), ("SQLite", "3.40.1"), ("Eigen", "3.4.0"), ...
std::vector<std::pair<std::string, std::string>> library_versions();

// The multi-line text of `autogyro --version`.
std::string version_text();

}  // namespace autogyro::jobs
