// `autogyro report JOB [--db FILE] --out report.html [--run N] [--confidence C]`: writes the
// self-contained HTML report of a stored job and its CSV tables beside it (reports/html_report.h;
// for a tuning campaign, a job of kind 'campaign', the campaign page of reports/campaign_report.h),
// then prints the path of the page and of every CSV file. --run is refused for a campaign.
//
// Exit codes: 0 the report was written (figures gnuplot could not draw are listed on stderr and
// marked in the page); 2 for an unknown job or run, a database that is missing or unreadable, or
// an output that cannot be written, with the reason on stderr.
//
// Thread safety: run_report() is a plain function; it opens its own read-only connection.
#pragma once

#include <optional>

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "core/closed_loop.h"
#include "core/model_cache.h"
#include "reports/html_report.h"

namespace CLI {
class App;
}

namespace autogyro::jobs {

struct ReportArguments {
  std::int64_t job_id = 0;
  std::string database_path = "autogyro.db";
  std::string out_html;           // --out: the page; CSV files go beside it
  std::int64_t run_index = -1;    // --run: also the single-flight figure set of this run (-1: none)
  double confidence = 0.95;       // --confidence: two-sided level of every interval
};

void add_report_options(CLI::App& command, ReportArguments& arguments);

// The quasi-static equilibria z(beta) of `scenario`'s parameters and fidelity (free rotors,
// core/trim.h through the cache's tracking map) at each wind level's mean wind, on the pitch grid
// 2..20 deg in 1 deg steps: what the job page draws behind the flown z-beta trajectory. `level_winds`
// are the levels' mean winds in order (level 1 first). Levels whose trim fails are left out (a
// page without them still renders); never throws for a trim failure.
std::vector<reports::EquilibriumCurve> equilibrium_curves(const core::ClosedLoopScenario& scenario,
                                                          const std::vector<double>& level_winds, core::ModelCache& cache);
// The page `report` writes (planned by the caller, storage/output_files.h): the campaign page for
// a tuning campaign, else the job page with its equilibrium curves (and, with `run_index`, that
// run's figures). `autogyro serve` builds its pages with it.
// @throws std::invalid_argument for --run of a campaign; reports::ReportError, storage::StorageError
//   as reports/html_report.h and reports/campaign_report.h.
reports::ReportFiles write_report_page(const std::string& database_path, std::int64_t job_id, const std::string& out_html,
                                       std::optional<std::int64_t> run_index, double confidence, int plot_threads = 0);

int run_report(const ReportArguments& arguments, std::ostream& out, std::ostream& err);

}  // namespace autogyro::jobs
