#include "batch/worker.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <ostream>
#include <random>
#include <thread>

#include "batch/batch_executor.h"
#include "batch/maximum_archive.h"
#include "batch/mpi_worker.h"
#include "batch/worker_support.h"

namespace autogyro::batch {
namespace {

using SteadyClock = std::chrono::steady_clock;
using detail::seconds_since;

// Accumulates the time spent inside store calls.
template <typename Call>
auto timed(double& total_s, double* also_s, Call&& call) {
  const auto start = SteadyClock::now();
  struct Add {
    double& total;
    double* also;
    SteadyClock::time_point start;
    ~Add() {
      const double elapsed = seconds_since(start);
      total += elapsed;
      if (also != nullptr) *also += elapsed;
    }
  } add{total_s, also_s, start};
  return call();
}

}  // namespace

std::string this_host_name() {
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0 || host[0] == '\0') return "unknown-host";
  return host;
}

std::string make_worker_id() {
  std::random_device entropy;
  const std::uint32_t tag = entropy();
  return fmt::format("{}:{}:{:08x}", this_host_name(), static_cast<long>(getpid()), tag);
}

std::optional<WorkerIdentity> parse_worker_id(const std::string& worker_id) {
  const std::size_t tag = worker_id.rfind(':');
  if (tag == std::string::npos || tag == 0) return std::nullopt;
  const std::size_t pid_start = worker_id.rfind(':', tag - 1);
  if (pid_start == std::string::npos || pid_start == 0) return std::nullopt;
  const std::string digits = worker_id.substr(pid_start + 1, tag - pid_start - 1);
  if (digits.empty() || digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) return std::nullopt;
  WorkerIdentity identity;
  identity.host = worker_id.substr(0, pid_start);
  identity.pid = std::stol(digits);
  if (identity.pid <= 0) return std::nullopt;
  return identity;
}

LeaseOwnerState lease_owner_state(const std::string& lease_owner) {
  const std::optional<WorkerIdentity> identity = parse_worker_id(lease_owner);
  if (!identity || identity->host != this_host_name()) return LeaseOwnerState::kUnknown;
  if (identity->pid == static_cast<long>(getpid())) return LeaseOwnerState::kAlive;
  if (::kill(static_cast<pid_t>(identity->pid), 0) == 0) return LeaseOwnerState::kAlive;
  return errno == ESRCH ? LeaseOwnerState::kGone : LeaseOwnerState::kAlive;  // EPERM: exists, not ours
}

std::string_view to_string(LeaseOwnerState state) {
  switch (state) {
    case LeaseOwnerState::kAlive: return "alive";
    case LeaseOwnerState::kGone: return "dead";
    case LeaseOwnerState::kUnknown: return "unknown";
  }
  return "unknown";
}

bool stop_signal_received() { return detail::stop_flag().load(); }

std::string describe(const WorkerSummary& summary) {
  const std::int64_t finished = summary.done + summary.failed;
  const double per_minute = summary.wall_time_s > 0 ? 60.0 * static_cast<double>(finished) / summary.wall_time_s : 0.0;
  std::string text = fmt::format("{} runs done, {} failed in {:.1f} s ({:.3g} runs/min", summary.done, summary.failed,
                                 summary.wall_time_s, per_minute);
  if (summary.ranks > 1) {
    text += fmt::format(" on {} computing ranks x {} threads", summary.ranks - 1, summary.threads);
  } else {
    text += fmt::format(" on {} thread{}", summary.threads, summary.threads == 1 ? "" : "s");
  }
  const double share = summary.wall_time_s > 0 ? 100.0 * summary.storage_time_s / summary.wall_time_s : 0.0;
  text += fmt::format("); storage {:.2g} % of the time ({:.3f} s storing results)", share, summary.store_time_s);
  if (summary.refused > 0) text += fmt::format("; {} results refused by the store (lease lost or cancelled)", summary.refused);
  if (summary.interrupted) {
    text += fmt::format("; interrupted: {} results stored after the stop, {} claimed runs released unstarted",
                        summary.stored_after_stop, summary.released);
  }
  return text;
}

