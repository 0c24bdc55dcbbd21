// The 13-degree-of-freedom tethered dual-rotor autogyro (seed paper section 2; model.md 2.1-2.6).
//
// Generalized coordinates q = [x_c, z_c, beta, psi_1, theta_1..theta_4, psi_2, theta_5..theta_8]:
// frame centre C in the X-Z plane (X downwind, Z up), frame pitch beta (positive tilts the shafts
// downwind), rotor azimuths psi_i, blade flap angles theta_j (positive up). Blade orientation by the
// seed's y-z-y sequence R_{-theta_j,y} R_{psi_i + n pi/2, z} R_{beta,y}. Rotor 1 (blades 1-4) is the
// upwind rotor, at C - (l/2) x_F + d z_F; rotor 2 at C + (l/2) x_F + d z_F.
//
// The equations of motion A(q) q'' + B(q, q') = Q are assembled from the exact kinematics in
// Jacobian form (model.md 2.3-2.4): every blade is a uniform slender rod whose point at distance s
// from the hinge has position r_hinge + s b_x, so its Jacobian is J0 + s J1 and the rod integrates
// exactly with the moments m_b, S = m_b L_b / 2 and I = m_b L_b^2 / 3. B holds Coriolis,
// centrifugal and gravity terms. Q collects aerodynamics (blade elements), tether and brakes.
//
// Thread safety: an AutogyroModel is immutable after construction and may be shared by any number
// of threads; every method is const and allocation-free.
#pragma once

#include <Eigen/Dense>
#include <array>

#include "core/parameters.h"

namespace autogyro::core {

namespace detail {
struct RotorFrame;       // one rotor's frame axes and hub (core/autogyro_model.cc)
struct BladeKinematics;  // one blade's axes, Jacobians, velocities and bias accelerations
}  // namespace detail

constexpr int kCoordinateCount = 13;
constexpr int kMechanicalStateCount = 2 * kCoordinateCount;  // q then q'
constexpr int kInflowStateCount = 2;                          // uniform induced velocity per rotor
constexpr int kStateCount = kMechanicalStateCount + kInflowStateCount;
constexpr int kRotorCount = 2;
constexpr int kBladesPerRotor = 4;

// Indices into q.
constexpr int kHorizontalPosition = 0;  // x_c [m]
constexpr int kAltitude = 1;            // z_c [m]
constexpr int kPitch = 2;               // beta [rad]
constexpr int azimuth_index(int rotor) { return rotor == 0 ? 3 : 8; }                      // psi_i [rad]
constexpr int flap_index(int rotor, int blade) { return azimuth_index(rotor) + 1 + blade; }  // theta_j [rad]
// Index of the induced velocity of `rotor` in the full state.
constexpr int inflow_state_index(int rotor) { return kMechanicalStateCount + rotor; }

using Vector3 = Eigen::Vector3d;
using CoordinateVector = Eigen::Matrix<double, kCoordinateCount, 1>;
using MassMatrix = Eigen::Matrix<double, kCoordinateCount, kCoordinateCount>;

// Loads of one rotor from its blade elements, in shaft axes (z_F up the shaft, x_F downwind in the
// disc plane), and its momentum inflow.
struct RotorLoads {
  double thrust_n = 0;              // sum of element forces along z_F
  double h_force_n = 0;             // sum along x_F (positive downwind)
  double shaft_torque_nm = 0;       // aerodynamic torque about z_F (positive drives the rotor)
  double quasi_steady_inflow_m_s = 0;  // Glauert v_qs = T / (2 rho pi R^2 V')
  double inflow_rate_m_s2 = 0;      // dv_i/dt of the first-order dynamic inflow
  double advance_ratio = 0;         // mu = in-plane hub-relative wind / (psi' R)
  double inflow_ratio = 0;          // lambda = (w_n - v_i) / (psi' R), up-flow positive
};

struct AerodynamicLoads {
  CoordinateVector generalized_force = CoordinateVector::Zero();  // Q_aero
  std::array<RotorLoads, kRotorCount> rotor{};
};

// Lift and drag coefficients of the blade section at angle of attack alpha in (-pi, pi] (model.md
// 2.5 item 3): attached flow blended smoothly (C1) into a flat plate beyond stall, which also covers
// reverse flow.
struct SectionCoefficients {
  double lift;
  double drag;
};

// Solves A a = b for a mass matrix of this model's structure, by block elimination: the frame's
// coordinates (x, z, beta) couple with everything, each rotor's azimuth with its own four flaps,
// and nothing else couples (no rotor with the other, no flap with another flap; the blade blocks
// of assemble() have columns (x, z, beta, psi_r, theta_b) only). Each rotor's 5x5 block is an arrow
// matrix, eliminated in O(5); the frame's 3x3 Schur complement is factored by Cholesky. About a
// fifth of a dense 13x13 Cholesky's work, and the same solution to rounding.
// Returns false (acceleration unspecified) when a pivot is not positive and finite, i.e. A is not
// positive definite. Pure; no allocation.
bool solve_mass_system(const MassMatrix& mass, const CoordinateVector& right, CoordinateVector& acceleration);

class AutogyroModel {
 public:
  // Per-element values of one blade (elements_per_blade <= kMaxElements, parameters.cc): fixed
  // capacity, so the element loop allocates nothing.
  static constexpr int kMaxElements = 200;
  using ElementArray = Eigen::Array<double, Eigen::Dynamic, 1, 0, kMaxElements, 1>;

