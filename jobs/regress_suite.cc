#include "jobs/regress_suite.h"

#include <fmt/format.h>
#include <fnmatch.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "jobs/job_spec.h"
#include "jobs/scenario_file.h"
#include "storage/digest.h"

namespace autogyro::jobs {
namespace {

namespace fs = std::filesystem;

constexpr double kLargeTolerance = 1e12;

QuantityTolerance read_quantity_tolerance(TableReader& reader, const QuantityTolerance& defaults) {
  QuantityTolerance tolerance;
  tolerance.rel = reader.real("rel", defaults.rel, 0.0, kLargeTolerance);
  tolerance.abs = reader.real("abs", defaults.abs, 0.0, kLargeTolerance);
  return tolerance;
}

// [tolerances] (with its [tolerances.metrics]) over `defaults`.
Tolerances read_tolerances(TableReader& reader, const Tolerances& defaults) {
  Tolerances tolerances = defaults;
  tolerances.metrics.clear();
  tolerances.results = read_quantity_tolerance(reader, defaults.results);
  tolerances.steps_rel = reader.real("steps_rel", defaults.steps_rel, 0.0, kLargeTolerance);
  tolerances.rhs_rel = reader.real("rhs_rel", defaults.rhs_rel, 0.0, kLargeTolerance);
  tolerances.wall_rel = reader.real("wall_rel", defaults.wall_rel, 0.0, kLargeTolerance);
  tolerances.wall_abs_s = reader.real("wall_abs_s", defaults.wall_abs_s, 0.0, kLargeTolerance);
  if (auto metrics = reader.table("metrics")) {
    for (const std::string& pattern : metrics->keys()) {
      const toml::node* node = metrics->node(pattern);
      const toml::table* table = node->as_table();
      if (table == nullptr || pattern.empty()) {
        metrics->refuse(pattern, describe(*node), "a table { rel = ..., abs = ... } under a metric name or glob");
      }
      TableReader entry(*table, metrics->key_path(pattern), reader.source());
      // An override starts from the results defaults for keys it does not give.
      tolerances.metrics[pattern] = read_quantity_tolerance(entry, tolerances.results);
      entry.finish();
    }
    metrics->finish();
  }
  reader.finish();
  return tolerances;
}

std::string read_text_file(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SpecError(fmt::format("{}: cannot read '{}'", what, path));
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// The tolerance of `quantity` in `overrides`: exact name, else the longest matching glob.
const QuantityTolerance* lookup(const std::map<std::string, QuantityTolerance>& overrides, const std::string& quantity) {
  if (auto exact = overrides.find(quantity); exact != overrides.end()) return &exact->second;
  const QuantityTolerance* best = nullptr;
  std::size_t best_length = 0;
  for (const auto& [pattern, tolerance] : overrides) {
    if (fnmatch(pattern.c_str(), quantity.c_str(), 0) == 0 && pattern.size() > best_length) {
      best = &tolerance;
      best_length = pattern.size();
    }
  }
  return best;
}

}  // namespace

double QuantityTolerance::allowed(double baseline) const {
  return abs + rel * (std::isfinite(baseline) ? std::fabs(baseline) : 0.0);
}

const char* to_string(CaseKind kind) {
  switch (kind) {
    case CaseKind::kScenario: return "scenario";
    case CaseKind::kJob: return "job";
    case CaseKind::kEquilibrium: return "equilibrium";
  }
  return "?";
}

Suite parse_suite(const std::string& text, const std::string& source) {
  Suite suite;
  suite.source = source;
  suite.text = text;
  const fs::path directory = fs::path(source).parent_path();
  const toml::table root_table = parse_toml(text, source);
  TableReader root(root_table, "", source);

  auto header = root.table("suite");
  if (!header) throw SpecError(source + ": [suite] is missing: expected a table with at least name = \"...\"");
  const std::optional<std::string> name = header->optional_text("name");
  if (!name || name->empty()) header->refuse("name", name ? "\"\"" : "(missing)", "a non-empty suite name");
  suite.name = *name;
  if (const std::optional<std::string> dir = header->optional_text("baseline_dir")) {
    if (dir->empty()) header->refuse("baseline_dir", "\"\"", "a directory relative to the suite file");
    suite.baseline_dir = (directory / *dir).lexically_normal().string();
  }
  suite.confidence = header->real("confidence", 0.99, 0.5, 1.0, true);
  if (suite.confidence >= 1.0) header->refuse("confidence", fmt::format("{}", suite.confidence), "a level in (0.5, 1)");
  header->finish();

  Tolerances defaults;
  if (auto tolerances = root.table("tolerances")) defaults = read_tolerances(*tolerances, Tolerances{});
  const std::map<std::string, QuantityTolerance> suite_metrics = defaults.metrics;

  std::string hashed = text;
  const toml::node* cases = root.node("case");
  if (cases == nullptr) throw SpecError(source + ": no [[case]] tables: a suite needs at least one case");
  const toml::array* entries = cases->as_array();
  if (entries == nullptr || !entries->is_array_of_tables() || entries->empty()) {
    root.refuse("case", describe(*cases), "[[case]] tables");
  }
  std::set<std::string> names;
  for (std::size_t k = 0; k < entries->size(); ++k) {
    TableReader reader(*entries->get(k)->as_table(), fmt::format("case[{}]", k), source);
    SuiteCase suite_case;
    const std::optional<std::string> case_name = reader.optional_text("name");
    if (!case_name || case_name->empty()) reader.refuse("name", case_name ? "\"\"" : "(missing)", "a non-empty case name");
    suite_case.name = *case_name;
    if (!names.insert(suite_case.name).second) reader.refuse("name", "\"" + suite_case.name + "\"", "a name no other case has");
    if (!reader.has("kind")) reader.refuse("kind", "(missing)", "one of \"scenario\", \"job\", \"equilibrium\"");
    const std::string kind = reader.choice("kind", "scenario", {"scenario", "job", "equilibrium"});
    suite_case.kind = kind == "job" ? CaseKind::kJob : kind == "equilibrium" ? CaseKind::kEquilibrium : CaseKind::kScenario;
    if (suite_case.kind == CaseKind::kEquilibrium) {
      suite_case.winds_m_s = reader.reals("winds_m_s", 0.0, 60.0);
      suite_case.betas_deg = reader.reals("beta_deg", 0.0, 60.0);
      if (suite_case.winds_m_s.empty()) reader.refuse("winds_m_s", "(missing)", "a list of wind speeds in (0, 60] m/s");
      if (suite_case.betas_deg.empty()) reader.refuse("beta_deg", "(missing)", "a list of pitch angles in (0, 60) deg");
      for (double wind : suite_case.winds_m_s) {
        if (!(wind > 0)) reader.refuse("winds_m_s", fmt::format("{}", wind), "wind speeds in (0, 60] m/s");
      }
      for (double beta : suite_case.betas_deg) {
        if (!(beta > 0 && beta < 60)) reader.refuse("beta_deg", fmt::format("{}", beta), "pitch angles in (0, 60) deg");
      }
    } else {
      const std::optional<std::string> file = reader.optional_text("file");
      if (!file || file->empty()) {
        reader.refuse("file", file ? "\"\"" : "(missing)",
                      std::string("the ") + (suite_case.kind == CaseKind::kJob ? "job spec" : "scenario file") +
                          " to run, relative to the suite file");
      }
      suite_case.file = *file;
      suite_case.path = (directory / *file).lexically_normal().string();
      if (!fs::is_regular_file(suite_case.path)) {
        reader.refuse("file", "\"" + *file + "\"", fmt::format("an existing file ('{}' does not exist)", suite_case.path));
      }
      suite_case.duration_s = reader.real("duration_s", 0.0, 0.0, kMaximumDurationS, true);
      if (suite_case.kind == CaseKind::kJob) suite_case.runs = reader.integer("runs", 0, 1, kMaximumRunsPerJob);
      const std::string case_text = read_text_file(suite_case.path, reader.key_path("file"));
      hashed += "\n--- " + suite_case.name + "\n" + case_text;
      // Refuse a case file that does not parse now, before anything runs.
      if (suite_case.kind == CaseKind::kJob) {
        parse_job_spec(case_text, suite_case.path);
      } else {
        load_scenario_file(suite_case.path);
      }
    }
    if (auto tolerances = reader.table("tolerances")) {
      suite_case.tolerances = read_tolerances(*tolerances, defaults);
    } else {
      suite_case.tolerances = defaults;
      suite_case.tolerances.metrics.clear();
    }
    suite_case.suite_metrics = suite_metrics;
    reader.finish();
    suite.cases.push_back(std::move(suite_case));
  }
  root.finish();
  suite.hash = storage::sha256_hex(hashed);
  return suite;
}

Suite load_suite_file(const std::string& path) {
  return parse_suite(read_text_file(path, "suite file"), path);
}

QuantityTolerance tolerance_for(const SuiteCase& suite_case, const std::string& quantity) {
  if (const QuantityTolerance* own = lookup(suite_case.tolerances.metrics, quantity)) return *own;
  if (const QuantityTolerance* shared = lookup(suite_case.suite_metrics, quantity)) return *shared;
  return suite_case.tolerances.results;
}

}  // namespace autogyro::jobs
