// A hand-made regression run for the report tests: a passing flight, a batch with a DIFF in one
// mean and in its cost, and a FAILed case without quantities.
#pragma once

#include <cmath>

#include "storage/regression_store.h"

namespace autogyro::reports::testing {

inline storage::RegressionRecord sample_regression() {
  storage::RegressionRecord regression;
  regression.baseline_name = "ci";
  regression.suite_name = "unit, \"quoted\"";
  regression.suite_hash = "abc";
  regression.created_at = 1765670400;
  regression.provenance_json = R"({"git_commit":"new","threads":2,"libraries":{"SUNDIALS":"6.4.1"}})";
  regression.baseline_provenance_json = R"({"git_commit":"old","threads":2,"libraries":{"SUNDIALS":"6.4.1"}})";
  regression.verdict = "FAIL";
  regression.pass_count = 1;
  regression.diff_count = 1;
  regression.fail_count = 1;
  storage::CaseVerdict flight{"flight", "scenario", "PASS", "", 1, "tension_max_n", 3e-13, true, {}, {}, {}};
  flight.quantities = {{"tension_max_n", "result", 1234.5, 1234.5 * (1 + 3e-13), 1234.5 * 3e-13, 1.2345e-6, "PASS", ""},
                       {"energy_harvested_j", "result", 5.0e5, 5.0e5, 0.0, 5e-4, "PASS", ""},
                       {"not_finite", "result", std::nan(""), std::nan(""), std::nan(""), 0.0, "PASS", "not finite in both"},
                       {"steps", "cost", 6000, 6000, 0, 120, "PASS", "ratio 1"},
                       {"rhs_evaluations", "cost", 24000, 24000, 0, 480, "PASS", "ratio 1"},
                       {"wall_time_s", "cost", 0.5, 0.55, 0.05, 1.5, "PASS", "ratio 1.1"}};
  storage::CaseVerdict batch{"batch", "job", "DIFF", "2 of 5 quantities outside tolerance: e_rms_m, rhs_evaluations", 2,
                             "e_rms_m", 0.2, false, {}, {}, {}};
  batch.quantities = {{"e_rms_m", "result", 2.5, 3.0, 0.5, 2.5e-9, "DIFF", "Welch 99 % CI of the difference [0.3, 0.7], n 16 vs 16"},
                      {"failure_rate", "failure_rate", 0.0, 0.0, 0.0, 0.0, "PASS", "0/16 vs 0/16 failed"},
                      {"steps", "cost", 96000, 96000, 0, 1920, "PASS", "ratio 1"},
                      {"rhs_evaluations", "cost", 384000, 420000, 36000, 7680, "DIFF", "ratio 1.094"},
                      {"wall_time_s", "cost", 8.0, 9.0, 1.0, 9.0, "PASS", "ratio 1.125"}};
  storage::CaseVerdict broken{"broken", "equilibrium", "FAIL", "could not run: trim at 10 m/s failed", 0, "", 0.0, false, {}, {}, {}};
  regression.cases = {flight, batch, broken};
  return regression;
}

}  // namespace autogyro::reports::testing
