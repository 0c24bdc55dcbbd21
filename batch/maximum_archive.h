// The results file's equilibrium cache as the second tier of core::ModelCache: the true maxima a
// batch's workers (and threads, and the ranks of an MPI worker on one host) compute once per
// parameter set and read back afterwards.
//
// Key: SHA-256 of (build revision, fidelity, parameters_fingerprint), the wind speed exact. The
// build revision keeps a new build from reading maxima an older model computed; a build from a
// modified tree (revision "...-dirty" or "unknown") has no revision to trust, so open() gives
// no archive for it. A value is stored as its exact bits (hexadecimal floating point in
// payload_json), so a maximum read back is the maximum computed: results do not depend on it.
//
// Thread safety: find() and store() may be called from any number of threads (one connection of
// its own, behind a mutex). Errors (a locked or missing file) are misses or lost writes, counted.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "core/model_cache.h"

namespace autogyro::storage {
class Database;
class EquilibriumCache;
}  // namespace autogyro::storage

namespace autogyro::batch {

class StoredMaximumArchive : public core::MaximumArchive {
 public:
  // An archive on the results file at `database_path` (which must exist with the results schema),
  // or null when `revision` is not a clean build's or the file cannot be opened.
  static std::unique_ptr<StoredMaximumArchive> open(const std::string& database_path, const std::string& revision,
                                                    int busy_timeout_ms = 30000);
  ~StoredMaximumArchive() override;

  std::optional<core::AltitudeMaximum> find(const std::string& key, double wind_speed_m_s) noexcept override;
  void store(const std::string& key, const core::AltitudeMaximum& maximum) noexcept override;

  std::int64_t errors() const;  // calls that failed (a miss or a lost write each)

  // Whether maxima of this build may be shared: a clean build's revision.
  static bool shareable_revision(const std::string& revision);

 private:
  StoredMaximumArchive(std::unique_ptr<storage::Database> database, std::string revision);
  std::string hashed(const std::string& key) const;

  mutable std::mutex mutex_;
  std::unique_ptr<storage::Database> database_;
  std::unique_ptr<storage::EquilibriumCache> cache_;
  std::string revision_;
  std::int64_t errors_ = 0;
};

}  // namespace autogyro::batch
