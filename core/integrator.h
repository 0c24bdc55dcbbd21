// Time integration of the plant between controller samples (model.md section 4 "Numerics").
//
// An Integrator advances an OdeSystem from one stop time to the next (one controller sample,
// typically 0.01 s) with one of three SUNDIALS 6.4.1 methods:
//   kAdaptiveRungeKutta  ARKODE ERKStep, adaptive, Dormand-Prince 5(4) (or Verner 6(5));
//   kFixedStepRk4        ARKODE ERKStep, classical 4-stage RK4, fixed step, deterministic;
//   kBdf                 CVODE BDF, dense direct linear solver, difference-quotient Jacobian,
//                        BDF stability-limit detection on.
// Zero-order-hold inputs are changed by the caller between advance_to() calls (they only change
// the right-hand side, the solver history is kept: CVODE is never re-initialised by advance_to).
// After a jump in the state itself (a discontinuity) call reset_state().
//
// Units: time in seconds; the state is whatever the OdeSystem defines.
//
// Errors: the constructor throws std::invalid_argument for bad options (the message names the
// field, the value and the allowed range) and std::runtime_error if SUNDIALS cannot be set up.
// advance_to() never throws and never allocates: every failure becomes an IntegrationStatus with
// a human-readable failure_message(). SUNDIALS' own printing to stderr is switched off.
//
// Thread safety: one Integrator must be used by one thread at a time. Distinct Integrators may run
// concurrently in different threads (each owns its own SUNContext, there is no shared state),
// provided their OdeSystem objects are distinct or themselves thread-safe. Results depend only on
// the options, the initial state and the sequence of stop times and resets: a run gives the same
// bits whether it runs alone or next to others.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace autogyro::core {

// The ODE y' = f(t, y) to integrate. The dimension must not change over the object's lifetime.
class OdeSystem {
 public:
  virtual ~OdeSystem() = default;
  // Number of states, >= 1.
  virtual int dimension() const = 0;
  // Writes f(time_s, state) into derivative (both arrays of dimension()); must not keep the
  // pointers. Returns 0 on success, > 0 for a recoverable failure (the solver may retry with a
  // smaller step; CVODE does, ERKStep in SUNDIALS 6.4.1 gives up at once), < 0 for an
  // unrecoverable one (advance_to returns kRightHandSideFailed).
  // Must not throw; must not assume it is called with monotonically increasing times (stages,
  // rejected steps and difference-quotient Jacobians evaluate f at trial points).
  virtual int right_hand_side(double time_s, const double* state, double* derivative) noexcept = 0;
};

enum class IntegratorMethod {
  kAdaptiveRungeKutta,  // ERKStep, ARKODE_DORMAND_PRINCE_7_4_5 (or ARKODE_VERNER_8_5_6)
  kFixedStepRk4,        // ERKStep, classical RK4 with a fixed step
  kBdf,                 // CVODE BDF (orders 1..5), dense Newton, difference-quotient Jacobian
};
const char* to_string(IntegratorMethod method);

struct IntegratorOptions {
  IntegratorMethod method = IntegratorMethod::kAdaptiveRungeKutta;
  // Local error control (adaptive and BDF; ignored by kFixedStepRk4). The error weight of state i
  // is w_i = 1 / (relative_tolerance * |y_i| + absolute_tolerances[i]), or 1 / absolute_tolerances[i]
  // where no_relative_tolerance[i] (use it for angles that grow without bound, e.g. rotor azimuth).
  double relative_tolerance = 1e-6;          // allowed: [0, 0.1]
  std::vector<double> absolute_tolerances;   // one per state, each finite and > 0
                                             // (may be empty for kFixedStepRk4 only)
  std::vector<bool> no_relative_tolerance;   // empty (all false) or one per state
  // kFixedStepRk4 only: the largest step [s]. Each interval to a stop time is split into
  // n = ceil(interval / fixed_step_s) equal steps, so steps land exactly on the stop times.
  double fixed_step_s = 2e-3;                // allowed: finite, > 0
  double max_step_s = 0.0;                   // adaptive and BDF: largest step [s]; 0 = no limit
  long max_steps_per_advance = 1000000;      // allowed: >= 1; more steps in one advance_to()
                                             // gives kTooMuchWork
  bool use_verner = false;                   // kAdaptiveRungeKutta: Verner 6(5) instead of DP 5(4)

