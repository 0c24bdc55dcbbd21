#include "core/integrator.h"

#include <arkode/arkode_butcher_erk.h>
#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace autogyro::core {
namespace {

static_assert(sizeof(sunrealtype) == sizeof(double), "SUNDIALS must be built in double precision");

constexpr double kMaxRelativeTolerance = 0.1;
constexpr std::size_t kMessageCapacity = 1024;

std::string format_number(double value) {
  std::array<char, 64> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

std::string bad_value(const std::string& field, const std::string& value, const std::string& allowed) {
  return "IntegratorOptions." + field + " = " + value + " is out of range; allowed: " + allowed;
}

// Names of the ARKODE and CVODE return flags we may see, without SUNDIALS' *GetReturnFlagName
// (those allocate with malloc).
const char* ark_flag_name(int flag) {
  switch (flag) {
    case ARK_TOO_MUCH_WORK: return "ARK_TOO_MUCH_WORK";
    case ARK_TOO_MUCH_ACC: return "ARK_TOO_MUCH_ACC";
    case ARK_ERR_FAILURE: return "ARK_ERR_FAILURE";
    case ARK_CONV_FAILURE: return "ARK_CONV_FAILURE";
    case ARK_RHSFUNC_FAIL: return "ARK_RHSFUNC_FAIL";
    case ARK_FIRST_RHSFUNC_ERR: return "ARK_FIRST_RHSFUNC_ERR";
    case ARK_REPTD_RHSFUNC_ERR: return "ARK_REPTD_RHSFUNC_ERR";
    case ARK_UNREC_RHSFUNC_ERR: return "ARK_UNREC_RHSFUNC_ERR";
    case ARK_MEM_FAIL: return "ARK_MEM_FAIL";
    case ARK_MEM_NULL: return "ARK_MEM_NULL";
    case ARK_ILL_INPUT: return "ARK_ILL_INPUT";
    case ARK_NO_MALLOC: return "ARK_NO_MALLOC";
    case ARK_TOO_CLOSE: return "ARK_TOO_CLOSE";
    case ARK_VECTOROP_ERR: return "ARK_VECTOROP_ERR";
    case ARK_INTERP_FAIL: return "ARK_INTERP_FAIL";
    case ARK_INVALID_TABLE: return "ARK_INVALID_TABLE";
    case ARK_CONTEXT_ERR: return "ARK_CONTEXT_ERR";
    default: return "ARKODE error";
  }
}

const char* cv_flag_name(int flag) {
  switch (flag) {
    case CV_TOO_MUCH_WORK: return "CV_TOO_MUCH_WORK";
    case CV_TOO_MUCH_ACC: return "CV_TOO_MUCH_ACC";
    case CV_ERR_FAILURE: return "CV_ERR_FAILURE";
    case CV_CONV_FAILURE: return "CV_CONV_FAILURE";
    case CV_LINIT_FAIL: return "CV_LINIT_FAIL";
    case CV_LSETUP_FAIL: return "CV_LSETUP_FAIL";
    case CV_LSOLVE_FAIL: return "CV_LSOLVE_FAIL";
    case CV_RHSFUNC_FAIL: return "CV_RHSFUNC_FAIL";
    case CV_FIRST_RHSFUNC_ERR: return "CV_FIRST_RHSFUNC_ERR";
    case CV_REPTD_RHSFUNC_ERR: return "CV_REPTD_RHSFUNC_ERR";
    case CV_UNREC_RHSFUNC_ERR: return "CV_UNREC_RHSFUNC_ERR";
    case CV_NLS_SETUP_FAIL: return "CV_NLS_SETUP_FAIL";
    case CV_NLS_FAIL: return "CV_NLS_FAIL";
    case CV_MEM_FAIL: return "CV_MEM_FAIL";
    case CV_MEM_NULL: return "CV_MEM_NULL";
    case CV_ILL_INPUT: return "CV_ILL_INPUT";
    case CV_NO_MALLOC: return "CV_NO_MALLOC";
    case CV_TOO_CLOSE: return "CV_TOO_CLOSE";
    case CV_VECTOROP_ERR: return "CV_VECTOROP_ERR";
    case CV_CONTEXT_ERR: return "CV_CONTEXT_ERR";
    default: return "CVODE error";
  }
}

struct ButcherTableDeleter {
  void operator()(ARKodeButcherTableMem* table) const { ARKodeButcherTable_Free(table); }
};
using ButcherTablePtr = std::unique_ptr<ARKodeButcherTableMem, ButcherTableDeleter>;

// Classical RK4 (order 4, no embedding).
ButcherTablePtr make_rk4_table() {
  sunrealtype c[4] = {0.0, 0.5, 0.5, 1.0};
  sunrealtype a[16] = {0.0, 0.0, 0.0, 0.0,  //
                       0.5, 0.0, 0.0, 0.0,  //
                       0.0, 0.5, 0.0, 0.0,  //
                       0.0, 0.0, 1.0, 0.0};
  sunrealtype b[4] = {1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0};
  return ButcherTablePtr(ARKodeButcherTable_Create(4, 4, 0, c, a, b, nullptr));
}

// SUNDIALS 6.4.1 quirk (fixed in 6.7.0): ERKStep treats every table whose last node is c[s-1] = 1
// as "first same as last" and reuses its last stage derivative f(t+h, Y_s) as the first stage of
// the next step, even when the last row of A differs from b. For such tables (classical RK4,
// ARKODE_VERNER_8_5_6) the results are silently wrong (both degrade to order 3). The fix here:
// append one stage with c = 1 and A-row = b (b and d weights 0). It is then truly FSAL: that stage
// is f(t+h, y_{n+1}), reused as the next first stage, so the cost per step is unchanged (RK4: 4
// evaluations, Verner: 8) and the results are those of the original method.
ButcherTablePtr make_fsal_safe(ButcherTablePtr table) {
  if (!table) return table;
  const int s = table->stages;
  if (table->c[s - 1] != 1.0) return table;
  bool truly_fsal = true;
  for (int j = 0; j < s; ++j) truly_fsal = truly_fsal && table->A[s - 1][j] == table->b[j];
  if (truly_fsal) return table;
  const bool embedded = table->d != nullptr;
  ButcherTablePtr padded(ARKodeButcherTable_Alloc(s + 1, embedded ? SUNTRUE : SUNFALSE));
  if (!padded) return padded;
  padded->q = table->q;
  padded->p = table->p;
  for (int i = 0; i <= s; ++i) {
    for (int j = 0; j <= s; ++j) padded->A[i][j] = 0.0;
  }
  for (int i = 0; i < s; ++i) {
    padded->c[i] = table->c[i];
    padded->b[i] = table->b[i];
    if (embedded) padded->d[i] = table->d[i];
    for (int j = 0; j < s; ++j) padded->A[i][j] = table->A[i][j];
  }
  padded->c[s] = 1.0;
  for (int j = 0; j < s; ++j) padded->A[s][j] = table->b[j];
  padded->b[s] = 0.0;
  if (embedded) padded->d[s] = 0.0;
  return padded;
}

}  // namespace

const char* to_string(IntegratorMethod method) {
  switch (method) {
    case IntegratorMethod::kAdaptiveRungeKutta: return "adaptive_runge_kutta";
    case IntegratorMethod::kFixedStepRk4: return "fixed_step_rk4";
    case IntegratorMethod::kBdf: return "bdf";
  }
  return "unknown";
}

const char* to_string(IntegrationStatus status) {
  switch (status) {
    case IntegrationStatus::kOk: return "ok";
    case IntegrationStatus::kRightHandSideFailed: return "right_hand_side_failed";
    case IntegrationStatus::kNonFiniteState: return "non_finite_state";
    case IntegrationStatus::kTooMuchWork: return "too_much_work";
    case IntegrationStatus::kSolverFailure: return "solver_failure";
  }
  return "unknown";
}

std::string IntegratorOptions::validate(int dimension) const {
  const bool fixed = method == IntegratorMethod::kFixedStepRk4;
  if (method != IntegratorMethod::kAdaptiveRungeKutta && !fixed && method != IntegratorMethod::kBdf) {
    return bad_value("method", std::to_string(static_cast<int>(method)),
                     "kAdaptiveRungeKutta, kFixedStepRk4 or kBdf");
  }
  if (!(relative_tolerance >= 0.0 && relative_tolerance <= kMaxRelativeTolerance)) {
    return bad_value("relative_tolerance", format_number(relative_tolerance),
                     "[0, " + format_number(kMaxRelativeTolerance) + "]");
  }
  const std::string per_state = dimension >= 1 ? std::to_string(dimension) : std::string("one per state");
  if (dimension >= 1) {
    const bool size_ok = absolute_tolerances.size() == static_cast<std::size_t>(dimension) ||
                         (fixed && absolute_tolerances.empty());
    if (!size_ok) {
      return "IntegratorOptions.absolute_tolerances has " + std::to_string(absolute_tolerances.size()) +
             " entries; allowed: exactly " + per_state + " (one per state)" + (fixed ? " or none" : "");
    }
  } else if (!fixed && absolute_tolerances.empty()) {
    return "IntegratorOptions.absolute_tolerances is empty; allowed: one entry per state";
  }
  for (std::size_t i = 0; i < absolute_tolerances.size(); ++i) {
    const double value = absolute_tolerances[i];
    if (!(std::isfinite(value) && value > 0.0)) {
      return bad_value("absolute_tolerances[" + std::to_string(i) + "]", format_number(value), "finite and > 0");
    }
  }
  if (dimension >= 1 && !no_relative_tolerance.empty() &&
      no_relative_tolerance.size() != static_cast<std::size_t>(dimension)) {
    return "IntegratorOptions.no_relative_tolerance has " + std::to_string(no_relative_tolerance.size()) +
           " entries; allowed: none (all false) or exactly " + per_state + " (one per state)";
  }
  if (fixed && !(std::isfinite(fixed_step_s) && fixed_step_s > 0.0)) {
    return bad_value("fixed_step_s", format_number(fixed_step_s), "finite and > 0 [s]");
  }
  if (!(std::isfinite(max_step_s) && max_step_s >= 0.0)) {
    return bad_value("max_step_s", format_number(max_step_s), "finite and >= 0 [s] (0 = no limit)");
  }
  if (max_steps_per_advance < 1) {
    return bad_value("max_steps_per_advance", std::to_string(max_steps_per_advance), ">= 1");
  }
  return "";
}

// ---- Implementation ------------------------------------------------------------------------------

struct Integrator::Impl {
  enum class Fault { kNone, kRecoverable, kFailed, kNonFinite };

