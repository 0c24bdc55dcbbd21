// The results file's schema: the SQL of each version, in the order Database::migrate() applies
// them (v1: jobs, runs, metrics, series and the equilibrium cache; v2: tuning campaigns; v3: the
// regression baselines and verdicts of storage/regression_store.h). PRAGMA user_version is the
// number of versions applied; kSchemaVersion and kApplicationId are in storage/results_store.h.
//
// Thread safety: the list is built once (function-local static) and immutable.
#pragma once

#include <string>
#include <vector>

namespace autogyro::storage {

const std::vector<std::string>& results_schema_migrations();

}  // namespace autogyro::storage