  // Checks every field. dimension >= 1 also checks the per-state vector sizes against it; a
  // negative dimension skips those size checks. Returns "" when valid, else a message naming the
  // first bad field, its value and the allowed range, e.g.
  // "IntegratorOptions.relative_tolerance = -1 is out of range; allowed: [0, 0.1]".
  std::string validate(int dimension = -1) const;
};

enum class IntegrationStatus {
  kOk,                   // reached the stop time
  kRightHandSideFailed,  // the OdeSystem returned < 0 (or kept returning > 0 until the solver gave up)
  kNonFiniteState,       // a NaN or infinity in the state or the derivative
  kTooMuchWork,          // max_steps_per_advance steps taken before the stop time
  kSolverFailure,        // anything else (error-test or convergence failures, bad stop time, ...)
};
const char* to_string(IntegrationStatus status);

// Cumulative counts since construction (kept across reset_state()).
struct IntegratorStatistics {
  long steps = 0;                 // accepted (for kFixedStepRk4: taken) steps
  long rhs_evaluations = 0;       // calls of OdeSystem::right_hand_side, including those of the
                                  // difference-quotient Jacobian (kBdf)
  long error_test_failures = 0;   // rejected steps (0 for kFixedStepRk4)
  long jacobian_evaluations = 0;  // kBdf only
  double last_step_s = 0.0;       // size of the last step taken [s]
};

class Integrator {
 public:
  // Sets up the solver at initial_time_s with initial_state (dimension() values, copied). The
  // system is referenced, not copied, and must outlive the Integrator. All memory is allocated
  // here, including SUNDIALS' lazily created work vectors (a throw-away step of y' = 0 from y = 0
  // forces them, then the solver is re-initialised; results are unaffected). The system's
  // right_hand_side is not called before the first advance_to().
  // @throws std::invalid_argument for bad options (see IntegratorOptions::validate), a system
  //         dimension < 1, a null initial_state or a non-finite initial_time_s.
  // @throws std::runtime_error if a SUNDIALS object cannot be created or configured.
  Integrator(OdeSystem& system, const IntegratorOptions& options, double initial_time_s,
             const double* initial_state);
  ~Integrator();
  Integrator(const Integrator&) = delete;
  Integrator& operator=(const Integrator&) = delete;

  // Integrates to exactly stop_time_s (the solver's stop time is set for every call, normal
  // mode). On kOk, time_s() == stop_time_s and state() is the state there. stop_time_s ==
  // time_s() is a no-op returning kOk; a stop time before time_s() or not finite returns
  // kSolverFailure and leaves the integrator unchanged.
  // On a failure, time_s() and state() are where the solver stopped and failure_message() tells
  // why. kTooMuchWork may be continued by calling advance_to() again; any other failure is
  // sticky: further calls return the same status without integrating until reset_state().
  // Never throws, never allocates, never prints.
  IntegrationStatus advance_to(double stop_time_s) noexcept;

  double time_s() const noexcept;
  // The current state (dimension() values); valid until the next non-const call.
  const double* state() const noexcept;

  // Restarts the integration from (time_s, state) after a discontinuity in the state: the solver
  // history is discarded (CVODE restarts at order 1, ERKStep estimates a new first step) and from
  // here on the results are bit-identical to those of a new Integrator constructed at
  // (time_s, state) with the same options. Statistics are kept (cumulative); a sticky failure is
  // cleared. time_s may lie before the current time. Does not allocate.
  // @throws std::invalid_argument for a null state or a non-finite time_s.
  // @throws std::runtime_error if SUNDIALS refuses the re-initialisation.
  void reset_state(double time_s, const double* state);

  IntegratorStatistics statistics() const noexcept;
  // Empty after a successful advance_to(); else the reason for the last failure.
  const std::string& failure_message() const noexcept;

  int dimension() const noexcept;
  const IntegratorOptions& options() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace autogyro::core
