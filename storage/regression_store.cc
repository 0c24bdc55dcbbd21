#include "storage/regression_store.h"

#include <cmath>
#include <stdexcept>

namespace autogyro::storage {
namespace {

constexpr const char* kSchemaV3 = R"sql(
CREATE TABLE IF NOT EXISTS baseline (
  id               INTEGER PRIMARY KEY,
  name             TEXT    NOT NULL UNIQUE CHECK (length(name) > 0),
  suite_name       TEXT    NOT NULL,
  suite_hash       TEXT    NOT NULL,
  created_at       REAL    NOT NULL,
  provenance_json  TEXT    CHECK (provenance_json IS NULL OR json_valid(provenance_json))
) STRICT;

CREATE TABLE IF NOT EXISTS baseline_case (
  baseline_id      INTEGER NOT NULL REFERENCES baseline(id) ON DELETE CASCADE,
  case_name        TEXT    NOT NULL CHECK (length(case_name) > 0),
  position         INTEGER NOT NULL CHECK (position >= 0),
  kind             TEXT    NOT NULL CHECK (kind IN ('scenario', 'job', 'equilibrium')),
  status           TEXT    NOT NULL CHECK (status IN ('ran', 'failed')),
  message          TEXT,
  job_id           INTEGER,
  run_count        INTEGER NOT NULL CHECK (run_count >= 0),
  failed_count     INTEGER NOT NULL CHECK (failed_count >= 0),
  failed_runs      TEXT    NOT NULL CHECK (json_valid(failed_runs)),
  steps            REAL    NOT NULL,
  rhs_evaluations  REAL    NOT NULL,
  wall_time_s      REAL    NOT NULL,
  digest           TEXT,
  PRIMARY KEY (baseline_id, case_name)
) STRICT;

CREATE TABLE IF NOT EXISTS baseline_quantity (
  baseline_id      INTEGER NOT NULL,
  case_name        TEXT    NOT NULL,
  name             TEXT    NOT NULL CHECK (length(name) > 0),
  value            REAL,   -- NULL: not finite
  sd               REAL,
  n                INTEGER NOT NULL CHECK (n >= 0),
  PRIMARY KEY (baseline_id, case_name, name),
  FOREIGN KEY (baseline_id, case_name) REFERENCES baseline_case(baseline_id, case_name) ON DELETE CASCADE
) STRICT, WITHOUT ROWID;

CREATE TABLE IF NOT EXISTS regression (
  id                        INTEGER PRIMARY KEY,
  baseline_name             TEXT    NOT NULL,
  suite_name                TEXT    NOT NULL,
  suite_hash                TEXT    NOT NULL,
  created_at                REAL    NOT NULL,
  provenance_json           TEXT    CHECK (provenance_json IS NULL OR json_valid(provenance_json)),
  baseline_provenance_json  TEXT    CHECK (baseline_provenance_json IS NULL OR json_valid(baseline_provenance_json)),
  verdict                   TEXT    NOT NULL CHECK (verdict IN ('PASS', 'DIFF', 'FAIL')),
  pass_count                INTEGER NOT NULL,
  diff_count                INTEGER NOT NULL,
  fail_count                INTEGER NOT NULL
) STRICT;

CREATE TABLE IF NOT EXISTS regression_case (
  regression_id    INTEGER NOT NULL REFERENCES regression(id) ON DELETE CASCADE,
  position         INTEGER NOT NULL CHECK (position >= 0),
  case_name        TEXT    NOT NULL,
  kind             TEXT    NOT NULL,
  verdict          TEXT    NOT NULL CHECK (verdict IN ('PASS', 'DIFF', 'FAIL')),
  message          TEXT,
  job_id           INTEGER,
  bitwise_identical INTEGER NOT NULL CHECK (bitwise_identical IN (0, 1)),
  worst_name       TEXT,
  worst_relative   REAL,
  PRIMARY KEY (regression_id, position)
) STRICT;

CREATE TABLE IF NOT EXISTS regression_quantity (
  regression_id    INTEGER NOT NULL,
  case_position    INTEGER NOT NULL,
  position         INTEGER NOT NULL CHECK (position >= 0),
  name             TEXT    NOT NULL,
  category         TEXT    NOT NULL CHECK (category IN ('result', 'failure_rate', 'cost')),
  baseline         REAL,
  current          REAL,
  difference       REAL,
  tolerance        REAL,
  verdict          TEXT    NOT NULL CHECK (verdict IN ('PASS', 'DIFF', 'FAIL')),
  note             TEXT,
  PRIMARY KEY (regression_id, case_position, position),
  FOREIGN KEY (regression_id, case_position) REFERENCES regression_case(regression_id, position) ON DELETE CASCADE
) STRICT, WITHOUT ROWID;
)sql";

void bind_text_or_null(Statement& statement, int index, const std::string& text) {
  if (text.empty()) {
    statement.bind_null(index);
  } else {
    statement.bind(index, std::string_view(text));
  }
}
void bind_finite_or_null(Statement& statement, int index, double value) {
  if (std::isfinite(value)) {
    statement.bind(index, value);
  } else {
    statement.bind_null(index);
  }
}
double column_or_nan(const Statement& statement, int index) {
  return statement.column_is_null(index) ? std::nan("") : statement.column_double(index);
}
std::string column_text_or_empty(const Statement& statement, int index) {
  return statement.column_is_null(index) ? std::string() : statement.column_text(index);
}

// A JSON array of run indices, "[1,4]".
std::string index_list(const std::vector<std::int64_t>& indices) {
  std::string text = "[";
  for (std::size_t k = 0; k < indices.size(); ++k) text.append(k > 0 ? "," : "").append(std::to_string(indices[k]));
  return text + "]";
}
std::vector<std::int64_t> parse_index_list(const std::string& text) {
  std::vector<std::int64_t> indices;
  std::string number;
  for (char c : text) {
    if (c == '-' || (c >= '0' && c <= '9')) {
      number += c;
    } else if (!number.empty()) {
      indices.push_back(std::stoll(number));
      number.clear();
    }
  }
  return indices;
}

}  // namespace