  OdeSystem* system = nullptr;
  IntegratorOptions options;
  int n = 0;
  bool erk = true;
  bool fixed = false;
  std::vector<double> absolute_tolerance;  // per state
  std::vector<double> relative_factor;     // per state: relative_tolerance or 0

  SUNContext context = nullptr;
  N_Vector y = nullptr;  // the output state (SUNDIALS keeps its own internal copy)
  SUNMatrix matrix = nullptr;
  SUNLinearSolver linear_solver = nullptr;
  void* memory = nullptr;  // ERKStep or CVODE memory
  double time = 0.0;

  // Failure bookkeeping; the buffers are fixed so that failures do not allocate.
  long rhs_calls = 0;
  Fault fault = Fault::kNone;
  IntegrationStatus sticky = IntegrationStatus::kOk;
  std::array<char, 320> fault_text{};
  std::array<char, 320> solver_text{};
  std::string message;  // capacity reserved in the constructor

  // Statistics carried across re-initialisations (ERKStepReInit / CVodeReInit zero SUNDIALS'
  // counters; CVODE's linear-solver counters only at the next CVode call, hence the stale flag).
  long base_steps = 0;
  long base_error_test_failures = 0;
  long base_jacobian_evaluations = 0;
  bool jacobian_counter_stale = false;
  double carried_last_step_s = 0.0;  // reported until the first step after a re-initialisation
  bool last_step_stale = true;
  bool warming_up = false;  // the RHS returns zeros without calling the system (constructor only)

