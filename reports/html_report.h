// Self-contained HTML reports of a job, read from the results database (engineering-notes A6,
// "What a robustness statistics report usually contains"; the seed paper's figures 6 and 7 for
// one flight).
//
// write_job_report() opens the database with a read-only storage::ResultsReader and writes
//   <out_html>              ONE page: inline CSS, figures as inline SVG (drawn by gnuplot), no
//                           script, no font, image or style sheet from anywhere: it opens offline;
//   <stem>-<table>.csv      every table of the page beside it, where <stem> is out_html without
//                           its extension ("report.html" -> "report-kpi.csv", ...).
//
// The page, by <section id="...">, answer first and provenance last:
//   verdict         (reports/report_page.h's verdict block, first) batch: failed flights with the
//                   Wilson interval of the rate and the reasons with their counts; the tension limit
//                   (the spec's [scenario.metrics] tension_limit_n, else 1500 N): flights above it,
//                   their share with its Wilson interval and the mean time above it with its t
//                   interval of the seconds flown; flights below mu_min; per law flown the settled
//                   deficit (mean over levels) below the true and the constrained maximum with t
//                   intervals; then a table per law and level (CSV verdict-levels): true beta|zmax and
//                   z_max, constrained beta_c and z_c, flown pitch, settled deficits with intervals,
//                   settled time above the limit. One flight: the same numbers of the flight.
//                   State fail when a flight failed or exceeded the tension limit, else pass.
//                   A job that compares values (several laws, or any "each" key's values:
//                   reports/law_notes.h compared_values) opens instead with the better value on the
//                   settled deficit below the constrained maximum, the time above the tension limit
//                   and the failure rate, with paired differences (runs paired by seed) and their
//                   intervals, and where it loses (a KPI, a level); the pooled figures follow,
//                   labelled. Its KPI, failure, per-level, distribution, band and sensitivity tables
//                   and figures are per value, never pooled.
//   side-by-side    (a paired job: a [[vary]] distribution = "each", found from the runs by
//                   reports/comparison.h): one column per value (combination) of the compared keys;
//                   rows runs, failed runs (count, rate with its Wilson interval) and the mean with
//                   its t interval of each metric of comparison_metrics() that is stored; a table of
//                   paired differences against the first column; one figure of the per-level
//                   settled deficit per column.
//   run             (a job of one run, or ReportOptions::run_index) the seed's figure set from the
//                   run's stored series, each with what it is judged against: altitude vs pitch
//                   coloured by time over the equilibrium curves z(beta) of each level
//                   (ReportOptions::equilibrium_curves) with each level's true and constrained
//                   maximum; estimated beta|zmax and pitch / beta_ref beside the true beta|zmax and
//                   beta_c per level; wind and mean wind; a_hat, b_hat, c_hat; e_zmax; altitude with
//                   z_max_true; braking torques as 10 s running means per rotor; rotor thrusts;
//                   tether tension with its limit; rotor speeds; mu_1 against the band outside
//                   mu_min..mu_max (14 figures when every channel is stored; a missing channel gives
//                   a note instead), then the run's metrics and solver statistics.
//   kpi, further-metrics   (run_count > 1) per metric: n, missing, mean with its Student-t CI,
//                   sd, min, P5, P50, P95, P99 with distribution-free order-statistic CIs, max.
//   failures        failure rates with Wilson intervals: any failure (run status 'failed'), each
//                   failed_* flag, and tension above its limit (time_above_tension_limit_s > 0);
//                   then the failure reasons with their counts.
//   levels          per wind level K: the level_K_* metrics summarised over the runs.
//   bands           P5-P50-P95 over all finished runs (per law flown) of altitude (with the median
//                   true z_max), pitch (with beta_ref and the median true beta|zmax and beta_c per
//                   level) and tension (with the limit) against time (3 figures).
//   distributions   histogram and exceedance curve (log y) of tension_max_n (with the limit),
//                   time_above_tension_limit_s and settled_deficit_mean_m (6 figures).
//   laws            what each law flown does, with the job's settled numbers per level.
//   sensitivity     one tornado chart of Spearman's rho of the key KPIs (settled deficit, time above
//                   the tension limit, peak tension) per sampled input that varies, ranked, labelled
//                   with the input's unit and each bar's p-value (exact, Edgeworth or t: see
//                   reports/statistics.h); a narrow table (5 KPIs; the CSV has all) and scatter
//                   plots of the 4 strongest pairs.
//   inputs          the sampled parameters (keys of run.parameters_json): n, min, mean, max, sd.
//   worst-runs      the ReportOptions::worst_run_count runs with the largest altitude deficit and
//                   the largest tension, each with the command that replays it:
//                   autogyro replay <job> <run> --db <db> --out replay-<job>-<run>
//   runs            one row per run: seed, status, attempts, wall time, failure reason.
//   campaign        (kind campaign) a notice only: `autogyro report` writes a campaign's own page
//                   (reports/campaign_report.h, built on reports/report_page.h).
//   provenance      job id, name, kind, status counts, every provenance_json field, wall times,
//                   the report's own generation time and gnuplot version, and the spec (escaped).
// The header counts the runs finished, done, failed and pending.
//
// Large jobs: the page lists the first 200 runs (the runs CSV has all), plots at most 4000 points
// per curve (min/max per bucket for time series, so peaks survive; every k-th run in scatter plots,
// failed runs always; the upper tail of exceedance curves in full).
//
// Statistics are over every finished run (status done or failed) with a finite stored value of
// the metric: failed runs' partial metrics are included, so tails are not made optimistic by
// leaving crashes out; "missing" counts finished runs without a finite value. Tables show 4
// significant digits; the CSV files carry each number with 17 (the stored double exactly).
//
// CSV files (header row, RFC 4180 quoting; "" for a missing value, "inf" / "-inf" for an interval
// end the data cannot bound at this n):
//   provenance       field,value
//   runs             run_index,seed,status,attempts,wall_time_s,failure_reason,parameters_json,
//                    <every parameter>,<every metric>
//   metrics          (run section) metric,unit,value          solver  (run section) field,value
//   kpi, further-metrics
//                    metric,unit,n,missing,mean,mean_ci_lower,mean_ci_upper,sd,min,
//                    p5,p5_ci_lower,p5_ci_upper,p5_ci_coverage, (the same for p50, p95, p99),max,
//                    confidence
//   failures         event,count,trials,rate,wilson_lower,wilson_upper,confidence
//   failure-reasons  reason,count,runs
//   inputs           parameter,n,min,mean,max,sd,distinct_values
//   sensitivity      parameter,metric,n,spearman_rho,p_value,p_method
//   verdict-levels   mode,level,runs,mean_wind_m_s,beta_max_deg,z_max_m,beta_constrained_deg,
//                    z_constrained_m,pitch_mean_deg,altitude_deficit_mean_m (with _ci_lower/_upper),
//                    constrained_deficit_mean_m (with _ci_lower/_upper),
//                    settled_time_above_tension_limit_s,confidence
//   levels           level,mean_wind_m_s,metric,unit,n,mean,sd,p5,p50,p95,max
//   worst-runs       criterion,rank,run_index,seed,value,status,failure_reason,parameters_json,
//                    replay_command
//   side-by-side     quantity,unit,column,count,n,value,ci_lower,ci_upper,confidence (quantity runs:
//                    count = runs, n = finished; failed_runs: count = failed, value = rate with the
//                    Wilson interval; a metric: n runs with a value, value = mean, t interval)
//   side-by-side-differences
//                    metric,unit,column,baseline,n_pairs,mean_difference,ci_lower,ci_upper,confidence
//
// Errors: ReportError for a database file that does not exist, a job that is not in it, a run
// index not in the job, or an output file that cannot be written; storage::StorageError (its
// what() names the file) for a database that is unreadable, corrupt or not an autogyro results
// file. Nothing is written when the job or the database is refused. A figure gnuplot cannot
// draw does not stop the report: the page shows the message in its place and ReportFiles::warnings
// lists it.
//
// Thread safety: write_job_report() may run concurrently for different output files (each call
// opens its own reader; figures are drawn by parallel gnuplot processes of its own).
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace autogyro::reports {

class ReportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr int kMaximumScatterPlots = 40;

// The quasi-static equilibria z(beta) at one wind level's mean wind for the job's nominal
// parameters (free rotors), drawn behind the flown z-beta trajectory. The caller computes them
// (jobs/report_command.cc, with core's trim through a core::ModelCache); a page without them
// still draws the trajectory and each level's true maximum.
struct EquilibriumCurve {
  int level = 0;                   // 1-based wind level
  double wind_m_s = 0.0;           // the level's mean wind
  std::vector<double> pitch_deg;   // ascending
  std::vector<double> altitude_m;  // per pitch; NaN where there is no equilibrium
  // The same level's curve with the tether's air load left out (drawn dotted beside the flown
  // model's when the parameters have one: jobs/report_command.h).
  bool without_tether_air_load = false;
};

struct ReportOptions {
  // Also draw the single-run figure set of this run (a job of one run always gets run 0's).
  std::optional<std::int64_t> run_index;
  double confidence = 0.95;         // two-sided level of every interval, in (0, 1)
  int worst_run_count = 5;          // rows per criterion in worst-runs, >= 1
  std::string replay_database;      // the --db shown in replay commands ("": the db_path given)
  int plot_threads = 0;             // parallel gnuplot processes (0: hardware threads, at most 8)
  std::vector<EquilibriumCurve> equilibrium_curves;  // per level; empty: none drawn
  std::string generator = "autogyro report";         // who wrote the page, for its footer
  bool show_replay = true;  // false: no replay commands (a page from a temporary results file)
  // Non-empty: the page of one flight of this scenario file (simulate --report), titled by the
  // scenario, without the temporary job's id, counts, times or results file.
  std::string flight_scenario;
};

struct ReportFiles {
  std::string html_path;
  std::vector<std::string> csv_paths;  // in the order of the page
  int figure_count = 0;                // inline SVG figures drawn
  std::vector<std::string> warnings;   // figures not drawn, with gnuplot's message
};

// Writes the page and its CSV tables (see the top of this file); returns their paths.
// @throws ReportError, storage::StorageError as described above; std::invalid_argument for
//   options out of range.
ReportFiles write_job_report(const std::string& db_path, std::int64_t job_id, const std::string& out_html,
                             const ReportOptions& options = {});

// The CSV path of `table` beside `out_html`: stem + "-" + table + ".csv".
std::string csv_path_for(const std::string& out_html, const std::string& table);

// Text for HTML element content and attribute values: & < > " ' escaped.
std::string html_escape(std::string_view text);

}  // namespace autogyro::reports