WorkerSummary run_worker(const WorkerOptions& options, const JobPreparer& prepare, std::ostream& out, std::ostream& err) {
  detail::validate_worker_options(options);
  if (options.mpi) return run_mpi_worker(options, prepare, out, err);
  detail::require_existing_database(options.database_path);

  const auto start = SteadyClock::now();
  WorkerSummary summary;
  summary.worker_id = options.worker_id.empty() ? make_worker_id() : options.worker_id;
  // The second signal: release the claimed runs from a connection of its own, then die.
  detail::SignalGuard signals(options.handle_signals, detail::kStopMessage, [&options, id = summary.worker_id] {
    storage::StoreOptions release_options;
    release_options.busy_timeout_ms = 2000;
    storage::ResultsStore(options.database_path, release_options).release_runs(id);
  });
  std::atomic<bool>& stop = detail::stop_flag();
  auto stopping = [&] {
    if (options.stop != nullptr && options.stop->load()) stop.store(true);
    return stop.load();
  };

  summary.threads = resolve_thread_count(options.threads);
  // A worker claims what it executes at once (one run per thread), so that `status` shows as
  // running only runs in flight and `cancel` reaches every run not started yet.
  const std::int64_t claim_batch = options.claim_batch > 0 ? options.claim_batch : std::int64_t{summary.threads};
  const double heartbeat_s = detail::heartbeat_period_s(options);

  storage::StoreOptions store_options;
  store_options.busy_timeout_ms = options.busy_timeout_ms;
  store_options.owner_is_gone = detail::lease_owner_is_gone;
  storage::ResultsStore store(options.database_path, store_options);
  storage::ResultsReader reader(options.database_path, options.busy_timeout_ms);
  const auto retried = [&](const char* what, auto&& call) { return detail::retry_when_busy(options.busy_retries, err, what, call); };
  detail::SpecCache specs(prepare);
  // The model cache of this worker's threads, backed by the file's equilibrium cache.
  const auto archive = StoredMaximumArchive::open(options.database_path, options.model_revision, options.busy_timeout_ms);
  core::ModelCache models({}, archive.get());
  detail::WorkerProgress progress(err, !options.progress_label.empty() ? options.progress_label
                                       : options.job_id             ? fmt::format("worker (job {})", *options.job_id)
                                                                    : "worker");
  // A claim: from the one job, from the listed jobs in order until the batch is full, or from any.
  const auto claim = [&]() {
    if (options.job_ids.empty()) return store.claim_runs(summary.worker_id, options.lease_seconds, claim_batch, options.job_id);
    std::vector<storage::ClaimedRun> claims;
    for (const std::int64_t job : options.job_ids) {
      const std::int64_t room = claim_batch - static_cast<std::int64_t>(claims.size());
      if (room <= 0) break;
      std::vector<storage::ClaimedRun> more = store.claim_runs(summary.worker_id, options.lease_seconds, room, job);
      claims.insert(claims.end(), std::make_move_iterator(more.begin()), std::make_move_iterator(more.end()));
    }
    return claims;
  };
  const auto remaining = [&] {
    if (options.job_ids.empty()) return detail::remaining_runs(reader, options.job_id);
    std::int64_t count = 0;
    for (const std::int64_t job : options.job_ids) count += detail::remaining_runs(reader, job);
    return count;
  };

  ExecutorOptions executor;
  executor.threads = summary.threads;
  executor.sink_batch_size = options.store_batch;
  executor.sink_delay = std::chrono::milliseconds(static_cast<long long>(options.store_period_s * 1000));
  executor.tick_period = std::chrono::milliseconds(200);

  std::int64_t finished_before = 0, failed_before = 0;
  auto last_heartbeat = SteadyClock::now();
  bool idle_said = false, waiting_said = false;
  try {
    while (!stopping()) {
      const auto claimed_at = SteadyClock::now();
      std::vector<storage::ClaimedRun> claims = timed(summary.storage_time_s, nullptr, [&] {
        return retried("claiming runs", claim);
      });
      if (claims.empty()) {
        if (options.once) {
          // --once finishes its scope: runs other workers hold are waited for, until their results
          // arrive or their leases expire (a dead owner on this host: at once) and a claim takes them.
          const std::vector<storage::LeaseRecord> others = timed(summary.storage_time_s, nullptr, [&] {
            return retried("reading leases", [&] { return detail::leases_held_elsewhere(reader, options, summary.worker_id); });
          });
          if (others.empty()) break;
          if (!waiting_said) {
            err << "autogyro worker: nothing pending; waiting for "
                << detail::describe_leases_waited_for(others, storage::wall_clock_seconds())
                << " to finish, or for their leases to expire, then running them here (Ctrl-C to stop)\n";
            waiting_said = true;
          }
          const auto until = SteadyClock::now() + std::chrono::duration<double>(options.poll_seconds);
          while (SteadyClock::now() < until && !stopping()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
          continue;
        }
        if (!idle_said) {
          progress.finish(fmt::format("{} failed; nothing pending", failed_before));
          err << "autogyro worker: nothing pending; checking every " << options.poll_seconds << " s (Ctrl-C to stop)\n";
          idle_said = true;
        }
        const auto until = SteadyClock::now() + std::chrono::duration<double>(options.poll_seconds);
        while (SteadyClock::now() < until && !stopping()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
        continue;
      }
      idle_said = waiting_said = false;
      ++summary.batches;
      for (const storage::ClaimedRun& claim : claims) {  // a takeover is said, not silent
        if (claim.attempt > 1) {
          err << fmt::format("autogyro worker: job {} run {} is on attempt {}: an earlier claim's lease expired or its worker died "
                             "(or the run was resumed); running it here\n",
                             claim.job_id, claim.run_index, claim.attempt);
        }
      }
      for (const storage::ClaimedRun& claim : claims) {
        if (specs.contains(claim.job_id)) continue;
        specs.prepare(claim.job_id, [&]() -> std::optional<std::string> {
          const auto job = timed(summary.storage_time_s, nullptr, [&] { return store.job(claim.job_id); });
          if (!job) return std::nullopt;
          return job->spec_text;
        });
      }
      progress.set_remaining(remaining());
      last_heartbeat = SteadyClock::now();

      BatchCallbacks callbacks;
      callbacks.sink = [&](std::vector<storage::RunResultRecord>& results) {
        const bool after_stop = stop.load();
        const std::vector<storage::ResultOutcome> outcomes =
            timed(summary.storage_time_s, &summary.store_time_s,
                  [&] { return retried("storing results", [&] { return store.store_results(results); }); });
        detail::tally_stored(results, outcomes, after_stop, "autogyro worker", err, summary);
        if (options.on_stored) options.on_stored(results, outcomes);
      };
      callbacks.progress = [&](const BatchProgress& batch_progress) {
        progress.update(finished_before + batch_progress.finished, failed_before + batch_progress.failed);
      };
      callbacks.tick = [&] {
        stopping();
        if (seconds_since(last_heartbeat) >= heartbeat_s) {
          timed(summary.storage_time_s, nullptr, [&] {
            return retried("renewing leases", [&] { return store.heartbeat(summary.worker_id, options.lease_seconds); });
          });
          last_heartbeat = SteadyClock::now();
        }
      };
      const BatchSummary batch_summary =
          execute_batch(claims, detail::execute_claim_function(specs, models), callbacks, executor, &stop);
      finished_before += batch_summary.finished;
      failed_before += batch_summary.failed;
      summary.compute_wall_time_s += seconds_since(claimed_at);
      if (!batch_summary.not_started.empty()) {
        summary.released += timed(summary.storage_time_s, nullptr, [&] { return store.release_runs(summary.worker_id); });
      }
    }
  } catch (...) {
    try {
      store.release_runs(summary.worker_id);
    } catch (...) {
      // The database is failing; the leases expire and another worker requeues the runs.
    }
    throw;
  }
  summary.interrupted = stopping();
  summary.released += timed(summary.storage_time_s, nullptr,
                            [&] { return retried("releasing runs", [&] { return store.release_runs(summary.worker_id); }); });
  progress.finish(fmt::format("{} failed", summary.failed));
  summary.wall_time_s = seconds_since(start);
  out << "worker " << summary.worker_id << ": " << describe(summary) << "\n";
  return summary;
}

}  // namespace autogyro::batch