  Impl() = default;
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  ~Impl() {
    // The integrator memory references the solver, matrix and vector: free it first, the
    // context last.
    if (memory != nullptr) {
      if (erk) {
        ERKStepFree(&memory);
      } else {
        CVodeFree(&memory);
      }
    }
    if (linear_solver != nullptr) SUNLinSolFree(linear_solver);
    if (matrix != nullptr) SUNMatDestroy(matrix);
    if (y != nullptr) N_VDestroy(y);
    if (context != nullptr) SUNContext_Free(&context);
  }

  void check(int flag, const char* call) const {
    if (flag < 0) {
      throw std::runtime_error(std::string("Integrator: ") + call + " failed with flag " + std::to_string(flag) +
                               (solver_text[0] != '\0' ? std::string(": ") + solver_text.data() : std::string()));
    }
  }

  // The first unrecoverable fault wins; a recoverable one only fills an empty record. Returns
  // whether the caller should write fault_text.
  bool take_fault(Fault kind) noexcept {
    if (fault == Fault::kFailed || fault == Fault::kNonFinite) return false;
    if (kind == Fault::kRecoverable && fault == Fault::kRecoverable) return false;
    fault = kind;
    return true;
  }

  void set_message(const char* text) noexcept {
    std::size_t length = 0;
    while (length + 1 < kMessageCapacity && text[length] != '\0') ++length;
    message.assign(text, length);  // fits the reserved capacity: no allocation
  }

  IntegrationStatus fail(IntegrationStatus status, bool make_sticky, const char* text) noexcept {
    set_message(text);
    if (make_sticky) sticky = status;
    return status;
  }

