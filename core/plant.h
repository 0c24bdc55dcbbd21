// The plant as an ODE: the 28 states [q, q', v_1, v_2] of the autogyro under aerodynamics, the
// elastic catenary tether, brake torques and gravity, q'' = A^{-1}(Q - B) by the mass matrix's
// block structure (solve_mass_system, core/autogyro_model.h).
//
// Brake torques are zero-order-hold inputs set between integrator calls (set_brake_torques);
// they enter only the psi_i equations (seed eq. EOM_con). Parts can be switched off for
// verification (energy conservation runs with aerodynamics and tether off), and the frame can be
// locked (x_c, z_c, beta held) for isolated-rotor tests.
//
// Thread safety: a plant owns mutable per-run state (the tether solver's warm start, the inputs);
// one plant per simulation. It only reads the shared AutogyroModel and WindField.
#pragma once

#include <array>
#include <optional>
#include <span>

#include "core/autogyro_model.h"
#include "core/integrator.h"
#include "core/tether_drag.h"
#include "core/wind.h"

namespace autogyro::core {

struct PlantConfiguration {
  bool aerodynamics = true;
  bool tether = true;
  bool lock_frame = false;  // hold x_c, z_c, beta: their accelerations are zero
};

// Everything the plant computes at one state, for recording and metrics.
struct PlantOutputs {
  AerodynamicLoads aerodynamics;
  TetherSolution tether{};
  Vector3 wind_m_s = Vector3::Zero();
  double air_density_kg_m3 = 0;
  std::array<double, kRotorCount> brake_torque_nm{};
  std::array<double, kRotorCount> regenerated_power_w{};  // -u_i psi_i' >= 0
};

// Why the last right-hand side failed (kNone when it did not).
enum class PlantFailure { kNone, kTetherNotConverged, kMassMatrixNotPositiveDefinite, kRotorStopped };
const char* to_string(PlantFailure failure);

// What a closed-loop simulation needs of a plant (core/simulation.h): the ODE, zero-order-hold
// brake inputs and the recorded outputs. Implemented by the full model (AutogyroPlant) and the
// reduced-order model (core/reduced_order_model.h); both use the full model's 28-state layout.
class ClosedLoopPlant : public OdeSystem {
 public:
  // Zero-order-hold brake torques u_i [N m], applied as given (the controller clamps them).
  virtual void set_brake_torques(double rotor_1_nm, double rotor_2_nm) = 0;
  // Evaluates the plant at a state and fills every output (not used in the hot path).
  virtual void evaluate(double time_s, const double* state, double* derivative, PlantOutputs& outputs) noexcept = 0;
  // Why the last right-hand side failed (kNone when it did not).
  virtual PlantFailure last_failure() const = 0;
  virtual double rotor_radius() const = 0;  // R [m], for the recorded advance ratio
  // The states that evolve, as increasing indices into the 28-state layout; every other state has
  // a derivative of exactly 0 at every state, so it keeps its initial value. simulate() integrates
  // only these (the solver's vector operations then run over them alone, with the same numbers
  // for the fixed-step method). Empty (the default) means all 28.
  virtual std::span<const int> evolving_states() const { return {}; }
};

class AutogyroPlant final : public ClosedLoopPlant {
 public:
  AutogyroPlant(const AutogyroModel& model, const WindField& wind, PlantConfiguration configuration = {});

  int dimension() const override { return kStateCount; }
  // Returns 0, or 1 (recoverable: the tether did not converge at a trial state), or -1 (A is
  // not positive definite). Never throws; no allocation.
  int right_hand_side(double time_s, const double* state, double* derivative) noexcept override;

  // Zero-order-hold brake torques u_i [N m], applied as given (the controller clamps them).
  void set_brake_torques(double rotor_1_nm, double rotor_2_nm) override;

  // Evaluates the plant at a state and fills every output (not used in the hot path).
  void evaluate(double time_s, const double* state, double* derivative, PlantOutputs& outputs) noexcept override;

  PlantFailure last_failure() const override { return last_failure_; }
  double rotor_radius() const override { return model_.parameters().rotor_radius; }
  const AutogyroModel& model() const { return model_; }

 private:
  const AutogyroModel& model_;
  const WindField& wind_;
  PlantConfiguration configuration_;
  std::optional<TetherStatics> tether_;  // only with the tether on
  std::array<double, kRotorCount> brake_torque_nm_{};
  PlantOutputs scratch_;
  MassMatrix mass_;
  CoordinateVector bias_;
  PlantFailure last_failure_ = PlantFailure::kNone;
};

}  // namespace autogyro::core
