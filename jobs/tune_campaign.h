// A campaign spec as a tuning campaign: the jobs half of `autogyro tune`. The loop itself (NLopt
// over the decision variables, evaluations on fixed seed sets, storage and resume, validation) is
// optimize/campaign.h; this file hands it what only the spec knows: the spec's text and hash, the
// [scenario] with a point written at the variables' keys (validated as a hand-written scenario),
// the reference gains (the seed paper's or the scenario's) and the provenance (build, libraries).
//
// Thread safety: as run_campaign() in optimize/campaign.h; the problem's scenario function reads
// the spec only.
#pragma once

#include "jobs/campaign_spec.h"
#include "optimize/campaign.h"
#include "storage/results_store.h"

namespace autogyro::jobs {

// The problem of `spec` (which must outlive it): options, text, hash, provenance, reference gains
// and scenario_for_point (jobs/campaign_spec.h).
optimize::CampaignProblem campaign_problem(const CampaignSpec& spec);

// optimize::run_campaign() of campaign_problem(spec).
optimize::CampaignSummary run_campaign(const CampaignSpec& spec, storage::ResultsStore& store,
                                       const optimize::CampaignOptions& options = {});

}  // namespace autogyro::jobs