  static int rhs(sunrealtype t, N_Vector y_vector, N_Vector derivative_vector, void* user_data) noexcept {
    Impl& self = *static_cast<Impl*>(user_data);
    const double* state = N_VGetArrayPointer(y_vector);
    double* derivative = N_VGetArrayPointer(derivative_vector);
    if (self.warming_up) {
      std::fill(derivative, derivative + self.n, 0.0);
      return 0;
    }
    if (!all_finite(state, self.n)) {
      const int i = first_non_finite(state, self.n);
      if (self.take_fault(Fault::kNonFinite)) {
        std::snprintf(self.fault_text.data(), self.fault_text.size(),
                      "non-finite state[%d] = %g passed to the right-hand side at t = %.17g s", i, state[i], t);
      }
      return -1;
    }
    ++self.rhs_calls;
    const int code = self.system->right_hand_side(t, state, derivative);
    if (code < 0) {
      if (self.take_fault(Fault::kFailed)) {
        std::snprintf(self.fault_text.data(), self.fault_text.size(),
                      "the right-hand side returned %d (unrecoverable) at t = %.17g s", code, t);
      }
      return -1;
    }
    if (code > 0) {
      if (self.take_fault(Fault::kRecoverable)) {
        std::snprintf(self.fault_text.data(), self.fault_text.size(),
                      "the right-hand side returned %d (recoverable) at t = %.17g s", code, t);
      }
      return code;
    }
    if (!all_finite(derivative, self.n)) {
      const int i = first_non_finite(derivative, self.n);
      if (self.take_fault(Fault::kNonFinite)) {
        std::snprintf(self.fault_text.data(), self.fault_text.size(),
                      "the right-hand side produced derivative[%d] = %g at t = %.17g s", i, derivative[i], t);
      }
      return -1;
    }
    return 0;
  }

  // Whether every value is finite, in one branch-free pass (|x| <= DBL_MAX is false for an
  // infinity and for a NaN).
  static bool all_finite(const double* values, int n) noexcept {
    bool finite = true;
    for (int i = 0; i < n; ++i) finite &= std::fabs(values[i]) <= std::numeric_limits<double>::max();
    return finite;
  }
  static int first_non_finite(const double* values, int n) noexcept {
    int i = 0;
    while (i < n && std::isfinite(values[i])) ++i;
    return i;
  }

  // w_i = 1 / (rtol |y_i| + atol_i), or 1 / atol_i where no_relative_tolerance[i].
  static int error_weights(N_Vector y_vector, N_Vector weight_vector, void* user_data) noexcept {
    Impl& self = *static_cast<Impl*>(user_data);
    const double* state = N_VGetArrayPointer(y_vector);
    double* weight = N_VGetArrayPointer(weight_vector);
    for (int i = 0; i < self.n; ++i) {
      if (!std::isfinite(state[i])) {
        if (self.take_fault(Fault::kNonFinite)) {
          std::snprintf(self.fault_text.data(), self.fault_text.size(),
                        "non-finite state[%d] = %g when computing the error weights", i, state[i]);
        }
        return -1;
      }
      weight[i] = 1.0 / (self.relative_factor[i] * std::fabs(state[i]) + self.absolute_tolerance[i]);
    }
    return 0;
  }

  // Fixed-step RK4 estimates no error and ERKStep then reads the weights for nothing but a
  // diagnostic it ignores in fixed-step mode ("too much accuracy requested"), yet asks for them
  // every step: unit weights, at no cost. Non-finite states are caught by rhs() and advance_to().
  static int unit_weights(N_Vector /*y_vector*/, N_Vector weight_vector, void* user_data) noexcept {
    const Impl& self = *static_cast<const Impl*>(user_data);
    double* weight = N_VGetArrayPointer(weight_vector);
    for (int i = 0; i < self.n; ++i) weight[i] = 1.0;
    return 0;
  }

