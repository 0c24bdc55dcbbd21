#include "jobs/tune_campaign.h"

#include <nlohmann/json.hpp>

#include "jobs/build_info.h"
#include "jobs/provenance.h"

namespace autogyro::jobs {

optimize::CampaignProblem campaign_problem(const CampaignSpec& spec) {
  optimize::CampaignProblem problem;
  problem.options = &spec;
  problem.source = spec.source;
  problem.text = spec.text;
  problem.hash = spec.hash;
  if (spec.text_hash != spec.hash) problem.former_hashes = {spec.text_hash};  // campaigns stored before the canonical hash
  nlohmann::json provenance = base_provenance();
  provenance["spec_file"] = spec.source;
  provenance["spec_sha256"] = spec.hash;            // of the canonical form (jobs/campaign_spec.h)
  provenance["spec_text_sha256"] = spec.text_hash;  // of the text as written
  problem.provenance_json = provenance.dump();
  problem.reference_gains = reference_point(spec);
  problem.scenario_for_point = [&spec](const std::vector<double>& point, std::uint64_t run_seed) {
    return scenario_for_point(spec, point, run_seed);
  };
  return problem;
}

optimize::CampaignSummary run_campaign(const CampaignSpec& spec, storage::ResultsStore& store,
                                       const optimize::CampaignOptions& options) {
  return optimize::run_campaign(campaign_problem(spec), store, options);
}

}  // namespace autogyro::jobs
