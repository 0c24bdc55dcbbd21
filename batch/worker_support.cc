#include "batch/worker_support.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace autogyro::batch::detail {
namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signals{0};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "the stop flag is set from a signal handler");

// Written by the handler: prepared before the handlers are installed (write(2) is signal-safe).
char g_message[512] = {};
std::size_t g_message_size = 0;

// Set by the second signal when a watcher thread will release the runs before dying.
std::atomic<bool> g_abort_watched{false};
std::atomic<int> g_abort_signal{0};

extern "C" void on_stop_signal(int signal_number) {
  const int count = g_signals.fetch_add(1);
  if (count == 0) {
    g_stop.store(true);
    if (::write(STDERR_FILENO, g_message, g_message_size) < 0) {
      // Nothing to do: stderr is gone.
    }
  } else if (count == 1 && g_abort_watched.load()) {
    g_abort_signal.store(signal_number);
  } else {
    struct sigaction default_action {};
    default_action.sa_handler = SIG_DFL;
    sigemptyset(&default_action.sa_mask);
    sigaction(signal_number, &default_action, nullptr);
    raise(signal_number);
  }
}

}  // namespace

std::atomic<bool>& stop_flag() { return g_stop; }

SignalGuard::SignalGuard(bool install, const std::string& message, std::function<void()> on_abort)
    : installed_(install), on_abort_(std::move(on_abort)) {
  g_stop.store(false);
  g_signals.store(0);
  g_abort_signal.store(0);
  if (!installed_) return;
  if (on_abort_) {
    watching_.store(true);
    g_abort_watched.store(true);
    watcher_ = std::thread([this] {
      while (watching_.load()) {
        if (const int signal_number = g_abort_signal.load(); signal_number != 0) {
          try {
            on_abort_();
          } catch (...) {
            // The database is failing: the leases expire instead.
          }
          struct sigaction default_action {};
          default_action.sa_handler = SIG_DFL;
          sigemptyset(&default_action.sa_mask);
          sigaction(signal_number, &default_action, nullptr);
          raise(signal_number);
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
    });
  }
  std::string text(1, '\n');
  text.append(message, 0, sizeof g_message - 3);
  text.push_back('\n');
  std::memcpy(g_message, text.data(), text.size());
  g_message_size = text.size();
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;
  sigaction(SIGINT, &action, &previous_interrupt_);
  sigaction(SIGTERM, &action, &previous_terminate_);
}

SignalGuard::~SignalGuard() {
  if (!installed_) return;
  g_abort_watched.store(false);
  if (watcher_.joinable()) {
    watching_.store(false);
    watcher_.join();
  }
  sigaction(SIGINT, &previous_interrupt_, nullptr);
  sigaction(SIGTERM, &previous_terminate_, nullptr);
}

void SpecCache::prepare(std::int64_t job_id, const std::function<std::optional<std::string>()>& load_text) {
  if (contains(job_id)) return;
  Entry entry;
  const std::optional<std::string> text = load_text();
  if (!text) {
    entry.error = fmt::format("job {} is not in the database", job_id);
  } else {
    try {
      entry.job = std::make_shared<const PreparedJob>(prepare_(job_id, *text));
    } catch (const std::exception& error) {
      entry.error = fmt::format("the spec of job {} no longer parses: {}", job_id, error.what());
    }
  }
  entries_.emplace(job_id, std::move(entry));
}

bool lease_owner_is_gone(const std::string& lease_owner) {
  return lease_owner_state(lease_owner) == LeaseOwnerState::kGone;
}

const SpecCache::Entry& SpecCache::find(std::int64_t job_id) const { return entries_.at(job_id); }

storage::RunResultRecord execute_claim(const SpecCache& specs, core::ModelCache& cache,
                                       const storage::ClaimedRun& claim) noexcept {
  try {
    const SpecCache::Entry& entry = specs.find(claim.job_id);
    if (!entry.job) {
      storage::RunResultRecord record = storage::result_for(claim);
      record.failed = true;
      record.failure_reason = entry.error;
      return record;
    }
    storage::RunResultRecord record = execute_run(*entry.job, claim.run_index, claim.seed, claim.parameters_json, cache);
    record.job_id = claim.job_id;
    record.worker_id = claim.worker_id;
    record.attempt = claim.attempt;
    return record;
  } catch (const std::exception& error) {
    storage::RunResultRecord record;
    record.job_id = claim.job_id;
    record.run_index = claim.run_index;
    record.failed = true;
    record.failure_reason = std::string("could not run: ") + error.what();
    return record;
  }
}

WorkFunction execute_claim_function(const SpecCache& specs, core::ModelCache& cache) {
  return [&specs, &cache](const storage::ClaimedRun& claim) { return execute_claim(specs, cache, claim); };
}

WorkerProgress::WorkerProgress(std::ostream& stream, std::string label) : stream_(stream), label_(std::move(label)) {}

void WorkerProgress::set_remaining(std::int64_t remaining) {
  remaining = std::max<std::int64_t>(remaining, 0);
  if (reporter_ && finished_ - base_ + remaining <= total_) return;
  // New work (or the first): a new bar over the runs left, so that its rate and ETA are right.
  if (reporter_) reporter_->finish(fmt::format("{} failed; more work arrived", failed_));
  base_ = finished_;
  total_ = remaining;
  ProgressOptions options;
  // The first runs of a worker compute the trims and true maxima its model cache then shares.
  if (!announced_setup_) options.setup = kReferenceSetup;
  announced_setup_ = true;
  reporter_ = std::make_unique<ProgressReporter>(stream_, label_, static_cast<double>(total_), "runs", std::move(options));
}

void WorkerProgress::update(std::int64_t finished, std::int64_t failed) {
  finished_ = finished;
  failed_ = failed;
  if (!reporter_ || finished_ - base_ > total_) set_remaining(0);
  reporter_->update(static_cast<double>(finished_ - base_),
                    base_ > 0 ? fmt::format("{} failed, {} runs in all", failed_, finished_) : fmt::format("{} failed", failed_));
}

void WorkerProgress::finish(const std::string& detail) {
  if (!reporter_) return;
  reporter_->finish(detail);
  reporter_.reset();
}

void tally_stored(const std::vector<storage::RunResultRecord>& results, const std::vector<storage::ResultOutcome>& outcomes,
                  bool after_stop, const char* who, std::ostream& err, WorkerSummary& summary) {
  for (std::size_t k = 0; k < results.size(); ++k) {
    summary.run_time_s += results[k].wall_time_s;
    if (outcomes[k] == storage::ResultOutcome::kStored) {
      ++(results[k].failed ? summary.failed : summary.done);
      if (after_stop) ++summary.stored_after_stop;
    } else {
      ++summary.refused;
      err << fmt::format("{}: result of job {} run {} not stored: {}\n", who, results[k].job_id, results[k].run_index,
                         storage::to_string(outcomes[k]));
    }
  }
}

std::int64_t remaining_runs(storage::ResultsReader& reader, std::optional<std::int64_t> job_id) {
  std::int64_t remaining = 0;
  if (job_id) {
    if (const auto summary = reader.job_summary(*job_id)) remaining = summary->pending + summary->running;
    return remaining;
  }
  for (const storage::JobSummary& summary : reader.job_summaries()) {
    if (summary.job.status == storage::JobStatus::kActive) remaining += summary.pending + summary.running;
  }
  return remaining;
}

std::vector<storage::LeaseRecord> leases_held_elsewhere(storage::ResultsReader& reader, const WorkerOptions& options,
                                                        const std::string& worker_id) {
  std::vector<std::int64_t> scope;
  if (options.job_id) {
    scope.push_back(*options.job_id);
  } else if (!options.job_ids.empty()) {
    scope = options.job_ids;
  } else {
    for (const storage::JobSummary& summary : reader.job_summaries()) {
      if (summary.job.status == storage::JobStatus::kActive && summary.running > 0) scope.push_back(summary.job.id);
    }
  }
  std::vector<storage::LeaseRecord> leases;
  for (const std::int64_t job : scope) {
    for (storage::LeaseRecord& lease : reader.leases(job)) {
      if (lease.lease_owner != worker_id) leases.push_back(std::move(lease));
    }
  }
  return leases;
}

std::string describe_leases_waited_for(const std::vector<storage::LeaseRecord>& leases, double now_s) {
  std::string text = fmt::format("{} run{} leased by other workers (", leases.size(), leases.size() == 1 ? "" : "s");
  const std::size_t shown = std::min<std::size_t>(leases.size(), 3);
  for (std::size_t k = 0; k < shown; ++k) {
    const storage::LeaseRecord& lease = leases[k];
    const double left = lease.lease_expires_at - now_s;
    text += fmt::format("{}job {} run {} by {}, {}, lease {}", k == 0 ? "" : "; ", lease.job_id, lease.run_index,
                        lease.lease_owner, to_string(lease_owner_state(lease.lease_owner)),
                        left >= 0 ? fmt::format("expires in {:.0f} s", left) : fmt::format("expired {:.0f} s ago", -left));
  }
  if (leases.size() > shown) text += fmt::format("; {} more", leases.size() - shown);
  return text + ")";
}

void require_existing_database(const std::string& path) {
  std::error_code error;
  if (path != ":memory:" && !std::filesystem::exists(path, error)) {
    throw std::invalid_argument("--db: no database at '" + path + "' (create one with: autogyro submit SPEC.toml --db " +
                                path + ")");
  }
}

void validate_worker_options(const WorkerOptions& options) {
  if (options.threads < 0 || options.threads > max_thread_count()) {
    throw std::invalid_argument(fmt::format("--threads {}: expected a thread count from 0 to {} (0: one per core)",
                                            options.threads, max_thread_count()));
  }
  if (!(options.lease_seconds > 0) || !std::isfinite(options.lease_seconds)) {
    throw std::invalid_argument(fmt::format("--lease-seconds {}: expected a finite number > 0", options.lease_seconds));
  }
  if (!(options.heartbeat_seconds >= 0) || options.heartbeat_seconds >= options.lease_seconds) {
    throw std::invalid_argument(fmt::format("heartbeat period {} s: expected >= 0 and below the lease ({} s)",
                                            options.heartbeat_seconds, options.lease_seconds));
  }
  if (!(options.poll_seconds > 0)) throw std::invalid_argument(fmt::format("poll period {} s: expected > 0", options.poll_seconds));
  if (options.claim_batch < 0) throw std::invalid_argument(fmt::format("claim batch {}: expected >= 0", options.claim_batch));
  if (options.store_batch < 1) throw std::invalid_argument("store batch: expected >= 1");
  if (options.busy_timeout_ms < 0 || options.busy_retries < 0) {
    throw std::invalid_argument(fmt::format("busy timeout {} ms, retries {}: expected >= 0", options.busy_timeout_ms,
                                            options.busy_retries));
  }
  if (!(options.store_period_s >= 0)) throw std::invalid_argument(fmt::format("store period {} s: expected >= 0", options.store_period_s));
  if (options.job_id && *options.job_id < 1) throw std::invalid_argument(fmt::format("--job {}: expected a job id >= 1", *options.job_id));
  if (!options.job_ids.empty() && (options.job_id || options.mpi)) {
    throw std::invalid_argument("a worker's job list goes with neither one job (--job) nor --mpi");
  }
}

double heartbeat_period_s(const WorkerOptions& options) {
  return options.heartbeat_seconds > 0 ? options.heartbeat_seconds : std::min(10.0, options.lease_seconds / 3);
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace autogyro::batch::detail
