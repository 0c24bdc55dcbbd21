// A thin, exception-safe bridge to NLopt 2.7.1 (function pointer + void* API; no lambdas in 2.7.1).
//
// An exception thrown by the objective never crosses NLopt's C code: the trampoline stores it,
// asks NLopt to stop (forced_stop), and minimize() rethrows it after optimize() returns.
// A non-finite objective value is replaced by `non_finite_penalty` and counted.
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
  std::string local_algorithm;            // required by G_MLSL_LDS and AUGLAG
  std::vector<double> lower_bounds;
  std::vector<double> upper_bounds;
  int max_evaluations = 200;
  double max_time_s = 0.0;                // 0: no limit
  double relative_x_tolerance = 1e-4;
  double non_finite_penalty = 1e12;
  std::uint64_t random_seed = 1;
};

struct OptimizerResult {
  std::vector<double> best_point;
  double best_objective = 0.0;
  int evaluations = 0;
  int non_finite_evaluations = 0;
  std::string termination;  // NLopt's result name, e.g. "XTOL_REACHED"
};

using Objective = std::function<double(const std::vector<double>&)>;

// Names of the algorithms a spec may choose.
const std::vector<std::string>& supported_algorithms();

// Minimises `objective` from `start` within the bounds.
// @throws std::invalid_argument naming the option for an unknown algorithm, a missing local
//         algorithm, or bounds that do not match the start point.
// @throws whatever the objective threw, after NLopt has stopped.
OptimizerResult minimize(const Objective& objective, std::vector<double> start, const OptimizerOptions& options);

// "2.7.1"
std::string nlopt_version();

}  // namespace autogyro::optimize
