#include "batch/maximum_archive.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "storage/database.h"
#include "storage/digest.h"
#include "storage/equilibrium_cache.h"

namespace autogyro::batch {
namespace {

std::string hex_bits(double value) {
  char text[40];
  std::snprintf(text, sizeof text, "%a", value);
  return text;
}

double from_hex_bits(const nlohmann::json& value) {
  const std::string text = value.get<std::string>();
  char* end = nullptr;
  const double parsed = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0') throw std::runtime_error("not a hexadecimal float: " + text);
  return parsed;
}

}  // namespace

bool StoredMaximumArchive::shareable_revision(const std::string& revision) {
  return !revision.empty() && revision != "unknown" && revision.find("dirty") == std::string::npos;
}

std::unique_ptr<StoredMaximumArchive> StoredMaximumArchive::open(const std::string& database_path,
                                                                 const std::string& revision, int busy_timeout_ms) {
  if (!shareable_revision(revision) || database_path == ":memory:") return nullptr;
  std::error_code error;
  if (!std::filesystem::is_regular_file(database_path, error)) return nullptr;  // never create a file
  try {
    auto database = std::make_unique<storage::Database>(database_path, storage::OpenMode::kReadWrite, busy_timeout_ms);
    return std::unique_ptr<StoredMaximumArchive>(new StoredMaximumArchive(std::move(database), revision));
  } catch (const std::exception&) {
    return nullptr;
  }
}

StoredMaximumArchive::StoredMaximumArchive(std::unique_ptr<storage::Database> database, std::string revision)
    : database_(std::move(database)),
      cache_(std::make_unique<storage::EquilibriumCache>(*database_)),
      revision_(std::move(revision)) {}

StoredMaximumArchive::~StoredMaximumArchive() = default;

std::string StoredMaximumArchive::hashed(const std::string& key) const {
  return storage::sha256_hex("autogyro " + revision_ + "|" + key);
}

std::optional<core::AltitudeMaximum> StoredMaximumArchive::find(const std::string& key, double wind_speed_m_s) noexcept {
  std::lock_guard<std::mutex> lock(mutex_);
  try {
    const auto record = cache_->find(hashed(key), wind_speed_m_s);
    if (!record || record->payload_json.empty()) return std::nullopt;
    const nlohmann::json payload = nlohmann::json::parse(record->payload_json);
    core::AltitudeMaximum maximum;
    maximum.wind_speed_m_s = wind_speed_m_s;
    maximum.found = payload.at("found").get<bool>();
    maximum.pitch_rad = from_hex_bits(payload.at("pitch_rad"));
    maximum.altitude_m = from_hex_bits(payload.at("altitude_m"));
    maximum.drift_m = from_hex_bits(payload.at("drift_m"));
    maximum.tension_n = from_hex_bits(payload.at("tension_n"));
    maximum.advance_ratio = from_hex_bits(payload.at("advance_ratio"));
    return maximum;
  } catch (...) {
    ++errors_;
    return std::nullopt;
  }
}

void StoredMaximumArchive::store(const std::string& key, const core::AltitudeMaximum& maximum) noexcept {
  std::lock_guard<std::mutex> lock(mutex_);
  try {
    nlohmann::json payload;
    payload["found"] = maximum.found;
    payload["pitch_rad"] = hex_bits(maximum.pitch_rad);
    payload["altitude_m"] = hex_bits(maximum.altitude_m);
    payload["drift_m"] = hex_bits(maximum.drift_m);
    payload["tension_n"] = hex_bits(maximum.tension_n);
    payload["advance_ratio"] = hex_bits(maximum.advance_ratio);
    storage::EquilibriumRecord record;
    record.parameters_hash = hashed(key);
    record.wind_speed_m_s = maximum.wind_speed_m_s;
    record.pitch_at_max_rad = maximum.pitch_rad;
    record.max_altitude_m = maximum.altitude_m;
    record.payload_json = payload.dump();
    cache_->store(record);
  } catch (...) {
    ++errors_;
  }
}

std::int64_t StoredMaximumArchive::errors() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return errors_;
}

}  // namespace autogyro::batch
