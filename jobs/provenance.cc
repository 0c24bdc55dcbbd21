#include "jobs/provenance.h"

#include <Eigen/Core>
#include <array>
#include <sundials/sundials_version.h>

#include "jobs/build_info.h"
#include "optimize/nlopt_bridge.h"
#include "storage/database.h"

namespace autogyro::jobs {

std::vector<std::pair<std::string, std::string>> library_versions() {
  std::array<char, 64> sundials{};
  SUNDIALSGetVersion(sundials.data(), static_cast<int>(sundials.size()));
  const std::string eigen = std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) + "." +
                            std::to_string(EIGEN_MINOR_VERSION);
  return {
      {"SUNDIALS", sundials.data()},
      {"NLopt", optimize::nlopt_version()},
      {"SQLite", storage::sqlite_version()},
      {"Eigen", eigen},
  };
}

std::string version_text() {
  std::string text = std::string("autogyro ") + build_version() + " (git " + build_git_commit() + ")\n";
  text += "built with:\n";
  for (const auto& [name, version] : library_versions()) text += "  " + name + " " + version + "\n";
  return text;
}

}  // namespace autogyro::jobs