const char* regression_schema_v3() { return kSchemaV3; }

StoredBaseline store_baseline(ResultsStore& store, const BaselineRecord& baseline) {
  if (baseline.name.empty()) throw std::invalid_argument("store_baseline: empty baseline name");
  Database& database = store.database();
  ImmediateTransaction transaction(database);
  StoredBaseline stored;
  {
    Statement remove(database, "DELETE FROM baseline WHERE name = ?1");
    remove.bind(1, std::string_view(baseline.name));
    remove.run();
    stored.replaced = database.changes() > 0;
  }
  {
    Statement insert(database,
                     "INSERT INTO baseline (name, suite_name, suite_hash, created_at, provenance_json) "
                     "VALUES (?1, ?2, ?3, ?4, ?5) RETURNING id");
    insert.bind(1, std::string_view(baseline.name)).bind(2, std::string_view(baseline.suite_name));
    insert.bind(3, std::string_view(baseline.suite_hash));
    insert.bind(4, baseline.created_at > 0 ? baseline.created_at : wall_clock_seconds());
    bind_text_or_null(insert, 5, baseline.provenance_json);
    insert.step();
    stored.id = insert.column_int(0);
  }
  Statement insert_case(database,
                        "INSERT INTO baseline_case (baseline_id, case_name, position, kind, status, message, job_id, "
                        "run_count, failed_count, steps, rhs_evaluations, wall_time_s, digest, failed_runs) "
                        "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14)");
  Statement insert_quantity(database,
                            "INSERT INTO baseline_quantity (baseline_id, case_name, name, value, sd, n) "
                            "VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
  std::int64_t position = 0;
  for (const CaseSnapshot& snapshot : baseline.cases) {
    insert_case.reset();
    insert_case.bind(1, stored.id).bind(2, std::string_view(snapshot.name)).bind(3, position++);
    insert_case.bind(4, std::string_view(snapshot.kind)).bind(5, std::string_view(snapshot.ran ? "ran" : "failed"));
    bind_text_or_null(insert_case, 6, snapshot.message);
    if (snapshot.job_id > 0) {
      insert_case.bind(7, snapshot.job_id);
    } else {
      insert_case.bind_null(7);
    }
    insert_case.bind(8, snapshot.run_count).bind(9, snapshot.failed_count);
    insert_case.bind(10, snapshot.steps).bind(11, snapshot.rhs_evaluations).bind(12, snapshot.wall_time_s);
    bind_text_or_null(insert_case, 13, snapshot.digest);
    insert_case.bind(14, std::string_view(index_list(snapshot.failed_runs)));
    insert_case.run();
    for (const QuantitySnapshot& quantity : snapshot.quantities) {
      insert_quantity.reset();
      insert_quantity.bind(1, stored.id).bind(2, std::string_view(snapshot.name)).bind(3, std::string_view(quantity.name));
      bind_finite_or_null(insert_quantity, 4, quantity.value);
      bind_finite_or_null(insert_quantity, 5, quantity.sd);
      insert_quantity.bind(6, quantity.n);
      insert_quantity.run();
    }
  }
  transaction.commit();
  return stored;
}

std::optional<BaselineRecord> find_baseline(Database& database, const std::string& name) {
  BaselineRecord baseline;
  {
    Statement select(database,
                     "SELECT id, name, suite_name, suite_hash, created_at, provenance_json FROM baseline WHERE name = ?1");
    select.bind(1, std::string_view(name));
    if (!select.step()) return std::nullopt;
    baseline.id = select.column_int(0);
    baseline.name = select.column_text(1);
    baseline.suite_name = select.column_text(2);
    baseline.suite_hash = select.column_text(3);
    baseline.created_at = select.column_double(4);
    baseline.provenance_json = column_text_or_empty(select, 5);
  }
  Statement cases(database,
                  "SELECT case_name, kind, status, message, job_id, run_count, failed_count, steps, rhs_evaluations, "
                  "wall_time_s, digest, failed_runs FROM baseline_case WHERE baseline_id = ?1 ORDER BY position");
  cases.bind(1, baseline.id);
  while (cases.step()) {
    CaseSnapshot snapshot;
    snapshot.name = cases.column_text(0);
    snapshot.kind = cases.column_text(1);
    snapshot.ran = cases.column_text(2) == "ran";
    snapshot.message = column_text_or_empty(cases, 3);
    snapshot.job_id = cases.column_is_null(4) ? 0 : cases.column_int(4);
    snapshot.run_count = cases.column_int(5);
    snapshot.failed_count = cases.column_int(6);
    snapshot.steps = cases.column_double(7);
    snapshot.rhs_evaluations = cases.column_double(8);
    snapshot.wall_time_s = cases.column_double(9);
    snapshot.digest = column_text_or_empty(cases, 10);
    snapshot.failed_runs = parse_index_list(cases.column_text(11));
    baseline.cases.push_back(std::move(snapshot));
  }
  Statement quantities(database,
                       "SELECT name, value, sd, n FROM baseline_quantity WHERE baseline_id = ?1 AND case_name = ?2 "
                       "ORDER BY name");
  for (CaseSnapshot& snapshot : baseline.cases) {
    quantities.reset();
    quantities.bind(1, baseline.id).bind(2, std::string_view(snapshot.name));
    while (quantities.step()) {
      snapshot.quantities.push_back({quantities.column_text(0), column_or_nan(quantities, 1), column_or_nan(quantities, 2),
                                     quantities.column_int(3)});
    }
  }
  return baseline;
}

std::vector<std::string> baseline_names(Database& database) {
  std::vector<std::string> names;
  Statement select(database, "SELECT name FROM baseline ORDER BY name");
  while (select.step()) names.push_back(select.column_text(0));
  return names;
}

std::int64_t store_regression(ResultsStore& store, const RegressionRecord& regression) {
  Database& database = store.database();
  ImmediateTransaction transaction(database);
  std::int64_t id = 0;
  {
    Statement insert(database,
                     "INSERT INTO regression (baseline_name, suite_name, suite_hash, created_at, provenance_json, "
                     "baseline_provenance_json, verdict, pass_count, diff_count, fail_count) "
                     "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10) RETURNING id");
    insert.bind(1, std::string_view(regression.baseline_name)).bind(2, std::string_view(regression.suite_name));
    insert.bind(3, std::string_view(regression.suite_hash));
    insert.bind(4, regression.created_at > 0 ? regression.created_at : wall_clock_seconds());
    bind_text_or_null(insert, 5, regression.provenance_json);
    bind_text_or_null(insert, 6, regression.baseline_provenance_json);
    insert.bind(7, std::string_view(regression.verdict));
    insert.bind(8, regression.pass_count).bind(9, regression.diff_count).bind(10, regression.fail_count);
    insert.step();
    id = insert.column_int(0);
  }
  Statement insert_case(database,
                        "INSERT INTO regression_case (regression_id, position, case_name, kind, verdict, message, job_id, "
                        "bitwise_identical, worst_name, worst_relative) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)");
  Statement insert_quantity(database,
                            "INSERT INTO regression_quantity (regression_id, case_position, position, name, category, "
                            "baseline, current, difference, tolerance, verdict, note) "
                            "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)");
  std::int64_t position = 0;
  for (const CaseVerdict& verdict : regression.cases) {
    insert_case.reset();
    insert_case.bind(1, id).bind(2, position).bind(3, std::string_view(verdict.name)).bind(4, std::string_view(verdict.kind));
    insert_case.bind(5, std::string_view(verdict.verdict));
    bind_text_or_null(insert_case, 6, verdict.message);
    if (verdict.job_id > 0) {
      insert_case.bind(7, verdict.job_id);
    } else {
      insert_case.bind_null(7);
    }
    insert_case.bind(8, std::int64_t{verdict.bitwise_identical ? 1 : 0});
    bind_text_or_null(insert_case, 9, verdict.worst_name);
    bind_finite_or_null(insert_case, 10, verdict.worst_relative);
    insert_case.run();
    std::int64_t quantity_position = 0;
    for (const ComparedQuantity& quantity : verdict.quantities) {
      insert_quantity.reset();
      insert_quantity.bind(1, id).bind(2, position).bind(3, quantity_position++);
      insert_quantity.bind(4, std::string_view(quantity.name)).bind(5, std::string_view(quantity.category));
      bind_finite_or_null(insert_quantity, 6, quantity.baseline);
      bind_finite_or_null(insert_quantity, 7, quantity.current);
      bind_finite_or_null(insert_quantity, 8, quantity.difference);
      bind_finite_or_null(insert_quantity, 9, quantity.tolerance);
      insert_quantity.bind(10, std::string_view(quantity.verdict));
      bind_text_or_null(insert_quantity, 11, quantity.note);
      insert_quantity.run();
    }
    ++position;
  }
  transaction.commit();
  return id;
}

namespace {

constexpr const char* kRegressionColumns =
    "SELECT id, baseline_name, suite_name, suite_hash, created_at, provenance_json, baseline_provenance_json, verdict, "
    "pass_count, diff_count, fail_count FROM regression ";

// One row of kRegressionColumns, without its cases.
RegressionRecord regression_row(const Statement& select) {
  RegressionRecord regression;
  regression.id = select.column_int(0);
  regression.baseline_name = select.column_text(1);
  regression.suite_name = select.column_text(2);
  regression.suite_hash = select.column_text(3);
  regression.created_at = select.column_double(4);
  regression.provenance_json = column_text_or_empty(select, 5);
  regression.baseline_provenance_json = column_text_or_empty(select, 6);
  regression.verdict = select.column_text(7);
  regression.pass_count = select.column_int(8);
  regression.diff_count = select.column_int(9);
  regression.fail_count = select.column_int(10);
  return regression;
}

}  // namespace

std::vector<RegressionRecord> list_regressions(Database& database, std::int64_t limit) {
  std::vector<RegressionRecord> list;
  Statement select(database, std::string(kRegressionColumns) + "ORDER BY id DESC LIMIT ?1");
  select.bind(1, limit);
  while (select.step()) list.push_back(regression_row(select));
  return list;
}

std::optional<RegressionRecord> find_regression(Database& database, std::int64_t id) {
  RegressionRecord regression;
  {
    Statement select(database, std::string(kRegressionColumns) + "WHERE id = ?1");
    select.bind(1, id);
    if (!select.step()) return std::nullopt;
    regression = regression_row(select);
  }
  Statement cases(database,
                  "SELECT case_name, kind, verdict, message, job_id, bitwise_identical, worst_name, worst_relative "
                  "FROM regression_case WHERE regression_id = ?1 ORDER BY position");
  cases.bind(1, id);
  while (cases.step()) {
    CaseVerdict verdict;
    verdict.name = cases.column_text(0);
    verdict.kind = cases.column_text(1);
    verdict.verdict = cases.column_text(2);
    verdict.message = column_text_or_empty(cases, 3);
    verdict.job_id = cases.column_is_null(4) ? 0 : cases.column_int(4);
    verdict.bitwise_identical = cases.column_int(5) == 1;
    verdict.worst_name = column_text_or_empty(cases, 6);
    verdict.worst_relative = column_or_nan(cases, 7);
    regression.cases.push_back(std::move(verdict));
  }
  Statement quantities(database,
                       "SELECT name, category, baseline, current, difference, tolerance, verdict, note "
                       "FROM regression_quantity WHERE regression_id = ?1 AND case_position = ?2 ORDER BY position");
  for (std::size_t k = 0; k < regression.cases.size(); ++k) {
    quantities.reset();
    quantities.bind(1, id).bind(2, static_cast<std::int64_t>(k));
    while (quantities.step()) {
      ComparedQuantity quantity;
      quantity.name = quantities.column_text(0);
      quantity.category = quantities.column_text(1);
      quantity.baseline = column_or_nan(quantities, 2);
      quantity.current = column_or_nan(quantities, 3);
      quantity.difference = column_or_nan(quantities, 4);
      quantity.tolerance = column_or_nan(quantities, 5);
      quantity.verdict = quantities.column_text(6);
      quantity.note = column_text_or_empty(quantities, 7);
      regression.cases[k].quantities.push_back(std::move(quantity));
    }
  }
  return regression;
}

}  // namespace autogyro::storage
