#include "jobs/tune_command.h"

#include <CLI/CLI.hpp>
#include <atomic>
#include <csignal>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <ostream>

#include <unistd.h>

#include "batch/mpi_flight_runner.h"
#include "jobs/campaign_spec.h"
#include "jobs/cli_checks.h"
#include "jobs/tune_campaign.h"
#include "storage/output_files.h"
#include "storage/results_store.h"

namespace autogyro::jobs {
namespace {

// SIGINT / SIGTERM: the first sets the flag (the campaign stops after the flights in flight and
// keeps every stored evaluation); a second one gets the default action (the process ends).
std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the stop flag is set from a signal handler");

extern "C" void on_tune_signal(int signal_number) {
  if (!g_stop.exchange(true)) {
    static const char message[] = "\nautogyro tune: stopping after the flights in flight (again to kill)\n";
    [[maybe_unused]] const auto written = write(2, message, sizeof message - 1);
    return;
  }
  std::signal(signal_number, SIG_DFL);
  std::raise(signal_number);
}

class TuneSignals {
 public:
  TuneSignals() {
    g_stop.store(false);
    struct sigaction action {};
    action.sa_handler = on_tune_signal;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, &previous_interrupt_);
    sigaction(SIGTERM, &action, &previous_terminate_);
  }
  ~TuneSignals() {
    sigaction(SIGINT, &previous_interrupt_, nullptr);
    sigaction(SIGTERM, &previous_terminate_, nullptr);
  }
  TuneSignals(const TuneSignals&) = delete;
  TuneSignals& operator=(const TuneSignals&) = delete;

 private:
  struct sigaction previous_interrupt_ {};
  struct sigaction previous_terminate_ {};
};

}  // namespace

void add_tune_options(CLI::App& command, TuneArguments& arguments) {
  command.add_option("campaign", arguments.campaign_path, "Campaign spec (TOML), e.g. examples/tuning-campaign.toml")
      ->required()
      ->check(CLI::ExistingFile);
  command.add_option("--db", arguments.database_path, "Results database (SQLite); the same spec resumes its campaign")
      ->capture_default_str();
  command.add_option("--threads", arguments.threads, "Flights of one evaluation in parallel (0: one per core)")
      ->check(thread_count_check());
  command.add_flag("--mpi", arguments.mpi,
                   "Under mpirun: rank 0 runs the campaign and the database, every rank flies flights (--threads per rank)");
}

int run_tune(const TuneArguments& arguments, std::ostream& out, std::ostream& err) {
  const CampaignSpec spec = load_campaign_spec_file(arguments.campaign_path);
  storage::OutputPlan plan;  // the database is never the campaign spec (storage/output_files.h)
  plan.input("the campaign spec", arguments.campaign_path);
  plan.database("--db", arguments.database_path);
  plan.check();
  std::optional<storage::ResultsStore> store;
  std::optional<TuneSignals> signals;
  const auto open_store = [&] {  // with --mpi on rank 0 only
    // A new user's `--db results/tuning.db`: create the directory.
    const std::filesystem::path directory = std::filesystem::path(arguments.database_path).parent_path();
    if (!directory.empty()) {
      std::error_code error;
      std::filesystem::create_directories(directory, error);
      if (error) throw std::invalid_argument("--db: cannot create the directory '" + directory.string() + "': " + error.message());
    }
    store.emplace(arguments.database_path);
    signals.emplace();
  };
  const auto campaign = [&](batch::FlightBatchRunner* runner) {
    optimize::CampaignOptions options;
    options.threads = arguments.threads;
    options.runner = runner;
    options.cancel = &g_stop;
    options.progress = &err;
    const optimize::CampaignSummary result = run_campaign(spec, *store, options);
    out << result.brief_report() << "\n\n" << result.full_report();
    if (result.status == optimize::CampaignStatus::kInterrupted) return 1;
    return result.feasible_found ? 0 : 1;
  };
  if (arguments.mpi) {
    const batch::PointScenarioFactory scenario = [&spec](const std::vector<double>& point, std::uint64_t seed) {
      return scenario_for_point(spec, point, seed);
    };
    return batch::run_mpi_campaign(scenario, arguments.threads, open_store,
                                   [&](batch::FlightBatchRunner& runner) { return campaign(&runner); }, err);
  }
  open_store();
  return campaign(nullptr);
}

}  // namespace autogyro::jobs
