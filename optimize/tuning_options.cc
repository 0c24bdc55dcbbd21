#include "optimize/tuning_options.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "batch/seeds.h"

namespace autogyro::optimize {
namespace {

constexpr std::uint64_t kValidationStream = 2;  // the validation seeds' stream of the campaign seed

}  // namespace

double DecisionVariable::to_unit(double value) const {
  if (scale == VariableScale::kLinear) return (value - lower) / (upper - lower);
  return (std::log(std::abs(value)) - std::log(std::abs(lower))) / (std::log(std::abs(upper)) - std::log(std::abs(lower)));
}

double DecisionVariable::from_unit(double unit) const {
  if (unit <= 0.0) return lower;
  if (unit >= 1.0) return upper;
  double value = 0.0;
  if (scale == VariableScale::kLinear) {
    value = lower + unit * (upper - lower);
  } else {
    const double a = std::log(std::abs(lower)), b = std::log(std::abs(upper));
    value = std::copysign(std::exp(a + unit * (b - a)), lower);
  }
  return std::clamp(value, lower, upper);
}

std::string ObjectiveSpec::describe() const { return statistic.describe() + " of " + metric; }

std::string ConstraintSpec::name() const { return failure_rate() ? metric : metric + " " + statistic.describe(); }

std::string ConstraintSpec::column_name() const {
  std::string column;
  for (const char c : name()) {
    const bool plain = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
    if (plain) column += c;
    else if (!column.empty() && column.back() != '_') column += '_';
  }
  while (!column.empty() && column.back() == '_') column.pop_back();
  return column;
}

double ConstraintSpec::effective_limit(bool in_sample) const {
  if (!in_sample) return limit;
  return limit - in_sample_margin * (limit == 0.0 ? 1.0 : std::abs(limit));
}

double ConstraintSpec::scaled(double value, bool in_sample) const {
  const double excess = value - effective_limit(in_sample);
  return limit == 0.0 ? excess : excess / std::abs(limit);
}

std::vector<std::uint64_t> training_seeds(const TuningOptions& spec, std::size_t count) {
  std::vector<std::uint64_t> seeds;
  for (std::size_t k = 0; k < count; ++k) seeds.push_back(batch::derive_run_seed(spec.seed, k));
  return seeds;
}

std::vector<std::uint64_t> validation_seeds(const TuningOptions& spec) {
  const std::uint64_t stream = batch::derive_stream_seed(batch::mix64(spec.seed), kValidationStream);
  std::vector<std::uint64_t> seeds;
  for (std::int64_t k = 0; k < spec.validation_seeds; ++k) seeds.push_back(batch::derive_run_seed(stream, static_cast<std::uint64_t>(k)));
  return seeds;
}

std::string point_key(const TuningOptions& spec, const std::vector<double>& point) {
  std::string key;
  for (std::size_t k = 0; k < spec.variables.size() && k < point.size(); ++k) {
    char text[48];
    std::snprintf(text, sizeof text, "%a", point[k]);
    key += (k ? ";" : "") + spec.variables[k].name + "=" + text;
  }
  return key;
}

std::string point_json(const TuningOptions& spec, const std::vector<double>& point) {
  nlohmann::json values = nlohmann::json::object();
  for (std::size_t k = 0; k < spec.variables.size() && k < point.size(); ++k) values[spec.variables[k].name] = point[k];
  return values.dump();
}

std::vector<double> point_from_key(const TuningOptions& spec, const std::string& key) {
  std::map<std::string, double> values;
  std::size_t begin = 0;
  while (begin < key.size()) {
    std::size_t end = key.find(';', begin);
    if (end == std::string::npos) end = key.size();
    const std::string item = key.substr(begin, end - begin);
    const std::size_t equals = item.find('=');
    if (equals != std::string::npos) values[item.substr(0, equals)] = std::strtod(item.c_str() + equals + 1, nullptr);
    begin = end + 1;
  }
  std::vector<double> point;
  for (const DecisionVariable& variable : spec.variables) {
    const auto found = values.find(variable.name);
    if (found == values.end()) {
      throw std::invalid_argument("stored point '" + key + "' has no value of the variable " + variable.name);
    }
    point.push_back(found->second);
  }
  return point;
}

}  // namespace autogyro::optimize
