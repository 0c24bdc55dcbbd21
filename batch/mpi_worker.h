// `autogyro worker --mpi` under `mpirun -np N`: the worker service spread over MPI ranks.
//
//   rank 0        the only process that opens the results file (ONE read-write connection, its
//                 main thread). It does not compute (with N = 1 it works alone, as run_worker
//                 without --mpi). It claims runs when a rank asks for work, sends them, receives
//                 the results, stores them in batched transactions, and renews the leases of all
//                 runs in flight on every rank (heartbeat). Claims carry rank 0's worker id.
//   ranks 1..N-1  compute: ask for `threads` runs, execute them with the batch executor on
//                 `threads` OpenMP threads, send each result as it finishes, ask again. They keep
//                 each job's prepared spec (the text is sent with the first run of a job a rank
//                 sees and prepared there with the JobPreparer every rank was given).
//
// Start N = compute ranks + 1 (rank 0 mostly sleeps: it polls with MPI_Iprobe and a 1 ms sleep
// instead of a busy-waiting receive), e.g. on a 2-core machine `mpirun --oversubscribe -np 3`.
// Messages are batch/wire_format.h (bit-exact doubles); ranks must share the byte order (they do
// on any x86-64 or ARM64 cluster).
//
// MPI is initialised with MPI_Init_thread(MPI_THREAD_FUNNELED) (batch/mpi_session.h): only each
// rank's main thread calls MPI (the executor's OpenMP threads never do). The binary calls MPI_Init
// only for --mpi.
//
// Ending: --once: a rank asking for work when nothing is pending is told to stop; rank 0 ends
// when every rank has stopped (every result received and stored). Without --once idle ranks wait
// and rank 0 polls the file every poll period. SIGINT/SIGTERM delivered to rank 0 (kill -INT):
// rank 0 stops claiming, tells each rank to stop once its runs in flight have been received and
// stored, releases anything left, and every rank calls MPI_Finalize and exits 0. Computing ranks
// ignore the first SIGINT/SIGTERM (rank 0 decides when they stop). Note that a Ctrl-C on the
// terminal goes to mpirun, which itself terminates every rank (SIGTERM, then SIGKILL after a few
// seconds): runs in flight are then lost and requeued after their lease, as after any crash.
//
// Errors: an input error found by rank 0 before any work (database missing, read-only, corrupt, no such --job)
// ends every rank cleanly and rank 0 rethrows it (exit 2). A failure after work has started (a
// storage error, a malformed message) calls MPI_Abort: mpirun then ends every rank.
#pragma once

#include <iosfwd>

#include "batch/worker.h"

namespace autogyro::batch {

// Called by run_worker() when options.mpi is set. Initialises and finalises MPI.
// The summary is rank 0's (its counts cover every rank); other ranks return theirs.
WorkerSummary run_mpi_worker(const WorkerOptions& options, const JobPreparer& prepare, std::ostream& out, std::ostream& err);

}  // namespace autogyro::batch
