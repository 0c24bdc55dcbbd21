// A thin, exception-safe bridge to NLopt 2.7.1 (function pointer + void* API; no lambdas in 2.7.1).
//
// An exception thrown by the objective never crosses NLopt's C code: the trampoline stores it,
// asks NLopt to stop (forced_stop), and minimize() rethrows it after optimize() returns.
// A non-finite objective (or constraint) value is replaced by `non_finite_penalty` and counted.
// An external stop (OptimizerOptions::stop_requested, checked before every evaluation) ends the
// run the same way, without an exception: termination "FORCED_STOP", the best point so far kept.
//
// Constraints c_i(x) <= 0 (minimize_constrained): the objective and all constraints come from ONE
// call of the user function per point (NLopt asks for f and c at the same x one after the other;
// the trampoline keeps the last point's values, so a point is computed once).
//   - LN_COBYLA, GN_ISRES, AUGLAG and AUGLAG_EQ take them natively (add_inequality_mconstraint,
//     tolerance constraint_tolerance).
//   - Every other algorithm is bound-constrained only; it minimises the quadratic penalty
//         f(x) + penalty_weight * sum_i max(0, c_i(x))^2
//     (so scale the constraints: e.g. c = value / limit - 1). The penalty is exterior: a point
//     slightly outside the feasible set can still win; the reported best point is chosen by
//     the rule below, which prefers feasible points.
//
// The best point (OptimizerResult::best_point) is chosen over all evaluated points, not taken
// from NLopt: a point with every c_i <= constraint_tolerance beats any infeasible one; among
// feasible points the lowest objective wins, among infeasible ones the lowest sum of violations;
// ties keep the earlier point. Without constraints this is the lowest objective.
//
// MLSL and AUGLAG get their local optimizer with its OWN stopping rules (engineering-notes
// pitfall 7: without them the local defaults never stop); global algorithms stop only on
// max_evaluations, max_time_s or the external stop.
//
// Thread safety: each call to minimize() owns its nlopt::opt; calls on different threads are
// independent. NLopt's RNG is thread-local: `random_seed` is applied in the calling thread.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace autogyro::optimize {

struct OptimizerOptions {
  std::string algorithm = "LN_BOBYQA";   // NLopt name, e.g. LN_COBYLA, GN_ISRES, G_MLSL_LDS, AUGLAG
  std::string local_algorithm;            // required by G_MLSL_LDS, AUGLAG and AUGLAG_EQ
  std::vector<double> lower_bounds;
  std::vector<double> upper_bounds;
  int max_evaluations = 200;
  double max_time_s = 0.0;                // 0: no limit (NLopt's maxtime)
  double relative_x_tolerance = 1e-4;     // 0: unset
  std::vector<double> absolute_x_tolerance;  // per coordinate; empty: unset
  double absolute_f_tolerance = 0.0;      // 0: unset; set it above the Monte Carlo standard error
  std::vector<double> initial_step;       // per coordinate; empty: NLopt's default
  // The local optimizer of MLSL / AUGLAG (0 or empty: the global setting above).
  int local_max_evaluations = 0;
  double local_relative_x_tolerance = 0.0;
  std::vector<double> local_absolute_x_tolerance;
  double local_absolute_f_tolerance = 0.0;
  unsigned population = 0;                // 0: NLopt's default (ISRES 20(n+1), CRS 10(n+1), MLSL)
  double constraint_tolerance = 0.0;      // c_i <= tolerance counts as feasible (native and best rule)
  double penalty_weight = 1e4;            // bound-only algorithms: quadratic penalty weight
  double non_finite_penalty = 1e12;
  std::uint64_t random_seed = 1;
  std::function<bool()> stop_requested;   // optional: true -> stop before the next evaluation
};

struct OptimizerResult {
  std::vector<double> best_point;
  double best_objective = 0.0;            // the objective at best_point (without any penalty)
  std::vector<double> best_constraints;   // c_i at best_point (minimize_constrained)
  bool best_feasible = true;
  int evaluations = 0;                    // calls of the user function (distinct points asked)
  int non_finite_evaluations = 0;
  bool constraints_native = true;         // false: handled by the quadratic penalty
  std::string termination;                // NLopt's result name, e.g. "XTOL_REACHED", "FORCED_STOP"
  std::string message;                    // NLopt's own message for "FAILURE" (else empty)
};

using Objective = std::function<double(const std::vector<double>&)>;

// The objective and the constraint values c_i(x) (<= 0 is feasible) of one point.
struct ConstrainedValue {
  double objective = 0.0;
  std::vector<double> constraints;
};
using ConstrainedObjective = std::function<ConstrainedValue(const std::vector<double>&)>;

// Names of the algorithms a spec may choose.
const std::vector<std::string>& supported_algorithms();
// Whether NLopt handles nonlinear inequality constraints of `algorithm` itself (else: penalty).
// @throws std::invalid_argument for an unknown name.
bool handles_constraints_natively(const std::string& algorithm);
// Whether `algorithm` needs a local_algorithm (G_MLSL_LDS, AUGLAG, AUGLAG_EQ).
bool needs_local_algorithm(const std::string& algorithm);

// Minimises `objective` from `start` within the bounds.
// @throws std::invalid_argument naming the option for an unknown algorithm, a missing local
//         algorithm, or bounds, steps or tolerances that do not match the start point.
// @throws whatever the objective threw, after NLopt has stopped.
OptimizerResult minimize(const Objective& objective, std::vector<double> start, const OptimizerOptions& options);

// Minimises the objective subject to constraint_count constraints c_i(x) <= 0 (see the header
// comment for how each algorithm treats them). The user function must return exactly
// constraint_count constraint values (else std::invalid_argument, after NLopt has stopped).
OptimizerResult minimize_constrained(const ConstrainedObjective& function, std::size_t constraint_count,
                                     std::vector<double> start, const OptimizerOptions& options);

// "2.7.1"
std::string nlopt_version();

}  // namespace autogyro::optimize
