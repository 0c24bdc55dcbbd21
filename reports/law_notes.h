// What each controller mode does and does not do, as a report states it beside its numbers
// (issue 11): the seed's adaptive law is reproduced as published and does not track the maximum
// on this model, and a reader of a batch or flight page must learn that from the page, not only
// from docs/controllers.md.
//
// flown_laws() finds the mode of every run: the run's sampled `controller.mode` (a job that varies
// the mode) or else the spec's `[scenario.controller] mode` / `[controller] mode`, "adaptive" when
// neither names one (the scenario reader's default). law_statement() is the plain-language
// statement for a mode, with the commands that show it.
//
// Thread safety: pure functions.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "storage/results_store.h"

namespace autogyro::reports {

struct FlownLaw {
  std::string mode;                // "adaptive", "map_schedule", ...
  std::vector<std::int64_t> runs;  // run indices, ascending
};

// The modes flown by `runs`, in the order of their first run. A spec that does not parse, or names
// no mode, counts as "adaptive".
std::vector<FlownLaw> flown_laws(const std::vector<storage::RunRecord>& runs, const std::string& spec_text);

// What a job compares: the runs grouped by the values of its "each" keys ([[vary]] with
// distribution = "each"), labelled "key = value" (several keys joined by ", "; the controller mode
// alone by its name, e.g. "map_schedule"), in the order of their first run; a job without "each"
// keys (or whose spec does not parse), by the mode flown (flown_laws). `mode` holds the label.
// The job page's verdict, KPI, level and distribution tables and figures are per group, never
// pooled.
std::vector<FlownLaw> compared_values(const std::vector<storage::RunRecord>& runs, const std::string& spec_text);

// Plain text (no markup): what the mode does, what it does not do on this model, and how to see
// it. Unknown modes get a one-line pointer to docs/controllers.md.
std::string law_statement(const std::string& mode);

}  // namespace autogyro::reports
