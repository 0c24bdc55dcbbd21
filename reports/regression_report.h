// The report page of one regression run (`autogyro regress`): one self-contained HTML page (inline
// CSS, figures as inline SVG drawn by gnuplot, no script, nothing loaded from anywhere) and every
// table as CSV beside it (<stem>-<table>.csv, see csv_path_for in reports/html_report.h).
//
// The page, by <section id="...">:
//   verdict      first: the overall verdict and counts, each case that did not pass with its
//                message, each PASS that fails as its baseline, the worst relative difference
//   provenance   the baseline's and the current run's provenance side by side (git commit,
//                library versions, host, threads, assertions on or off, suite hash)
//   cases        one row per case: verdict (PASS marked "fails as baseline" when it is),
//                kind, job id, compared quantities, worst relative difference, bitwise
//                identical, message
//   quantities   every compared result quantity (and failure rate): case, name, baseline,
//                current, difference, tolerance, verdict, note
//   cost         steps, RHS evaluations and compute time per case: baseline, current, ratio,
//                allowed increase, verdict
//   plots        relative difference |cur - base| / |base| per quantity grouped by case (log
//                scale) with each quantity's relative tolerance; exact matches as "identical"
//                markers on a labelled floor line two decades below every other value; and cost
//                ratios current / baseline per case (named) with the allowed increase
//
// The page is built by reports/report_page's ReportPage, like every page. CSV tables in the one
// format of reports/csv.h (header row, RFC 4180 quoting, shortest round-trip numbers, "" for
// NaN): provenance (source,field,value), cases (case,kind,verdict,job_id,quantities,
// worst_name,worst_relative,bitwise_identical,fails_as_baseline,message), quantities (case,name,category,baseline,
// current,difference,tolerance,verdict,note), cost (the same columns, the cost rows only).
// The quantities and cost CSV rows are exactly the regression_quantity rows of the database.
//
// Errors: ReportError for a file that cannot be written. A figure gnuplot cannot draw becomes
// a message on the page and a warning in the result.
//
// Thread safety: different output files may be written concurrently.
#pragma once

#include <string>
#include <vector>

#include "storage/regression_store.h"

namespace autogyro::reports {

struct RegressionReportFiles {
  std::string html_path;
  std::vector<std::string> csv_paths;
  int figure_count = 0;
  std::vector<std::string> warnings;
};

// A PASS that is no success: the case's runs failed now as they did in the baseline (its current
// snapshot has failed runs, or its message starts with "fails as baseline", as
// jobs/regress_compare.h writes it). The page marks it in the verdict and the cases table.
bool fails_as_baseline(const storage::CaseVerdict& verdict);

RegressionReportFiles write_regression_report(const storage::RegressionRecord& regression, const std::string& out_html);

}  // namespace autogyro::reports