  // @throws ParameterError if the parameters are invalid.
  explicit AutogyroModel(const AutogyroParameters& parameters);

  const AutogyroParameters& parameters() const { return parameters_; }

  // A(q) and B(q, q') (B includes gravity). q and q' point to kCoordinateCount doubles.
  void mass_matrix_and_bias(const double* q, const double* q_dot, MassMatrix& mass, CoordinateVector& bias) const;

  // The air the vehicle flies in: inflow_m_s[rotor] (kRotorCount doubles), the wind, the density.
  struct AirAtVehicle {
    const double* inflow_m_s;
    Vector3 wind_m_s;
    double air_density_kg_m3;
  };
  // mass_matrix_and_bias and aerodynamics together, from one evaluation of each rotor's frame and
  // each blade's kinematics (the plant's right-hand side): the same numbers, bit for bit.
  void dynamics(const double* q, const double* q_dot, const AirAtVehicle& air, MassMatrix& mass,
                CoordinateVector& bias, AerodynamicLoads& loads) const;

  // Blade-element loads for the air velocity `wind_m_s` (uniform over the vehicle), the induced
  // velocities inflow_m_s[rotor] and the air density. Element relative velocity includes frame
  // translation and pitch rate, rotor spin and flap rate.
  void aerodynamics(const double* q, const double* q_dot, const double* inflow_m_s, const Vector3& wind_m_s,
                    double air_density_kg_m3, AerodynamicLoads& loads) const;

  // What the periodic blade solver (core/periodic_blade.h) needs of one blade, from one evaluation
  // of its kinematics: its aerodynamic generalized force on its flap and on the pitch, its thrust,
  // H and torque (as aerodynamics() sums them per blade), and its flap bias B_theta, the flap row of
  // B (Coriolis, centrifugal, gravity): with the frame held and the rotor at constant speed the flap
  // equation is I_s theta'' + B_theta = Q_theta.
  struct BladeFlapTerms {
    double flap_force_nm = 0.0;   // Q_theta
    double pitch_force_nm = 0.0;  // the blade's aerodynamic generalized force on beta
    double flap_bias_nm = 0.0;    // B_theta
    RotorLoads loads;             // this blade's thrust, H and shaft torque
  };
  // (cos, sin) of the frame's pitch q[kPitch] and of the rotor's azimuth q[psi], computed by the
  // caller: the periodic solver evaluates one pitch at many azimuths, and each of its RK4 steps at
  // the same mid-step azimuth twice. They must be std::cos and std::sin of those coordinates; the
  // results are then bitwise those computed without them.
  struct FrameAngles {
    double cos_pitch, sin_pitch, cos_azimuth, sin_azimuth;
  };
  BladeFlapTerms blade_flap_terms(int rotor, int blade, const double* q, const double* q_dot, double inflow_m_s,
                                  const Vector3& wind_m_s, double air_density_kg_m3,
                                  const FrameAngles* angles = nullptr) const;

