#include "core/model_cache.h"

#include <cmath>
#include <cstdio>
#include <future>
#include <list>
#include <mutex>
#include <unordered_map>
#include <utility>

#include "core/reduced_order_model.h"

namespace autogyro::core {
namespace {

// A bounded map from key to a value built once: the first caller of a key builds it outside the
// lock, later callers of that key wait on its future, least recently used entries are dropped.
template <typename Value>
class OnceCache {
 public:
  explicit OnceCache(std::size_t limit) : limit_(limit > 0 ? limit : 1) {}

  // build() -> Value; `built` is set when this call built the value.
  template <typename Build>
  Value get(const std::string& key, Build&& build, bool& built) {
    built = false;
    std::shared_future<Value> future;
    std::promise<Value> promise;
    std::uint64_t id = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      const auto found = index_.find(key);
      if (found != index_.end()) {
        order_.splice(order_.begin(), order_, found->second);  // most recently used first
        future = found->second->future;
      } else {
        future = promise.get_future().share();
        id = ++next_id_;
        order_.push_front(Entry{key, future, id});
        index_.emplace(key, order_.begin());
        while (order_.size() > limit_) {
          index_.erase(order_.back().key);
          order_.pop_back();
        }
        built = true;
      }
    }
    if (!built) return future.get();
    try {
      promise.set_value(build());
    } catch (...) {
      promise.set_exception(std::current_exception());
      forget(key, id);
    }
    return future.get();
  }

 private:
  struct Entry {
    std::string key;
    std::shared_future<Value> future;
    std::uint64_t id;
  };

  // A failed build is not remembered (its waiters get the exception; the next caller tries
  // again). Only the entry this build made is dropped, not one made after it was evicted.
  void forget(const std::string& key, std::uint64_t id) {
    std::lock_guard<std::mutex> lock(mutex_);
    const auto found = index_.find(key);
    if (found == index_.end() || found->second->id != id) return;
    order_.erase(found->second);
    index_.erase(found);
  }

  const std::size_t limit_;
  std::mutex mutex_;
  std::uint64_t next_id_ = 0;
  std::list<Entry> order_;
  std::unordered_map<std::string, typename std::list<Entry>::iterator> index_;
};

std::string with_wind(const std::string& key, double wind_speed_m_s) {
  char text[40];
  std::snprintf(text, sizeof text, "|wind=%a", wind_speed_m_s);
  return key + text;
}

bool archivable(const AltitudeMaximum& maximum) {
  return maximum.found && std::isfinite(maximum.wind_speed_m_s) && std::isfinite(maximum.pitch_rad) &&
         std::isfinite(maximum.altitude_m) && std::isfinite(maximum.drift_m) && std::isfinite(maximum.tension_n) &&
         std::isfinite(maximum.advance_ratio);
}

}  // namespace

struct ModelCache::Impl {
  Impl(const ModelCacheLimits& limits, MaximumArchive* archive)
      : tables(limits.load_tables), curves(limits.rotor_curves), maxima(limits.maxima), maps(limits.tracking_maps), archive(archive) {}

  template <typename Compute>
  AltitudeMaximum maximum(const std::string& key, double wind_speed_m_s, Compute&& compute) {
    bool built = false;
    bool from_archive = false;
    const AltitudeMaximum value = maxima.get(
        with_wind(key, wind_speed_m_s),
        [&] {
          if (archive) {
            if (auto stored = archive->find(key, wind_speed_m_s)) {
              from_archive = true;
              return *stored;
            }
          }
          const AltitudeMaximum computed = compute();
          if (archive && archivable(computed)) archive->store(key, computed);
          return computed;
        },
        built);
    count(built, from_archive);
    return value;
  }

  void count(bool built, bool from_archive) {
    std::lock_guard<std::mutex> lock(statistics_mutex);
    if (!built) ++statistics.hits;
    else if (from_archive) ++statistics.archive_hits;
    else ++statistics.builds;
  }

  OnceCache<std::shared_ptr<const RotorLoadTable>> tables;
  OnceCache<std::shared_ptr<RotorPitchCurve>> curves;
  OnceCache<AltitudeMaximum> maxima;
  OnceCache<std::shared_ptr<const TrackingMap>> maps;
  MaximumArchive* archive;
  mutable std::mutex statistics_mutex;
  ModelCacheStatistics statistics;
};

ModelCache::ModelCache(ModelCacheLimits limits, MaximumArchive* archive)
    : impl_(std::make_unique<Impl>(limits, archive)) {}

ModelCache::~ModelCache() = default;

std::string ModelCache::maximum_key(const char* fidelity, const AutogyroParameters& parameters) {
  return std::string(fidelity) + "|" + parameters_fingerprint(parameters);
}

std::shared_ptr<const RotorLoadTable> ModelCache::rotor_load_table(const AutogyroParameters& parameters) {
  bool built = false;
  auto table = impl_->tables.get(
      rotor_fingerprint(parameters), [&] { return std::make_shared<const RotorLoadTable>(parameters); }, built);
  impl_->count(built, false);
  return table;
}

std::shared_ptr<RotorPitchCurve> ModelCache::rotor_curve(const AutogyroParameters& parameters, double wind_speed_m_s) {
  bool built = false;
  auto curve = impl_->curves.get(
      with_wind(rotor_fingerprint(parameters), wind_speed_m_s),
      [&] { return std::make_shared<RotorPitchCurve>(parameters, wind_speed_m_s); }, built);
  if (built) {
    std::lock_guard<std::mutex> lock(impl_->statistics_mutex);
    ++impl_->statistics.rotor_curves;
  }
  return curve;
}

AltitudeMaximum ModelCache::altitude_maximum(const AutogyroModel& model, double wind_speed_m_s) {
  return impl_->maximum(maximum_key("full", model.parameters()), wind_speed_m_s, [&] {
    return find_altitude_maximum(*rotor_curve(model.parameters(), wind_speed_m_s), model);
  });
}

AltitudeMaximum ModelCache::altitude_maximum(const ReducedOrderModel& model, double wind_speed_m_s) {
  return impl_->maximum(maximum_key("reduced", model.parameters()), wind_speed_m_s,
                        [&] { return find_reduced_altitude_maximum(model, wind_speed_m_s); });
}

std::shared_ptr<const TrackingMap> ModelCache::tracking_map(const std::string& key, const EquilibriumAt& equilibrium,
                                                            const TrackingMapGrid& grid,
                                                            const TrackingConstraints& constraints) {
  char grid_text[256];
  std::snprintf(grid_text, sizeof grid_text, "|%.17g|%.17g|%.17g|%.17g|%.17g|%.17g|%.17g|%.17g", grid.lowest_wind_m_s,
                grid.highest_wind_m_s, grid.wind_step_m_s, grid.lowest_pitch_rad, grid.highest_pitch_rad,
                grid.pitch_step_rad, constraints.mu_min, constraints.tension_limit_n);
  bool built = false;
  auto map = impl_->maps.get(
      key + grid_text, [&] { return std::make_shared<const TrackingMap>(equilibrium, grid, constraints); }, built);
  impl_->count(built, false);
  return map;
}

ModelCacheStatistics ModelCache::statistics() const {
  std::lock_guard<std::mutex> lock(impl_->statistics_mutex);
  return impl_->statistics;
}

}  // namespace autogyro::core
