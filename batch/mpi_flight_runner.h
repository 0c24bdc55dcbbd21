// `autogyro tune CAMPAIGN.toml --mpi` under `mpirun -np N`: the flights of each campaign evaluation
// spread over MPI ranks.
//
//   rank 0        runs the campaign (NLopt, the results store: the only process that opens the
//                 database). Its MpiFlightRunner farms each evaluation's flights dynamically: to
//                 its own `threads` local threads and to every other rank as the rank asks for
//                 work; it collects the FlightOutcomes into the evaluation's seed slots, and the
//                 campaign reduces them in seed order, so the result is bit-identical to a run
//                 without MPI (and independent of N and of the thread counts).
//   ranks 1..N-1  parse the same spec, then loop: report (the outcomes of the last flights and how
//                 many they take next, `threads`), receive flights - (point, seed) pairs, the
//                 point's doubles bit for bit, batch/wire_format.h - build each scenario with
//                 the PointScenarioFactory (jobs: the spec's scenario_for_point()) exactly as
//                 rank 0 would, fly them on `threads` OpenMP
//                 threads, report again; until rank 0 tells them to stop. Between evaluations a
//                 rank waits (Iprobe and 1 ms sleeps, not a busy receive).
//
// MPI is initialised with MPI_THREAD_FUNNELED only when --mpi is given (batch/mpi_session.h): only
// each rank's main thread calls MPI (rank 0's local flight threads and the OpenMP threads never do).
//
// Failures: a flight that throws or fails on any rank is a recorded failed flight (fly_one()). A
// malformed message or an exception on a computing rank, or an error on rank 0 after the work has
// started (a storage error), calls MPI_Abort: mpirun then ends every rank; the evaluations stored
// so far are kept and the same command resumes. An error before any work (the database cannot be
// opened) ends every rank cleanly and rank 0 rethrows it (exit 2).
//
// Ending: when the campaign ends (finished or interrupted) rank 0 answers every rank's next report
// with stop; every rank calls MPI_Finalize. SIGINT/SIGTERM: rank 0 stops the campaign after the
// flights in flight (as without MPI: nothing of the unfinished evaluation is stored); computing
// ranks ignore the first signal and finish their flights so rank 0 can collect them. A Ctrl-C on
// the terminal goes to mpirun, which forwards SIGTERM to every rank (and kills them after a few
// seconds): rank 0 then ends the campaign as interrupted as soon as the flights in flight return.
#pragma once

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <vector>

#include "batch/flight_runner.h"
#include "core/closed_loop.h"

namespace autogyro::batch {

// The scenario of the flight of `point` (natural units) with `seed`, built on every rank exactly
// as rank 0 builds it (jobs: scenario_for_point() of the parsed campaign spec). May throw for an
// invalid point. Called concurrently from the OpenMP threads: must be thread-safe.
using PointScenarioFactory = std::function<core::ClosedLoopScenario(const std::vector<double>& point, std::uint64_t seed)>;

// Rank 0's runner. Construct after MPI_Init on rank 0 of MPI_COMM_WORLD.
class MpiFlightRunner : public FlightBatchRunner {
 public:
  // local_threads: flights rank 0 flies at once itself (0: none; it only coordinates).
  MpiFlightRunner(int local_threads, FlightSimulator simulator);
  ~MpiFlightRunner() override;
  bool fly(const FlightBatch& batch, std::vector<FlightOutcome>& flights, const std::atomic<bool>* cancel) override;
  // Answers every rank's next report with stop (waiting for flights still in flight). Once.
  void stop_ranks();

  std::int64_t flights_sent() const { return flights_sent_; }  // to ranks 1..N-1

 private:
  struct State;
  std::unique_ptr<State> state_;
  std::int64_t flights_sent_ = 0;
};

// The computing ranks' loop (ranks 1..N-1) until rank 0 says stop. threads 0: omp_get_max_threads().
void serve_campaign_flights(const PointScenarioFactory& scenario_for_point, int threads, const FlightSimulator& simulator);

// Initialises MPI, runs `startup` then `campaign(runner)` on rank 0 and serve_campaign_flights() on
// the other ranks, stops every rank and finalises MPI. Returns campaign()'s exit code on rank 0, 0
// on the others. A single rank runs campaign() with an OpenMpFlightRunner. `startup` errors end
// every rank cleanly and are rethrown on rank 0 (other ranks throw a runtime_error saying so);
// later errors on rank 0 call MPI_Abort.
int run_mpi_campaign(const PointScenarioFactory& scenario_for_point, int threads, const std::function<void()>& startup,
                     const std::function<int(FlightBatchRunner&)>& campaign, std::ostream& err);

}  // namespace autogyro::batch
