#include "storage/equilibrium_cache.h"

#include <limits>

#include "storage/store_rows.h"

namespace autogyro::storage {

using detail::bind_finite_or_null;
using detail::bind_text_or_null;
using detail::column_optional_double;

EquilibriumCache::EquilibriumCache(Database& database)
    : upsert_(database,
              "INSERT OR REPLACE INTO equilibrium_cache(parameters_hash, wind_speed_m_s, pitch_at_max_rad, "
              "max_altitude_m, payload_json) VALUES (?1, ?2, ?3, ?4, ?5)"),
      select_(database,
              "SELECT pitch_at_max_rad, max_altitude_m, payload_json FROM equilibrium_cache "
              "WHERE parameters_hash = ?1 AND wind_speed_m_s = ?2") {}

void EquilibriumCache::store(const EquilibriumRecord& record) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  upsert_.reset();
  upsert_.bind(1, std::string_view(record.parameters_hash)).bind(2, record.wind_speed_m_s);
  bind_finite_or_null(upsert_, 3, record.pitch_at_max_rad.value_or(kNaN));
  bind_finite_or_null(upsert_, 4, record.max_altitude_m.value_or(kNaN));
  bind_text_or_null(upsert_, 5, record.payload_json);
  upsert_.run();
  upsert_.reset();
}

std::optional<EquilibriumRecord> EquilibriumCache::find(const std::string& parameters_hash, double wind_speed_m_s) {
  select_.reset();
  select_.bind(1, std::string_view(parameters_hash)).bind(2, wind_speed_m_s);
  if (!select_.step()) {
    select_.reset();
    return std::nullopt;
  }
  EquilibriumRecord record;
  record.parameters_hash = parameters_hash;
  record.wind_speed_m_s = wind_speed_m_s;
  record.pitch_at_max_rad = column_optional_double(select_, 0);
  record.max_altitude_m = column_optional_double(select_, 1);
  record.payload_json = select_.column_is_null(2) ? std::string() : select_.column_text(2);
  select_.reset();
  return record;
}

}  // namespace autogyro::storage
