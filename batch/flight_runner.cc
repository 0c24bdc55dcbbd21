#include "batch/flight_runner.h"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>

namespace autogyro::batch {

FlightOutcome simulate_flight(const core::ClosedLoopScenario& scenario, core::ModelCache& cache) {
  const core::ClosedLoopRun run = core::run_closed_loop(scenario, cache);
  FlightOutcome flight;
  flight.completed = run.simulation.status == core::RunStatus::kCompleted;
  flight.metrics = run.metrics.values;
  flight.failed = run.metrics.failed() || !flight.completed;
  for (const std::string& reason : run.metrics.failure_reasons) {
    flight.failure_reason += (flight.failure_reason.empty() ? "" : "; ") + reason;
  }
  if (!flight.completed && flight.failure_reason.empty()) flight.failure_reason = run.simulation.reason;
  flight.wall_time_s = run.simulation.wall_time_s;
  return flight;
}

FlightSimulator caching_flight_simulator() {
  auto cache = std::make_shared<core::ModelCache>();
  return [cache](const core::ClosedLoopScenario& scenario) { return simulate_flight(scenario, *cache); };
}

FlightOutcome fly_one(const FlightSimulator& simulator, const core::ClosedLoopScenario& scenario) {
  const auto began = std::chrono::steady_clock::now();
  FlightOutcome flight;
  try {
    flight = simulator(scenario);
  } catch (const std::exception& error) {
    flight = FlightOutcome{};
    flight.failed = true;
    flight.failure_reason = std::string("the simulation threw: ") + error.what();
  } catch (...) {
    flight = FlightOutcome{};
    flight.failed = true;
    flight.failure_reason = "the simulation threw an unknown exception";
  }
  if (flight.wall_time_s <= 0) flight.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - began).count();
  return flight;
}

OpenMpFlightRunner::OpenMpFlightRunner(int threads, FlightSimulator simulator) : simulator_(std::move(simulator)) {
  if (threads < 0) throw std::invalid_argument("threads must be >= 0, got " + std::to_string(threads));
  if (!simulator_) simulator_ = caching_flight_simulator();
  threads_ = threads > 0 ? threads : std::max(1, omp_get_max_threads());
}

bool OpenMpFlightRunner::fly(const FlightBatch& batch, std::vector<FlightOutcome>& flights, const std::atomic<bool>* cancel) {
  if (batch.slots.empty()) return true;
  const int count = static_cast<int>(batch.slots.size());
  const int threads = std::min(threads_, count);
  std::vector<char> skipped(batch.slots.size(), 0);
  const std::vector<core::ClosedLoopScenario>& scenarios = *batch.scenarios;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (int k = 0; k < count; ++k) {
    const std::size_t slot = batch.slots[static_cast<std::size_t>(k)];
    if (cancel != nullptr && cancel->load()) {
      skipped[static_cast<std::size_t>(k)] = 1;
      continue;
    }
    flights[slot] = fly_one(simulator_, scenarios[slot]);
  }
  return std::none_of(skipped.begin(), skipped.end(), [](char skip) { return skip != 0; });
}

}  // namespace autogyro::batch
