// `autogyro regress SUITE.toml --baseline NAME [--db FILE] [--update-baseline] [--out report.html]
//  [--threads N] [--set PARAM=VALUE ...]`: the nightly regression batch (docs/regression.md).
//
// Runs every case of the suite (jobs/regress_suite.h) into the results file as ordinary jobs
// (scenario cases as one-run 'simulation' jobs, job cases as 'batch' jobs, equilibrium cases as
// one-run 'regression' jobs whose metrics are the trim points), so `autogyro report`, `replay`
// and `export` work on them; compares each case with baseline NAME (jobs/regress_compare.h);
// prints one line per case and the worst offenders of DIFF and FAIL cases, then a summary; stores
// the verdicts (storage/regression_store.h) and writes the report page (reports/regression_report.h).
//
// Baselines: looked up in the database, else imported from <baseline_dir>/<NAME>.json (saying
// so); a file newer than the database's baseline of that name replaces it (saying so).
// --update-baseline runs the suite and records the result as baseline NAME (replacing an older
// one, saying so) in the database and, when the suite sets baseline_dir, in its JSON file.
//
// --set PARAM=VALUE overrides a model parameter in every case, with the syntax and validation of
// `autogyro simulate --set` (core/parameters.h); the stored job specs carry the override.
//
// Exit codes: 0 every case PASS (with --update-baseline: every case ran); 1 any DIFF or FAIL
// (with --update-baseline: a case could not run); 2 bad input: a suite file that does not parse,
// an unknown baseline without --update-baseline, a bad --set, a database that cannot be opened
// (the run functions throw SpecError / std::invalid_argument / StorageError; the CLI prints them).
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace autogyro::jobs {

struct RegressArguments {
  std::string suite_path;
  std::string baseline;
  std::string database_path = "autogyro.db";
  bool update_baseline = false;
  std::string out_html;                   // "": regress-<NAME>.html beside the database
  int threads = 0;                        // OpenMP threads (0: every core)
  std::vector<std::string> assignments;   // --set name=value
};

void add_regress_options(CLI::App& command, RegressArguments& arguments);

int run_regress(const RegressArguments& arguments, std::ostream& out, std::ostream& err);

}  // namespace autogyro::jobs
