// One closed-loop flight: the plant integrated from controller sample to controller sample, the
// brake torques held constant in between (zero-order hold), a pitch reference from a supplied
// law, and decimated samples recorded for metrics and plots.
//
// A run that fails (solver failure, non-finite state, ground strike, tether failure) is a result
// with a status and a reason, never an exception; simulate() throws only for invalid options.
// A run is a pure function of its arguments: the same inputs give bit-identical results.
//
// Thread safety: simulate() may run concurrently on different threads with a shared model and
// wind (each call owns its plant, controller, integrator and SUNDIALS context).
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "core/autogyro_model.h"
#include "core/braking_controller.h"
#include "core/integrator.h"
#include "core/plant.h"
#include "core/wind.h"

namespace autogyro::core {

using PlantState = std::array<double, kStateCount>;

enum class RunStatus { kCompleted, kStopped, kGroundStrike, kSolverFailure, kNonFiniteState };
const char* to_string(RunStatus status);

// One recorded instant (SI units, radians).
struct TimeSample {
  double time_s;
  double x_m, z_m, pitch_rad, pitch_reference_rad;
  std::array<double, kRotorCount> rotor_speed_rad_s;
  std::array<double, kRotorCount> advance_ratio;  // seed definition: V_w cos(beta) / (psi' R)
  std::array<double, kRotorCount> thrust_n;
  std::array<double, kRotorCount> inflow_m_s;
  std::array<double, kRotorCount> brake_torque_nm;
  double tension_n;          // at the vehicle
  double wind_m_s;           // horizontal wind at the vehicle
  double mean_wind_m_s;      // the schedule's mean at this time
  std::array<double, kRotorCount> regenerated_power_w;
  // Filled by the pitch reference source (NaN when it has no estimator).
  double a_hat, b_hat, c_hat;   // estimate of z ~ -a beta^2 + b beta + c (beta in rad)
  double pitch_at_max_rad;      // beta|zmax = b_hat / (2 a_hat)
  double estimator_error_m;     // e_zh on entry of the last estimator update
};

// Supplies the pitch reference beta_r [rad] at each controller sample. Implementations hold their
// own state (estimators, integrators) and belong to one simulation.
class PitchReferenceSource {
 public:
  virtual ~PitchReferenceSource() = default;
  // Called once per controller sample, in time order, with the state at that sample.
  virtual double pitch_reference(double time_s, const double* state) = 0;
  // Adds the source's own quantities (estimates) to a recorded sample.
  virtual void annotate(TimeSample& /*sample*/) const {}
  // Told the brake torques the PI law commanded at this sample (after pitch_reference()).
  virtual void observe_brakes(const std::array<double, kRotorCount>& /*torque_nm*/) {}
};

// Holds a fixed pitch.
class ConstantPitchReference final : public PitchReferenceSource {
 public:
  explicit ConstantPitchReference(double pitch_rad) : pitch_rad_(pitch_rad) {}
  double pitch_reference(double, const double*) override { return pitch_rad_; }

 private:
  double pitch_rad_;
};

struct SimulationOptions {
  double duration_s = 600.0;
  double controller_period_s = 0.01;   // the PI loop's sample time
  double record_period_s = 0.1;        // 0: record nothing
  IntegratorOptions integrator;        // default_integrator_options() if absolute_tolerances is empty
  BrakingGains braking;
  PlantConfiguration plant;
  bool braking_enabled = true;
  double initial_brake_integral_rad_s = 0.0;  // the PI integral at t = 0 (a warm start)
  PitchReferenceSource* pitch_reference = nullptr;  // not owned; null: hold the initial pitch
  // Optional: called at each recorded sample; returning true ends the run with kStopped.
  std::function<bool(const TimeSample&)> stop_when;
  // Optional: called about every 1 % of the duration with the simulated time (for progress bars).
  std::function<void(double time_s)> progress;
};

struct SimulationResult {
  RunStatus status = RunStatus::kCompleted;
  std::string reason;
  double end_time_s = 0;
  PlantState final_state{};
  IntegratorStatistics statistics;
  double wall_time_s = 0;
  std::array<double, kRotorCount> harvested_energy_j{};  // integral of -u_i psi_i' dt
  std::vector<TimeSample> samples;
};

// model.md section 4: rtol 1e-6; x, z 1e-4 m; beta, theta 1e-7 rad; psi 1e-6 rad with no relative
// part (it grows without bound); rates 1e-5 / 1e-6; inflow 1e-6 m/s.
IntegratorOptions default_integrator_options(IntegratorMethod method = IntegratorMethod::kAdaptiveRungeKutta);

// Flies the full model (an AutogyroPlant built from options.plant).
// @throws std::invalid_argument naming the option for invalid durations, periods or gains.
SimulationResult simulate(const AutogyroModel& model, const WindField& wind, const PlantState& initial_state,
                          const SimulationOptions& options);

// Flies any plant with the same 28-state layout (the full model or the reduced-order model of
// core/reduced_order_model.h); options.plant is not used (the plant comes configured). The plant
// is used by this call only and must have been built on `wind`. The integrator advances only the
// plant's evolving_states() (the reduced model's 12; absolute tolerances and statistics are those
// of these states; a failure message's state index counts them, as its reason then says); the
// others keep their initial values, and the controllers, recording and final_state see all 28.
// @throws std::invalid_argument as above.
SimulationResult simulate(ClosedLoopPlant& plant, const WindField& wind, const PlantState& initial_state,
                          const SimulationOptions& options);

}  // namespace autogyro::core
