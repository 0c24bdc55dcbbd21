#include "batch/mpi_worker.h"

#include <fmt/format.h>
#include <mpi.h>
#include <unistd.h>

#include <chrono>
#include <exception>
#include <map>
#include <ostream>
#include <set>
#include <stdexcept>
#include <thread>

#include "batch/batch_executor.h"
#include "batch/maximum_archive.h"
#include "batch/mpi_session.h"
#include "batch/wire_format.h"
#include "batch/worker_support.h"

namespace autogyro::batch {
namespace {

using SteadyClock = std::chrono::steady_clock;
using detail::seconds_since;
using mpi::kRequestTag;
using mpi::kResultTag;
using mpi::kStopTag;
using mpi::kWorkTag;
using mpi::kIdleSleep;
using mpi::receive_bytes;
using mpi::send_bytes;

// ---- computing ranks -----------------------------------------------------------------------------

WorkerSummary compute_rank(const WorkerOptions& options, const JobPreparer& prepare, int rank) {
  // The first signal is ignored: rank 0 decides when every rank stops.
  detail::SignalGuard signals(options.handle_signals,
                              fmt::format("autogyro worker --mpi: rank {} goes on until rank 0 tells it to stop", rank));
  WorkerSummary summary;
  summary.worker_id = fmt::format("rank {}", rank);
  summary.threads = options.threads > 0 ? options.threads : 1;
  const std::int64_t capacity = summary.threads;
  const auto start = SteadyClock::now();

  detail::SpecCache specs(prepare);
  // This rank's model cache; on a host that sees the results file, backed by its equilibrium cache.
  const auto archive = StoredMaximumArchive::open(options.database_path, options.model_revision, options.busy_timeout_ms);
  core::ModelCache models({}, archive.get());
  ExecutorOptions executor;
  executor.threads = summary.threads;
  executor.sink_batch_size = 1;
  executor.sink_delay = std::chrono::milliseconds(0);
  BatchCallbacks callbacks;
  callbacks.sink = [&](std::vector<storage::RunResultRecord>& results) {
    for (const storage::RunResultRecord& record : results) {
      send_bytes(wire::encode_result(record), 0, kResultTag);
      ++(record.failed ? summary.failed : summary.done);
      summary.run_time_s += record.wall_time_s;
    }
  };

  for (;;) {
    MPI_Send(&capacity, 1, MPI_INT64_T, 0, kRequestTag, MPI_COMM_WORLD);
    const MPI_Status status = *mpi::next_message(0, true);
    const std::string bytes = receive_bytes(status);
    if (status.MPI_TAG == kStopTag) break;
    if (status.MPI_TAG != kWorkTag) throw std::runtime_error(fmt::format("rank {}: unexpected message tag {}", rank, status.MPI_TAG));
    std::vector<storage::ClaimedRun> claims;
    for (wire::WorkItem& item : wire::decode_work(bytes)) {
      const std::string spec_text = std::move(item.spec_text);
      specs.prepare(item.claim.job_id, [&]() -> std::optional<std::string> {
        if (spec_text.empty()) return std::nullopt;
        return spec_text;
      });
      claims.push_back(std::move(item.claim));
    }
    ++summary.batches;
    const auto batch_start = SteadyClock::now();
    execute_batch(claims, detail::execute_claim_function(specs, models), callbacks, executor);
    summary.compute_wall_time_s += seconds_since(batch_start);
  }
  summary.wall_time_s = seconds_since(start);
  return summary;
}

// ---- rank 0: the only writer ---------------------------------------------------------------------

// Calls `call`, adding the time it took to `total_s`.
template <typename Call>
auto add_time(double& total_s, Call&& call) {
  const auto start = SteadyClock::now();
  struct Add {
    double& total;
    SteadyClock::time_point start;
    ~Add() { total += seconds_since(start); }
  } add{total_s, start};
  return call();
}

class Coordinator {
 public:
  Coordinator(const WorkerOptions& options, int size, storage::ResultsStore& store, storage::ResultsReader& reader,
              std::ostream& err)
      : options_(options),
        store_(store),
        reader_(reader),
        ranks_(static_cast<std::size_t>(size)),
        progress_(err, options.job_id ? fmt::format("worker --mpi (job {})", *options.job_id) : "worker --mpi"),
        err_(err) {
    summary_.worker_id = options.worker_id.empty() ? make_worker_id() : options.worker_id;
    summary_.threads = options.threads > 0 ? options.threads : 1;
    summary_.ranks = size;
    active_ = size - 1;
  }

