// `autogyro compare JOB_A JOB_B [--db FILE] --out FILE.html [--confidence C]`: the paired
// comparison page of two jobs flown over the same design (reports/job_comparison.h), e.g. the
// seed law's job (A) against a tracking law's job (B). The limits drawn on the distributions come
// from each job's stored spec ([scenario.metrics] tension_limit_n, mu_min, mu_max). Prints the
// page's headline, one line per KPI and the paths written.
//
// Exit codes: 0 the page was written; 2 for jobs whose designs differ (the message names the run
// count, seed or parameter that differs and both values), a missing job or database, the same job
// twice, or an output that cannot be written, with the reason on stderr.
//
// Thread safety: run_compare() is a plain function; it opens its own read-only connection.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "reports/job_comparison.h"

namespace CLI {
class App;
}

namespace autogyro::jobs {

struct CompareArguments {
  std::int64_t job_a = 0;
  std::int64_t job_b = 0;
  std::string database_path = "autogyro.db";
  std::string out_html;
  double confidence = 0.95;
  std::vector<std::string> allow_different;  // --allow-different: spec keys the jobs may differ in
};

void add_compare_options(CLI::App& command, CompareArguments& arguments);
int run_compare(const CompareArguments& arguments, std::ostream& out, std::ostream& err);

// One key in which two specs differ: the dotted TOML key ("scenario.controller.mode",
// "vary[1].high") and its value in each ("(absent)" where one lacks it).
struct SpecDifference {
  std::string key, a, b;
};
// Every key in which the two spec texts differ, [job] name excepted, in key order; none when
// either text is not TOML.
std::vector<SpecDifference> spec_differences(const std::string& spec_a, const std::string& spec_b);

// The page `compare` writes (planned by the caller), with the limits of both stored specs drawn
// and the keys in which the specs differ listed; `autogyro serve` builds its comparison pages
// with it.
// @throws std::invalid_argument when the specs differ in a key not in `allowed` (a key, or a table
//   that holds it: "scenario.controller" allows every key under it), naming each key with both
//   values; reports::DesignMismatch, reports::ReportError, storage::StorageError as
//   reports/job_comparison.h.
reports::JobComparisonResult write_comparison_page(const std::string& database_path, std::int64_t job_a, std::int64_t job_b,
                                                   const std::string& out_html, double confidence, int plot_threads = 0,
                                                   const std::vector<std::string>& allowed = {});

// The limits of a stored job spec's [scenario.metrics] for the KPIs they bound, labelled with
// `who` ("A", "B"); none when the text is not a job spec this program reads.
std::vector<reports::KpiLimit> limits_of_spec(const std::string& spec_text, const std::string& who);

}  // namespace autogyro::jobs
