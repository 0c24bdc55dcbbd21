#include "optimize/nlopt_bridge.h"

#include <cmath>
#include <exception>
#include <map>
#include <nlopt.hpp>
#include <stdexcept>

namespace autogyro::optimize {
namespace {

const std::map<std::string, nlopt::algorithm>& algorithm_table() {
  static const std::map<std::string, nlopt::algorithm> table = {
      {"LN_COBYLA", nlopt::LN_COBYLA},     {"LN_BOBYQA", nlopt::LN_BOBYQA},
      {"LN_SBPLX", nlopt::LN_SBPLX},       {"LN_NELDERMEAD", nlopt::LN_NELDERMEAD},
      {"GN_ISRES", nlopt::GN_ISRES},       {"GN_DIRECT_L", nlopt::GN_DIRECT_L},
      {"GN_CRS2_LM", nlopt::GN_CRS2_LM},   {"G_MLSL_LDS", nlopt::G_MLSL_LDS},
      {"AUGLAG", nlopt::AUGLAG},           {"AUGLAG_EQ", nlopt::AUGLAG_EQ},
  };
  return table;
}

nlopt::algorithm lookup(const std::string& name, const char* option) {
  const auto& table = algorithm_table();
  const auto found = table.find(name);
  if (found == table.end()) {
    std::string known;
    for (const auto& [key, value] : table) known += (known.empty() ? "" : ", ") + key;
    throw std::invalid_argument(std::string(option) + " = '" + name + "' is not supported; choose one of: " + known);
  }
  return found->second;
}

struct TrampolineContext {
  const Objective* objective;
  double penalty;
  int evaluations = 0;
  int non_finite = 0;
  std::exception_ptr error;
};

double trampoline(const std::vector<double>& x, std::vector<double>& /*gradient*/, void* data) {
  auto* context = static_cast<TrampolineContext*>(data);
  ++context->evaluations;
  try {
    const double value = (*context->objective)(x);
    if (std::isfinite(value)) return value;
    ++context->non_finite;
    return context->penalty;
  } catch (...) {
    context->error = std::current_exception();
    throw nlopt::forced_stop();  // NLopt's own way to stop from inside; it is caught by nlopt.hpp
  }
}

std::string result_name(nlopt::result result) {
  switch (result) {
    case nlopt::SUCCESS: return "SUCCESS";
    case nlopt::STOPVAL_REACHED: return "STOPVAL_REACHED";
    case nlopt::FTOL_REACHED: return "FTOL_REACHED";
    case nlopt::XTOL_REACHED: return "XTOL_REACHED";
    case nlopt::MAXEVAL_REACHED: return "MAXEVAL_REACHED";
    case nlopt::MAXTIME_REACHED: return "MAXTIME_REACHED";
    case nlopt::ROUNDOFF_LIMITED: return "ROUNDOFF_LIMITED";
    case nlopt::FORCED_STOP: return "FORCED_STOP";
    default: return "FAILURE";
  }
}

}  // namespace

const std::vector<std::string>& supported_algorithms() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> list;
    for (const auto& [name, value] : algorithm_table()) list.push_back(name);
    return list;
  }();
  return names;
}

OptimizerResult minimize(const Objective& objective, std::vector<double> start, const OptimizerOptions& options) {
  const nlopt::algorithm algorithm = lookup(options.algorithm, "algorithm");
  const std::size_t dimension = start.size();
  if (options.lower_bounds.size() != dimension || options.upper_bounds.size() != dimension) {
    throw std::invalid_argument("bounds: expected " + std::to_string(dimension) + " lower and upper bounds, got " +
                                std::to_string(options.lower_bounds.size()) + " and " +
                                std::to_string(options.upper_bounds.size()));
  }
  nlopt::srand(options.random_seed);
  nlopt::opt optimizer(algorithm, static_cast<unsigned>(dimension));
  optimizer.set_lower_bounds(options.lower_bounds);
  optimizer.set_upper_bounds(options.upper_bounds);
  optimizer.set_maxeval(options.max_evaluations);
  if (options.max_time_s > 0) optimizer.set_maxtime(options.max_time_s);
  optimizer.set_xtol_rel(options.relative_x_tolerance);
  if (algorithm == nlopt::G_MLSL_LDS || algorithm == nlopt::AUGLAG || algorithm == nlopt::AUGLAG_EQ) {
    if (options.local_algorithm.empty()) {
      throw std::invalid_argument("local_algorithm: " + options.algorithm + " needs a local algorithm, e.g. LN_BOBYQA");
    }
    nlopt::opt local(lookup(options.local_algorithm, "local_algorithm"), static_cast<unsigned>(dimension));
    local.set_xtol_rel(options.relative_x_tolerance);
    local.set_maxeval(options.max_evaluations);
    optimizer.set_local_optimizer(local);
  }
  TrampolineContext context{&objective, options.non_finite_penalty, 0, 0, nullptr};
  optimizer.set_min_objective(trampoline, &context);

  OptimizerResult result;
  double best = 0.0;
  nlopt::result status = nlopt::FAILURE;
  try {
    status = optimizer.optimize(start, best);
  } catch (const nlopt::forced_stop&) {
    status = nlopt::FORCED_STOP;
  } catch (const nlopt::roundoff_limited&) {
    status = nlopt::ROUNDOFF_LIMITED;
    best = optimizer.last_optimum_value();
  }
  if (context.error) std::rethrow_exception(context.error);
  result.best_point = start;
  result.best_objective = best;
  result.evaluations = context.evaluations;
  result.non_finite_evaluations = context.non_finite;
  result.termination = result_name(status);
  return result;
}

std::string nlopt_version() {
  int major = 0, minor = 0, bugfix = 0;
  nlopt::version(major, minor, bugfix);
  return std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(bugfix);
}

}  // namespace autogyro::optimize