  WorkerSummary run() {
    const auto start = SteadyClock::now();
    std::atomic<bool>& stop = detail::stop_flag();
    auto last_heartbeat = SteadyClock::now(), last_poll = SteadyClock::now();
    progress_.set_remaining(detail::remaining_runs(reader_, options_.job_id));
    try {
      while (active_ > 0) {
        if (options_.stop != nullptr && options_.stop->load()) stop.store(true);
        if (stop.load() && !stopping_) {
          stopping_ = true;
          summary_.interrupted = true;
          flush();  // what has arrived is stored at once (mpirun may kill every rank soon)
        }
        int flag = 0;
        MPI_Status status;
        MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status);
        if (flag != 0) {
          handle(status);
        } else {
          std::this_thread::sleep_for(kIdleSleep);
        }
        const auto now = SteadyClock::now();
        if (!pending_.empty() && (pending_.size() >= options_.store_batch ||
                                  seconds_since(oldest_pending_) >= options_.store_period_s)) {
          flush();
        }
        if (in_flight_ > 0 && seconds_since(last_heartbeat) >= detail::heartbeat_period_s(options_)) {
          add_time(summary_.storage_time_s, [&] { store_.heartbeat(summary_.worker_id, options_.lease_seconds); });
          last_heartbeat = now;
        }
        // Ranks waiting for work (nothing was pending when they asked): retry every poll period,
        // or at once when stopping (they are told to stop).
        if (stopping_ || seconds_since(last_poll) >= options_.poll_seconds) {
          last_poll = now;
          for (std::size_t rank = 1; rank < ranks_.size(); ++rank) {
            if (ranks_[rank].waiting) serve(static_cast<int>(rank));
          }
        }
      }
      flush();
      summary_.released += add_time(summary_.storage_time_s, [&] { return store_.release_runs(summary_.worker_id); });
    } catch (const std::exception& error) {
      err_ << "autogyro worker --mpi: rank 0: " << error.what() << "; aborting every rank\n" << std::flush;
      try {
        store_.release_runs(summary_.worker_id);
      } catch (...) {
        // The leases expire and the runs are requeued.
      }
      MPI_Abort(MPI_COMM_WORLD, 3);
    }
    progress_.finish(fmt::format("{} failed", summary_.failed));
    summary_.wall_time_s = seconds_since(start);
    summary_.compute_wall_time_s = summary_.wall_time_s;
    return summary_;
  }

 private:
  struct RankState {
    bool waiting = false;   // asked for work, not yet answered
    bool stopped = false;   // told to stop
    std::int64_t capacity = 1;
    std::int64_t in_flight = 0;
    std::set<std::int64_t> jobs_sent;  // jobs whose spec text this rank has
  };

