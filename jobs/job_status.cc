#include "jobs/job_status.h"

#include <fmt/format.h>

#include <cmath>
#include <ctime>

#include "batch/progress.h"
#include "jobs/campaign_spec.h"

namespace autogyro::jobs {
namespace {

nlohmann::json optional_number(const std::optional<double>& value) {
  return value && std::isfinite(*value) ? nlohmann::json(*value) : nlohmann::json(nullptr);
}

nlohmann::json optional_time(const std::optional<double>& value) {
  return value ? nlohmann::json(iso8601_utc(*value)) : nlohmann::json(nullptr);
}

// 3 significant digits, without an exponent below 10^6: "0.167", "30", "1090".
std::string rounded(double value) {
  return std::fabs(value) >= 100 && std::fabs(value) < 1e6 ? fmt::format("{:.0f}", value) : fmt::format("{:.3g}", value);
}

std::string lease_text(const RunLeaseStatus& lease) {
  std::string state;
  switch (lease.state) {
    case batch::LeaseOwnerState::kAlive: state = "alive (its process runs on this host)"; break;
    case batch::LeaseOwnerState::kGone:
      state = "DEAD (no such process on this host; the next claim requeues the run)";
      break;
    case batch::LeaseOwnerState::kUnknown:
      state = lease.lease_left_s >= 0 ? "another host: alive while it renews its lease"
                                      : "another host: presumed dead (its lease expired)";
      break;
  }
  const std::string expiry = lease.lease_left_s >= 0 ? fmt::format("lease expires in {:.0f} s", lease.lease_left_s)
                                                     : fmt::format("lease expired {:.0f} s ago", -lease.lease_left_s);
  const std::string running = lease.running_for_s ? fmt::format(", running for {}", batch::format_duration(*lease.running_for_s)) : "";
  return fmt::format("run {}: {} (attempt {}{}): {}, {}", lease.run_index, lease.owner, lease.attempt, running, state, expiry);
}

CampaignProgress campaign_progress(storage::ResultsReader& reader, const storage::JobSummary& summary, double now_s) {
  CampaignProgress progress;
  const std::vector<storage::CampaignEvaluationRecord> evaluations = reader.campaign_evaluations(summary.job.id);
  progress.evaluations = static_cast<std::int64_t>(evaluations.size());
  const std::optional<CampaignSpec> spec = stored_campaign_spec(reader, summary.job.id);  // none: no budget, the stored limits
  if (spec) {
    for (const std::int64_t cap : spec->max_evaluations) progress.budget += cap;
    progress.objective_name = spec->objective.describe();
  }
  std::optional<double> first_at;
  for (const storage::CampaignEvaluationRecord& evaluation : evaluations) {
    if (!first_at) first_at = evaluation.created_at;
    progress.last_evaluation_at = evaluation.created_at;
    if (!evaluation.feasible || evaluation.status == "invalid" || !std::isfinite(evaluation.objective)) continue;
    ++progress.feasible;
    if (!progress.best_objective || evaluation.objective < *progress.best_objective) {
      progress.best_objective = evaluation.objective;
      progress.best_index = evaluation.evaluation_index;
      progress.best_constraints = evaluation.constraints;
      const std::vector<double> applied = applied_constraint_limits(spec ? &*spec : nullptr, evaluation);
      for (std::size_t c = 0; c < applied.size(); ++c) progress.best_constraints[c].limit = applied[c];
    }
  }
  const std::int64_t left = progress.budget - progress.evaluations;
  if (summary.job.status == storage::JobStatus::kActive && left > 0 && progress.evaluations > 0 && first_at) {
    const double elapsed = std::max(now_s, *progress.last_evaluation_at) - *first_at;
    if (elapsed > 0) progress.eta_s = elapsed / static_cast<double>(progress.evaluations) * static_cast<double>(left);
  }
  return progress;
}

}  // namespace

std::string iso8601_utc(double seconds_since_epoch) {
  if (!std::isfinite(seconds_since_epoch)) return "-";
  const std::time_t whole = static_cast<std::time_t>(std::floor(seconds_since_epoch));
  std::tm utc{};
  if (gmtime_r(&whole, &utc) == nullptr) return "-";
  return fmt::format("{:04}-{:02}-{:02}T{:02}:{:02}:{:02}Z", utc.tm_year + 1900, utc.tm_mon + 1, utc.tm_mday, utc.tm_hour,
                     utc.tm_min, utc.tm_sec);
}

JobStatusReport job_status(storage::ResultsReader& reader, const storage::JobSummary& summary, double now_s,
                           const LivenessCheck& liveness) {
  if (summary.job.kind == storage::JobKind::kCampaign) {
    JobStatusReport report;
    report.summary = summary;
    report.campaign = campaign_progress(reader, summary, now_s);
    report.eta_s = report.campaign->eta_s;
    report.eta_note = summary.job.status != storage::JobStatus::kActive ? "finished"
                      : report.campaign->eta_s                          ? ""
                                                                        : "no evaluation stored yet";
    return report;
  }
  JobStatusReport report;
  report.summary = summary;
  const std::int64_t left = summary.pending + summary.running;
  const storage::JobTiming timing = reader.job_timing(summary.job.id);
  report.finished = timing.finished;
  report.started_at = timing.first_started_at;
  if (left == 0 && timing.last_finished_at) report.finished_at = timing.last_finished_at;
  if (report.started_at) {
    const double end = report.finished_at ? *report.finished_at : now_s;
    report.elapsed_s = std::max(end - *report.started_at, 0.0);
  }
  if (report.elapsed_s && *report.elapsed_s > 0 && timing.finished > 0) {
    report.runs_per_hour = 3600.0 * static_cast<double>(timing.finished) / *report.elapsed_s;
    if (timing.simulated_runs > 0) report.simulated_per_wall_s = timing.simulated_s / *report.elapsed_s;
  }
  if (timing.simulated_runs > 0 && timing.run_wall_time_s > 0) {
    report.simulated_per_compute_s = timing.simulated_s / timing.run_wall_time_s;
  }
  report.failure_reasons = reader.failure_reasons(summary.job.id);

  bool someone_working = false;
  for (const storage::LeaseRecord& lease : reader.leases(summary.job.id)) {
    RunLeaseStatus status;
    status.run_index = lease.run_index;
    status.owner = lease.lease_owner;
    status.state = liveness ? liveness(lease.lease_owner) : batch::lease_owner_state(lease.lease_owner);
    status.lease_left_s = lease.lease_expires_at - now_s;
    status.attempt = lease.attempts;
    if (lease.started_at) status.running_for_s = std::max(now_s - *lease.started_at, 0.0);
    if (status.state == batch::LeaseOwnerState::kAlive ||
        (status.state == batch::LeaseOwnerState::kUnknown && status.lease_left_s >= 0)) {
      someone_working = true;
    }
    report.leases.push_back(std::move(status));
  }

  if (left == 0) {
    report.eta_s = 0;
    report.eta_note = "nothing left";
  } else if (summary.job.status == storage::JobStatus::kCancelled && summary.running == 0) {
    report.eta_note = "cancelled (autogyro resume requeues)";
  } else if (!someone_working) {
    report.eta_note = summary.running > 0 ? "the workers holding its runs are dead; start one: autogyro worker"
                                          : "no worker holds a run; start one: autogyro worker";
  } else if (!report.runs_per_hour) {
    report.eta_note = "no run finished yet";
  } else {
    report.eta_s = static_cast<double>(left) * 3600.0 / *report.runs_per_hour;
  }
  return report;
}

std::string format_job_status(const JobStatusReport& report) {
  const storage::JobSummary& s = report.summary;
  std::string text = fmt::format("job {} '{}' ({}, {}): {} runs: {} pending, {} running, {} done, {} failed, {} cancelled\n",
                                 s.job.id, s.job.name, storage::to_string(s.job.kind), storage::to_string(s.job.status),
                                 s.job.run_count, s.pending, s.running, s.done, s.failed, s.cancelled);
  if (report.campaign) {
    const CampaignProgress& c = *report.campaign;
    text = fmt::format("job {} '{}' (campaign, {}): {} of {} evaluations{}\n", s.job.id, s.job.name,
                       storage::to_string(s.job.status), c.evaluations, c.budget > 0 ? std::to_string(c.budget) : "?",
                       c.budget > 0 ? " (the budget; the optimiser may stop earlier)" : "");
    if (c.best_objective) {
      text += fmt::format("  best feasible so far: evaluation {}, objective {} = {}; {} of {} evaluations feasible\n",
                          *c.best_index, c.objective_name.empty() ? "objective" : c.objective_name, rounded(*c.best_objective),
                          c.feasible, c.evaluations);
      for (const storage::CampaignConstraintValue& constraint : c.best_constraints) {
        text += fmt::format("    {} = {} (limit {}: {})\n", constraint.name, rounded(constraint.value), rounded(constraint.limit),
                            constraint.value <= constraint.limit ? "met" : "NOT met");
      }
    } else {
      text += fmt::format("  no feasible evaluation yet ({} stored)\n", c.evaluations);
    }
    if (c.eta_s) text += fmt::format("  ETA {} for {} evaluations left at the rate so far\n", batch::format_duration(*c.eta_s), c.budget - c.evaluations);
    return text + fmt::format("  its page: autogyro report {}\n", s.job.id);
  }
  const std::int64_t left = s.pending + s.running;
  const std::string elapsed = batch::format_duration(report.elapsed_s.value_or(NAN));
  if (report.finished_at) {
    text += fmt::format("  finished {}; started {}, {} elapsed\n", iso8601_utc(*report.finished_at),
                        iso8601_utc(report.started_at.value_or(NAN)), elapsed);
  } else {
    text += report.eta_s && left > 0
                ? fmt::format("  ETA {} for {} run{} left", batch::format_duration(*report.eta_s), left, left == 1 ? "" : "s")
                : fmt::format("  ETA unknown: {}", report.eta_note);
    text += report.started_at ? fmt::format("; started {}, running for {}\n", iso8601_utc(*report.started_at), elapsed)
                              : std::string("; not started\n");
  }
  if (report.runs_per_hour) {
    text += fmt::format("  throughput {} runs/h", rounded(*report.runs_per_hour));
    if (report.simulated_per_wall_s) text += fmt::format(", {} simulated s per wall s", rounded(*report.simulated_per_wall_s));
    if (report.simulated_per_compute_s) {
      text += fmt::format(" ({} per compute s of a run)", rounded(*report.simulated_per_compute_s));
    }
    text += "\n";
  }
  if (!report.failure_reasons.empty()) {
    text += "  failure reasons:\n";
    for (const auto& [reason, count] : report.failure_reasons) {
      text += fmt::format("    {:>5} x {}\n", count, reason.empty() ? "(no reason stored)" : reason);
    }
  }
  for (const RunLeaseStatus& lease : report.leases) text += "  " + lease_text(lease) + "\n";
  return text;
}

nlohmann::json job_status_json(const JobStatusReport& report) {
  const storage::JobSummary& s = report.summary;
  nlohmann::json job = {{"id", s.job.id},           {"name", s.job.name},         {"kind", storage::to_string(s.job.kind)},
                        {"status", storage::to_string(s.job.status)},             {"runs", s.job.run_count},
                        {"pending", s.pending},     {"running", s.running},       {"done", s.done},
                        {"failed", s.failed},       {"cancelled", s.cancelled},   {"created_at", s.job.created_at},
                        {"spec_hash", s.job.spec_hash}, {"job_seed", s.job.job_seed}};
  job["created_at_utc"] = iso8601_utc(s.job.created_at);
  job["started_at"] = optional_number(report.started_at);
  job["started_at_utc"] = optional_time(report.started_at);
  job["finished_at"] = optional_number(report.finished_at);
  job["finished_at_utc"] = optional_time(report.finished_at);
  job["elapsed_s"] = optional_number(report.elapsed_s);
  job["runs_per_hour"] = optional_number(report.runs_per_hour);
  job["simulated_s_per_wall_s"] = optional_number(report.simulated_per_wall_s);
  job["simulated_s_per_compute_s"] = optional_number(report.simulated_per_compute_s);
  job["eta_s"] = optional_number(report.eta_s);
  job["eta_note"] = report.eta_note;
  nlohmann::json reasons = nlohmann::json::array();
  for (const auto& [reason, count] : report.failure_reasons) reasons.push_back({{"reason", reason}, {"count", count}});
  job["failure_reasons"] = reasons;
  nlohmann::json leases = nlohmann::json::array();
  for (const RunLeaseStatus& lease : report.leases) {
    leases.push_back({{"run_index", lease.run_index},
                      {"owner", lease.owner},
                      {"owner_state", batch::to_string(lease.state)},
                      {"lease_left_s", lease.lease_left_s},
                      {"attempt", lease.attempt},
                      {"running_for_s", optional_number(lease.running_for_s)}});
  }
  job["running_runs"] = leases;
  if (report.campaign) {
    const CampaignProgress& c = *report.campaign;
    nlohmann::json constraints = nlohmann::json::array();
    for (const storage::CampaignConstraintValue& constraint : c.best_constraints) {
      constraints.push_back({{"name", constraint.name},
                             {"value", optional_number(constraint.value)},
                             {"limit", constraint.limit},
                             {"met", constraint.value <= constraint.limit}});
    }
    job["campaign"] = {{"evaluations", c.evaluations},
                       {"budget", c.budget},
                       {"feasible", c.feasible},
                       {"objective", c.objective_name},
                       {"best_index", c.best_index ? nlohmann::json(*c.best_index) : nlohmann::json(nullptr)},
                       {"best_objective", optional_number(c.best_objective)},
                       {"best_constraints", constraints},
                       {"last_evaluation_at", optional_number(c.last_evaluation_at)},
                       {"eta_s", optional_number(c.eta_s)}};
  }
  return job;
}

}  // namespace autogyro::jobs
