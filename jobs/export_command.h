// autogyro export: a stored job's results out of the database.
//
//   autogyro export JOB --csv FILE [--db FILE]            one CSV row per run
//
// Exit codes: 0 success; 2 bad input (an unknown job, a database that is missing or not an
// autogyro file, an unwritable output path). The output is written to a temporary file renamed
// into place (jobs/output_files.h), so a failed export leaves no partial file.
//
// run_export throws std::invalid_argument / storage::StorageError for bad input; the CLI
// (jobs/cli.cc) prints "autogyro export: <message>" and exits 2.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>

#include "jobs/service_commands.h"

namespace CLI {
class App;
}

namespace autogyro::jobs {

struct ExportArguments {
  std::int64_t job = 0;
  std::string csv_path;
  std::string database_path = kDefaultDatabase;
};

void add_export_options(CLI::App& command, ExportArguments& arguments);

// Returns the exit code; writes a one-line summary to `out`.
int run_export(const ExportArguments& arguments, std::ostream& out, std::ostream& err);

}  // namespace autogyro::jobs
