// The live pages of `autogyro serve` (jobs/results_service.h): the dashboard (every job and
// campaign with its progress, throughput, ETA, failure reasons and workers, updated in place by
// polling the JSON API with a cursor), a campaign's live page (where the optimiser is: objective
// and constraints per evaluation and the best so far, drawn as the campaign runs) and their
// script. The pages hold no data: the script fetches it from /api/ and writes it with textContent
// (never as HTML), so a hostile job name is shown, not run. They use the report pages' style
// sheet (reports/report_page.h).
//
// Thread safety: pure functions over constant text.
#pragma once

#include <cstdint>
#include <string>

namespace autogyro::reports {

// The dashboard, served at "/". `title` is plain text (escaped here), e.g. the database's name.
std::string dashboard_html(const std::string& title);
// A campaign's live page, served at "/campaigns/<id>".
std::string campaign_live_html(std::int64_t job_id);
// A page of the service without a script (an error, the regression history) in the same frame:
// `title` is plain text (escaped here), `body` HTML sections (the caller escapes).
std::string service_page_html(const std::string& title, const std::string& body);
// The script both pages load from "/static/live.js".
const std::string& live_script();

}  // namespace autogyro::reports