  // Dense difference-quotient Jacobian with CVODE's own increments (cvLsDenseDQJac):
  //   inc_j = max(sqrt(uround) |y_j|, min_inc / ewt_j),
  //   min_inc = 1000 |h| uround N ||f||_wrms (or 1 when f = 0),
  //   column j = (f(t, y + inc_j e_j) - f(t, y)) / inc_j.
  // SUNDIALS 6.4.1's internal version allocates (N_VCloneEmpty) on every evaluation; this one
  // works in the solver's scratch vectors. tmp1: perturbed derivative, tmp2: perturbed state,
  // tmp3: error weights.
  static int dense_dq_jacobian(sunrealtype t, N_Vector y_vector, N_Vector f_vector, SUNMatrix jacobian,
                               void* user_data, N_Vector tmp1, N_Vector tmp2, N_Vector tmp3) noexcept {
    Impl& self = *static_cast<Impl*>(user_data);
    if (CVodeGetErrWeights(self.memory, tmp3) != CV_SUCCESS) return -1;
    sunrealtype tcur = 0.0;
    sunrealtype gamma = 0.0;
    sunrealtype rl1 = 1.0;
    N_Vector ypred = nullptr;
    N_Vector yn = nullptr;
    N_Vector fn = nullptr;
    N_Vector zn1 = nullptr;
    void* data = nullptr;
    if (CVodeGetNonlinearSystemData(self.memory, &tcur, &ypred, &yn, &fn, &gamma, &rl1, &zn1, &data) != CV_SUCCESS) {
      return -1;
    }
    const double h = rl1 != 0.0 ? gamma / rl1 : 0.0;
    const double uround = SUN_UNIT_ROUNDOFF;
    const double srur = std::sqrt(uround);
    const double f_norm = N_VWrmsNorm(f_vector, tmp3);
    const double min_increment = f_norm != 0.0 ? 1000.0 * std::fabs(h) * uround * self.n * f_norm : 1.0;
    const double* y = N_VGetArrayPointer(y_vector);
    const double* f = N_VGetArrayPointer(f_vector);
    const double* weight = N_VGetArrayPointer(tmp3);
    double* f_perturbed = N_VGetArrayPointer(tmp1);
    double* y_perturbed = N_VGetArrayPointer(tmp2);
    std::copy(y, y + self.n, y_perturbed);
    for (int j = 0; j < self.n; ++j) {
      const double increment = std::max(srur * std::fabs(y[j]), min_increment / weight[j]);
      y_perturbed[j] = y[j] + increment;
      const int code = rhs(t, tmp2, tmp1, user_data);
      if (code != 0) return code;
      y_perturbed[j] = y[j];
      const double inverse = 1.0 / increment;
      double* column = SUNDenseMatrix_Column(jacobian, j);
      for (int i = 0; i < self.n; ++i) column[i] = inverse * (f_perturbed[i] - f[i]);
    }
    return 0;
  }

  static void error_handler(int code, const char* module, const char* function, char* text, void* user_data) noexcept {
    if (code >= 0) return;  // warnings (e.g. "t + h = t") are dropped: nothing is printed
    Impl& self = *static_cast<Impl*>(user_data);
    std::snprintf(self.solver_text.data(), self.solver_text.size(), "%s in %s/%s: %s",
                  self.erk ? ark_flag_name(code) : cv_flag_name(code), module != nullptr ? module : "?",
                  function != nullptr ? function : "?", text != nullptr ? text : "");
  }

  void setup_erk(double t0) {
    memory = ERKStepCreate(&Impl::rhs, t0, y, context);
    if (memory == nullptr) throw std::runtime_error("Integrator: ERKStepCreate failed");
    check(ERKStepSetErrHandlerFn(memory, &Impl::error_handler, this), "ERKStepSetErrHandlerFn");
    check(ERKStepSetUserData(memory, this), "ERKStepSetUserData");
    ButcherTablePtr table;
    if (fixed) {
      table = make_rk4_table();
    } else {
      table = ButcherTablePtr(
          ARKodeButcherTable_LoadERK(options.use_verner ? ARKODE_VERNER_8_5_6 : ARKODE_DORMAND_PRINCE_7_4_5));
    }
    table = make_fsal_safe(std::move(table));
    if (!table) throw std::runtime_error("Integrator: cannot create the Butcher table");
    check(ERKStepSetTable(memory, table.get()), "ERKStepSetTable");  // copies the table
    if (fixed) {
      // Must be set before the first step: the RK4 table has no embedding, which ERKStep accepts
      // only in fixed-step mode. advance_to() sets the step of each interval.
      check(ERKStepSetFixedStep(memory, options.fixed_step_s), "ERKStepSetFixedStep");
    } else {
      check(ERKStepSetMaxStep(memory, options.max_step_s), "ERKStepSetMaxStep");
    }
    // SUNDIALS 6.4.1 interpolates the output to the stop time even when the step ends on it, and
    // ARKODE's default Hermite interpolant (degree min(q - 1, 5)) costs extra right-hand side
    // evaluations for degree > 3 (DP 5(4): +1, Verner: +4 per advance_to). The output is only ever
    // requested at the end of a step, where the cubic interpolant is exact, so use degree 3.
    check(ERKStepSetInterpolantDegree(memory, 3), "ERKStepSetInterpolantDegree");
    if (fixed) {
      check(ERKStepWFtolerances(memory, &Impl::unit_weights), "ERKStepWFtolerances");
    } else if (!absolute_tolerance.empty()) {
      check(ERKStepWFtolerances(memory, &Impl::error_weights), "ERKStepWFtolerances");
    }
    check(ERKStepSetMaxNumSteps(memory, options.max_steps_per_advance), "ERKStepSetMaxNumSteps");
  }

