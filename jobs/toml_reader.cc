#include "jobs/toml_reader.h"

#include <cmath>
#include <iostream>
#include <sstream>

#include "core/scenario_keys.h"

namespace autogyro::jobs {
namespace {

std::string number_text(double value) {
  std::ostringstream out;
  out.precision(12);
  out << value;
  return out.str();
}

std::string range_text(double lower, double upper, bool lower_open) {
  return std::string(lower_open ? "(" : "[") + number_text(lower) + ", " +
         (std::isinf(upper) ? std::string("inf)") : number_text(upper) + "]");
}

}  // namespace

std::string type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    case toml::node_type::boolean: return "a boolean";
    default: return "a date or time";
  }
}

std::string describe(const toml::node& node) {
  std::ostringstream out;
  if (const auto* text = node.as_string()) {
    out << '"' << text->get() << '"';
  } else if (node.is_table()) {
    out << "a table";
  } else if (node.is_array()) {
    out << "an array";
  } else if (const auto* integral = node.as_integer()) {
    out << integral->get();
  } else if (const auto* floating = node.as_floating_point()) {
    out.precision(12);
    out << floating->get();
  } else if (const auto* flag = node.as_boolean()) {
    out << (flag->get() ? "true" : "false");
  } else {
    out << "a date or time";
  }
  return out.str();
}

TableReader::TableReader(const toml::table& table, std::string path, std::string source)
    : table_(&table), path_(std::move(path)), source_(std::move(source)) {}

std::string where(const std::string& source, const toml::node& node) {
  const toml::source_region& region = node.source();
  if (region.begin.line == 0) return source;
  return source + ":" + std::to_string(region.begin.line) + ":" + std::to_string(region.begin.column);
}

std::string TableReader::key_path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

std::string TableReader::where(const std::string& key) const {
  const std::size_t bracket = key.find('[');
  const toml::node* found = table_->get(key.substr(0, bracket));
  if (found != nullptr && bracket != std::string::npos) {
    const std::string digits = key.substr(bracket + 1, key.find(']', bracket) - bracket - 1);
    const auto* array = found->as_array();
    const bool index = !digits.empty() && digits.size() < 10 && digits.find_first_not_of("0123456789") == std::string::npos;
    const toml::node* item = array != nullptr && index ? array->get(std::stoul(digits)) : nullptr;
    if (item != nullptr) found = item;
  }
  return jobs::where(source_, found != nullptr ? *found : *table_);
}

void TableReader::refuse(const std::string& key, const std::string& value, const std::string& allowed) const {
  throw SpecError(where(key) + ": " + key_path(key) + " = " + value + " is not allowed: expected " + allowed);
}

void TableReader::warn(const std::string& key, const std::string& text) const {
  std::cerr << where(key) << ": warning: " << text << "\n";
}

bool TableReader::has(const std::string& key) const { return table_->contains(key); }

const toml::node* TableReader::node(const std::string& key) {
  read_.insert(key);
  return table_->get(key);
}

double TableReader::real(const std::string& key, double fallback, double lower, double upper, bool lower_open) {
  const std::optional<double> value = optional_real(key, lower, upper, lower_open);
  return value ? *value : fallback;
}

std::optional<double> TableReader::optional_real(const std::string& key, double lower, double upper, bool lower_open) {
  const toml::node* found = node(key);
  if (found == nullptr) return std::nullopt;
  double value = 0;
  if (const auto* floating = found->as_floating_point()) value = floating->get();
  else if (const auto* integral = found->as_integer()) value = static_cast<double>(integral->get());
  else refuse(key, describe(*found), "a number in " + range_text(lower, upper, lower_open) + ", not " + type_name(*found));
  const bool ok = std::isfinite(value) && (lower_open ? value > lower : value >= lower) && value <= upper;
  if (!ok) refuse(key, describe(*found), "a number in " + range_text(lower, upper, lower_open));
  return value;
}

std::int64_t TableReader::integer(const std::string& key, std::int64_t fallback, std::int64_t lower, std::int64_t upper) {
  const toml::node* found = node(key);
  if (found == nullptr) return fallback;
  const auto* integral = found->as_integer();
  if (integral == nullptr) {
    refuse(key, describe(*found), "a whole number in [" + std::to_string(lower) + ", " + std::to_string(upper) + "], not " + type_name(*found));
  }
  const std::int64_t value = integral->get();
  if (value < lower || value > upper) {
    refuse(key, describe(*found), "a whole number in [" + std::to_string(lower) + ", " + std::to_string(upper) + "]");
  }
  return value;
}

