#include "jobs/regress_compare.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>

#include "jobs/job_spec.h"
#include "jobs/toml_reader.h"
#include "reports/statistics.h"
#include "storage/digest.h"
#include "storage/output_files.h"

namespace autogyro::jobs {
namespace {

// "a, b, c" (fmt::join trips GCC 12's -Wstringop-overflow with fmt 9 at -O3).
template <typename Items>
std::string joined(const Items& items) {
  std::string text;
  for (const auto& item : items) text.append(text.empty() ? "" : ", ").append(fmt::format("{}", item));
  return text;
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double relative_difference(double baseline, double current) {
  if (std::isnan(baseline) && std::isnan(current)) return 0.0;
  const double difference = std::fabs(current - baseline);
  if (!std::isfinite(difference)) return std::numeric_limits<double>::infinity();
  return baseline != 0.0 ? difference / std::fabs(baseline) : difference;
}

// |difference| / tolerance, for ranking offenders (infinite for a non-zero difference with no tolerance).
double excess(const storage::ComparedQuantity& quantity) {
  if (quantity.verdict == "FAIL") return std::numeric_limits<double>::infinity();
  const double difference = std::fabs(quantity.difference);
  if (std::isnan(difference)) return std::numeric_limits<double>::infinity();
  return quantity.tolerance > 0 ? difference / quantity.tolerance : (difference > 0 ? 1e300 : 0.0);
}

storage::ComparedQuantity compare_result(const SuiteCase& suite_case, const storage::QuantitySnapshot& base,
                                         const storage::QuantitySnapshot& current, double confidence) {
  storage::ComparedQuantity quantity;
  quantity.name = base.name;
  quantity.category = "result";
  quantity.baseline = base.value;
  quantity.current = current.value;
  quantity.difference = current.value - base.value;
  quantity.tolerance = tolerance_for(suite_case, base.name).allowed(base.value);
  const bool both_nan = std::isnan(base.value) && std::isnan(current.value);
  const bool within = both_nan || std::fabs(quantity.difference) <= quantity.tolerance;
  bool pass = within;
  if (!within && base.n >= 2 && current.n >= 2 && std::isfinite(quantity.difference)) {
    const DifferenceInterval interval =
        welch_interval(base.value, base.sd, base.n, current.value, current.sd, current.n, confidence);
    pass = interval.lower <= 0.0 && 0.0 <= interval.upper;
    quantity.note = fmt::format("Welch {:g} % CI of the difference [{:.6g}, {:.6g}], n {} vs {}", confidence * 100,
                                interval.lower, interval.upper, base.n, current.n);
  } else if (base.n >= 2 || current.n >= 2) {
    quantity.note = fmt::format("means over n {} vs {}", base.n, current.n);
  }
  if (both_nan) quantity.note = "not finite in both";
  quantity.verdict = pass ? "PASS" : "DIFF";
  return quantity;
}

storage::ComparedQuantity compare_cost(const std::string& name, double baseline, double current, double allowed_increase) {
  storage::ComparedQuantity quantity;
  quantity.name = name;
  quantity.category = "cost";
  quantity.baseline = baseline;
  quantity.current = current;
  quantity.difference = current - baseline;
  quantity.tolerance = allowed_increase;
  quantity.verdict = quantity.difference <= allowed_increase ? "PASS" : "DIFF";
  if (baseline > 0) quantity.note = fmt::format("ratio {:.4g}", current / baseline);
  return quantity;
}

double number_or_nan(const nlohmann::json& value) { return value.is_number() ? value.get<double>() : kNaN; }

nlohmann::json json_number(double value) { return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(); }

}  // namespace

DifferenceInterval welch_interval(double mean_a, double sd_a, std::int64_t n_a, double mean_b, double sd_b,
                                  std::int64_t n_b, double confidence) {
  if (n_a < 2 || n_b < 2) throw std::invalid_argument("welch_interval: needs n >= 2 on both sides");
  const double difference = mean_b - mean_a;
  const double va = sd_a * sd_a / static_cast<double>(n_a), vb = sd_b * sd_b / static_cast<double>(n_b);
  const double se2 = va + vb;
  if (!(se2 > 0)) return {difference, difference};
  const double df = se2 * se2 / (va * va / static_cast<double>(n_a - 1) + vb * vb / static_cast<double>(n_b - 1));
  const double t = reports::student_t_quantile(0.5 + confidence / 2, df);
  const double half = t * std::sqrt(se2);
  return {difference - half, difference + half};
}

DifferenceInterval proportion_difference_interval(std::int64_t failures_a, std::int64_t trials_a,
                                                  std::int64_t failures_b, std::int64_t trials_b, double confidence) {
  const double pa = trials_a > 0 ? static_cast<double>(failures_a) / static_cast<double>(trials_a) : 0.0;
  const double pb = trials_b > 0 ? static_cast<double>(failures_b) / static_cast<double>(trials_b) : 0.0;
  const reports::Interval a = reports::wilson_interval(failures_a, trials_a, confidence);
  const reports::Interval b = reports::wilson_interval(failures_b, trials_b, confidence);
  const double difference = pb - pa;
  const double lower = difference - std::sqrt((pb - b.lower) * (pb - b.lower) + (a.upper - pa) * (a.upper - pa));
  const double upper = difference + std::sqrt((b.upper - pb) * (b.upper - pb) + (pa - a.lower) * (pa - a.lower));
  return {lower, upper};
}

storage::CaseSnapshot snapshot_runs(const std::string& name, CaseKind kind, std::int64_t job_id,
                                    std::vector<RunOutcome> runs, bool statistical) {
  if (!statistical && runs.size() != 1) {
    throw std::invalid_argument(fmt::format("snapshot_runs: case '{}' is deterministic but has {} runs", name, runs.size()));
  }
  std::sort(runs.begin(), runs.end(), [](const RunOutcome& a, const RunOutcome& b) { return a.run_index < b.run_index; });
  storage::CaseSnapshot snapshot;
  snapshot.name = name;
  snapshot.kind = to_string(kind);
  snapshot.job_id = job_id;
  snapshot.run_count = static_cast<std::int64_t>(runs.size());
  std::string digest_text;
  std::map<std::string, std::vector<double>> values;  // finite values per metric
  std::set<std::string> names;
  std::vector<std::string> reasons;
  for (const RunOutcome& run : runs) {
    if (run.failed) {
      ++snapshot.failed_count;
      snapshot.failed_runs.push_back(run.run_index);
      if (reasons.size() < 5) reasons.push_back(fmt::format("run {}: {}", run.run_index, run.failure_reason));
    }
    snapshot.steps += run.steps;
    snapshot.rhs_evaluations += run.rhs_evaluations;
    snapshot.wall_time_s += run.wall_time_s;
    digest_text += fmt::format("run {} {}\n", run.run_index, run.failed ? "failed" : "done");
    std::vector<std::pair<std::string, double>> metrics = run.metrics;
    std::sort(metrics.begin(), metrics.end());
    for (const auto& [metric, value] : metrics) {
      digest_text += fmt::format("{}={:a}\n", metric, value);
      names.insert(metric);
      if (std::isfinite(value)) values[metric].push_back(value);
    }
  }
  for (std::size_t k = 0; k < reasons.size(); ++k) snapshot.message.append(k > 0 ? "; " : "").append(reasons[k]);
  snapshot.digest = storage::sha256_hex(digest_text);
  for (const std::string& metric : names) {
    const std::vector<double>& finite = values[metric];
    storage::QuantitySnapshot quantity;
    quantity.name = metric;
    if (!statistical) {
      quantity.value = kNaN;
      for (const auto& [run_metric, value] : runs.front().metrics) {
        if (run_metric == metric) quantity.value = value;
      }
      quantity.n = 1;
      quantity.sd = 0;
    } else {
      quantity.n = static_cast<std::int64_t>(finite.size());
      quantity.value = finite.empty() ? kNaN : reports::mean(finite);
      quantity.sd = finite.size() >= 2 ? reports::standard_deviation(finite) : 0.0;
    }
    snapshot.quantities.push_back(quantity);
  }
  return snapshot;
}

storage::CaseVerdict compare_case(const SuiteCase& suite_case, const storage::CaseSnapshot* baseline,
                                  const storage::CaseSnapshot& current, double confidence) {
  storage::CaseVerdict verdict;
  verdict.name = suite_case.name;
  verdict.kind = to_string(suite_case.kind);
  verdict.job_id = current.job_id;
  verdict.current = current;
  if (baseline != nullptr) verdict.baseline = *baseline;
  std::vector<std::string> failures;
  if (!current.ran) failures.push_back("could not run: " + current.message);
  if (baseline == nullptr) {
    failures.push_back("the baseline has no case of this name (record one with --update-baseline)");
  } else if (!baseline->ran) {
    failures.push_back("the baseline's case could not run: " + baseline->message);
  } else if (baseline->kind != verdict.kind) {
    failures.push_back(fmt::format("the baseline's case is a {} case, this one a {}", baseline->kind, verdict.kind));
  }
  if (!failures.empty()) {
    verdict.verdict = "FAIL";
    for (std::size_t k = 0; k < failures.size(); ++k) verdict.message.append(k > 0 ? "; " : "").append(failures[k]);
    return verdict;
  }
  verdict.bitwise_identical = !current.digest.empty() && current.digest == baseline->digest;

  // Runs that failed where the baseline's did not.
  const std::set<std::int64_t> baseline_failed(baseline->failed_runs.begin(), baseline->failed_runs.end());
  std::vector<std::int64_t> new_failures;
  for (std::int64_t run : current.failed_runs) {
    if (!baseline_failed.contains(run)) new_failures.push_back(run);
  }
  if (!new_failures.empty()) {
    failures.push_back(fmt::format("{} run(s) failed where the baseline's did not (run {}): {}", new_failures.size(),
                                   joined(new_failures), current.message));
  }

  // Results.
  std::map<std::string, const storage::QuantitySnapshot*> now;
  for (const storage::QuantitySnapshot& quantity : current.quantities) now[quantity.name] = &quantity;
  std::set<std::string> seen;
  for (const storage::QuantitySnapshot& base : baseline->quantities) {
    seen.insert(base.name);
    auto found = now.find(base.name);
    if (found == now.end()) {
      storage::ComparedQuantity missing;
      missing.name = base.name;
      missing.category = "result";
      missing.baseline = base.value;
      missing.current = kNaN;
      missing.difference = kNaN;
      missing.tolerance = tolerance_for(suite_case, base.name).allowed(base.value);
      missing.verdict = "FAIL";
      missing.note = "missing from the current results";
      verdict.quantities.push_back(missing);
      continue;
    }
    verdict.quantities.push_back(compare_result(suite_case, base, *found->second, confidence));
  }
  std::vector<std::string> missing_names;
  for (const storage::ComparedQuantity& quantity : verdict.quantities) {
    if (quantity.verdict == "FAIL") missing_names.push_back(quantity.name);
  }
  if (!missing_names.empty()) {
    failures.push_back(fmt::format("{} quantit{} of the baseline missing: {}", missing_names.size(),
                                   missing_names.size() == 1 ? "y" : "ies", joined(missing_names)));
  }
  for (const storage::QuantitySnapshot& quantity : current.quantities) {
    if (seen.contains(quantity.name)) continue;
    storage::ComparedQuantity added;
    added.name = quantity.name;
    added.category = "result";
    added.baseline = kNaN;
    added.current = quantity.value;
    added.difference = kNaN;
    added.tolerance = kNaN;
    added.verdict = "PASS";
    added.note = "new: not in the baseline";
    verdict.quantities.push_back(added);
  }

  // Failure rate of a batch.
  if (suite_case.kind == CaseKind::kJob) {
    storage::ComparedQuantity rate;
    rate.name = "failure_rate";
    rate.category = "failure_rate";
    rate.baseline = baseline->run_count > 0 ? static_cast<double>(baseline->failed_count) / static_cast<double>(baseline->run_count) : 0.0;
    rate.current = current.run_count > 0 ? static_cast<double>(current.failed_count) / static_cast<double>(current.run_count) : 0.0;
    rate.difference = rate.current - rate.baseline;
    rate.tolerance = 0.0;
    const DifferenceInterval interval = proportion_difference_interval(baseline->failed_count, baseline->run_count,
                                                                       current.failed_count, current.run_count, confidence);
    const bool pass = rate.difference == 0.0 || (interval.lower <= 0.0 && 0.0 <= interval.upper);
    rate.verdict = pass ? "PASS" : "DIFF";
    rate.note = fmt::format("{}/{} vs {}/{} failed; Newcombe {:g} % CI of the difference [{:.4g}, {:.4g}]",
                            baseline->failed_count, baseline->run_count, current.failed_count, current.run_count,
                            confidence * 100, interval.lower, interval.upper);
    verdict.quantities.push_back(rate);
  }

  // Cost: only more is a regression.
  const Tolerances& t = suite_case.tolerances;
  verdict.quantities.push_back(compare_cost("steps", baseline->steps, current.steps, t.steps_rel * baseline->steps));
  verdict.quantities.push_back(
      compare_cost("rhs_evaluations", baseline->rhs_evaluations, current.rhs_evaluations, t.rhs_rel * baseline->rhs_evaluations));
  verdict.quantities.push_back(compare_cost("wall_time_s", baseline->wall_time_s, current.wall_time_s,
                                            t.wall_abs_s + t.wall_rel * baseline->wall_time_s));

  // The worst result (relative difference), and the verdict.
  verdict.worst_relative = 0.0;
  for (const storage::ComparedQuantity& quantity : verdict.quantities) {
    if (quantity.category == "cost" || std::isnan(quantity.baseline)) continue;
    const double relative = relative_difference(quantity.baseline, quantity.current);
    if (verdict.worst_name.empty() || relative > verdict.worst_relative) {
      verdict.worst_name = quantity.name;
      verdict.worst_relative = relative;
    }
  }
  std::vector<const storage::ComparedQuantity*> offenders;
  for (const storage::ComparedQuantity& quantity : verdict.quantities) {
    if (quantity.verdict != "PASS") offenders.push_back(&quantity);
  }
  if (!failures.empty()) {
    verdict.verdict = "FAIL";
    for (std::size_t k = 0; k < failures.size(); ++k) verdict.message.append(k > 0 ? "; " : "").append(failures[k]);
  } else if (!offenders.empty()) {
    verdict.verdict = "DIFF";
    std::stable_sort(offenders.begin(), offenders.end(),
                     [](const auto* a, const auto* b) { return excess(*a) > excess(*b); });
    std::vector<std::string> names;
    for (const auto* offender : offenders) names.push_back(offender->name);
    verdict.message = fmt::format("{} of {} quantities outside tolerance: {}", offenders.size(), verdict.quantities.size(),
                                  joined(names));
  } else {
    verdict.verdict = "PASS";
    // A PASS that is no success: its runs fail now exactly as they failed in the baseline (every
    // failed run failed there too). Flagged in the message, which reports and the console show.
    if (current.failed_count > 0) {
      verdict.message = fmt::format("{} ({} of {} run(s) failed now and in the baseline (run {}): {})", kFailsAsBaseline,
                                    current.failed_count, current.run_count, joined(current.failed_runs), current.message);
    }
  }
  return verdict;
}

std::string baseline_to_json(const storage::BaselineRecord& baseline) {
  nlohmann::json document;
  document["format"] = "autogyro-baseline";
  document["version"] = 1;
  document["name"] = baseline.name;
  document["suite"] = baseline.suite_name;
  document["suite_hash"] = baseline.suite_hash;
  document["created_at"] = baseline.created_at;
  nlohmann::json provenance = nlohmann::json::object();
  if (!baseline.provenance_json.empty()) provenance = nlohmann::json::parse(baseline.provenance_json);
  document["provenance"] = provenance;
  nlohmann::json& cases = document["cases"] = nlohmann::json::array();
  for (const storage::CaseSnapshot& snapshot : baseline.cases) {
    nlohmann::json entry;
    entry["name"] = snapshot.name;
    entry["kind"] = snapshot.kind;
    entry["ran"] = snapshot.ran;
    entry["message"] = snapshot.message;
    entry["run_count"] = snapshot.run_count;
    entry["failed_count"] = snapshot.failed_count;
    entry["failed_runs"] = snapshot.failed_runs;
    entry["steps"] = json_number(snapshot.steps);
    entry["rhs_evaluations"] = json_number(snapshot.rhs_evaluations);
    entry["wall_time_s"] = json_number(snapshot.wall_time_s);
    entry["digest"] = snapshot.digest;
    nlohmann::json& quantities = entry["quantities"] = nlohmann::json::object();
    for (const storage::QuantitySnapshot& quantity : snapshot.quantities) {
      quantities[quantity.name] = {{"value", json_number(quantity.value)}, {"sd", json_number(quantity.sd)}, {"n", quantity.n}};
    }
    cases.push_back(entry);
  }
  return document.dump(2) + "\n";
}

storage::BaselineRecord baseline_from_json(const std::string& text, const std::string& source) {
  nlohmann::json document;
  try {
    document = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& error) {
    throw SpecError(fmt::format("{}: not a JSON document: {}", source, error.what()));
  }
  const auto require = [&](const nlohmann::json& object, const char* key, const std::string& where) -> const nlohmann::json& {
    if (!object.is_object() || !object.contains(key)) {
      throw SpecError(fmt::format("{}: {}{} is missing: not an autogyro baseline file", source, where, key));
    }
    return object.at(key);
  };
  try {
    if (require(document, "format", "") != "autogyro-baseline") {
      throw SpecError(fmt::format("{}: format = {} is not allowed: expected \"autogyro-baseline\"", source,
                                  document.at("format").dump()));
    }
    if (require(document, "version", "") != 1) {
      throw SpecError(fmt::format("{}: version = {} is not allowed: expected 1", source, document.at("version").dump()));
    }
    storage::BaselineRecord baseline;
    baseline.name = require(document, "name", "").get<std::string>();
    baseline.suite_name = require(document, "suite", "").get<std::string>();
    baseline.suite_hash = require(document, "suite_hash", "").get<std::string>();
    baseline.created_at = require(document, "created_at", "").get<double>();
    baseline.provenance_json = require(document, "provenance", "").dump();
    const nlohmann::json& cases = require(document, "cases", "");
    if (!cases.is_array()) throw SpecError(source + ": cases is not an array");
    for (std::size_t k = 0; k < cases.size(); ++k) {
      const nlohmann::json& entry = cases[k];
      const std::string where = fmt::format("cases[{}].", k);
      storage::CaseSnapshot snapshot;
      snapshot.name = require(entry, "name", where).get<std::string>();
      snapshot.kind = require(entry, "kind", where).get<std::string>();
      snapshot.ran = require(entry, "ran", where).get<bool>();
      snapshot.message = require(entry, "message", where).get<std::string>();
      snapshot.run_count = require(entry, "run_count", where).get<std::int64_t>();
      snapshot.failed_count = require(entry, "failed_count", where).get<std::int64_t>();
      snapshot.failed_runs = require(entry, "failed_runs", where).get<std::vector<std::int64_t>>();
      snapshot.steps = number_or_nan(require(entry, "steps", where));
      snapshot.rhs_evaluations = number_or_nan(require(entry, "rhs_evaluations", where));
      snapshot.wall_time_s = number_or_nan(require(entry, "wall_time_s", where));
      snapshot.digest = require(entry, "digest", where).get<std::string>();
      for (const auto& [name, quantity] : require(entry, "quantities", where).items()) {
        snapshot.quantities.push_back({name, number_or_nan(require(quantity, "value", where + name + ".")),
                                       number_or_nan(require(quantity, "sd", where + name + ".")),
                                       require(quantity, "n", where + name + ".").get<std::int64_t>()});
      }
      baseline.cases.push_back(std::move(snapshot));
    }
    return baseline;
  } catch (const nlohmann::json::exception& error) {
    throw SpecError(fmt::format("{}: not a valid baseline: {}", source, error.what()));
  }
}

std::string baseline_file_path(const std::string& directory, const std::string& name) {
  return (std::filesystem::path(directory) / (name + ".json")).string();
}

void write_baseline_file(const std::string& path, const storage::BaselineRecord& baseline) {
  storage::write_output_file("the baseline file", path, [&](std::ostream& out) { out << baseline_to_json(baseline); });
}

}  // namespace autogyro::jobs
