// The results file's equilibrium_cache table (schema v1): true altitude maxima by (key, wind), so
// the workers of a batch that share one results file compute each parameter set's maxima once
// (batch/maximum_archive.h puts core::ModelCache's maxima here).
//
// A row: parameters_hash (the caller's key, e.g. the SHA-256 of the build revision, fidelity and
// parameters), wind_speed_m_s (matched exactly), pitch_at_max_rad and max_altitude_m (NULL when
// not finite), payload_json (the whole value as JSON).
//
// Thread safety: an EquilibriumCache uses the caller's connection and belongs, like it, to one
// thread at a time.
#pragma once

#include <optional>
#include <string>

#include "storage/database.h"

namespace autogyro::storage {

struct EquilibriumRecord {
  std::string parameters_hash;  // the key of the parameter set
  double wind_speed_m_s = 0.0;  // matched exactly: use the same value to find it again
  std::optional<double> pitch_at_max_rad;
  std::optional<double> max_altitude_m;
  std::string payload_json;  // anything else (the whole row) as JSON; "" stores NULL
};

class EquilibriumCache {
 public:
  // `database` must hold the results schema (a ResultsStore opened it) and outlive this object.
  explicit EquilibriumCache(Database& database);

  // Inserts or replaces the entry (parameters_hash, wind_speed_m_s). @throws StorageError.
  void store(const EquilibriumRecord& record);
  // @throws StorageError.
  std::optional<EquilibriumRecord> find(const std::string& parameters_hash, double wind_speed_m_s);

 private:
  Statement upsert_;
  Statement select_;
};

}  // namespace autogyro::storage
