// Flight batch runners: how a campaign (jobs/tune_campaign.h) flies the flights of one evaluation.
// An evaluation is a point (the gains) flown on a seed set; a flight is the point and one seed,
// identified by its slot (position in the seed set). A runner flies the slots it is given, in any
// order and on any threads or processes, and writes each flight's outcome to its slot; the
// campaign then reduces the slots in seed order, so the result does not depend on the runner.
//
//   OpenMpFlightRunner   this process: an OpenMP loop over the slots (schedule(dynamic)).
//   MpiFlightRunner      MPI ranks (batch/mpi_flight_runner.h).
//
// A flight that throws is a failed flight (fly_one()); no exception leaves a runner's threads. A
// cancel (the campaign's cancel flag) stops starting flights; the flights in flight finish and
// fly() returns false (the campaign then stores nothing of the evaluation).
//
// Thread safety: fly() is called from the campaign's thread only; the simulator it calls from
// several threads must be thread-safe (run_closed_loop is).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/closed_loop.h"
#include "core/model_cache.h"

namespace autogyro::batch {

// One flight as the campaign sees it.
struct FlightOutcome {
  bool completed = false;         // the flight ran to its end (simulation status 'completed')
  bool failed = false;            // not completed, or the run's metrics flag a failure
  std::string failure_reason;
  std::map<std::string, double> metrics;
  double wall_time_s = 0.0;
};

// Flies one scenario. Must be thread-safe; may throw (the campaign records the failure).
using FlightSimulator = std::function<FlightOutcome(const core::ClosedLoopScenario&)>;

// One flight with core::run_closed_loop and the model cache `cache`.
FlightOutcome simulate_flight(const core::ClosedLoopScenario& scenario, core::ModelCache& cache);

// The runners' default simulator: simulate_flight() with a model cache of its own, shared by the
// threads that call it and by its copies, alive while any copy is (a campaign's runner keeps its
// load tables, maxima and tracking maps for the whole campaign).
FlightSimulator caching_flight_simulator();

// The flights of one evaluation still to be flown.
struct FlightBatch {
  const std::vector<double>* point = nullptr;                          // natural units
  const std::vector<std::uint64_t>* seeds = nullptr;                   // the evaluation's seed set
  const std::vector<core::ClosedLoopScenario>* scenarios = nullptr;    // the scenario of (point, seeds[i])
  std::vector<std::size_t> slots;                                      // which of them to fly
};

class FlightBatchRunner {
 public:
  virtual ~FlightBatchRunner() = default;
  // Flies every slot of `batch` into flights[slot] (flights has one element per seed). Returns
  // false when `cancel` stopped it before every slot was flown.
  virtual bool fly(const FlightBatch& batch, std::vector<FlightOutcome>& flights, const std::atomic<bool>* cancel) = 0;
};

// One flight with the simulator: an exception becomes a failed flight whose reason says so; the
// wall time is measured when the simulator does not report it.
FlightOutcome fly_one(const FlightSimulator& simulator, const core::ClosedLoopScenario& scenario);

class OpenMpFlightRunner : public FlightBatchRunner {
 public:
  // threads 0: omp_get_max_threads(). An empty simulator: caching_flight_simulator().
  // @throws std::invalid_argument for threads < 0.
  OpenMpFlightRunner(int threads, FlightSimulator simulator);
  bool fly(const FlightBatch& batch, std::vector<FlightOutcome>& flights, const std::atomic<bool>* cancel) override;

 private:
  int threads_ = 1;
  FlightSimulator simulator_;
};

}  // namespace autogyro::batch