bool TableReader::boolean(const std::string& key, bool fallback) {
  const toml::node* found = node(key);
  if (found == nullptr) return fallback;
  const auto* flag = found->as_boolean();
  if (flag == nullptr) refuse(key, describe(*found), "true or false, not " + type_name(*found));
  return flag->get();
}

std::optional<std::string> TableReader::optional_text(const std::string& key) {
  const toml::node* found = node(key);
  if (found == nullptr) return std::nullopt;
  const auto* text = found->as_string();
  if (text == nullptr) refuse(key, describe(*found), "a string, not " + type_name(*found));
  return text->get();
}

std::string TableReader::choice(const std::string& key, const std::string& fallback,
                                const std::vector<std::string>& allowed) {
  std::string list;
  for (const std::string& option : allowed) list += (list.empty() ? "" : ", ") + ("\"" + option + "\"");
  const toml::node* found = node(key);
  if (found == nullptr) return fallback;
  const auto* text = found->as_string();
  if (text == nullptr) refuse(key, describe(*found), "one of " + list + ", not " + type_name(*found));
  for (const std::string& option : allowed)
    if (text->get() == option) return option;
  refuse(key, describe(*found), "one of " + list);
}

std::vector<double> TableReader::reals(const std::string& key, double lower, double upper) {
  std::vector<double> values;
  const toml::node* found = node(key);
  if (found == nullptr) return values;
  const auto* array = found->as_array();
  if (array == nullptr) refuse(key, describe(*found), "an array of numbers, not " + type_name(*found));
  for (std::size_t k = 0; k < array->size(); ++k) {
    const toml::node& item = *array->get(k);
    double value = 0;
    if (const auto* floating = item.as_floating_point()) value = floating->get();
    else if (const auto* integral = item.as_integer()) value = static_cast<double>(integral->get());
    else refuse(key + "[" + std::to_string(k) + "]", describe(item), "a number");
    if (!std::isfinite(value) || value < lower || value > upper) {
      refuse(key + "[" + std::to_string(k) + "]", describe(item), "a number in " + range_text(lower, upper, false));
    }
    values.push_back(value);
  }
  return values;
}

std::optional<TableReader> TableReader::table(const std::string& key) {
  const toml::node* found = node(key);
  if (found == nullptr) return std::nullopt;
  const auto* sub = found->as_table();
  if (sub == nullptr) refuse(key, describe(*found), "a table [" + key_path(key) + "], not " + type_name(*found));
  return TableReader(*sub, key_path(key), source_);
}

std::vector<std::string> TableReader::keys() const {
  std::vector<std::string> names;
  for (const auto& [key, value] : *table_) names.emplace_back(key.str());
  return names;
}

void TableReader::finish(const std::vector<std::string>& also_allowed) {
  for (const auto& [key, value] : *table_) {
    const std::string name(key.str());
    if (read_.count(name) != 0) continue;
    bool allowed_anyway = false;
    for (const std::string& extra : also_allowed) allowed_anyway = allowed_anyway || extra == name;
    if (allowed_anyway) continue;
    std::string known;
    std::vector<std::string> candidates(read_.begin(), read_.end());
    candidates.insert(candidates.end(), also_allowed.begin(), also_allowed.end());
    for (const std::string& k : candidates) known += (known.empty() ? "" : ", ") + k;
    const std::optional<std::string> near = core::nearest_name(name, candidates);
    const toml::source_region& at = key.source();
    const std::string position =
        at.begin.line == 0 ? jobs::where(source_, value)
                           : source_ + ":" + std::to_string(at.begin.line) + ":" + std::to_string(at.begin.column);
    throw SpecError(position + ": unknown key '" + key_path(name) + "'" +
                    (near ? std::string("; did you mean '").append(key_path(*near)).append("'?") : std::string()) +
                    (known.empty() ? std::string() : "; allowed here: " + known));
  }
}

}  // namespace autogyro::jobs