  void setup_cvode(double t0) {
    memory = CVodeCreate(CV_BDF, context);
    if (memory == nullptr) throw std::runtime_error("Integrator: CVodeCreate failed");
    check(CVodeSetErrHandlerFn(memory, &Impl::error_handler, this), "CVodeSetErrHandlerFn");
    check(CVodeInit(memory, &Impl::rhs, t0, y), "CVodeInit");
    check(CVodeSetUserData(memory, this), "CVodeSetUserData");
    check(CVodeWFtolerances(memory, &Impl::error_weights), "CVodeWFtolerances");
    matrix = SUNDenseMatrix(n, n, context);
    if (matrix == nullptr) throw std::runtime_error("Integrator: SUNDenseMatrix failed");
    linear_solver = SUNLinSol_Dense(y, matrix, context);
    if (linear_solver == nullptr) throw std::runtime_error("Integrator: SUNLinSol_Dense failed");
    check(CVodeSetLinearSolver(memory, linear_solver, matrix), "CVodeSetLinearSolver");
    // Difference-quotient Jacobian (n RHS calls each), same increments as CVODE's internal one,
    // which would allocate on every evaluation.
    check(CVodeSetJacFn(memory, &Impl::dense_dq_jacobian), "CVodeSetJacFn");
    check(CVodeSetStabLimDet(memory, SUNTRUE), "CVodeSetStabLimDet");
    check(CVodeSetMaxNumSteps(memory, options.max_steps_per_advance), "CVodeSetMaxNumSteps");
    check(CVodeSetMaxStep(memory, options.max_step_s), "CVodeSetMaxStep");
  }

  struct RawCounts {
    long steps = 0;
    long error_test_failures = 0;
    long jacobian_evaluations = 0;
    double last_step_s = 0.0;
  };

  RawCounts raw_counts() const noexcept {
    RawCounts raw;
    sunrealtype last_step = 0.0;
    if (erk) {
      ERKStepGetNumSteps(memory, &raw.steps);
      ERKStepGetNumErrTestFails(memory, &raw.error_test_failures);
      ERKStepGetLastStep(memory, &last_step);
    } else {
      CVodeGetNumSteps(memory, &raw.steps);
      CVodeGetNumErrTestFails(memory, &raw.error_test_failures);
      CVodeGetNumJacEvals(memory, &raw.jacobian_evaluations);
      CVodeGetLastStep(memory, &last_step);
    }
    raw.last_step_s = last_step;
    return raw;
  }

  // Restarts the solver at (t, y) as if freshly created with all options kept: the results from
  // here on are those of a new Integrator started at (t, y). SUNDIALS keeps its work memory.
  void reinitialise(double t) {
    const RawCounts before = raw_counts();
    if (erk) {
      check(ERKStepReInit(memory, &Impl::rhs, t, y), "ERKStepReInit");
    } else {
      check(CVodeReInit(memory, t, y), "CVodeReInit");
    }
    const RawCounts after = raw_counts();
    base_steps += before.steps - after.steps;
    base_error_test_failures += before.error_test_failures - after.error_test_failures;
    if (!erk) {
      if (!jacobian_counter_stale) base_jacobian_evaluations += before.jacobian_evaluations;
      jacobian_counter_stale = true;
    }
    if (!last_step_stale) carried_last_step_s = before.last_step_s;
    last_step_stale = true;
  }

  // SUNDIALS allocates its stage, interpolation and solver work vectors lazily, in the first
  // ERKStepEvolve / CVode call. Take one throw-away step of y' = 0 from y = 0 here (the system is
  // not called), then re-initialise at the real initial condition: advance_to() never allocates,
  // and the results are bit-identical to those without this warm-up.
  // Precondition: the solver was created at (t0, y = 0).
  void warm_up(double t0, const double* initial_state) {
    warming_up = true;
    sunrealtype reached = t0;
    const double stop = t0 + 1.0;
    int flag = 0;
    if (erk) {
      flag = ERKStepSetStopTime(memory, stop);
      if (flag >= 0) flag = ERKStepEvolve(memory, stop, y, &reached, ARK_ONE_STEP);
    } else {
      flag = CVodeSetStopTime(memory, stop);
      if (flag >= 0) flag = CVode(memory, stop, y, &reached, CV_ONE_STEP);
    }
    warming_up = false;
    check(flag, erk ? "ERKStepEvolve (warm-up)" : "CVode (warm-up)");
    std::copy(initial_state, initial_state + n, N_VGetArrayPointer(y));
    reinitialise(t0);
    base_steps = 0;
    base_error_test_failures = 0;
    base_jacobian_evaluations = 0;
    carried_last_step_s = 0.0;
    solver_text[0] = '\0';
  }

