// Regression suite files (TOML) for `autogyro regress`: which cases to run and how closely each
// quantity must match its baseline. The format (docs/regression.md):
//
//   [suite]       name = "nightly", baseline_dir = "baselines" (optional, relative to the suite
//                 file), confidence = 0.99 (level of the statistical intervals, in (0.5, 1))
//   [tolerances]  the suite's defaults (every key optional):
//                 rel = 1e-9, abs = 0        a result passes when |cur - base| <= abs + rel |base|
//                 steps_rel = 0.02, rhs_rel = 0.02   allowed relative INCREASE of integrator steps
//                                                    and right-hand-side evaluations (less is fine)
//                 wall_rel = 1.0, wall_abs_s = 1.0   allowed increase of compute time: at most
//                                                    wall_abs_s + (1 + wall_rel) x baseline (CI is noisy)
//   [tolerances.metrics]   "name" or "glob*" = { rel = ..., abs = ... }: per-quantity overrides
//   [[case]]      name (unique), kind = "scenario" | "job" | "equilibrium", and
//                 scenario, job: file = "..." (relative to the suite file; a scenario file as
//                   `autogyro simulate` reads it, or a job spec as `autogyro submit` reads it),
//                   duration_s (optional override of the flight's duration), and for a job
//                   runs (optional override of its run count)
//                 equilibrium: winds_m_s = [8, 10, 12], beta_deg = [4, 6, ...] (trim points)
//                 [case.tolerances] and [case.tolerances.metrics]: as above, for this case
//
// A quantity's tolerance: the case's exact-name override, else the case's most specific glob
// (longest pattern), else the suite's exact override, else its most specific glob, else the
// case's defaults, which start from the suite's.
//
// Errors: SpecError naming the file, the key path, the value and what is allowed (unknown keys,
// wrong types, values out of range, duplicate case names, missing or unreadable case files).
//
// Thread safety: a Suite is an immutable value after parsing; functions are pure.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "jobs/toml_reader.h"

namespace autogyro::jobs {

struct QuantityTolerance {
  double rel = 1e-9;
  double abs = 0.0;
  // The allowed |difference| for a baseline value.
  double allowed(double baseline) const;
};

struct Tolerances {
  QuantityTolerance results;                          // defaults for results
  std::map<std::string, QuantityTolerance> metrics;   // pattern (exact or fnmatch glob) -> override
  double steps_rel = 0.02;
  double rhs_rel = 0.02;
  double wall_rel = 1.0;
  double wall_abs_s = 1.0;
};

enum class CaseKind { kScenario, kJob, kEquilibrium };
const char* to_string(CaseKind kind);

struct SuiteCase {
  std::string name;
  CaseKind kind = CaseKind::kScenario;
  std::string file;          // as written
  std::string path;          // resolved against the suite file's directory ("" for equilibrium)
  double duration_s = 0;     // 0: the file's own
  std::int64_t runs = 0;     // job: 0: the spec's own run count
  std::vector<double> winds_m_s;   // equilibrium
  std::vector<double> betas_deg;   // equilibrium
  Tolerances tolerances;     // suite defaults with the case's overrides applied
  std::map<std::string, QuantityTolerance> suite_metrics;  // the suite's overrides (looked up after the case's)
};

struct Suite {
  std::string name;
  std::string source;        // the suite file's path
  std::string text;          // its text
  std::string hash;          // SHA-256 of the text and every case file's text
  std::string baseline_dir;  // resolved ("" when not set)
  double confidence = 0.99;
  std::vector<SuiteCase> cases;
};

// @throws SpecError as described above.
Suite parse_suite(const std::string& text, const std::string& source);
Suite load_suite_file(const std::string& path);

// The tolerance of one result quantity of a case (see the lookup order above).
QuantityTolerance tolerance_for(const SuiteCase& suite_case, const std::string& quantity);

}  // namespace autogyro::jobs
