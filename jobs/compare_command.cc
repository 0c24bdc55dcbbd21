#include "jobs/compare_command.h"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <algorithm>
#include <sstream>
#include <set>
#include <map>
#include <toml++/toml.h>
#include <filesystem>
#include <optional>
#include <ostream>

#include "jobs/cli_checks.h"
#include "jobs/job_spec.h"
#include "storage/output_files.h"
#include "storage/results_store.h"

namespace autogyro::jobs {

void add_compare_options(CLI::App& command, CompareArguments& arguments) {
  command.add_option("job_a", arguments.job_a, "Job A (e.g. the seed law's)")->required()->check(whole_number_check("a job id", 1));
  command.add_option("job_b", arguments.job_b, "Job B, flown over the same design (e.g. a tracking law's)")
      ->required()
      ->check(whole_number_check("a job id", 1));
  command.add_option("--db", arguments.database_path, "Database file")->capture_default_str();
  command.add_option("--out", arguments.out_html, "The HTML page to write; its tables go beside it as <stem>-<table>.csv")->required();
  command.add_option("--confidence", arguments.confidence, "Two-sided confidence level of every interval")
      ->check(CLI::Range(0.5, 0.9999))
      ->capture_default_str();
  command.add_option("--allow-different", arguments.allow_different,
                     "Spec keys the two jobs may differ in (repeatable), e.g. scenario.controller.mode; any other difference is refused");
}

namespace {

// Every leaf of a TOML table as dotted key -> its TOML text.
void flatten_toml(const toml::node& node, const std::string& prefix, std::map<std::string, std::string>& out) {
  if (const toml::table* table = node.as_table()) {
    for (const auto& [key, value] : *table) flatten_toml(value, prefix.empty() ? std::string(key.str()) : prefix + "." + std::string(key.str()), out);
    return;
  }
  if (const toml::array* array = node.as_array(); array != nullptr && array->is_array_of_tables()) {
    for (std::size_t k = 0; k < array->size(); ++k) flatten_toml(*array->get(k), prefix + "[" + std::to_string(k) + "]", out);
    return;
  }
  if (const auto* text = node.as_string()) {  // as written in a spec: double quotes
    out[prefix] = nlohmann::json(text->get()).dump();
    return;
  }
  std::ostringstream text;
  node.visit([&](const auto& value) { text << value; });
  out[prefix] = text.str();
}

}  // namespace

std::vector<SpecDifference> spec_differences(const std::string& spec_a, const std::string& spec_b) {
  std::map<std::string, std::string> a, b;
  try {
    flatten_toml(toml::parse(spec_a), "", a);
    flatten_toml(toml::parse(spec_b), "", b);
  } catch (const std::exception&) {
    return {};
  }
  std::vector<SpecDifference> differences;
  std::set<std::string> keys;
  for (const auto& [key, value] : a) keys.insert(key);
  for (const auto& [key, value] : b) keys.insert(key);
  for (const std::string& key : keys) {
    if (key == "job.name") continue;
    const auto in_a = a.find(key), in_b = b.find(key);
    const std::string value_a = in_a == a.end() ? "(absent)" : in_a->second;
    const std::string value_b = in_b == b.end() ? "(absent)" : in_b->second;
    if (value_a != value_b) differences.push_back({key, value_a, value_b});
  }
  return differences;
}

std::vector<reports::KpiLimit> limits_of_spec(const std::string& spec_text, const std::string& who) {
  std::vector<reports::KpiLimit> limits;
  try {
    const JobSpec spec = parse_job_spec(spec_text, "the stored spec of job " + who);
    const core::MetricsOptions& metrics = spec.base.metrics;
    for (const char* kpi : {"tension_max_n", "tension_p99_n"}) {
      limits.push_back({kpi, metrics.tension_limit_n, fmt::format("tension limit ({})", who)});
    }
    limits.push_back({"mu_min", metrics.advance_ratio_min, fmt::format("mu_min bound ({})", who)});
    limits.push_back({"mu_max", metrics.advance_ratio_max, fmt::format("mu_max bound ({})", who)});
  } catch (const std::exception&) {
    limits.clear();  // a spec this version cannot read: no limits drawn (the page still compares)
  }
  return limits;
}

reports::JobComparisonResult write_comparison_page(const std::string& database_path, std::int64_t job_a, std::int64_t job_b,
                                                   const std::string& out_html, double confidence, int plot_threads,
                                                   const std::vector<std::string>& allowed) {
  reports::JobComparisonOptions options;
  options.confidence = confidence;
  options.plot_threads = plot_threads;
  if (std::filesystem::exists(database_path)) {
    storage::ResultsReader reader(database_path);
    const std::optional<storage::JobRecord> spec_a = reader.job(job_a), spec_b = reader.job(job_b);
    if (spec_a && spec_b) {
      std::vector<std::string> refused;
      for (const SpecDifference& difference : spec_differences(spec_a->spec_text, spec_b->spec_text)) {
        const std::string line = fmt::format("{}: A {}, B {}", difference.key, difference.a, difference.b);
        options.spec_differences.push_back(line);
        const bool allowed_key = std::any_of(allowed.begin(), allowed.end(), [&](const std::string& key) {
          return difference.key == key || difference.key.rfind(key + ".", 0) == 0 || difference.key.rfind(key + "[", 0) == 0;
        });
        if (!allowed_key) refused.push_back(difference.key);
      }
      if (!refused.empty()) {
        std::string list, options_text;
        for (const std::string& line : options.spec_differences) list += "\n  " + line;
        for (const std::string& key : refused) options_text += " --allow-different " + key;
        throw std::invalid_argument(fmt::format(
            "jobs {} and {} differ in {} key{} of their specs:{}\na comparison says what differs: name each key the jobs may "
            "differ in ({} to compare them as they are)",
            job_a, job_b, options.spec_differences.size(), options.spec_differences.size() == 1 ? "" : "s", list,
            options_text.substr(1)));
      }
    }
    std::vector<std::pair<std::int64_t, std::string>> sides = {{job_a, "A"}, {job_b, "B"}};
    std::vector<std::vector<reports::KpiLimit>> found;
    for (const auto& [id, who] : sides) {
      const std::optional<storage::JobRecord> job = reader.job(id);
      found.push_back(job ? limits_of_spec(job->spec_text, who) : std::vector<reports::KpiLimit>{});
    }
    // One line per limit when both jobs have the same one.
    for (const reports::KpiLimit& limit : found[0]) {
      bool same = false;
      for (const reports::KpiLimit& other : found[1]) same = same || (other.kpi == limit.kpi && other.value == limit.value);
      reports::KpiLimit shown = limit;
      if (same) shown.label = shown.label.substr(0, shown.label.rfind(" ("));
      options.limits.push_back(shown);
    }
    for (const reports::KpiLimit& limit : found[1]) {
      bool same = false;
      for (const reports::KpiLimit& other : found[0]) same = same || (other.kpi == limit.kpi && other.value == limit.value);
      if (!same) options.limits.push_back(limit);
    }
  }
  return reports::write_job_comparison(database_path, job_a, job_b, out_html, options);
}

int run_compare(const CompareArguments& arguments, std::ostream& out, std::ostream& err) {
  storage::OutputPlan plan;  // checked before any work (storage/output_files.h)
  plan.database("--db", arguments.database_path);
  plan.page("--out", arguments.out_html, storage::OutputPlan::Folder::kCreate);  // as it always did
  plan.check();
  try {
    const reports::JobComparisonResult result = write_comparison_page(arguments.database_path, arguments.job_a, arguments.job_b,
                                                                      arguments.out_html, arguments.confidence, 0,
                                                                      arguments.allow_different);
    if (const auto& different = result.spec_differences; !different.empty()) {
      out << "the specs differ in (allowed):\n";
      for (const std::string& line : different) out << "  " << line << "\n";
    }
    out << result.headline << "\n";
    for (const reports::KpiComparison& kpi : result.kpis) {
      out << fmt::format("  {:<44} n {:>4}  B - A {:>11.5g} [{:.5g}, {:.5g}] {}  {}\n", kpi.kpi, kpi.n, kpi.mean_difference, kpi.ci_lower,
                         kpi.ci_upper, kpi.unit, kpi.judgement);
    }
    for (const std::string& warning : result.files.warnings) err << "autogyro compare: warning: " << warning << "\n";
    out << "page: " << result.files.html_path << "\ntables:\n";
    for (const std::string& path : result.files.csv_paths) out << "  " << path << "\n";
  } catch (const storage::StorageError& error) {
    err << "autogyro compare: cannot read the database: " << error.what() << "\n";
    return 2;
  } catch (const reports::ReportError& error) {
    err << "autogyro compare: " << error.what() << "\n";
    return 2;
  }
  return 0;
}

}  // namespace autogyro::jobs