  bool state_is_finite(int* bad_index) const noexcept {
    const double* state = N_VGetArrayPointer(y);
    for (int i = 0; i < n; ++i) {
      if (!std::isfinite(state[i])) {
        *bad_index = i;
        return false;
      }
    }
    return true;
  }
};

Integrator::Integrator(OdeSystem& system, const IntegratorOptions& options, double initial_time_s,
                       const double* initial_state)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  const int n = system.dimension();
  if (n < 1) throw std::invalid_argument("Integrator: OdeSystem::dimension() = " + std::to_string(n) + "; allowed: >= 1");
  if (initial_state == nullptr) throw std::invalid_argument("Integrator: initial_state is null");
  if (!std::isfinite(initial_time_s)) {
    throw std::invalid_argument("Integrator: initial_time_s = " + format_number(initial_time_s) + "; allowed: finite");
  }
  const std::string problem = options.validate(n);
  if (!problem.empty()) throw std::invalid_argument(problem);

  s.system = &system;
  s.options = options;
  s.n = n;
  s.erk = options.method != IntegratorMethod::kBdf;
  s.fixed = options.method == IntegratorMethod::kFixedStepRk4;
  s.time = initial_time_s;
  s.message.reserve(kMessageCapacity);
  if (!options.absolute_tolerances.empty()) {
    s.absolute_tolerance = options.absolute_tolerances;
    s.relative_factor.assign(static_cast<std::size_t>(n), options.relative_tolerance);
    for (std::size_t i = 0; i < options.no_relative_tolerance.size(); ++i) {
      if (options.no_relative_tolerance[i]) s.relative_factor[i] = 0.0;
    }
  }

  if (SUNContext_Create(nullptr, &s.context) != 0 || s.context == nullptr) {
    s.context = nullptr;
    throw std::runtime_error("Integrator: SUNContext_Create failed");
  }
  s.y = N_VNew_Serial(n, s.context);
  if (s.y == nullptr) throw std::runtime_error("Integrator: N_VNew_Serial failed");
  // The fused vector operations (one pass for a stage's linear combination instead of one
  // N_VScale and a chain of N_VLinearSum): the same sums in the same order, fewer passes and calls.
  // The steppers' internal vectors are clones of y and inherit them.
  if (N_VEnableFusedOps_Serial(s.y, SUNTRUE) != 0) throw std::runtime_error("Integrator: N_VEnableFusedOps_Serial failed");
  std::fill(N_VGetArrayPointer(s.y), N_VGetArrayPointer(s.y) + n, 0.0);  // warm_up() starts from y = 0
  if (s.erk) {
    s.setup_erk(initial_time_s);
  } else {
    s.setup_cvode(initial_time_s);
  }
  s.warm_up(initial_time_s, initial_state);
}

Integrator::~Integrator() = default;

