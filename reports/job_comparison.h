// The comparison page of two jobs flown over the same design (`autogyro compare JOB_A JOB_B`):
// e.g. the seed law's job against a tracking law's job, both with the same run count, seeds and
// sampled parameters. Runs are paired by run index (the same design point in both jobs); for
// every KPI the page gives the paired differences B - A with a paired Student-t interval of
// their mean (n = the pairs with a finite value in both, done runs only), the overlaid empirical
// distributions of A and B with the limits they are judged against, and which job is better on
// which KPI, significantly or not. Self-contained HTML (reports/report_page.h), tables as CSV.
//
// The page, by <section id="...">, with its CSV tables:
//   verdict      first: per KPI, better / worse / no significant difference, with the mean
//                paired difference and its interval; failed runs of each job.   (verdict table)
//   differences  the per-KPI table (kpi, unit, direction, n, mean_a, mean_b, mean_difference,
//                sd_difference, ci_lower, ci_upper, confidence, significant, better) and a
//                figure of every KPI's mean difference with its interval in % of A's mean.
//                                                                              differences.csv
//   distributions per KPI the ECDFs of A and B with their means and the KPI's limits.
//   pairs        every pair: design point (run index), seed, KPI, a, b, b - a.  pairs.csv
//   design       how the designs were matched: run counts, seeds, the parameters both jobs
//                sample (equal in every run), those only one job samples, failed runs.
//   provenance   last: both jobs' identity, status, spec hash, stored provenance and spec text.
//
// Direction: a KPI whose name says less is better (deficits, RMS values, tension, time above a
// limit, saturation) is "better" when B - A is significantly below 0; energy_harvested_j when
// above; other KPIs (mu_min, ...) have no preferred direction: the page says higher or lower.
//
// Errors: DesignMismatch (a ReportError) when the two jobs are not flown over the same design,
// naming what differs (run count, the first run whose seed differs, the first parameter whose
// value differs, with both values); ReportError for a missing database or job, the same job twice,
// or an output that cannot be written; storage::StorageError for an unreadable database.
// Nothing is written when the jobs are refused.
//
// Thread safety: a plain function; it opens its own read-only connection.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "reports/html_report.h"

namespace autogyro::reports {

class DesignMismatch : public ReportError {
 public:
  using ReportError::ReportError;
};

// A limit a KPI is judged against, drawn on its distribution figure (e.g. tension_max_n against
// the scenario's tension limit). The caller reads them from the jobs' specs (reports/ does not
// parse TOML): jobs/compare_command.h.
struct KpiLimit {
  std::string kpi;    // metric name
  double value = 0;   // in the metric's unit
  std::string label;  // "tension limit (job A)"
};

struct JobComparisonOptions {
  double confidence = 0.95;       // two-sided level of every interval, in (0, 1)
  std::vector<KpiLimit> limits;
  // The keys in which the two jobs' specs differ, as "key: A value, B value" lines (plain text),
  // listed in the verdict (jobs/compare_command.h computes them from the stored specs).
  std::vector<std::string> spec_differences;
  int plot_threads = 0;           // parallel gnuplot processes (0: hardware threads, at most 8)
};

// One KPI's paired comparison, as the page shows it (also for tests and the CLI summary).
struct KpiComparison {
  std::string kpi;
  std::string unit;
  int direction = 0;              // -1 lower is better, +1 higher is better, 0 neither
  std::size_t n = 0;              // pairs with a finite value in both jobs
  double mean_a = 0, mean_b = 0;  // over the pairs
  double mean_difference = 0;     // mean of b - a
  double sd_difference = 0;
  double ci_lower = 0, ci_upper = 0;
  bool significant = false;       // the interval excludes 0
  std::string judgement;          // "B better", "B worse", "B higher", "B lower", "no significant difference"
};

struct JobComparisonResult {
  ReportFiles files;
  std::vector<std::string> spec_differences;  // JobComparisonOptions::spec_differences
  std::vector<KpiComparison> kpis;
  std::string headline;
};

// @throws DesignMismatch, ReportError, storage::StorageError as above.
JobComparisonResult write_job_comparison(const std::string& db_path, std::int64_t job_a, std::int64_t job_b,
                                         const std::string& out_html, const JobComparisonOptions& options = {});

}  // namespace autogyro::reports
