// What a result was computed with: program version and commit, library versions, host, threads.
// Stored with every job and shown by `autogyro --version` and in reports.
//
// Thread safety: pure functions (they read the libraries' own version queries).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace autogyro::jobs {

// ("SUNDIALS", "6.4.1"), ("NLopt", "2.7.1"), ("SQLite", "3.40.1"), ("Eigen", "3.4.0"), ...
std::vector<std::pair<std::string, std::string>> library_versions();

// The host's name ("unknown-host" when it has none).
std::string host_name();

// The fields every stored job, campaign and regression run carries: autogyro (version),
// git_commit, libraries (name -> version), host, assertions (whether this build checks them).
// Each caller adds what identifies its input (spec or suite file and hash, threads, --set).
nlohmann::json base_provenance();

// The multi-line text of `autogyro --version`.
std::string version_text();

}  // namespace autogyro::jobs
