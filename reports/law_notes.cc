#include "reports/law_notes.h"

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <toml++/toml.h>

namespace autogyro::reports {
namespace {

constexpr const char* kDefaultMode = "adaptive";  // jobs/scenario_file.cc's default for [controller] mode

std::string spec_mode(const std::string& spec_text) {
  toml::table root;
  try {
    root = toml::parse(spec_text);
  } catch (const toml::parse_error&) {
    return kDefaultMode;
  }
  if (const auto mode = root.at_path("scenario.controller.mode").value<std::string>()) return *mode;
  if (const auto mode = root.at_path("controller.mode").value<std::string>()) return *mode;
  return kDefaultMode;
}

std::string sampled_mode(const std::string& parameters_json) {
  if (parameters_json.empty()) return {};
  const nlohmann::json parsed = nlohmann::json::parse(parameters_json, nullptr, false);
  if (!parsed.is_object()) return {};
  // Sampled parameters are stored either flat ("controller.mode") or nested.
  if (const auto flat = parsed.find("controller.mode"); flat != parsed.end() && flat->is_string()) return flat->get<std::string>();
  if (const auto controller = parsed.find("controller"); controller != parsed.end() && controller->is_object()) {
    if (const auto mode = controller->find("mode"); mode != controller->end() && mode->is_string()) return mode->get<std::string>();
  }
  return {};
}

// The runs by run index.
std::vector<const storage::RunRecord*> in_run_order(const std::vector<storage::RunRecord>& runs) {
  std::vector<const storage::RunRecord*> ordered;
  for (const storage::RunRecord& run : runs) ordered.push_back(&run);
  std::stable_sort(ordered.begin(), ordered.end(), [](const auto* a, const auto* b) { return a->run_index < b->run_index; });
  return ordered;
}

}  // namespace

std::vector<FlownLaw> flown_laws(const std::vector<storage::RunRecord>& runs, const std::string& spec_text) {
  const std::string fallback = spec_mode(spec_text);
  const std::vector<const storage::RunRecord*> ordered = in_run_order(runs);
  std::vector<FlownLaw> laws;
  std::map<std::string, std::size_t> index_of;
  for (const storage::RunRecord* run : ordered) {
    std::string mode = sampled_mode(run->parameters_json);
    if (mode.empty()) mode = fallback;
    const auto [found, inserted] = index_of.emplace(mode, laws.size());
    if (inserted) laws.push_back({mode, {}});
    laws[found->second].runs.push_back(run->run_index);
  }
  return laws;
}

std::vector<FlownLaw> compared_values(const std::vector<storage::RunRecord>& runs, const std::string& spec_text) {
  std::vector<std::string> keys;  // the "each" keys, in the spec's order
  try {
    const toml::table root = toml::parse(spec_text);
    if (const toml::array* vary = root["vary"].as_array()) {
      for (const toml::node& entry : *vary) {
        const toml::table* table = entry.as_table();
        if (table == nullptr) continue;
        const auto key = (*table)["key"].value<std::string>();
        const auto distribution = (*table)["distribution"].value<std::string>();
        if (key && distribution && *distribution == "each") keys.push_back(*key);
      }
    }
  } catch (const toml::parse_error&) {
    keys.clear();
  }
  if (keys.empty()) return flown_laws(runs, spec_text);
  const std::vector<const storage::RunRecord*> ordered = in_run_order(runs);
  std::vector<FlownLaw> groups;
  std::map<std::string, std::size_t> index_of;
  for (const storage::RunRecord* run : ordered) {
    const nlohmann::json parsed = run->parameters_json.empty() ? nlohmann::json() : nlohmann::json::parse(run->parameters_json, nullptr, false);
    std::string label;
    for (const std::string& key : keys) {
      std::string value = "?";
      if (parsed.is_object()) {
        if (const auto found = parsed.find(key); found != parsed.end()) value = found->is_string() ? found->get<std::string>() : found->dump();
      }
      const bool mode_alone = keys.size() == 1 && key == "controller.mode";
      label += (label.empty() ? "" : ", ") + (mode_alone ? value : key + " = " + value);
    }
    const auto [found, inserted] = index_of.emplace(label, groups.size());
    if (inserted) groups.push_back({label, {}});
    groups[found->second].runs.push_back(run->run_index);
  }
  return groups;
}

std::string law_statement(const std::string& mode) {
  if (mode == "adaptive") {
    return "The seed paper's adaptive law, reproduced exactly as published. On this model it does not track the "
           "maximum altitude. Every point of the z(beta) curve is a rest point of its estimator: the closed form "
           "forces the estimate through each measurement, so the estimated vertex follows the vehicle instead of "
           "leading it, and the law settles near beta = 14 deg at every wind. On the default rotor the true "
           "beta|zmax is 13.5 / 9.8 / 7.6 deg at 8 / 10 / 12 m/s, so it flies 4 to 6 deg beyond the maximum at "
           "10 and 12 m/s (calm settled deficits 0.9 / 8.5 / 14.4 m), where the tether tension passes 1500 N; "
           "mu sits at 0.096 to 0.099, below the seed's own mu >= 0.1 (the examples check mu >= 0.09 for this reason). Its gains "
           "cannot fix this: k1 and k2 only shift the rest point by about -0.0055 deg per metre of altitude "
           "change. See it with `build/jobs/autogyro simulate examples/seed-paper.toml --out results/seed-paper` "
           "(settled pitch per level against beta|zmax) and in docs/controllers.md; the tracking laws "
           "(map_schedule, slope_seeking, extremum_seeking) reach the maximum "
           "(`build/jobs/autogyro run examples/tracking-comparison.toml`).";
  }
  if (mode == "map_schedule") {
    return "Flies beta_r = beta_c(V_hat): the constrained maximum (mu >= mu_min + mu_margin, tension <= limit - "
           "tension_margin) of the equilibrium map of the parameters flown, at the mean wind V_hat estimated from "
           "the free rotor's speed and beta. It trusts the map: a map error (map_bias_deg, or a vehicle that "
           "differs from the model) moves it off the maximum by that error, and it has no correction of its own. "
           "docs/controllers.md holds its measured deficits.";
  }
  if (mode == "slope_seeking") {
    return "Flies the map's beta_c(V_mean) plus a slow, bounded correction (max_correction_deg, "
           "max_correction_rate_deg_s) driven by a least-squares slope dz/dbeta with the wind regressed out "
           "(feedforward = \"none\": model-free). In turbulence the fitted slope is biased, so the correction "
           "can settle up to its bound away from the map's maximum; docs/controllers.md holds its measured "
           "deficits and tension.";
  }
  if (mode == "extremum_seeking") {
    return "Flies the map's beta_c(V_mean) plus a slow, bounded correction from perturbation-based extremum "
           "seeking: a sinusoidal dither on beta_r, the altitude high-pass filtered and demodulated into a "
           "gradient, integrated (feedforward = \"none\": model-free). The dither costs altitude, and in "
           "turbulence the demodulated gradient is noisy and biased; docs/controllers.md holds its noise "
           "limit and measured deficits.";
  }
  if (mode == "hold") return "Holds the hold pitch throughout: it does not seek the maximum.";
  if (mode == "pid_altitude") {
    return "The earlier two-loop PID on altitude: it holds an altitude set-point and does not seek the maximum.";
  }
  return "Controller mode '" + mode + "': see docs/controllers.md.";
}

}  // namespace autogyro::reports
