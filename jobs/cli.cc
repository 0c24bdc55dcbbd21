#include "jobs/cli.h"

#include <CLI/CLI.hpp>
#include <exception>
#include <functional>
#include <map>
#include <ostream>

#include "core/parameters.h"
#include "jobs/equilibrium_command.h"
#include "jobs/provenance.h"
#include "jobs/replay_command.h"
#include "jobs/simulate_command.h"

namespace autogyro::jobs {
namespace {

// Subcommands that later work fills in; until then they say so and exit 2.
struct PlannedCommand {
  const char* name;
  const char* description;
};
constexpr PlannedCommand kPlanned[] = {
    {"run", "submit a job spec and work it to the end"},
    {"submit", "store a job spec in the database and print its id"},
    {"worker", "claim and execute pending runs"},
    {"status", "show run counts per job"},
    {"tune", "run a gain-tuning campaign with NLopt"},
    {"report", "write a self-contained HTML report of a job"},
    {"regress", "run the nightly regression suite against a baseline"},
};

}  // namespace

int run_cli(const std::vector<std::string>& arguments, std::ostream& out, std::ostream& err) {
  CLI::App app{"autogyro: batch Monte Carlo and optimisation for tethered multirotor autogyros", "autogyro"};
  app.set_help_all_flag("--help-all", "Show help for every subcommand");
  bool show_version = false;
  app.add_flag("--version", show_version, "Print the version, git commit and library versions");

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

  ReplayArguments replay;
  CLI::App* replay_command = app.add_subcommand("replay", "Rerun one stored run and compare it with its stored results, bit for bit");
  add_replay_options(*replay_command, replay);
  actions["replay"] = [&] { return run_replay(replay, out, err); };
  for (const PlannedCommand& planned : kPlanned) {
    CLI::App* command = app.add_subcommand(planned.name, planned.description);
    command->allow_extras();
    const std::string name = planned.name;
    actions[name] = [name, &err] {
      err << "autogyro " << name << ": not built yet in this version\n";
      return 2;
    };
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
