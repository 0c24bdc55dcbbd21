#include "batch/mpi_flight_runner.h"

#include <fmt/format.h>
#include <mpi.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <deque>
#include <exception>
#include <mutex>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <thread>

#include "batch/mpi_session.h"
#include "batch/wire_format.h"
#include "batch/worker_support.h"

namespace autogyro::batch {
namespace {

using mpi::kFlightReportTag;
using mpi::kFlightsTag;
using mpi::kFlightStopTag;
using mpi::kIdleSleep;
using mpi::next_message;
using mpi::receive_bytes;
using mpi::send_bytes;

int world_size() {
  int size = 1;
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  return size;
}

}  // namespace

// ---- rank 0 --------------------------------------------------------------------------------------

struct MpiFlightRunner::State {
  int local_threads = 0;
  FlightSimulator simulator;
  int size = 1;
  std::vector<std::int64_t> idle_capacity;  // per rank: > 0 when its report is waiting for an answer
  std::vector<std::int64_t> in_flight;      // per rank: flights sent and not reported yet
  std::vector<char> stopped;
  std::uint64_t batch = 0;
  bool ranks_stopped = false;
};

MpiFlightRunner::MpiFlightRunner(int local_threads, FlightSimulator simulator) : state_(std::make_unique<State>()) {
  if (local_threads < 0) throw std::invalid_argument("threads must be >= 0, got " + std::to_string(local_threads));
  state_->local_threads = local_threads;
  state_->simulator = simulator ? std::move(simulator) : caching_flight_simulator();
  state_->size = world_size();
  state_->idle_capacity.assign(static_cast<std::size_t>(state_->size), 0);
  state_->in_flight.assign(static_cast<std::size_t>(state_->size), 0);
  state_->stopped.assign(static_cast<std::size_t>(state_->size), 0);
}

MpiFlightRunner::~MpiFlightRunner() = default;

bool MpiFlightRunner::fly(const FlightBatch& batch, std::vector<FlightOutcome>& flights, const std::atomic<bool>* cancel) {
  if (batch.slots.empty()) return true;
  State& s = *state_;
  ++s.batch;
  std::mutex mutex;  // guards queue and local_running
  std::deque<std::size_t> queue(batch.slots.begin(), batch.slots.end());
  int local_running = 0;
  std::atomic<bool> failing{false};  // an error on this thread: the local threads stop taking flights
  auto cancelled = [&] { return failing.load() || (cancel != nullptr && cancel->load()); };
  // Takes up to `count` slots to start (none once cancelled).
  auto take = [&](std::int64_t count) {
    std::vector<std::size_t> taken;
    const std::lock_guard lock(mutex);
    while (!cancelled() && !queue.empty() && static_cast<std::int64_t>(taken.size()) < count) {
      taken.push_back(queue.front());
      queue.pop_front();
    }
    return taken;
  };
  // Rank 0's own threads: no MPI, only the shared queue.
  std::vector<std::thread> local;
  const int local_threads = std::min<int>(s.local_threads, static_cast<int>(batch.slots.size()));
  for (int t = 0; t < local_threads; ++t) {
    {
      const std::lock_guard lock(mutex);
      ++local_running;
    }
    local.emplace_back([&] {
      for (;;) {
        const std::vector<std::size_t> slot = take(1);
        if (slot.empty()) break;
        flights[slot.front()] = fly_one(s.simulator, (*batch.scenarios)[slot.front()]);
      }
      const std::lock_guard lock(mutex);
      --local_running;
    });
  }
  auto send_work = [&](int rank) {
    const std::vector<std::size_t> slots = take(s.idle_capacity[static_cast<std::size_t>(rank)]);
    if (slots.empty()) return false;
    wire::FlightWork work;
    work.batch = s.batch;
    work.point = *batch.point;
    for (std::size_t slot : slots) work.flights.emplace_back(slot, (*batch.seeds)[slot]);
    send_bytes(wire::encode_flight_work(work), rank, kFlightsTag);
    s.idle_capacity[static_cast<std::size_t>(rank)] = 0;
    s.in_flight[static_cast<std::size_t>(rank)] += static_cast<std::int64_t>(slots.size());
    flights_sent_ += static_cast<std::int64_t>(slots.size());
    return true;
  };
  // The loop of the evaluation: hands the queued slots to the ranks as they report and stores
  // their outcomes, until nothing is queued (or the batch is cancelled) and nothing is in flight.
  auto collect = [&] {
    for (int rank = 1; rank < s.size; ++rank) {
      if (s.idle_capacity[static_cast<std::size_t>(rank)] > 0) send_work(rank);
    }

    auto remote_in_flight = [&] {
      std::int64_t total = 0;
      for (std::int64_t n : s.in_flight) total += n;
      return total;
    };
    for (;;) {
      bool open_work = false;
      {
        const std::lock_guard lock(mutex);
        open_work = (!queue.empty() && !cancelled()) || local_running > 0;
      }
      if (!open_work && remote_in_flight() == 0) break;
      const std::optional<MPI_Status> status = next_message(MPI_ANY_SOURCE, false);
      if (!status) {
        std::this_thread::sleep_for(kIdleSleep);
        continue;
      }
      const int rank = status->MPI_SOURCE;
      if (status->MPI_TAG != kFlightReportTag) throw std::runtime_error(fmt::format("unexpected MPI message tag {} from rank {}", status->MPI_TAG, rank));
      const wire::FlightReport report = wire::decode_flight_report(receive_bytes(*status));
      if (!report.results.empty() && report.batch != s.batch) {
        throw std::runtime_error(fmt::format("rank {} reported flights of evaluation {} during evaluation {}", rank, report.batch, s.batch));
      }
      for (const auto& [slot, outcome] : report.results) {
        if (slot >= flights.size()) throw std::runtime_error(fmt::format("rank {} reported slot {} of {}", rank, slot, flights.size()));
        flights[slot] = outcome;
      }
      s.in_flight[static_cast<std::size_t>(rank)] -= static_cast<std::int64_t>(report.results.size());
      s.idle_capacity[static_cast<std::size_t>(rank)] = std::max<std::int64_t>(1, report.capacity);
      send_work(rank);
    }
  };
  try {
    collect();
  } catch (...) {
    failing.store(true);
    for (std::thread& thread : local) thread.join();
    throw;
  }
  for (std::thread& thread : local) thread.join();
  return queue.empty();
}

void MpiFlightRunner::stop_ranks() {
  State& s = *state_;
  if (s.ranks_stopped) return;
  s.ranks_stopped = true;
  int left = 0;
  for (int rank = 1; rank < s.size; ++rank) {
    if (s.idle_capacity[static_cast<std::size_t>(rank)] > 0) {
      send_bytes(std::string(), rank, kFlightStopTag);
      s.stopped[static_cast<std::size_t>(rank)] = 1;
    } else {
      ++left;
    }
  }
  // Ranks still starting up (no first report yet) or, after an error, still flying.
  while (left > 0) {
    const MPI_Status status = *next_message(MPI_ANY_SOURCE, true);
    receive_bytes(status);
    const auto rank = static_cast<std::size_t>(status.MPI_SOURCE);
    if (s.stopped[rank] == 0) {
      send_bytes(std::string(), status.MPI_SOURCE, kFlightStopTag);
      s.stopped[rank] = 1;
      --left;
    }
  }
}

// ---- ranks 1..N-1 --------------------------------------------------------------------------------

void serve_campaign_flights(const PointScenarioFactory& scenario_for_point, int threads, const FlightSimulator& simulator) {
  if (threads < 0) throw std::invalid_argument("threads must be >= 0, got " + std::to_string(threads));
  const int team = threads > 0 ? threads : std::max(1, omp_get_max_threads());
  const FlightSimulator fly = simulator ? simulator : caching_flight_simulator();
  wire::FlightReport report;
  report.capacity = team;
  for (;;) {
    send_bytes(wire::encode_flight_report(report), 0, kFlightReportTag);
    const MPI_Status status = *next_message(0, true);
    const std::string bytes = receive_bytes(status);
    if (status.MPI_TAG == kFlightStopTag) return;
    if (status.MPI_TAG != kFlightsTag) throw std::runtime_error(fmt::format("unexpected MPI message tag {} from rank 0", status.MPI_TAG));
    const wire::FlightWork work = wire::decode_flight_work(bytes);
    report.batch = work.batch;
    report.results.assign(work.flights.size(), {});
    const int count = static_cast<int>(work.flights.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(std::min(team, std::max(count, 1)))
    for (int k = 0; k < count; ++k) {
      const auto [slot, seed] = work.flights[static_cast<std::size_t>(k)];
      FlightOutcome outcome;
      try {
        outcome = fly_one(fly, scenario_for_point(work.point, seed));
      } catch (const std::exception& error) {  // the scenario: rank 0 sends valid points only
        outcome.failed = true;
        outcome.failure_reason = std::string("invalid point: ") + error.what();
      }
      report.results[static_cast<std::size_t>(k)] = {slot, std::move(outcome)};
    }
  }
}

// ---- the program ---------------------------------------------------------------------------------

int run_mpi_campaign(const PointScenarioFactory& scenario_for_point, int threads, const std::function<void()>& startup,
                     const std::function<int(FlightBatchRunner&)>& campaign, std::ostream& err) {
  const mpi::MpiSession session("run_mpi_campaign");
  const int rank = session.rank();
  const int size = session.size();

  std::exception_ptr startup_error;
  if (rank == 0) {
    try {
      startup();
    } catch (...) {
      startup_error = std::current_exception();
    }
  }
  mpi::share_startup(startup_error, fmt::format("rank {}: stopping because rank 0 could not start the campaign", rank));

  if (rank != 0) {
    // The first SIGINT/SIGTERM is ignored: rank 0 decides when every rank stops.
    const detail::SignalGuard signals(true, fmt::format("autogyro tune --mpi: rank {} finishes its flights until rank 0 tells it to stop", rank));
    try {
      serve_campaign_flights(scenario_for_point, threads, FlightSimulator{});
    } catch (const std::exception& error) {
      err << "autogyro tune --mpi: rank " << rank << ": " << error.what() << "; aborting every rank\n" << std::flush;
      MPI_Abort(MPI_COMM_WORLD, 3);
    }
    return 0;
  }
  if (size == 1) {
    err << "autogyro tune --mpi: a single rank: flying on this process's threads (start at least 2 ranks to distribute)\n";
    OpenMpFlightRunner alone(threads, FlightSimulator{});
    return campaign(alone);
  }
  try {
    // Rank 0 flies too, on `threads` threads (default one: it also coordinates).
    MpiFlightRunner runner(threads > 0 ? threads : 1, FlightSimulator{});
    err << fmt::format("autogyro tune --mpi: {} ranks; rank 0 (the campaign and the database) is pid {}\n", size,
                       static_cast<long>(getpid()));
    const int code = campaign(runner);
    runner.stop_ranks();
    return code;
  } catch (const std::exception& error) {
    err << "autogyro tune --mpi: rank 0: " << error.what() << "; aborting every rank\n" << std::flush;
    MPI_Abort(MPI_COMM_WORLD, 3);
    throw;
  }
}

}  // namespace autogyro::batch