  void handle(const MPI_Status& status) {
    const int source = status.MPI_SOURCE;
    if (source <= 0 || source >= static_cast<int>(ranks_.size())) throw std::runtime_error("message from an unknown rank");
    RankState& rank = ranks_[static_cast<std::size_t>(source)];
    if (status.MPI_TAG == kRequestTag) {
      std::int64_t capacity = 1;
      MPI_Recv(&capacity, 1, MPI_INT64_T, source, kRequestTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      rank.capacity = std::max<std::int64_t>(capacity, 1);
      rank.waiting = true;
      serve(source);
    } else if (status.MPI_TAG == kResultTag) {
      storage::RunResultRecord record = wire::decode_result(receive_bytes(status));
      --rank.in_flight;
      --in_flight_;
      ++finished_;
      failed_ += record.failed ? 1 : 0;
      if (pending_.empty()) oldest_pending_ = SteadyClock::now();
      pending_.push_back(std::move(record));
      progress_.update(finished_, failed_);
    } else {
      throw std::runtime_error(fmt::format("unexpected message tag {} from rank {}", status.MPI_TAG, source));
    }
  }

  // Answers a waiting rank: runs if any are pending, stop if stopping or (--once) nothing is left.
  void serve(int source) {
    RankState& rank = ranks_[static_cast<std::size_t>(source)];
    std::vector<storage::ClaimedRun> claims;
    if (!stopping_) {
      claims = add_time(summary_.storage_time_s, [&] {
        return store_.claim_runs(summary_.worker_id, options_.lease_seconds, rank.capacity, options_.job_id);
      });
    }
    if (claims.empty()) {
      // --once waits (the rank stays waiting, served again every poll period) while other
      // workers hold runs of its scope: they finish, or their leases expire and are claimed here.
      if (!stopping_ && options_.once) {
        const std::vector<storage::LeaseRecord> others = add_time(
            summary_.storage_time_s, [&] { return detail::leases_held_elsewhere(reader_, options_, summary_.worker_id); });
        if (!others.empty()) {
          if (!waiting_said_) {
            err_ << "autogyro worker --mpi: nothing pending; waiting for "
                 << detail::describe_leases_waited_for(others, storage::wall_clock_seconds())
                 << " to finish, or for their leases to expire, then running them here (Ctrl-C to stop)\n";
            waiting_said_ = true;
          }
          return;
        }
      }
      if (stopping_ || options_.once) {
        MPI_Send(nullptr, 0, MPI_BYTE, source, kStopTag, MPI_COMM_WORLD);
        rank.waiting = false;
        rank.stopped = true;
        --active_;
      }
      return;
    }
    ++summary_.batches;
    waiting_said_ = false;
    std::vector<wire::WorkItem> items;
    for (storage::ClaimedRun& claim : claims) {
      wire::WorkItem item;
      if (rank.jobs_sent.insert(claim.job_id).second) item.spec_text = spec_text(claim.job_id);
      item.claim = std::move(claim);
      items.push_back(std::move(item));
    }
    send_bytes(wire::encode_work(items), source, kWorkTag);
    rank.in_flight += static_cast<std::int64_t>(items.size());
    in_flight_ += static_cast<std::int64_t>(items.size());
    rank.waiting = false;
    // Results received but not yet stored are still 'running' in the file.
    progress_.set_remaining(detail::remaining_runs(reader_, options_.job_id) - static_cast<std::int64_t>(pending_.size()));
  }

  const std::string& spec_text(std::int64_t job_id) {
    auto found = spec_texts_.find(job_id);
    if (found == spec_texts_.end()) {
      const std::optional<storage::JobRecord> job = add_time(summary_.storage_time_s, [&] { return store_.job(job_id); });
      // A job that vanished (never, as jobs are not deleted) fails its runs on the computing rank.
      found = spec_texts_.emplace(job_id, job ? job->spec_text : std::string()).first;
    }
    return found->second;
  }

  void flush() {
    if (pending_.empty()) return;
    const bool after_stop = stopping_;
    const auto start = SteadyClock::now();
    const std::vector<storage::ResultOutcome> outcomes = add_time(summary_.storage_time_s, [&] { return store_.store_results(pending_); });
    summary_.store_time_s += seconds_since(start);
    detail::tally_stored(pending_, outcomes, after_stop, "autogyro worker --mpi", err_, summary_);
    pending_.clear();
  }

  const WorkerOptions& options_;
  storage::ResultsStore& store_;
  storage::ResultsReader& reader_;
  std::vector<RankState> ranks_;
  detail::WorkerProgress progress_;
  bool waiting_said_ = false;  // the --once wait for other workers' leases was announced
  std::ostream& err_;
  WorkerSummary summary_;
  std::map<std::int64_t, std::string> spec_texts_;
  std::vector<storage::RunResultRecord> pending_;
  SteadyClock::time_point oldest_pending_{};
  std::int64_t active_ = 0, in_flight_ = 0, finished_ = 0, failed_ = 0;
  bool stopping_ = false;
};

}  // namespace

WorkerSummary run_mpi_worker(const WorkerOptions& options, const JobPreparer& prepare, std::ostream& out, std::ostream& err) {
  const mpi::MpiSession session("run_mpi_worker");
  const int rank = session.rank(), size = session.size();

  if (size == 1) {
    err << "autogyro worker --mpi: a single rank: working alone (start at least 2 ranks to distribute)\n";
    WorkerOptions alone = options;
    alone.mpi = false;
    return run_worker(alone, prepare, out, err);
  }

  // Rank 0 opens the database; every rank learns whether it could, before any work.
  std::exception_ptr startup_error;
  std::optional<storage::ResultsStore> store;
  std::optional<storage::ResultsReader> reader;
  std::optional<detail::SignalGuard> signals;
  if (rank == 0) {
    try {
      detail::require_existing_database(options.database_path);
      storage::StoreOptions store_options;
      store_options.busy_timeout_ms = options.busy_timeout_ms;
      store_options.owner_is_gone = detail::lease_owner_is_gone;  // a dead worker of this host: its runs at once
      store.emplace(options.database_path, store_options);
      reader.emplace(options.database_path, options.busy_timeout_ms);
      if (options.job_id && !reader->job_summary(*options.job_id)) {
        throw std::invalid_argument(fmt::format("no job {} in '{}'", *options.job_id, options.database_path));
      }
      signals.emplace(options.handle_signals);
      err << fmt::format("autogyro worker --mpi: rank 0 (the writer) is pid {}; kill -INT {} stops every rank cleanly\n",
                         static_cast<long>(getpid()), static_cast<long>(getpid()));
    } catch (...) {
      startup_error = std::current_exception();
    }
  }
  mpi::share_startup(startup_error, fmt::format("rank {}: stopping because rank 0 could not open the database", rank));

  if (rank != 0) {
    try {
      return compute_rank(options, prepare, rank);
    } catch (const std::exception& error) {
      err << "autogyro worker --mpi: rank " << rank << ": " << error.what() << "; aborting every rank\n" << std::flush;
      MPI_Abort(MPI_COMM_WORLD, 3);
      throw;
    }
  }
  Coordinator coordinator(options, size, *store, *reader, err);
  WorkerSummary summary = coordinator.run();
  out << "worker " << summary.worker_id << " (MPI, " << size << " ranks): " << describe(summary) << "\n";
  return summary;
}

}  // namespace autogyro::batch
