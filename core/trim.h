// Quasi-static trim (model.md 3.3): the equilibrium of the vehicle for one (wind, beta) pair,
// without time-marching the full model.
//
// For a rotor whose shaft is tilted by beta in a steady horizontal wind, the periodic blade-element
// solution of the same blade model as the full plant (elements, polars, flap dynamics with gravity,
// hinge offset) is found at 1 deg azimuth steps (RK4), with Glauert uniform inflow; the rotor speed
// is the stable root of the mean shaft torque balance <Q> = -u (u = 0 unbraked), searched on a 4 deg
// azimuth grid first and refined by secant steps on the 1 deg grid (the answer is the 1 deg grid's;
// each periodic solve is Newton's method on the flap state and inflow). Both rotors see the
// same air, so the vehicle carries 2 (T cos beta - H sin beta) - M g upward and 2 (T sin beta +
// H cos beta) downwind on the tether, and the elastic catenary gives the drift and the altitude.
//
// Infeasible points (no autorotation root, or rotor lift below the weight) are returned with
// feasible = false and a reason, never thrown.
//
// Thread safety: pure functions of their arguments; safe to call from several threads.
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/autogyro_model.h"

namespace autogyro::core {

constexpr int kTrimAzimuthSteps = 360;   // RK4 steps per revolution of the periodic blade solution (1 deg)
constexpr int kCoarseAzimuthSteps = 90;  // the coarse grid the autorotation root is searched on first (4 deg)

struct TrimPoint;

struct TrimOptions {
  double brake_torque_nm = 0.0;     // u on each rotor (<= 0)
  double advance_ratio_guess = 0.0; // a nearby solution's mu to start from (0: scan from mu = 0.03)
  double torque_tolerance_nm = 1e-7;
  // A solved point nearby (same wind and brake, a near pitch) to start from: its mu (instead of
  // advance_ratio_guess), its flap state at psi = 0 and its inflow. Read during the call only.
  const TrimPoint* start = nullptr;
  // Stop at the coarse azimuth grid's root (kCoarseAzimuthSteps, tolerances kCoarseToleranceScale
  // times looser): about 1e-6 relative from the fine answer at a tenth of the cost, for searches
  // that only rank points (the maximum's sweep). The flap tables then hold kCoarseAzimuthSteps entries.
  bool coarse_only = false;
};

struct TrimPoint {
  double wind_speed_m_s = 0;
  double pitch_rad = 0;
  bool feasible = false;
  std::string reason;               // why not feasible
  double advance_ratio = 0;         // mu = V cos(beta) / (Omega R), the seed's definition
  double rotor_speed_rad_s = 0;     // Omega
  double inflow_m_s = 0;            // uniform induced velocity v_i
  double inflow_ratio = 0;          // (V sin(beta) - v_i) / (Omega R)
  double thrust_n = 0;              // per rotor, along the shaft
  double h_force_n = 0;             // per rotor, in the disc plane, downwind
  double torque_residual_nm = 0;    // <Q> + u at the solution
  double coning_rad = 0;            // a0 = <theta>
  double longitudinal_flap_rad = 0; // a1 = -2 <theta cos psi>
  double lateral_flap_rad = 0;      // b1 = -2 <theta sin psi>
  double tether_horizontal_force_n = 0;
  double tether_vertical_force_n = 0;
  double tension_n = 0;             // at the vehicle
  double anchor_tension_n = 0;
  double x_m = 0;                   // drift of C from the anchor
  double z_m = 0;                   // altitude of C
  int torque_evaluations = 0;       // periodic solves, on either azimuth grid
  long blade_revolutions = 0;       // blade revolutions integrated, in fine-grid (360-step) equivalents
  int azimuth_steps = kTrimAzimuthSteps;  // entries of the flap tables below that hold the solution
  // Periodic flap solution of a blade at azimuth 2 pi k / azimuth_steps, k < azimuth_steps.
  std::array<double, kTrimAzimuthSteps> flap_rad{};
  std::array<double, kTrimAzimuthSteps> flap_rate_rad_s{};
};

// Why a point has no autorotation (TrimPoint::reason).
inline constexpr const char* kNoAutorotation = "no autorotation: the shaft torque has no stable root for 0.03 <= mu <= 2";

// The stable autorotation root of a rotor-torque residual r(mu) [N m] (negative below the root:
// the rotor slows; positive above it), shared by the full and the reduced-order trim: bracketed
// around `guess` (0: none) by widening steps of 20 %, else by a scan of 0.03 <= mu <= 2 in steps of
// 20 %, then refined by Illinois regula falsi until |r| < tolerance_nm or the bracket is 1e-12 mu
// wide. Returns nullopt when no bracket is found. `residual` is called in a fixed order, so
// callers that keep warm-start state in it stay deterministic.
std::optional<double> solve_autorotation(const std::function<double(double)>& residual, double guess,
                                         double tolerance_nm);

// Hangs a trimmed rotor pair from the elastic catenary: from point.pitch_rad, thrust_n and
// h_force_n (per rotor) and the vehicle's weight, fills the tether-end forces, x_m, z_m and both
// tensions and sets feasible, or sets reason when the rotors do not lift the weight. With an air
// load on the tether (has_air_load) the tether is core/tether_drag.h's, in the point's wind speed
// uniform along its length (the trim's wind has no shear) and the density at half its length.
void hang_from_tether(const AutogyroParameters& parameters, double total_mass_kg, TrimPoint& point);

// What a trim's rotor solution (everything but the tether-end forces, x_m, z_m, the tensions and
// feasibility, which hang_from_tether derives from it) depends on besides the wind, the pitch and
// the options: parameters_fingerprint() of the parameters with the tether's mass per length,
// stiffness, diameter and drag coefficients left out, and its length left out too unless the atmosphere is ISA (the
// trim takes the density at half the tether length). Equal texts give bit-identical rotor
// solutions; the cache key of rotor curves and load tables (core/model_cache.h).
std::string rotor_fingerprint(const AutogyroParameters& parameters);

TrimPoint solve_trim(const AutogyroModel& model, double wind_speed_m_s, double pitch_rad,
                     const TrimOptions& options = {});

// Trims over a grid of pitch angles at one wind speed, continuing each solution from the last.
std::vector<TrimPoint> solve_trim_sweep(const AutogyroModel& model, double wind_speed_m_s,
                                        const std::vector<double>& pitch_rad, const TrimOptions& options = {});

// Trims at one wind, each started from the nearest pitch solved before (its mu, flap state and
// inflow): what sweeps, maximum searches and boundary bisections call point after point. The
// result of each call depends on the calls before it only through the start, i.e. within the
// solver's tolerances. Not thread-safe (one per thread); `model` must outlive it.
class TrimContinuation {
 public:
  TrimContinuation(const AutogyroModel& model, double wind_speed_m_s, const TrimOptions& options = {});
  // `advance_ratio_guess` (> 0) replaces the options' guess while nothing has been solved yet.
  TrimPoint solve(double pitch_rad, bool coarse_only = false, double advance_ratio_guess = 0.0);

 private:
  static constexpr std::size_t kRemembered = 16;
  const AutogyroModel& model_;
  double wind_speed_m_s_;
  TrimOptions options_;
  std::vector<TrimPoint> solved_;
};

// The full 28-state initial condition on the trimmed periodic orbit: x, z from the catenary,
// psi_1 = psi_2 = 0, psi' = Omega, each blade's (theta, theta') from the periodic solution at its
// azimuth, v_i from Glauert.
std::array<double, kStateCount> initial_state_from_trim(const TrimPoint& trim);

}  // namespace autogyro::core