IntegrationStatus Integrator::advance_to(double stop_time_s) noexcept {
  Impl& s = *impl_;
  if (s.sticky != IntegrationStatus::kOk) return s.sticky;
  std::array<char, kMessageCapacity> text{};
  if (!std::isfinite(stop_time_s) || stop_time_s < s.time) {
    std::snprintf(text.data(), text.size(), "advance_to(%.17g): the stop time must be finite and >= time_s() = %.17g",
                  stop_time_s, s.time);
    return s.fail(IntegrationStatus::kSolverFailure, false, text.data());
  }
  if (stop_time_s == s.time) {
    s.message.clear();
    return IntegrationStatus::kOk;
  }

  s.fault = Impl::Fault::kNone;
  s.fault_text[0] = '\0';
  s.solver_text[0] = '\0';
  sunrealtype reached = s.time;
  int flag = 0;
  bool one_step = false;
  if (s.erk) {
    if (s.fixed) {
      // n equal steps per interval, each <= fixed_step_s, so the last one lands on the stop time.
      sunrealtype internal_time = s.time;
      ERKStepGetCurrentTime(s.memory, &internal_time);
      double interval = stop_time_s - internal_time;
      if (!(interval > 0.0)) interval = stop_time_s - s.time;
      const double ratio = interval / s.options.fixed_step_s;
      const double steps = std::max(1.0, std::ceil(ratio - 1e-9));
      flag = ERKStepSetFixedStep(s.memory, interval / steps);
      // Exact landing needs stop - t exact: t >= stop / 2 (Sterbenz) or t = 0.
      one_step = steps == 1.0 && (internal_time == 0.0 || (internal_time > 0.0 && internal_time >= 0.5 * stop_time_s));
    }
    if (one_step) {
      // One step of exactly the interval (the usual case: the step is the control period). It lands
      // on the stop time exactly (t + (stop - t) == stop, see one_step), so no stop time is set and
      // ARKODE returns the step's end state itself instead of evaluating its interpolant there
      // (the same numbers at more cost: the CI and nightly suites are bitwise identical).
      if (flag >= 0) flag = ERKStepEvolve(s.memory, stop_time_s, s.y, &reached, ARK_ONE_STEP);
    } else {
      if (flag >= 0) flag = ERKStepSetStopTime(s.memory, stop_time_s);  // cleared by 6.4.1 once reached
      if (flag >= 0) flag = ERKStepEvolve(s.memory, stop_time_s, s.y, &reached, ARK_NORMAL);
    }
  } else {
    flag = CVodeSetStopTime(s.memory, stop_time_s);  // cleared by 6.4.1 once reached
    if (flag >= 0) flag = CVode(s.memory, stop_time_s, s.y, &reached, CV_NORMAL);
    s.jacobian_counter_stale = false;
  }
  s.last_step_stale = false;
  s.time = reached;

  int bad_index = 0;
  if (flag >= 0) {
    if (s.state_is_finite(&bad_index)) {
      s.message.clear();
      return IntegrationStatus::kOk;
    }
    std::snprintf(text.data(), text.size(), "%s advance_to(%.17g): state[%d] = %g is not finite at t = %.17g s",
                  to_string(s.options.method), stop_time_s, bad_index, N_VGetArrayPointer(s.y)[bad_index], s.time);
    return s.fail(IntegrationStatus::kNonFiniteState, true, text.data());
  }

  IntegrationStatus status = IntegrationStatus::kSolverFailure;
  const bool too_much_work = s.erk ? flag == ARK_TOO_MUCH_WORK : flag == CV_TOO_MUCH_WORK;
  const bool rhs_flag = s.erk ? (flag == ARK_RHSFUNC_FAIL || flag == ARK_FIRST_RHSFUNC_ERR ||
                                 flag == ARK_REPTD_RHSFUNC_ERR || flag == ARK_UNREC_RHSFUNC_ERR)
                              : (flag == CV_RHSFUNC_FAIL || flag == CV_FIRST_RHSFUNC_ERR ||
                                 flag == CV_REPTD_RHSFUNC_ERR || flag == CV_UNREC_RHSFUNC_ERR);
  if (s.fault == Impl::Fault::kNonFinite) {
    status = IntegrationStatus::kNonFiniteState;
  } else if (s.fault == Impl::Fault::kFailed) {
    status = IntegrationStatus::kRightHandSideFailed;
  } else if (too_much_work) {
    status = IntegrationStatus::kTooMuchWork;
  } else if (rhs_flag) {
    status = IntegrationStatus::kRightHandSideFailed;
  }
  if (s.solver_text[0] == '\0') {
    std::snprintf(s.solver_text.data(), s.solver_text.size(), "%s",
                  s.erk ? ark_flag_name(flag) : cv_flag_name(flag));
  }
  std::snprintf(text.data(), text.size(), "%s advance_to(%.17g) stopped at t = %.17g s: %s%s%s%s(solver: %s)",
                to_string(s.options.method), stop_time_s, s.time, to_string(status),
                s.fault_text[0] != '\0' ? ": " : "", s.fault_text.data(), " ", s.solver_text.data());
  return s.fail(status, status != IntegrationStatus::kTooMuchWork, text.data());
}

double Integrator::time_s() const noexcept { return impl_->time; }

const double* Integrator::state() const noexcept { return N_VGetArrayPointer(impl_->y); }

void Integrator::reset_state(double time_s, const double* state) {
  Impl& s = *impl_;
  if (state == nullptr) throw std::invalid_argument("Integrator::reset_state: state is null");
  if (!std::isfinite(time_s)) {
    throw std::invalid_argument("Integrator::reset_state: time_s = " + format_number(time_s) + "; allowed: finite");
  }
  std::copy(state, state + s.n, N_VGetArrayPointer(s.y));
  s.solver_text[0] = '\0';
  s.reinitialise(time_s);
  s.time = time_s;
  s.sticky = IntegrationStatus::kOk;
  s.fault = Impl::Fault::kNone;
  s.message.clear();
}

IntegratorStatistics Integrator::statistics() const noexcept {
  const Impl& s = *impl_;
  const Impl::RawCounts raw = s.raw_counts();
  IntegratorStatistics result;
  result.steps = s.base_steps + raw.steps;
  result.rhs_evaluations = s.rhs_calls;
  result.error_test_failures = s.base_error_test_failures + raw.error_test_failures;
  result.jacobian_evaluations = s.base_jacobian_evaluations + (s.jacobian_counter_stale ? 0 : raw.jacobian_evaluations);
  result.last_step_s = s.last_step_stale ? s.carried_last_step_s : raw.last_step_s;
  return result;
}

const std::string& Integrator::failure_message() const noexcept { return impl_->message; }

int Integrator::dimension() const noexcept { return impl_->n; }

const IntegratorOptions& Integrator::options() const noexcept { return impl_->options; }

}  // namespace autogyro::core