  SectionCoefficients section_coefficients(double angle_of_attack_rad) const;

  // I_s = m_b L_b^2 / 3, the blade's flap inertia about its hinge (the flap diagonal of A).
  double flap_inertia() const { return blade_second_moment_; }

  double kinetic_energy(const double* q, const double* q_dot) const;
  double potential_energy(const double* q) const;

  // Air density at altitude z (constant, or ISA from the ground value).
  double air_density(double altitude_m) const;

  // Position of hub `rotor` in the inertial frame.
  Vector3 hub_position(const double* q, int rotor) const;

  // Derived constants.
  double total_mass() const { return total_mass_; }
  double blade_length() const { return blade_length_; }
  double rotor_polar_inertia() const { return rotor_polar_inertia_; }
  double lock_number() const;
  double apparent_mass_factor() const { return apparent_mass_; }

 private:
  // Sums over the blade's elements of the normal and tangential section forces and of their
  // moments about the hinge, for section velocities U_T = t0 + s t1, U_P = n0 + s n1.
  struct ElementSums {
    double normal_force = 0, normal_moment = 0, tangential_force = 0, tangential_moment = 0;
  };
  ElementSums element_sums(double tangential_0, double tangential_1, double normal_0, double normal_1,
                           double air_density_kg_m3) const;
  // One blade's aerodynamic generalized force on its five coordinates (x_c, z_c, beta, psi, theta)
  // and its loads.
  Eigen::Matrix<double, 5, 1> blade_aerodynamic_force(const detail::RotorFrame& frame,
                                                      const detail::BladeKinematics& kinematics, double inflow_m_s,
                                                      const Vector3& wind_m_s, double air_density_kg_m3,
                                                      RotorLoads& blade_loads) const;
  // A rotor's Glauert inflow and its rate, advance and inflow ratios, from its summed thrust.
  void inflow_dynamics(const detail::RotorFrame& frame, double inflow_m_s, const Vector3& wind_m_s,
                       double air_density_kg_m3, RotorLoads& rotor_loads) const;
  // The shared loop: the mass matrix and bias when `mass` (and `bias`) are given, the loads when
  // `air` (and `loads`) are.
  void assemble(const double* q, const double* q_dot, MassMatrix* mass, CoordinateVector* bias,
                const AirAtVehicle* air, AerodynamicLoads* loads) const;

  AutogyroParameters parameters_;
  double blade_length_;
  double blade_first_moment_;   // S = m_b L_b / 2
  double blade_second_moment_;  // I = m_b L_b^2 / 3 about the hinge
  double frame_pitch_inertia_;  // m_f l^2 / 12
  double hub_transverse_inertia_;  // m_h r_h^2 / 4
  double hub_polar_inertia_;       // m_h r_h^2 / 2
  double total_mass_;
  double rotor_polar_inertia_;
  double element_span_;
  ElementArray element_distance_;     // s of each element's midpoint from the hinge
  ElementArray element_lift_factor_;  // 1, or 0 beyond the tip-loss radius
  double apparent_mass_;
  double tip_loss_radius_;
  double stall_angle_;
  double inverse_blend_width_;
  double sin_pitch_, cos_pitch_;
};

}  // namespace autogyro::core
