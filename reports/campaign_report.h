// The report page of a tuning campaign (a job of kind 'campaign', optimize/campaign.h), read
// from the results database: `autogyro report JOB` writes it instead of the batch page when JOB is
// a campaign. Self-contained HTML (inline CSS, gnuplot SVG figures, no script) with every table
// also as CSV beside it (<stem>-<table>.csv, reports/report_page.h).
//
// The page, by <section id="...">, with its CSV tables, in this order:
//   verdict      first (page::ReportPage::verdict()): the best gains against the reference out of
//                sample and in sample - the paired per-seed difference of the objective metric
//                with its Student-t interval and n, significant or not - and every constraint
//                against the limit applied to it (in sample the limit less its margin), met or
//                not. pass: significantly better out of sample, constraints met, campaign done;
//                fail: a constraint not met (or no feasible point), or significantly worse; warn
//                otherwise; info before any training evaluation.
//   best, progress, evaluations (below), then
//   provenance   last: the campaign job, evaluation and flight counts, wall times, the provenance
//                stored at creation (git commit, library versions), the spec text. provenance.csv
//
// Figures: axis labels carry units; stand-in values (an invalid evaluation, a statistic at or
// above its failure value) are drawn as triangles at the top edge of the axis, which the real
// points and the limits set, never at their value. Gains print in shortest round-trip form; the
// evaluations.csv constraint columns are ConstraintSpec::column_name() ("tension_max_n_p95").
//
//   progress     the objective against evaluation index (marked by stage and feasibility, with the
//                best feasible objective so far in each stage), each constraint's statistic
//                against evaluation index with its limit (and the in-sample limit when a margin
//                applies), and the decision variables normalised to their bounds (0 = lower,
//                1 = upper; linear in log|x| for log-scaled variables).
//   best         the best gains (per variable: bounds, scale, initial, reference, best);
//                best-gains.csv. The best and the reference gains in sample (the last stage's
//                seeds) and out of sample (the validation seeds): the objective's statistic, the
//                mean of the objective metric with its confidence interval, the paired difference
//                best - reference with its interval, each constraint's statistic against its limit
//                and its metric's mean with an interval, failed flights; comparison.csv. A figure
//                of the per-seed objective metric, best against reference, with y = x;
//                validation-samples.csv (or in-sample-samples.csv without validation).
//   evaluations  every evaluation: index, stage, seed set, gains, objective, constraints,
//                feasible, failures, status, message, wall time; evaluations.csv.
//
// Numbers: the per-seed samples are rebuilt from the stored flights (evaluation_from_record(), so
// failed flights carry the spec's failure values exactly as in the optimisation); intervals are
// Student-t intervals (reports/statistics.h) at the requested confidence; nothing is simulated.
// Which evaluation is the best: the validation stage's evaluation that is not the reference point
// (its in-sample twin on the last stage); without validation the best of the last stage by the
// campaign's order (better_evaluation()), leaving out the reference evaluation that the campaign
// adds after its optimisation (the stage's last evaluation when it is the reference point).
//
// The stored spec is TOML, which reports/ does not parse: the caller hands in a reader that turns
// the spec text into the campaign's typed options and reference gains (jobs/campaign_spec.h has
// campaign_definition_reader()).
//
// Errors: reports::ReportError for a missing database, a job that is not in it or is not a
// campaign, a stored spec this program cannot parse, or an output that cannot be written;
// storage::StorageError for an unreadable database. Nothing is written when the job is refused.
//
// Thread safety: a plain function; it opens its own read-only connection.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "optimize/tuning_options.h"
#include "reports/html_report.h"

namespace autogyro::reports {

// What the page needs to know of a campaign beyond the database: its typed options and the
// reference gains (one per variable) the winner is compared with.
struct CampaignDefinition {
  optimize::TuningOptions options;
  std::vector<double> reference_gains;
};
// Reads a stored spec text (source: a name for messages). @throws on a spec it cannot read.
using CampaignSpecReader = std::function<CampaignDefinition(const std::string& spec_text, const std::string& source)>;

struct CampaignReportOptions {
  double confidence = 0.95;  // two-sided level of every interval, in (0, 1)
  int plot_threads = 0;      // parallel gnuplot processes (0: hardware threads, at most 8)
};

ReportFiles write_campaign_report(const std::string& db_path, std::int64_t job_id, const std::string& out_html,
                                  const CampaignSpecReader& read_spec, const CampaignReportOptions& options = {});

}  // namespace autogyro::reports
