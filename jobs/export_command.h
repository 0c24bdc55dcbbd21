// autogyro export: a stored job's results out of the database, for other tools.
//
//   autogyro export JOB --csv FILE [--db FILE]      batch/simulation job: one row per run (run_index,
//                                                   seed, status, failure_reason, parameters, metrics);
//                                                   tuning campaign: one row per evaluation (gains,
//                                                   objective, constraints and limits, validity, sample)
//   autogyro export JOB --series FILE [--run N] [--channel NAME]...
//                                                   stored series, long format: job, run, series, unit,
//                                                   time_s, value (one row per sample)
//   autogyro export JOB --json FILE                 the job, its runs (parameters, metrics, status,
//                                                   failure reason) or its evaluations, as JSON
//
// One or more of --csv, --series and --json per call. Numbers are written in their shortest form
// that reads back to the same double (reports/csv.h); a metric stored NULL (not finite) is an empty
// CSV field and JSON null. Series names are the current ones (a legacy name of an older file reads
// under its rename, storage/series_names.h). docs/results-schema.md describes the columns.
//
// Exit codes: 0 success; 2 bad input (an unknown job: the message lists the jobs the file holds; a
// request the job cannot answer, e.g. --series of a campaign or --run of a run that does not exist:
// the message says what the job has; a database that is missing or not an autogyro file; an
// unwritable output path, or one that is the database or another output). Outputs are checked
// before any is written, then written together, each to a temporary file renamed into place
// (storage/output_files.h), so a failed export leaves every earlier file whole. A campaign's
// constraints carry the limit applied to them (in sample: less the margin) and met against it.
//
// run_export throws std::invalid_argument / storage::StorageError for bad input; the CLI
// (jobs/cli.cc) prints "autogyro export: <message>" and exits 2.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "jobs/service_commands.h"

namespace CLI {
class App;
}

namespace autogyro::jobs {

struct ExportArguments {
  std::int64_t job = 0;
  std::string csv_path;     // "" : not asked for
  std::string series_path;  // ""
  std::string json_path;    // ""
  std::int64_t run = -1;    // --series: only this run (-1: every run)
  std::vector<std::string> channels;  // --series: only these channels (empty: all)
  std::string database_path = kDefaultDatabase;
};

void add_export_options(CLI::App& command, ExportArguments& arguments);

// Returns the exit code; writes one summary line per file written to `out`.
int run_export(const ExportArguments& arguments, std::ostream& out, std::ostream& err);

}  // namespace autogyro::jobs
