// `autogyro equilibrium`: the equilibrium map over wind speeds and pitch angles (the seed's Fig. 3
// as a table), by quasi-static trim or by time-marching the full model.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

namespace CLI {
class App;
}

namespace autogyro::jobs {

struct EquilibriumArguments {
  std::string wind_list = "8,10,12";  // m/s, comma separated
  std::string beta_range = "2:20:0.5";  // deg: start:stop:step, or a comma-separated list
  std::string method = "trim";          // trim | timemarch
  std::vector<std::string> assignments;  // --set name=value
  std::string csv_path;                  // empty: no file
  int threads = 0;                       // timemarch: OpenMP threads (0: all)
};

void add_equilibrium_options(CLI::App& command, EquilibriumArguments& arguments);

// Parses "a,b,c" of numbers, or "start:stop:step" (inclusive of stop within 1e-9 of a step).
// @throws std::invalid_argument naming `option`, the text and what is allowed.
std::vector<double> parse_number_list(const std::string& option, const std::string& text);

// Runs the command; returns the exit code (0, or 1 when a time-marched point failed to settle).
// @throws std::invalid_argument / core::ParameterError for bad input (the CLI exits 2).
int run_equilibrium(const EquilibriumArguments& arguments, std::ostream& out, std::ostream& err);

}  // namespace autogyro::jobs
