// The service subcommands: the job queue in a results file (SQLite, storage/results_store.h).
//
//   autogyro submit SPEC.toml [--db FILE]                 store a job and its run designs, print its id
//   autogyro worker [--db FILE] [--threads N] [--once] [--job ID] [--mpi]
//                                                         claim and execute pending runs (batch/worker.h)
//   autogyro status [JOB] [--db FILE] [--json] [--watch [SECONDS]]
//                                                         per job: run counts, start and finish times,
//                                                         throughput, ETA, failure reasons, the running
//                                                         runs' leases and whether their workers live
//                                                         (jobs/job_status.h)
//   autogyro cancel JOB [--db FILE]                       pending runs -> cancelled
//   autogyro resume JOB [--db FILE]                       cancelled and failed runs -> pending
//   autogyro run SPEC.toml [--db FILE] [--threads N]      submit + worker --job ID --once + summary
//   (autogyro export: jobs/export_command.h)
//
// The default database is ./autogyro.db. Only submit and run create a database; the others
// refuse a path where no file exists.
//
// Exit codes: 0 success (for run and worker: the work was done, even if some runs failed: the
// failed count is printed); 2 bad input: a spec that does not parse, an unknown job, a database
// that is missing, read-only, locked, corrupt or not an autogyro file (the message names which),
// an unwritable CSV path. Bad input changes nothing already stored: a spec is validated before
// the database is opened, a store operation is one transaction, and the CSV is written to a
// temporary file renamed into place. `run` interrupted by Ctrl-C exits 130 (runs in flight are
// stored; `autogyro worker --job ID` continues), and so does `status --watch` (which exits 0 once
// every job shown is finished). A worker's Ctrl-C is its normal stop: the runs in flight are
// stored, the claimed ones released, and it exits 0 (1 with failed runs).
// `worker --once` (and `run`) finish their scope: runs leased by other workers are waited for until
// their results arrive or their leases expire (at once for a dead worker of this host) and are
// then run here, so they do not exit with runs left 'running'.
//
// The run functions throw std::invalid_argument / SpecError / StorageError for bad input; the CLI
// (jobs/cli.cc) prints "autogyro <command>: <message>" and exits 2.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>

#include "jobs/job_spec.h"

namespace CLI {
class App;
}

namespace autogyro::jobs {

inline constexpr const char* kDefaultDatabase = "autogyro.db";

struct SubmitArguments {
  std::string spec_path;
  std::string database_path = kDefaultDatabase;
};

struct WorkerArguments {
  std::string database_path = kDefaultDatabase;
  int threads = 0;             // 0: every core (1 per rank with --mpi)
  bool once = false;
  std::int64_t job = 0;        // 0: every active job
  bool mpi = false;
  double lease_seconds = 60;   // hidden option, for tests of lease expiry
  bool accept_failures = false;  // exit 0 although runs it executed failed
};

struct StatusArguments {
  std::int64_t job = 0;        // 0: every job
  std::string database_path = kDefaultDatabase;
  bool json = false;
  bool watch = false;          // --watch [SECONDS]: redraw until every job is finished or Ctrl-C
  double watch_seconds = 2;    // refresh period [s]
  std::string watch_text;      // the option's text as given ("" for the default)
  bool redraw = false;         // set by the CLI: stdout is a terminal and CI is not set (clear and redraw)
};

struct JobArguments {          // cancel, resume
  std::int64_t job = 0;
  std::string database_path = kDefaultDatabase;
};

struct RunArguments {
  std::string spec_path;
  std::string database_path = kDefaultDatabase;
  int threads = 0;
  double lease_seconds = 60;   // hidden
  bool accept_failures = false;  // exit 0 although runs of the job failed
};

void add_submit_options(CLI::App& command, SubmitArguments& arguments);
void add_worker_options(CLI::App& command, WorkerArguments& arguments);
void add_status_options(CLI::App& command, StatusArguments& arguments);
void add_cancel_options(CLI::App& command, JobArguments& arguments);
void add_resume_options(CLI::App& command, JobArguments& arguments);
void add_run_options(CLI::App& command, RunArguments& arguments);

// Each returns the exit code and writes results to `out`, progress and notes to `err`.
int run_submit(const SubmitArguments& arguments, std::ostream& out, std::ostream& err);
int run_worker_command(const WorkerArguments& arguments, std::ostream& out, std::ostream& err);
int run_status(const StatusArguments& arguments, std::ostream& out, std::ostream& err);
int run_cancel(const JobArguments& arguments, std::ostream& out, std::ostream& err);
int run_resume(const JobArguments& arguments, std::ostream& out, std::ostream& err);
int run_run(const RunArguments& arguments, std::ostream& out, std::ostream& err);

// Parses and validates the spec file, then creates the job with its run designs and provenance
// (program version, git commit, library versions, host). Returns the job id.
// @throws SpecError for the spec, storage::StorageError for the database (nothing written).
std::int64_t submit_job_file(const std::string& spec_path, const std::string& database_path);
// The same for a parsed spec (the service's POST /api/jobs): `origin` is recorded in the job's
// provenance as its spec_file (e.g. "submitted over HTTP").
std::int64_t submit_job_spec(const JobSpec& spec, const std::string& origin, const std::string& database_path);

}  // namespace autogyro::jobs
