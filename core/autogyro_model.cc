#include "core/autogyro_model.h"

#include <Eigen/Cholesky>

#include <cmath>
#include <numbers>

namespace autogyro::core {
namespace {

using Jacobian = Eigen::Matrix<double, 3, 5>;  // columns: x_c, z_c, beta, psi_i, theta_j
using Reduced = Eigen::Matrix<double, 5, 1>;
using ReducedMatrix = Eigen::Matrix<double, 5, 5>;

const Vector3 kUnitX(1, 0, 0);
const Vector3 kUnitY(0, 1, 0);
const Vector3 kUnitZ(0, 0, 1);

// Y x v for v = (vx, vy, vz): (vz, 0, -vx).
inline Vector3 y_cross(const Vector3& v) { return {v.z(), 0.0, -v.x()}; }

}  // namespace

namespace detail {

// Frame axes and the rotor hub of one rotor.
struct RotorFrame {
  Vector3 x_f, z_f;
  Vector3 hub_offset;    // r_A - r_C
  Vector3 hub_velocity;  // r_A'
  Vector3 frame_velocity;  // r_C'
  double pitch_rate;
  double spin_rate;
  double cos_azimuth, sin_azimuth;  // of the rotor's azimuth psi (blade 1's); blade b is psi + b pi/2
};

// Kinematics of one blade as an affine function of the distance s from its hinge:
// position r_hinge + s b_x, Jacobian J0 + s J1, velocity v0 + s v1, bias acceleration a0 + s a1.
struct BladeKinematics {
  Vector3 e_r, e_t, b_x, z_b;
  Jacobian j0, j1;
  Vector3 v0, v1;
  Vector3 a0, a1;
  int columns[5];
};

}  // namespace detail

namespace {

using detail::BladeKinematics;
using detail::RotorFrame;

RotorFrame rotor_frame(const AutogyroParameters& p, const double* q, const double* q_dot, int rotor,
                       const AutogyroModel::FrameAngles* angles = nullptr) {
  RotorFrame frame;
  const double cb = angles != nullptr ? angles->cos_pitch : std::cos(q[kPitch]);
  const double sb = angles != nullptr ? angles->sin_pitch : std::sin(q[kPitch]);
  frame.x_f = Vector3(cb, 0, -sb);
  frame.z_f = Vector3(sb, 0, cb);
  const double side = rotor == 0 ? -1.0 : 1.0;
  frame.hub_offset = side * 0.5 * p.hub_separation * frame.x_f + p.mast_height * frame.z_f;
  frame.pitch_rate = q_dot[kPitch];
  frame.spin_rate = q_dot[azimuth_index(rotor)];
  frame.cos_azimuth = angles != nullptr ? angles->cos_azimuth : std::cos(q[azimuth_index(rotor)]);
  frame.sin_azimuth = angles != nullptr ? angles->sin_azimuth : std::sin(q[azimuth_index(rotor)]);
  frame.frame_velocity = Vector3(q_dot[kHorizontalPosition], 0, q_dot[kAltitude]);
  frame.hub_velocity = frame.frame_velocity + frame.pitch_rate * y_cross(frame.hub_offset);
  return frame;
}

BladeKinematics blade_kinematics(const AutogyroParameters& p, const RotorFrame& frame, const double* q,
                                 const double* q_dot, int rotor, int blade, bool with_bias) {
  BladeKinematics k;
  const int psi = azimuth_index(rotor);
  const int theta = flap_index(rotor, blade);
  k.columns[0] = kHorizontalPosition;
  k.columns[1] = kAltitude;
  k.columns[2] = kPitch;
  k.columns[3] = psi;
  k.columns[4] = theta;

  // The blades are a quarter turn apart: (cos, sin) of psi + b pi/2 by exact quarter rotations of
  // the rotor's (cos psi, sin psi), once per rotor instead of a sincos per blade.
  double ca = frame.cos_azimuth, sa = frame.sin_azimuth;
  for (int quarter = 0; quarter < blade; ++quarter) {
    const double turned = -sa;
    sa = ca;
    ca = turned;
  }
  const double ct = std::cos(q[theta]), st = std::sin(q[theta]);
  k.e_r = ca * frame.x_f + sa * kUnitY;
  k.e_t = -sa * frame.x_f + ca * kUnitY;
  k.b_x = ct * k.e_r + st * frame.z_f;
  k.z_b = -st * k.e_r + ct * frame.z_f;

  const Vector3 hinge_offset = frame.hub_offset + p.hub_radius * k.e_r;  // r_hinge - r_C
  k.j0.col(0) = kUnitX;
  k.j0.col(1) = kUnitZ;
  k.j0.col(2) = y_cross(hinge_offset);
  k.j0.col(3) = p.hub_radius * k.e_t;
  k.j0.col(4).setZero();
  k.j1.col(0).setZero();
  k.j1.col(1).setZero();
  k.j1.col(2) = y_cross(k.b_x);
  k.j1.col(3) = ct * k.e_t;
  k.j1.col(4) = k.z_b;

  Reduced rates;
  rates << q_dot[kHorizontalPosition], q_dot[kAltitude], q_dot[kPitch], q_dot[psi], q_dot[theta];
  k.v0 = k.j0 * rates;
  k.v1 = k.j1 * rates;

  if (with_bias) {
    const double beta_dot = frame.pitch_rate;
    const double psi_dot = frame.spin_rate;
    const double theta_dot = q_dot[theta];
    const Vector3 z_f_dot = beta_dot * y_cross(frame.z_f);
    const Vector3 blade_rate = beta_dot * kUnitY + psi_dot * frame.z_f - theta_dot * k.e_t;
    k.a0 = beta_dot * y_cross(k.v0 - frame.frame_velocity) +
           psi_dot * (z_f_dot.cross(p.hub_radius * k.e_r) + frame.z_f.cross(k.v0 - frame.hub_velocity));
    k.a1 = beta_dot * y_cross(k.v1) + psi_dot * (z_f_dot.cross(k.b_x) + frame.z_f.cross(k.v1)) +
           theta_dot * blade_rate.cross(k.z_b);
  }
  return k;
}

}  // namespace

AutogyroModel::AutogyroModel(const AutogyroParameters& parameters) : parameters_(parameters) {
  validate(parameters_);
  const AutogyroParameters& p = parameters_;
  blade_length_ = p.rotor_radius - p.hub_radius;
  blade_first_moment_ = p.blade_mass * blade_length_ / 2.0;
  blade_second_moment_ = p.blade_mass * blade_length_ * blade_length_ / 3.0;
  frame_pitch_inertia_ = p.frame_mass * p.hub_separation * p.hub_separation / 12.0;
  hub_transverse_inertia_ = p.hub_mass * p.hub_radius * p.hub_radius / 4.0;
  hub_polar_inertia_ = p.hub_mass * p.hub_radius * p.hub_radius / 2.0;
  total_mass_ = p.frame_mass + kRotorCount * (p.hub_mass + kBladesPerRotor * p.blade_mass);
  rotor_polar_inertia_ = kBladesPerRotor * p.blade_mass *
                             (std::pow(p.rotor_radius, 3) - std::pow(p.hub_radius, 3)) / (3.0 * blade_length_) +
                         hub_polar_inertia_;
  element_span_ = blade_length_ / p.elements_per_blade;
  apparent_mass_ = p.inflow == InflowModel::kDynamicPittPeters ? 128.0 / (75.0 * std::numbers::pi)
                                                                : 8.0 / (3.0 * std::numbers::pi);
  tip_loss_radius_ = p.tip_loss_factor * p.rotor_radius;
  element_distance_.resize(p.elements_per_blade);
  element_lift_factor_.resize(p.elements_per_blade);
  for (int element = 0; element < p.elements_per_blade; ++element) {
    element_distance_(element) = (element + 0.5) * element_span_;
    element_lift_factor_(element) = p.hub_radius + element_distance_(element) > tip_loss_radius_ ? 0.0 : 1.0;
  }
  stall_angle_ = p.stall_angle;
  inverse_blend_width_ = 1.0 / p.stall_blend_width;
  sin_pitch_ = std::sin(p.blade_pitch);
  cos_pitch_ = std::cos(p.blade_pitch);
}

double AutogyroModel::lock_number() const {
  const AutogyroParameters& p = parameters_;
  return p.air_density * p.lift_slope * p.chord * std::pow(p.rotor_radius, 4) / blade_second_moment_;
}

double AutogyroModel::air_density(double altitude_m) const { return air_density_at(parameters_, altitude_m); }

Vector3 AutogyroModel::hub_position(const double* q, int rotor) const {
  const double zero[kCoordinateCount] = {};
  const RotorFrame frame = rotor_frame(parameters_, q, zero, rotor);
  return Vector3(q[kHorizontalPosition], 0, q[kAltitude]) + frame.hub_offset;
}

void AutogyroModel::mass_matrix_and_bias(const double* q, const double* q_dot, MassMatrix& mass,
                                         CoordinateVector& bias) const {
  assemble(q, q_dot, &mass, &bias, nullptr, nullptr);
}

void AutogyroModel::dynamics(const double* q, const double* q_dot, const AirAtVehicle& air, MassMatrix& mass,
                             CoordinateVector& bias, AerodynamicLoads& loads) const {
  assemble(q, q_dot, &mass, &bias, &air, &loads);
}

void AutogyroModel::assemble(const double* q, const double* q_dot, MassMatrix* mass, CoordinateVector* bias,
                             const AirAtVehicle* air, AerodynamicLoads* loads) const {
  const AutogyroParameters& p = parameters_;
  const double g = p.gravity;
  const bool inertia = mass != nullptr;
  if (inertia) {
    mass->setZero();
    bias->setZero();
    // Frame: point mass at C and a slender rod about C.
    (*mass)(kHorizontalPosition, kHorizontalPosition) += p.frame_mass;
    (*mass)(kAltitude, kAltitude) += p.frame_mass;
    (*mass)(kPitch, kPitch) += frame_pitch_inertia_;
    (*bias)(kAltitude) += p.frame_mass * g;
  }
  if (loads != nullptr) loads->generalized_force.setZero();

  for (int rotor = 0; rotor < kRotorCount; ++rotor) {
    const RotorFrame frame = rotor_frame(p, q, q_dot, rotor);
    const int psi = azimuth_index(rotor);
    if (inertia) {
      // Hub: point mass at A plus a disc (transverse inertia about Y, polar about z_F).
      Eigen::Matrix<double, 3, 3> hub_jacobian;
      hub_jacobian.col(0) = kUnitX;
      hub_jacobian.col(1) = kUnitZ;
      hub_jacobian.col(2) = y_cross(frame.hub_offset);
      const Vector3 hub_bias_acceleration = frame.pitch_rate * y_cross(frame.hub_velocity - frame.frame_velocity);
      mass->topLeftCorner<3, 3>() += p.hub_mass * hub_jacobian.transpose() * hub_jacobian;
      bias->head<3>() += p.hub_mass * hub_jacobian.transpose() * (hub_bias_acceleration + g * kUnitZ);
      (*mass)(kPitch, kPitch) += hub_transverse_inertia_;
      (*mass)(psi, psi) += hub_polar_inertia_;
    }
    RotorLoads* rotor_loads = loads != nullptr ? &loads->rotor[rotor] : nullptr;
    if (rotor_loads != nullptr) *rotor_loads = RotorLoads{};

    for (int blade = 0; blade < kBladesPerRotor; ++blade) {
      const BladeKinematics k = blade_kinematics(p, frame, q, q_dot, rotor, blade, inertia);
      if (inertia) {
        // m J0'J0 + S (J0'J1 + J1'J0) + I J1'J1 = J0'(m J0 + S J1) + J1'(S J0 + I J1): two products.
        const Eigen::Matrix<double, 3, 5> near = p.blade_mass * k.j0 + blade_first_moment_ * k.j1;
        const Eigen::Matrix<double, 3, 5> far = blade_first_moment_ * k.j0 + blade_second_moment_ * k.j1;
        const ReducedMatrix block = k.j0.transpose() * near + k.j1.transpose() * far;
        const Reduced reduced_bias =
            k.j0.transpose() * (p.blade_mass * (k.a0 + g * kUnitZ) + blade_first_moment_ * k.a1) +
            k.j1.transpose() * (blade_first_moment_ * (k.a0 + g * kUnitZ) + blade_second_moment_ * k.a1);
        for (int row = 0; row < 5; ++row) {
          (*bias)(k.columns[row]) += reduced_bias(row);
          for (int column = 0; column < 5; ++column) (*mass)(k.columns[row], k.columns[column]) += block(row, column);
        }
      }
      if (rotor_loads != nullptr) {
        RotorLoads blade_loads;
        const Reduced reduced = blade_aerodynamic_force(frame, k, air->inflow_m_s[rotor], air->wind_m_s,
                                                        air->air_density_kg_m3, blade_loads);
        for (int row = 0; row < 5; ++row) loads->generalized_force(k.columns[row]) += reduced(row);
        rotor_loads->thrust_n += blade_loads.thrust_n;
        rotor_loads->h_force_n += blade_loads.h_force_n;
        rotor_loads->shaft_torque_nm += blade_loads.shaft_torque_nm;
      }
    }
    if (rotor_loads != nullptr) inflow_dynamics(frame, air->inflow_m_s[rotor], air->wind_m_s, air->air_density_kg_m3, *rotor_loads);
  }
}

namespace {

using ElementArray = AutogyroModel::ElementArray;

// The attached-flow weight 1 / (1 + e^x) of the blend (0 beyond x = 50), for a number or an array.
inline double attached_weight(double exponent) { return exponent > 50 ? 0.0 : 1.0 / (1.0 + std::exp(exponent)); }
inline ElementArray attached_weight(const ElementArray& exponent) {
  return (exponent > 50.0).select(ElementArray::Zero(exponent.size()), 1.0 / (1.0 + exponent.min(50.0).exp()));
}

// The blended polar with sin(alpha), cos(alpha) supplied (the element loop has them without trig),
// for one section (double) or for a blade's elements at once (ElementArray).
template <typename T>
void blended_polar(const AutogyroParameters& p, double stall_angle, double inverse_blend_width, const T& alpha,
                   const T& sin_alpha, const T& cos_alpha, T& lift, T& drag) {
  using std::abs;
  const T magnitude = abs(alpha);
  const T weight = attached_weight(T((magnitude - stall_angle) * inverse_blend_width));
  const T lift_attached = p.lift_slope * alpha;
  const T drag_attached = p.drag_coefficient_0 + p.drag_coefficient_1 * magnitude + p.drag_coefficient_2 * alpha * alpha;
  const T lift_plate = p.flat_plate_drag_max * sin_alpha * cos_alpha;
  const T drag_plate = 0.02 + p.flat_plate_drag_max * sin_alpha * sin_alpha;
  lift = weight * lift_attached + (1 - weight) * lift_plate;
  drag = weight * drag_attached + (1 - weight) * drag_plate;
}

}  // namespace

SectionCoefficients AutogyroModel::section_coefficients(double alpha) const {
  SectionCoefficients coefficients{};
  blended_polar(parameters_, stall_angle_, inverse_blend_width_, alpha, std::sin(alpha), std::cos(alpha),
                coefficients.lift, coefficients.drag);
  return coefficients;
}

AutogyroModel::ElementSums AutogyroModel::element_sums(double tangential_0, double tangential_1, double normal_0,
                                                      double normal_1, double air_density_kg_m3) const {
  // All elements at once (Eigen arrays, no allocation: at most kMaxElements); only atan2 is a loop.
  const AutogyroParameters& p = parameters_;
  const int n = p.elements_per_blade;
  const ElementArray& s = element_distance_;
  const ElementArray u_t = tangential_0 + s * tangential_1;
  const ElementArray u_p = normal_0 + s * normal_1;
  const ElementArray speed_squared = u_t.square() + u_p.square();
  // Sections in still air (|U| < 1e-12 m/s) carry nothing.
  const ElementArray moving = (speed_squared >= 1e-24).select(ElementArray::Ones(n), ElementArray::Zero(n));
  const ElementArray speed = speed_squared.sqrt();
  const ElementArray inverse_speed = moving / speed.max(1e-12);
  ElementArray alpha(n);
  for (int element = 0; element < n; ++element) {
    double angle = p.blade_pitch + std::atan2(u_p(element), u_t(element));
    if (angle > std::numbers::pi) angle -= 2.0 * std::numbers::pi;
    alpha(element) = angle;
  }
  // alpha = theta_bp + phi with cos(phi) = U_T / U, sin(phi) = U_P / U.
  const ElementArray cos_phi = u_t * inverse_speed, sin_phi = u_p * inverse_speed;
  const ElementArray sin_alpha = sin_pitch_ * cos_phi + cos_pitch_ * sin_phi;
  const ElementArray cos_alpha = cos_pitch_ * cos_phi - sin_pitch_ * sin_phi;
  ElementArray lift(n), drag(n);
  blended_polar(p, stall_angle_, inverse_blend_width_, alpha, sin_alpha, cos_alpha, lift, drag);
  lift *= element_lift_factor_;  // no lift beyond the tip-loss radius
  // Force along z_b and e_t: (1/2) rho c ds U [C_l (U_T, U_P) + C_d (U_P, -U_T)] rotated.
  const ElementArray scale = (0.5 * air_density_kg_m3 * p.chord * element_span_) * speed * moving;
  const ElementArray f_normal = scale * (lift * u_t + drag * u_p);
  const ElementArray f_tangential = scale * (lift * u_p - drag * u_t);
  ElementSums sums;
  sums.normal_force = f_normal.sum();
  sums.normal_moment = (s * f_normal).sum();
  sums.tangential_force = f_tangential.sum();
  sums.tangential_moment = (s * f_tangential).sum();
  return sums;
}

Eigen::Matrix<double, 5, 1> AutogyroModel::blade_aerodynamic_force(const detail::RotorFrame& frame,
                                                                    const detail::BladeKinematics& k,
                                                                    double inflow_m_s, const Vector3& wind_m_s,
                                                                    double air_density_kg_m3,
                                                                    RotorLoads& blade_loads) const {
  const Vector3 air = wind_m_s - inflow_m_s * frame.z_f;
  // Section velocities are affine in s: U_T = -(air - v0 - s v1).e_t, U_P = (air - v0 - s v1).z_b.
  const Vector3 relative_at_hinge = air - k.v0;
  const ElementSums sums = element_sums(-relative_at_hinge.dot(k.e_t), k.v1.dot(k.e_t), relative_at_hinge.dot(k.z_b),
                                        -k.v1.dot(k.z_b), air_density_kg_m3);
  const Vector3 force = sums.normal_force * k.z_b + sums.tangential_force * k.e_t;
  const Vector3 moment_weighted = sums.normal_moment * k.z_b + sums.tangential_moment * k.e_t;
  const Reduced reduced = k.j0.transpose() * force + k.j1.transpose() * moment_weighted;
  blade_loads = RotorLoads{};
  blade_loads.thrust_n = force.dot(frame.z_f);
  blade_loads.h_force_n = force.dot(frame.x_f);
  blade_loads.shaft_torque_nm = reduced(3);
  return reduced;
}

void AutogyroModel::inflow_dynamics(const detail::RotorFrame& frame, double inflow_m_s, const Vector3& wind_m_s,
                                    double air_density_kg_m3, RotorLoads& rotor_loads) const {
  // Glauert momentum inflow with first-order dynamics (model.md 2.5).
  const AutogyroParameters& p = parameters_;
  const Vector3 hub_wind = wind_m_s - frame.hub_velocity;
  const double normal = hub_wind.dot(frame.z_f);
  const double in_plane = (hub_wind - normal * frame.z_f).norm();
  const double through_disc = normal - inflow_m_s;
  const double resultant = std::max(std::sqrt(in_plane * in_plane + through_disc * through_disc), 0.1);
  const double disc_area = std::numbers::pi * p.rotor_radius * p.rotor_radius;
  rotor_loads.quasi_steady_inflow_m_s = rotor_loads.thrust_n / (2.0 * air_density_kg_m3 * disc_area * resultant);
  const double time_constant = 0.5 * apparent_mass_ * p.rotor_radius / resultant;
  rotor_loads.inflow_rate_m_s2 = (rotor_loads.quasi_steady_inflow_m_s - inflow_m_s) / time_constant;
  const double tip_speed = frame.spin_rate * p.rotor_radius;
  const double safe_tip_speed = std::abs(tip_speed) > 1e-9 ? tip_speed : 1e-9;
  rotor_loads.advance_ratio = in_plane / safe_tip_speed;
  rotor_loads.inflow_ratio = through_disc / safe_tip_speed;
}

AutogyroModel::BladeFlapTerms AutogyroModel::blade_flap_terms(int rotor, int blade, const double* q,
                                                              const double* q_dot, double inflow_m_s,
                                                              const Vector3& wind_m_s, double air_density_kg_m3,
                                                              const FrameAngles* angles) const {
  const AutogyroParameters& p = parameters_;
  const RotorFrame frame = rotor_frame(p, q, q_dot, rotor, angles);
  const BladeKinematics k = blade_kinematics(p, frame, q, q_dot, rotor, blade, true);
  BladeFlapTerms terms;
  const Reduced reduced = blade_aerodynamic_force(frame, k, inflow_m_s, wind_m_s, air_density_kg_m3, terms.loads);
  terms.flap_force_nm = reduced(4);
  terms.pitch_force_nm = reduced(2);
  terms.flap_bias_nm = k.z_b.dot(blade_first_moment_ * (k.a0 + p.gravity * kUnitZ) + blade_second_moment_ * k.a1);
  return terms;
}

void AutogyroModel::aerodynamics(const double* q, const double* q_dot, const double* inflow_m_s,
                                 const Vector3& wind_m_s, double air_density_kg_m3, AerodynamicLoads& loads) const {
  const AirAtVehicle air{inflow_m_s, wind_m_s, air_density_kg_m3};
  assemble(q, q_dot, nullptr, nullptr, &air, &loads);
}

double AutogyroModel::kinetic_energy(const double* q, const double* q_dot) const {
  MassMatrix mass;
  CoordinateVector bias;
  mass_matrix_and_bias(q, q_dot, mass, bias);
  const Eigen::Map<const CoordinateVector> rates(q_dot);
  return 0.5 * rates.dot(mass * rates);
}

double AutogyroModel::potential_energy(const double* q) const {
  const AutogyroParameters& p = parameters_;
  const double zero[kCoordinateCount] = {};
  double height_weighted = p.frame_mass * q[kAltitude];
  for (int rotor = 0; rotor < kRotorCount; ++rotor) {
    const RotorFrame frame = rotor_frame(p, q, zero, rotor);
    const double hub_height = q[kAltitude] + frame.hub_offset.z();
    height_weighted += p.hub_mass * hub_height;
    for (int blade = 0; blade < kBladesPerRotor; ++blade) {
      const BladeKinematics k = blade_kinematics(p, frame, q, zero, rotor, blade, false);
      const double hinge_height = hub_height + p.hub_radius * k.e_r.z();
      height_weighted += p.blade_mass * (hinge_height + 0.5 * blade_length_ * k.b_x.z());
    }
  }
  return p.gravity * height_weighted;
}

bool solve_mass_system(const MassMatrix& mass, const CoordinateVector& right, CoordinateVector& acceleration) {
  constexpr int kFrame = 3;
  // Per rotor: the arrow block D = [[p, c'], [c, diag(d)]] of (psi, theta_1..4) and the products
  // D^-1 [A_RF | b_R] (three columns of the frame coupling and the right-hand side).
  struct RotorBlock {
    double inverse_flap[kBladesPerRotor];
    double coupling[kBladesPerRotor];  // c
    double schur;                      // p - sum c^2 / d
    double solved[kBladesPerRotor + 1][kFrame + 1];  // D^-1 [A_RF | b_R]
  };
  RotorBlock blocks[kRotorCount];
  for (int rotor = 0; rotor < kRotorCount; ++rotor) {
    RotorBlock& block = blocks[rotor];
    const int psi = azimuth_index(rotor);
    double schur = mass(psi, psi);
    for (int blade = 0; blade < kBladesPerRotor; ++blade) {
      const int theta = flap_index(rotor, blade);
      const double d = mass(theta, theta);
      if (!(d > 0.0) || !std::isfinite(d)) return false;
      block.inverse_flap[blade] = 1.0 / d;
      block.coupling[blade] = mass(theta, psi);
      schur -= block.coupling[blade] * block.coupling[blade] * block.inverse_flap[blade];
    }
    if (!(schur > 0.0) || !std::isfinite(schur)) return false;
    block.schur = schur;
    // Columns: the frame couplings A_RF(:, j), then b_R.
    for (int column = 0; column <= kFrame; ++column) {
      auto entry = [&](int row) { return column < kFrame ? mass(row, column) : right(row); };
      double u = entry(psi);
      for (int blade = 0; blade < kBladesPerRotor; ++blade) {
        u -= block.coupling[blade] * block.inverse_flap[blade] * entry(flap_index(rotor, blade));
      }
      const double x_psi = u / schur;
      block.solved[0][column] = x_psi;
      for (int blade = 0; blade < kBladesPerRotor; ++blade) {
        block.solved[1 + blade][column] =
            (entry(flap_index(rotor, blade)) - block.coupling[blade] * x_psi) * block.inverse_flap[blade];
      }
    }
  }
  // The frame's Schur complement S = A_FF - sum A_FR D^-1 A_RF and its right-hand side.
  Eigen::Matrix3d schur_frame;
  Eigen::Vector3d right_frame;
  for (int i = 0; i < kFrame; ++i) {
    right_frame(i) = right(i);
    for (int j = 0; j < kFrame; ++j) schur_frame(i, j) = mass(i, j);
  }
  for (int rotor = 0; rotor < kRotorCount; ++rotor) {
    const RotorBlock& block = blocks[rotor];
    for (int r = 0; r <= kBladesPerRotor; ++r) {
      const int row = r == 0 ? azimuth_index(rotor) : flap_index(rotor, r - 1);
      for (int i = 0; i < kFrame; ++i) {
        const double coupling = mass(i, row);
        for (int j = 0; j < kFrame; ++j) schur_frame(i, j) -= coupling * block.solved[r][j];
        right_frame(i) -= coupling * block.solved[r][kFrame];
      }
    }
  }
  const Eigen::LLT<Eigen::Matrix3d> frame_cholesky(schur_frame);
  if (frame_cholesky.info() != Eigen::Success) return false;
  const Eigen::Vector3d frame_acceleration = frame_cholesky.solve(right_frame);
  if (!frame_acceleration.allFinite()) return false;
  for (int i = 0; i < kFrame; ++i) acceleration(i) = frame_acceleration(i);
  // Each rotor's coordinates: D^-1 (b_R - A_RF a_F) = solved[:, b] - solved[:, F] a_F.
  for (int rotor = 0; rotor < kRotorCount; ++rotor) {
    const RotorBlock& block = blocks[rotor];
    for (int r = 0; r <= kBladesPerRotor; ++r) {
      const int row = r == 0 ? azimuth_index(rotor) : flap_index(rotor, r - 1);
      double value = block.solved[r][kFrame];
      for (int j = 0; j < kFrame; ++j) value -= block.solved[r][j] * frame_acceleration(j);
      acceleration(row) = value;
    }
  }
  return true;
}

}  // namespace autogyro::core
