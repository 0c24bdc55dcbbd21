#include "storage/series_names.h"

namespace autogyro::storage {

const std::vector<std::pair<std::string, std::string>>& legacy_series_names() {
  static const std::vector<std::pair<std::string, std::string>> names = {
      {"u_1_nm", "u_1_n_m"},
      {"u_2_nm", "u_2_n_m"},
      {"wind_mps", "wind_m_s"},
      {"mean_wind_mps", "mean_wind_m_s"},
  };
  return names;
}

std::string current_series_name(std::string_view stored) {
  for (const auto& [legacy, current] : legacy_series_names()) {
    if (stored == legacy) return current;
  }
  return std::string(stored);
}

std::optional<std::string> legacy_series_name(std::string_view current) {
  for (const auto& [legacy, name] : legacy_series_names()) {
    if (current == name) return legacy;
  }
  return std::nullopt;
}

}  // namespace autogyro::storage
