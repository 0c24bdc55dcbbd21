// What a flight derives from its model parameters alone and may share with other flights: the
// reduced model's rotor load table, the true altitude maxima of either fidelity, and the tracking
// laws' equilibrium maps. One explicit, bounded cache object, owned by whoever runs many flights
// (a worker, a campaign, a regression suite) and handed to core::run_closed_loop(); there is no
// process-wide state. A flight run without one gets a cache of its own.
//
// Keys: what each value depends on, as text (rotor_fingerprint() leaves the tether out: core/trim.h).
//   load table        rotor_fingerprint(parameters)
//   rotor curve       rotor_fingerprint(parameters), and the wind speed: the full model's rotor
//                     solutions on the maximum search's pitch grid (RotorPitchCurve), shared by
//                     every flight whose parameters differ only in the tether
//   altitude maximum  fidelity "|" parameters_fingerprint(parameters), and the wind speed (a
//                     full-model maximum is found on the rotor curve: a flight that changes only
//                     the tether pays its catenaries, not its trims)
//   tracking map      the caller's key (fidelity and fingerprint) and the grid and constraints
//
// Archive: an optional second tier for the maxima (MaximumArchive), e.g. the results file's
// equilibrium_cache table (batch/maximum_archive.h), so the workers of a batch on one results file
// compute each parameter set's maxima once. The cache asks it on a miss and gives it what it
// computes. Only finite, found maxima are archived.
//
// Determinism: a cached value is the value the builder would compute (the builders are pure), so
// a flight's result does not depend on what the cache held.
//
// Thread safety: every member may be called from any number of threads. A value is built once:
// concurrent callers asking for the same key wait for the one build, callers of other keys do not
// wait (no lock is held while building). Each kind of value keeps at most its limit of entries,
// the least recently used dropped first (a value in use stays alive through its shared_ptr).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "core/altitude_maximum.h"
#include "core/rotor_load_table.h"
#include "core/tracking_map.h"

namespace autogyro::core {

class ReducedOrderModel;

// A store of maxima outside the process. Implementations must be thread-safe and must not throw
// (a failing archive is a miss, or a write that is lost).
class MaximumArchive {
 public:
  virtual ~MaximumArchive() = default;
  virtual std::optional<AltitudeMaximum> find(const std::string& key, double wind_speed_m_s) noexcept = 0;
  virtual void store(const std::string& key, const AltitudeMaximum& maximum) noexcept = 0;
};

struct ModelCacheLimits {
  std::size_t load_tables = 4;     // a table is about 0.2 MB and takes seconds to build
  std::size_t rotor_curves = 32;   // (rotor, wind) pairs; a curve holds up to 94 trims, about 0.6 MB
  std::size_t maxima = 4096;       // (fidelity, parameters, wind) triples
  std::size_t tracking_maps = 16;  // a map is a few hundred equilibria
};

struct ModelCacheStatistics {
  std::int64_t hits = 0;           // found in memory
  std::int64_t archive_hits = 0;   // maxima read from the archive
  std::int64_t builds = 0;         // computed here
  std::int64_t rotor_curves = 0;   // rotor curves made (not counted above; their trims are solved lazily)
};

class ModelCache {
 public:
  // `archive` may be null (memory only). It must outlive the cache.
  explicit ModelCache(ModelCacheLimits limits = {}, MaximumArchive* archive = nullptr);
  ~ModelCache();
  ModelCache(const ModelCache&) = delete;
  ModelCache& operator=(const ModelCache&) = delete;

  // The reduced model's load table for these parameters. @throws what RotorLoadTable throws.
  std::shared_ptr<const RotorLoadTable> rotor_load_table(const AutogyroParameters& parameters);

  // The full model's rotor solutions at a mean wind speed for these parameters' rotor.
  std::shared_ptr<RotorPitchCurve> rotor_curve(const AutogyroParameters& parameters, double wind_speed_m_s);

  // The true maximum (find_altitude_maximum) of the full model, or of the reduced model on its own
  // equilibria, at a mean wind speed.
  AltitudeMaximum altitude_maximum(const AutogyroModel& model, double wind_speed_m_s);
  AltitudeMaximum altitude_maximum(const ReducedOrderModel& model, double wind_speed_m_s);

  // The tracking map for `key` (which must identify the equilibrium solver's fidelity and
  // parameters), built with `equilibrium` on first use.
  std::shared_ptr<const TrackingMap> tracking_map(const std::string& key, const EquilibriumAt& equilibrium,
                                                  const TrackingMapGrid& grid, const TrackingConstraints& constraints);

  ModelCacheStatistics statistics() const;

  // The key of the maxima of a model (what the archive is asked with).
  static std::string maximum_key(const char* fidelity, const AutogyroParameters& parameters);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace autogyro::core
