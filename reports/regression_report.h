// The report page of one regression run (`autogyro regress`): one self-contained HTML page (inline
// CSS, figures as inline SVG drawn by gnuplot, no script, nothing loaded from anywhere) and every
// table as CSV beside it (<stem>-<table>.csv, see csv_path_for in reports/html_report.h).
//
// The page, by <section id="...">:
//   summary      the overall verdict, counts, suite and baseline names
//   provenance   the baseline's and the current run's provenance side by side (git commit,
//                library versions, host, threads, assertions on or off, suite hash)
//   cases        one row per case: verdict, kind, job id, compared quantities, worst relative
//                difference, bitwise identical, message
//   quantities   every compared result quantity (and failure rate): case, name, baseline,
//                current, difference, tolerance, verdict, note
//   cost         steps, RHS evaluations and compute time per case: baseline, current, ratio,
//                allowed increase, verdict
//   plots        relative difference |cur - base| / |base| per quantity (log scale; exact
//                matches drawn at 1e-17), and cost ratios current / baseline per case
//
// The page is built by reports/report_page's ReportPage, like every page. CSV tables in the one
// format of reports/csv.h (header row, RFC 4180 quoting, shortest round-trip numbers, "" for
// NaN): provenance (source,field,value), cases (case,kind,verdict,job_id,quantities,
// worst_name,worst_relative,bitwise_identical,message), quantities (case,name,category,baseline,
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

RegressionReportFiles write_regression_report(const storage::RegressionRecord& regression, const std::string& out_html);

}  // namespace autogyro::reports
