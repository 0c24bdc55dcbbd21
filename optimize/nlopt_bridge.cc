#include "optimize/nlopt_bridge.h"

#include <cmath>
#include <cstring>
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

bool native(nlopt::algorithm algorithm) {
  return algorithm == nlopt::LN_COBYLA || algorithm == nlopt::GN_ISRES || algorithm == nlopt::AUGLAG ||
         algorithm == nlopt::AUGLAG_EQ;
}

bool wants_local(nlopt::algorithm algorithm) {
  return algorithm == nlopt::G_MLSL_LDS || algorithm == nlopt::AUGLAG || algorithm == nlopt::AUGLAG_EQ;
}

struct TrampolineContext {
  const ConstrainedObjective* function = nullptr;
  std::size_t constraint_count = 0;
  bool native_constraints = true;
  double penalty_weight = 0.0;
  double tolerance = 0.0;
  double non_finite_penalty = 0.0;
  const std::function<bool()>* stop_requested = nullptr;
  int evaluations = 0;
  int non_finite = 0;
  std::exception_ptr error;

  bool has_last = false;
  std::vector<double> last_point;
  ConstrainedValue last;

  bool has_best = false;
  std::vector<double> best_point;
  ConstrainedValue best;
  bool best_feasible = false;
  double best_violation = 0.0;

  double violation(const ConstrainedValue& value) const {
    double sum = 0.0;
    for (double c : value.constraints) sum += std::max(0.0, c - tolerance);
    return sum;
  }

  void consider(const std::vector<double>& point, const ConstrainedValue& value) {
    const double v = violation(value);
    const bool feasible = v == 0.0;
    bool better = !has_best;
    if (has_best) {
      if (feasible != best_feasible) better = feasible;
      else if (feasible) better = value.objective < best.objective;
      else better = v < best_violation || (v == best_violation && value.objective < best.objective);
    }
    if (!better) return;
    has_best = true;
    best_point = point;
    best = value;
    best_feasible = feasible;
    best_violation = v;
  }

  // The values at x: the cached last point, or one call of the user function.
  const ConstrainedValue& evaluate(unsigned n, const double* x) {
    if (has_last && std::memcmp(last_point.data(), x, n * sizeof(double)) == 0) return last;
    if (stop_requested != nullptr && *stop_requested && (*stop_requested)()) throw nlopt::forced_stop();
    std::vector<double> point(x, x + n);
    ConstrainedValue value;
    try {
      value = (*function)(point);
      if (value.constraints.size() != constraint_count) {
        throw std::invalid_argument("the objective returned " + std::to_string(value.constraints.size()) +
                                    " constraint values, expected " + std::to_string(constraint_count));
      }
    } catch (...) {
      error = std::current_exception();
      throw nlopt::forced_stop();  // NLopt's own way to stop from inside; caught by nlopt.hpp
    }
    ++evaluations;
    bool finite = std::isfinite(value.objective);
    if (!finite) value.objective = non_finite_penalty;
    for (double& c : value.constraints) {
      if (!std::isfinite(c)) {
        c = non_finite_penalty;
        finite = false;
      }
    }
    if (!finite) ++non_finite;
    consider(point, value);
    last_point = std::move(point);
    last = std::move(value);
    has_last = true;
    return last;
  }
};

double objective_trampoline(unsigned n, const double* x, double* /*gradient*/, void* data) {
  auto* context = static_cast<TrampolineContext*>(data);
  const ConstrainedValue& value = context->evaluate(n, x);
  if (context->native_constraints) return value.objective;
  double penalty = 0.0;
  for (double c : value.constraints) {
    const double excess = std::max(0.0, c);
    penalty += excess * excess;
  }
  return value.objective + context->penalty_weight * penalty;
}

