#include "reports/comparison.h"

#include <algorithm>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

namespace autogyro::reports {
namespace {

// A parameter's value as a person reads it: strings without quotes, numbers as JSON writes them.
std::string value_text(const nlohmann::json& value) {
  return value.is_string() ? value.get<std::string>() : value.dump();
}

}  // namespace

ComparisonDesign find_comparison(const std::vector<storage::RunRecord>& runs) {
  ComparisonDesign design;
  std::vector<const storage::RunRecord*> ordered;
  for (const storage::RunRecord& run : runs) ordered.push_back(&run);
  std::stable_sort(ordered.begin(), ordered.end(), [](const auto* a, const auto* b) { return a->run_index < b->run_index; });

  // Parsed parameters of every run, and the runs of each seed.
  std::map<std::int64_t, nlohmann::json> parameters;
  std::map<std::uint64_t, std::vector<std::int64_t>> runs_of_seed;
  for (const storage::RunRecord* run : ordered) {
    if (run->parameters_json.empty()) continue;
    nlohmann::json parsed = nlohmann::json::parse(run->parameters_json, nullptr, false);
    if (!parsed.is_object()) continue;
    parameters[run->run_index] = std::move(parsed);
    runs_of_seed[run->seed].push_back(run->run_index);
  }
  // The compared keys: a value that differs (or is missing) within the runs of one seed.
  std::set<std::string> keys;
  for (const auto& [seed, members] : runs_of_seed) {
    if (members.size() < 2) continue;
    std::set<std::string> names;
    for (std::int64_t run : members) {
      for (const auto& item : parameters[run].items()) names.insert(item.key());
    }
    for (const std::string& name : names) {
      std::set<std::string> distinct;
      for (std::int64_t run : members) {
        const auto found = parameters[run].find(name);
        distinct.insert(found == parameters[run].end() ? std::string("\x01missing") : found->dump());
      }
      if (distinct.size() > 1) keys.insert(name);
    }
  }
  if (keys.empty()) return design;
  design.keys.assign(keys.begin(), keys.end());

  // Columns: the combinations of the compared values in order of first appearance; design points
  // by the first appearance of their seed.
  std::map<std::string, std::size_t> column_of_combination;
  std::map<std::uint64_t, std::int64_t> point_of_seed;
  for (const storage::RunRecord* run : ordered) {
    const auto found = parameters.find(run->run_index);
    if (found == parameters.end()) continue;
    std::string combination, label;
    for (const std::string& key : design.keys) {
      const auto value = found->second.find(key);
      const std::string text = value == found->second.end() ? "(none)" : value_text(*value);
      combination += (value == found->second.end() ? std::string("\x01") : value->dump()) + '\x02';
      if (design.keys.size() == 1) label = text;
      else label += (label.empty() ? "" : "; ") + key + " = " + text;
    }
    auto [column, inserted] = column_of_combination.emplace(combination, design.labels.size());
    if (inserted) design.labels.push_back(label);
    design.column_of_run[run->run_index] = column->second;
    const auto point = point_of_seed.emplace(run->seed, static_cast<std::int64_t>(point_of_seed.size())).first;
    design.design_point_of_run[run->run_index] = point->second;
  }
  design.design_points = static_cast<std::int64_t>(point_of_seed.size());
  return design;
}

std::vector<std::string> comparison_metrics(const std::vector<std::string>& stored) {
  const std::set<std::string> names(stored.begin(), stored.end());
  std::set<int> levels;
  for (const std::string& name : stored) {
    if (!name.starts_with("level_")) continue;
    const std::size_t end = name.find('_', 6);
    if (end == std::string::npos || end == 6 || end - 6 > 6) continue;
    const std::string digits = name.substr(6, end - 6);
    if (digits.find_first_not_of("0123456789") != std::string::npos) continue;
    levels.insert(std::stoi(digits));
  }
  std::vector<std::string> metrics;
  auto add = [&](const std::string& name) {
    if (names.count(name) != 0) metrics.push_back(name);
  };
  for (int level : levels) {
    const std::string prefix = "level_" + std::to_string(level) + "_";
    for (const char* quantity : {"altitude_deficit_mean_m", "constrained_deficit_mean_m", "pitch_error_mean_deg",
                                 "time_above_tension_limit_s", "settled_time_above_tension_limit_s"}) {
      add(prefix + quantity);
    }
  }
  for (const char* name : {"settled_deficit_mean_m", "settled_constrained_deficit_mean_m", "time_above_tension_limit_s",
                           "settled_time_above_tension_limit_s", "tension_p99_n", "tension_max_n", "mu_min"}) {
    add(name);
  }
  return metrics;
}

std::vector<double> paired_differences(const ComparisonDesign& design, std::size_t column, std::size_t baseline,
                                       const std::map<std::int64_t, double>& value_of_run) {
  // design point -> (value in column, value in baseline)
  std::map<std::int64_t, std::pair<std::optional<double>, std::optional<double>>> pairs;
  for (const auto& [run, value] : value_of_run) {
    const auto column_found = design.column_of_run.find(run);
    const auto point_found = design.design_point_of_run.find(run);
    if (column_found == design.column_of_run.end() || point_found == design.design_point_of_run.end()) continue;
    auto& pair = pairs[point_found->second];
    if (column_found->second == column && !pair.first) pair.first = value;
    if (column_found->second == baseline && !pair.second) pair.second = value;
  }
  std::vector<double> differences;
  for (const auto& [point, pair] : pairs) {
    if (pair.first && pair.second) differences.push_back(*pair.first - *pair.second);
  }
  return differences;
}

}  // namespace autogyro::reports
