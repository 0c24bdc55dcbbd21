#include "jobs/cli.h"

#include <CLI/CLI.hpp>
#include <exception>
#include <functional>
#include <map>
#include <optional>
#include <ostream>

#include "batch/progress.h"
#include "core/parameters.h"
#include "jobs/compare_command.h"
#include "core/scenario_keys.h"
#include "jobs/equilibrium_command.h"
#include "jobs/export_command.h"
#include "jobs/provenance.h"
#include "jobs/regress_command.h"
#include "jobs/replay_command.h"
#include "jobs/report_command.h"
#include "jobs/serve_command.h"
#include "jobs/service_commands.h"
#include "jobs/simulate_command.h"
#include "jobs/tune_command.h"

namespace autogyro::jobs {

int run_cli(const std::vector<std::string>& arguments, std::ostream& out, std::ostream& err) {
  CLI::App app{"autogyro: batch Monte Carlo and optimisation for tethered multirotor autogyros", "autogyro"};
  app.set_help_all_flag("--help-all", "Show help for every subcommand");
  bool show_version = false;
  app.add_flag("--version", show_version, "Print the version, git commit and library versions");
  bool quiet = false;  // before or after the command: `autogyro --quiet run ...`, `autogyro run ... --quiet`
  app.add_flag("--quiet,-q", quiet, "No progress lines or bars on stderr (results, notes and errors are still printed)");
  app.fallthrough();

  std::map<std::string, std::function<int()>> actions;

  EquilibriumArguments equilibrium;
  CLI::App* equilibrium_command = app.add_subcommand(
      "equilibrium", "Equilibrium map over wind speeds and pitch angles (quasi-static trim or time-marched)");
  add_equilibrium_options(*equilibrium_command, equilibrium);
  actions["equilibrium"] = [&] { return run_equilibrium(equilibrium, out, err); };

  SimulateArguments simulate;
  CLI::App* simulate_command = app.add_subcommand("simulate", "Run one closed-loop flight from a scenario file");
  add_simulate_options(*simulate_command, simulate);
  actions["simulate"] = [&] { return run_simulate(simulate, out, err); };

  // The job queue (jobs/service_commands.h).
  SubmitArguments submit;
  add_submit_options(*app.add_subcommand("submit", "Store a job spec and its run designs in the database; print the job id"), submit);
  actions["submit"] = [&] { return run_submit(submit, out, err); };
  WorkerArguments worker;
  add_worker_options(*app.add_subcommand("worker", "Claim and execute pending runs (OpenMP threads, or MPI ranks with --mpi)"), worker);
  actions["worker"] = [&] { return run_worker_command(worker, out, err); };
  StatusArguments status;
  add_status_options(*app.add_subcommand("status", "Run counts per job: pending, running, done, failed, cancelled"), status);
  actions["status"] = [&] { return run_status(status, out, err); };
  JobArguments cancel;
  add_cancel_options(*app.add_subcommand("cancel", "Cancel a job's pending runs"), cancel);
  actions["cancel"] = [&] { return run_cancel(cancel, out, err); };
  JobArguments resume;
  add_resume_options(*app.add_subcommand("resume", "Requeue a job's cancelled and failed runs"), resume);
  actions["resume"] = [&] { return run_resume(resume, out, err); };
  RunArguments run;
  add_run_options(*app.add_subcommand("run", "Submit a job spec and work it to the end here, then summarise"), run);
  actions["run"] = [&] { return run_run(run, out, err); };
  ExportArguments export_arguments;
  add_export_options(*app.add_subcommand("export", "Write a job's runs (or a campaign's evaluations) as CSV or JSON, and its stored series as long-format CSV"), export_arguments);
  actions["export"] = [&] { return run_export(export_arguments, out, err); };

  TuneArguments tune;
  add_tune_options(*app.add_subcommand("tune", "Run or resume a gain-tuning campaign with NLopt; print the best gains against the seed's"), tune);
  actions["tune"] = [&] { return run_tune(tune, out, err); };

  ReplayArguments replay;
  CLI::App* replay_command = app.add_subcommand("replay", "Rerun one stored run and compare it with its stored results, bit for bit");
  add_replay_options(*replay_command, replay);
  actions["replay"] = [&] { return run_replay(replay, out, err); };

  ReportArguments report;
  add_report_options(*app.add_subcommand("report", "Write a self-contained HTML report of a job, with its tables as CSV"), report);
  actions["report"] = [&] { return run_report(report, out, err); };

  CompareArguments compare;
  add_compare_options(*app.add_subcommand("compare", "Compare two jobs flown over the same design: paired differences per KPI, a page"), compare);
  actions["compare"] = [&] { return run_compare(compare, out, err); };

  ServeArguments serve;
  add_serve_options(*app.add_subcommand("serve", "Serve the results file in a browser and over a JSON API (a live dashboard, pages, submit)"), serve);
  actions["serve"] = [&] { return run_serve(serve, out, err); };

  RegressArguments regress;
  add_regress_options(*app.add_subcommand("regress", "Run a regression suite against a baseline: PASS, DIFF or FAIL per case, a report page"), regress);
  actions["regress"] = [&] { return run_regress(regress, out, err); };

  // An unknown command: say so with the nearest one ("did you mean"), not CLI11's "arguments were
  // not expected".
  if (!arguments.empty() && !arguments.front().empty() && arguments.front().front() != '-' &&
      actions.count(arguments.front()) == 0) {
    std::vector<std::string> commands;
    for (const auto& [name, action] : actions) commands.push_back(name);
    const std::optional<std::string> near = core::nearest_name(arguments.front(), commands);
    std::string list;
    for (const std::string& name : commands) list += (list.empty() ? "" : ", ") + name;
    err << "autogyro: unknown command '" << arguments.front() << "'" << (near ? "; did you mean '" + *near + "'?" : std::string())
        << "\nThe commands: " << list << ". Run 'autogyro --help' for what each does.\n";
    return 2;
  }
  std::vector<std::string> reversed(arguments.rbegin(), arguments.rend());
  try {
    app.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    out << app.help();
    return 0;
  } catch (const CLI::CallForAllHelp&) {
    out << app.help("", CLI::AppFormatMode::All);
    return 0;
  } catch (const CLI::ParseError& error) {
    err << "autogyro: " << error.what() << "\n" << "Run 'autogyro --help' for the commands and options.\n";
    return 2;
  }

  batch::set_progress_quiet(quiet);
  if (show_version) {
    out << version_text();
    return 0;
  }
  for (CLI::App* command : app.get_subcommands()) {
    try {
      return actions.at(command->get_name())();
    } catch (const std::exception& error) {
      err << "autogyro " << command->get_name() << ": " << error.what() << "\n";
      return 2;
    }
  }
  err << "autogyro: no command given\n" << app.help();
  return 2;
}

}  // namespace autogyro::jobs