void constraints_trampoline(unsigned m, double* result, unsigned n, const double* x, double* /*gradient*/, void* data) {
  auto* context = static_cast<TrampolineContext*>(data);
  const ConstrainedValue& value = context->evaluate(n, x);
  for (unsigned i = 0; i < m; ++i) result[i] = value.constraints[i];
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

void check_size(const std::vector<double>& values, std::size_t dimension, const char* name) {
  if (!values.empty() && values.size() != dimension) {
    throw std::invalid_argument(std::string(name) + ": expected " + std::to_string(dimension) + " values, got " +
                                std::to_string(values.size()));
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

bool handles_constraints_natively(const std::string& algorithm) { return native(lookup(algorithm, "algorithm")); }

bool needs_local_algorithm(const std::string& algorithm) { return wants_local(lookup(algorithm, "algorithm")); }

OptimizerResult minimize(const Objective& objective, std::vector<double> start, const OptimizerOptions& options) {
  const ConstrainedObjective function = [&objective](const std::vector<double>& x) {
    return ConstrainedValue{objective(x), {}};
  };
  return minimize_constrained(function, 0, std::move(start), options);
}

OptimizerResult minimize_constrained(const ConstrainedObjective& function, std::size_t constraint_count,
                                     std::vector<double> start, const OptimizerOptions& options) {
  const nlopt::algorithm algorithm = lookup(options.algorithm, "algorithm");
  const std::size_t dimension = start.size();
  if (dimension == 0) throw std::invalid_argument("start: at least one variable is needed");
  if (options.lower_bounds.size() != dimension || options.upper_bounds.size() != dimension) {
    throw std::invalid_argument("bounds: expected " + std::to_string(dimension) + " lower and upper bounds, got " +
                                std::to_string(options.lower_bounds.size()) + " and " +
                                std::to_string(options.upper_bounds.size()));
  }
  check_size(options.absolute_x_tolerance, dimension, "absolute_x_tolerance");
  check_size(options.local_absolute_x_tolerance, dimension, "local_absolute_x_tolerance");
  check_size(options.initial_step, dimension, "initial_step");
  if (options.max_evaluations < 1) throw std::invalid_argument("max_evaluations must be >= 1");
  for (std::size_t k = 0; k < dimension; ++k) {
    if (!(options.lower_bounds[k] <= start[k] && start[k] <= options.upper_bounds[k])) {
      throw std::invalid_argument("start[" + std::to_string(k) + "] = " + std::to_string(start[k]) +
                                  " is outside its bounds [" + std::to_string(options.lower_bounds[k]) + ", " +
                                  std::to_string(options.upper_bounds[k]) + "]");
    }
  }
  const bool takes_local = wants_local(algorithm);
  if (takes_local && options.local_algorithm.empty()) {
    throw std::invalid_argument("local_algorithm: " + options.algorithm + " needs a local algorithm, e.g. LN_BOBYQA");
  }
  const auto unsigned_dimension = static_cast<unsigned>(dimension);

  nlopt::srand(options.random_seed);
  nlopt::opt optimizer(algorithm, unsigned_dimension);
  optimizer.set_lower_bounds(options.lower_bounds);
  optimizer.set_upper_bounds(options.upper_bounds);
  optimizer.set_maxeval(options.max_evaluations);
  if (options.max_time_s > 0) optimizer.set_maxtime(options.max_time_s);
  if (options.relative_x_tolerance > 0) optimizer.set_xtol_rel(options.relative_x_tolerance);
  if (!options.absolute_x_tolerance.empty()) optimizer.set_xtol_abs(options.absolute_x_tolerance);
  if (options.absolute_f_tolerance > 0) optimizer.set_ftol_abs(options.absolute_f_tolerance);
  if (!options.initial_step.empty()) optimizer.set_initial_step(options.initial_step);
  if (options.population > 0) optimizer.set_population(options.population);
  if (takes_local) {
    nlopt::opt local(lookup(options.local_algorithm, "local_algorithm"), unsigned_dimension);
    if (wants_local(local.get_algorithm())) {
      throw std::invalid_argument("local_algorithm = '" + options.local_algorithm + "' needs a local algorithm itself");
    }
    local.set_lower_bounds(options.lower_bounds);
    local.set_upper_bounds(options.upper_bounds);
    local.set_maxeval(options.local_max_evaluations > 0 ? options.local_max_evaluations : options.max_evaluations);
    const double xtol_rel =
        options.local_relative_x_tolerance > 0 ? options.local_relative_x_tolerance : options.relative_x_tolerance;
    if (xtol_rel > 0) local.set_xtol_rel(xtol_rel);
    const std::vector<double>& xtol_abs =
        options.local_absolute_x_tolerance.empty() ? options.absolute_x_tolerance : options.local_absolute_x_tolerance;
    if (!xtol_abs.empty()) local.set_xtol_abs(xtol_abs);
    const double ftol_abs =
        options.local_absolute_f_tolerance > 0 ? options.local_absolute_f_tolerance : options.absolute_f_tolerance;
    if (ftol_abs > 0) local.set_ftol_abs(ftol_abs);
    if (!options.initial_step.empty()) local.set_initial_step(options.initial_step);
    optimizer.set_local_optimizer(local);
  }

  TrampolineContext context;
  context.function = &function;
  context.constraint_count = constraint_count;
  context.native_constraints = native(algorithm) || constraint_count == 0;
  context.penalty_weight = options.penalty_weight;
  context.tolerance = options.constraint_tolerance;
  context.non_finite_penalty = options.non_finite_penalty;
  context.stop_requested = options.stop_requested ? &options.stop_requested : nullptr;
  optimizer.set_min_objective(objective_trampoline, &context);
  if (constraint_count > 0 && native(algorithm)) {
    optimizer.add_inequality_mconstraint(constraints_trampoline, &context,
                                         std::vector<double>(constraint_count, options.constraint_tolerance));
  }

  OptimizerResult result;
  double best = 0.0;
  nlopt::result status = nlopt::FAILURE;
  try {
    status = optimizer.optimize(start, best);
  } catch (const nlopt::forced_stop&) {
    status = nlopt::FORCED_STOP;
  } catch (const nlopt::roundoff_limited&) {
    status = nlopt::ROUNDOFF_LIMITED;
  } catch (const std::invalid_argument& error) {
    if (context.error) std::rethrow_exception(context.error);
    throw std::invalid_argument(std::string("NLopt refused the options of ") + options.algorithm + ": " + error.what());
  } catch (const std::runtime_error& error) {
    // NLOPT_FAILURE from the algorithm itself (our own exceptions all become forced_stop).
    status = nlopt::FAILURE;
    result.message = error.what();
  }
  if (context.error) std::rethrow_exception(context.error);
  result.constraints_native = context.native_constraints;
  result.evaluations = context.evaluations;
  result.non_finite_evaluations = context.non_finite;
  result.termination = result_name(status);
  if (context.has_best) {
    result.best_point = context.best_point;
    result.best_objective = context.best.objective;
    result.best_constraints = context.best.constraints;
    result.best_feasible = context.best_feasible;
  } else {
    result.best_point = start;
    result.best_objective = std::nan("");
    result.best_feasible = false;
  }
  return result;
}

std::string nlopt_version() {
  int major = 0, minor = 0, bugfix = 0;
  nlopt::version(major, minor, bugfix);
  return std::to_string(major) + "." + std::to_string(minor) + "." + std::to_string(bugfix);
}

}  // namespace autogyro::optimize
