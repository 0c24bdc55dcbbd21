#include "jobs/provenance.h"

#include <unistd.h>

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

std::string host_name() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0 || host[0] == '\0') return "unknown-host";
  return host;
}

nlohmann::json base_provenance() {
  nlohmann::json provenance;
  provenance["autogyro"] = build_version();
  provenance["git_commit"] = build_git_commit();
  nlohmann::json& libraries = provenance["libraries"];
  for (const auto& [name, version] : library_versions()) libraries[name] = version;
  provenance["host"] = host_name();
#ifdef NDEBUG
  provenance["assertions"] = false;
#else
  provenance["assertions"] = true;
#endif
  return provenance;
}

std::string version_text() {
  std::string text = std::string("autogyro ") + build_version() + " (git " + build_git_commit() + ")\n";
  text += "built with:\n";
  for (const auto& [name, version] : library_versions()) text += "  " + name + " " + version + "\n";
  return text;
}

}  // namespace autogyro::jobs
