// Build provenance written at build time (cmake/write_build_info.cmake).
#pragma once

namespace autogyro::jobs {
const char* build_version();     // project version, e.g. "0.1.0"
const char* build_git_commit();  // short git commit, "-dirty" when built from a modified tree
}  // namespace autogyro::jobs
