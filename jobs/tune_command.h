// `autogyro tune CAMPAIGN.toml [--db FILE] [--threads N] [--mpi]`: runs (or resumes) a gain-tuning
// campaign (jobs/tune_campaign.h) and prints the best gains, the objective and constraint values
// in sample and out of sample with 95 % confidence intervals, and the same for the seed paper's
// gains on the same seeds. The same spec text on the same database resumes the campaign without
// recomputing stored evaluations; Ctrl-C (SIGINT) or SIGTERM stops it after the flights in flight.
// With --mpi (under `mpirun -np N`) rank 0 runs the campaign and owns the database, and every
// evaluation's flights are flown on all ranks; the result is bit-identical to a run without MPI.
//
// Exit codes: 0 the campaign finished with a feasible best point; 1 it finished without one (an
// infeasible constraint set, reported) or was interrupted; 2 bad input (spec, options, database).
#pragma once

#include <iosfwd>
#include <string>

namespace CLI {
class App;
}

namespace autogyro::jobs {

struct TuneArguments {
  std::string campaign_path;
  std::string database_path = "autogyro.db";
  int threads = 0;  // flights of one evaluation in parallel; 0: one per core (with --mpi: per rank, rank 0 one)
  bool mpi = false; // --mpi: under mpirun, spread each evaluation's flights over the ranks (batch/mpi_flight_runner.h)
};

void add_tune_options(CLI::App& command, TuneArguments& arguments);

int run_tune(const TuneArguments& arguments, std::ostream& out, std::ostream& err);

}  // namespace autogyro::jobs
