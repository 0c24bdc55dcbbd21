// `autogyro simulate SCENARIO.toml --out DIR [--report FILE.html]`: one closed-loop flight, written as
// DIR/timeseries.csv (decimated at the scenario's record period) and DIR/metrics.json; with
// --report also the flight's page (the single-flight job page of reports/html_report.h, with its
// verdict and its tables as CSV beside it), rendered from a temporary results file holding the
// flight as a worker stores it (series every 1 s) that is removed afterwards.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "core/closed_loop.h"

namespace CLI {
class App;
}

namespace autogyro::jobs {

struct SimulateArguments {
  std::string scenario_path;
  std::string out_dir;
  std::vector<std::string> assignments;  // --set model parameter overrides
  long long seed = -1;                   // --seed: the wind seed (-1: the scenario's)
  double duration_s = 0;                 // --duration: override (0: the scenario's)
  std::string report_html;               // --report: the flight's page ("": none)
};

void add_simulate_options(CLI::App& command, SimulateArguments& arguments);

// The files of a flight's folder: timeseries.csv and metrics.json (simulate --out, replay --out).
const std::vector<std::string>& flight_file_names();
// Writes them together into `out_dir` by the output rule (storage/output_files.h): the command
// planned the folder (storage::OutputPlan::folder with flight_file_names()) before the flight.
// @throws storage::OutputRefused if they cannot be written.
void write_flight_files(const std::string& out_dir, const core::ClosedLoopScenario& scenario, const core::ClosedLoopRun& run);

// The flight's verdict as its page gives it: the status and PASS / FAILED first (failure reasons,
// time above the tension limit, mu below its bound), then per level the settled deficits below the
// true and the constrained maxima with those maxima, the pitch (e_zmax only for a law that
// estimates it), and the tension, mu and energy. A quantity the flight does not have is "-".
void print_flight_verdict(const core::ClosedLoopScenario& scenario, const core::ClosedLoopRun& run, std::ostream& out);

// Exit code 0 for a completed flight, 1 for a flight that failed (its files are still written).
int run_simulate(const SimulateArguments& arguments, std::ostream& out, std::ostream& err);

}  // namespace autogyro::jobs
