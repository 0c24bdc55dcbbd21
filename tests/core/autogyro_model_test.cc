// The multibody model against an independent derivation: positions from the seed's rotation
// matrices R_{-theta,y} R_{psi,z} R_{beta,y}, kinetic energy by quadrature of finite-difference
// velocities, and Lagrange's equations by finite differences of those energies.
#include "core/autogyro_model.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

namespace autogyro::core {
namespace {

using Matrix3 = Eigen::Matrix3d;

// Passive rotations, inertial components -> body components (model.md 2.1).
Matrix3 rotation_y(double a) {
  Matrix3 r;
  r << std::cos(a), 0, -std::sin(a), 0, 1, 0, std::sin(a), 0, std::cos(a);
  return r;
}
Matrix3 rotation_z(double a) {
  Matrix3 r;
  r << std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a), 0, 0, 0, 1;
  return r;
}

struct Reference {
  AutogyroParameters p;
  // Inertial position of the point at distance s along blade (rotor, blade) from its hinge.
  Vector3 blade_point(const CoordinateVector& q, int rotor, int blade, double s) const {
    const Matrix3 frame = rotation_y(q(2));                                  // N -> F
    const Matrix3 hub = rotation_z(q(azimuth_index(rotor)) + blade * std::numbers::pi / 2) * frame;  // N -> hub
    const Matrix3 body = rotation_y(-q(flap_index(rotor, blade))) * hub;     // N -> blade
    const double side = rotor == 0 ? -1.0 : 1.0;
    const Vector3 centre(q(0), 0, q(1));
    const Vector3 hub_centre = centre + frame.transpose() * Vector3(side * p.hub_separation / 2, 0, p.mast_height);
    return hub_centre + hub.transpose() * Vector3(p.hub_radius, 0, 0) + body.transpose() * Vector3(s, 0, 0);
  }
  Vector3 hub_centre(const CoordinateVector& q, int rotor) const {
    const double side = rotor == 0 ? -1.0 : 1.0;
    return Vector3(q(0), 0, q(1)) + rotation_y(q(2)).transpose() * Vector3(side * p.hub_separation / 2, 0, p.mast_height);
  }
  double kinetic(const CoordinateVector& q, const CoordinateVector& rate) const {
    const double h = 1e-5;
    auto velocity = [&](auto position) -> Vector3 { return (position(q + h * rate) - position(q - h * rate)) / (2 * h); };
    double energy = 0.5 * p.frame_mass * (rate(0) * rate(0) + rate(1) * rate(1)) +
                    0.5 * (p.frame_mass * p.hub_separation * p.hub_separation / 12) * rate(2) * rate(2);
    const double blade_length = p.rotor_radius - p.hub_radius;
    // 3-point Gauss-Legendre is exact for the quadratic integrand |v(s)|^2.
    const double nodes[3] = {-std::sqrt(0.6), 0.0, std::sqrt(0.6)};
    const double weights[3] = {5.0 / 9, 8.0 / 9, 5.0 / 9};
    for (int rotor = 0; rotor < 2; ++rotor) {
      const Vector3 v = velocity([&](const CoordinateVector& x) { return hub_centre(x, rotor); });
      energy += 0.5 * p.hub_mass * v.squaredNorm();
      energy += 0.5 * (p.hub_mass * p.hub_radius * p.hub_radius / 4) * rate(2) * rate(2);
      energy += 0.5 * (p.hub_mass * p.hub_radius * p.hub_radius / 2) * std::pow(rate(azimuth_index(rotor)), 2);
      for (int blade = 0; blade < 4; ++blade) {
        for (int node = 0; node < 3; ++node) {
          const double s = 0.5 * blade_length * (1 + nodes[node]);
          const Vector3 vs = velocity([&](const CoordinateVector& x) { return blade_point(x, rotor, blade, s); });
          energy += 0.5 * (p.blade_mass / blade_length) * vs.squaredNorm() * 0.5 * blade_length * weights[node];
        }
      }
    }
    return energy;
  }
  double potential(const CoordinateVector& q) const {
    const double blade_length = p.rotor_radius - p.hub_radius;
    double height = p.frame_mass * q(1);
    for (int rotor = 0; rotor < 2; ++rotor) {
      height += p.hub_mass * hub_centre(q, rotor).z();
      for (int blade = 0; blade < 4; ++blade) height += p.blade_mass * blade_point(q, rotor, blade, blade_length / 2).z();
    }
    return p.gravity * height;
  }
};

CoordinateVector random_vector(std::mt19937& generator, double scale) {
  std::uniform_real_distribution<double> uniform(-scale, scale);
  CoordinateVector v;
  for (int k = 0; k < kCoordinateCount; ++k) v(k) = uniform(generator);
  return v;
}

CoordinateVector random_configuration(std::mt19937& generator) {
  CoordinateVector q = random_vector(generator, 0.3);
  // The energies do not depend on x_c, z_c (but for linear gravity); keeping them small keeps the
  // reference's nested finite differences free of round-off.
  q(0) = 0.4;
  q(1) = 0.9;
  q(azimuth_index(0)) = 2.1;
  q(azimuth_index(1)) = -0.7;
  return q;
}

TEST(AutogyroModel, MassMatrixIsSymmetricPositiveDefinite) {
  const AutogyroModel model{AutogyroParameters{}};
  std::mt19937 generator(7);
  for (int trial = 0; trial < 20; ++trial) {
    const CoordinateVector q = random_configuration(generator);
    const CoordinateVector rate = random_vector(generator, 2.0);
    MassMatrix mass;
    CoordinateVector bias;
    model.mass_matrix_and_bias(q.data(), rate.data(), mass, bias);
    EXPECT_LT((mass - mass.transpose()).norm(), 1e-12 * mass.norm());
    const Eigen::SelfAdjointEigenSolver<MassMatrix> eigen(mass);
    EXPECT_GT(eigen.eigenvalues().minCoeff(), 0.0);
  }
}

TEST(AutogyroModel, MassMatrixMatchesIndependentKineticEnergy) {
  const AutogyroParameters parameters;
  const AutogyroModel model{parameters};
  const Reference reference{parameters};
  std::mt19937 generator(11);
  const CoordinateVector q = random_configuration(generator);
  MassMatrix mass;
  CoordinateVector bias;
  const CoordinateVector zero = CoordinateVector::Zero();
  model.mass_matrix_and_bias(q.data(), zero.data(), mass, bias);
  // A_ij = T(e_i + e_j) - T(e_i) - T(e_j) (polarisation of T = q'^T A q' / 2).
  for (int i = 0; i < kCoordinateCount; ++i) {
    for (int j = 0; j <= i; ++j) {
      const CoordinateVector ei = CoordinateVector::Unit(i), ej = CoordinateVector::Unit(j);
      const double expected = i == j ? 2 * reference.kinetic(q, ei)
                                     : reference.kinetic(q, ei + ej) - reference.kinetic(q, ei) - reference.kinetic(q, ej);
      EXPECT_NEAR(mass(i, j), expected, 1e-6 * std::max(1.0, std::abs(expected))) << "A(" << i << "," << j << ")";
    }
  }
  // Total energy of a random motion.
  const CoordinateVector rate = random_vector(generator, 1.5);
  EXPECT_NEAR(model.kinetic_energy(q.data(), rate.data()), reference.kinetic(q, rate), 1e-6);
  EXPECT_NEAR(model.potential_energy(q.data()), reference.potential(q), 1e-8 * std::abs(reference.potential(q)));
}

TEST(AutogyroModel, BiasMatchesLagrangesEquations) {
  // B = (dA/dq . q') q' - dT/dq + dV/dq, each term by central differences of the independent energies.
  const AutogyroParameters parameters;
  const AutogyroModel model{parameters};
  const Reference reference{parameters};
  std::mt19937 generator(13);
  for (int trial = 0; trial < 3; ++trial) {
    const CoordinateVector q = random_configuration(generator);
    const CoordinateVector rate = random_vector(generator, 3.0);
    MassMatrix mass;
    CoordinateVector bias;
    model.mass_matrix_and_bias(q.data(), rate.data(), mass, bias);
    const double h = 1e-5;
    MassMatrix ahead, behind;
    CoordinateVector ignored;
    model.mass_matrix_and_bias(CoordinateVector(q + h * rate).data(), rate.data(), ahead, ignored);
    model.mass_matrix_and_bias(CoordinateVector(q - h * rate).data(), rate.data(), behind, ignored);
    const CoordinateVector momentum_rate = (ahead - behind) / (2 * h) * rate;
    for (int k = 0; k < kCoordinateCount; ++k) {
      const CoordinateVector dk = 1e-4 * CoordinateVector::Unit(k);
      const double dT = (reference.kinetic(q + dk, rate) - reference.kinetic(q - dk, rate)) / 2e-4;
      const double dV = (reference.potential(q + dk) - reference.potential(q - dk)) / 2e-4;
      const double expected = momentum_rate(k) - dT + dV;
      EXPECT_NEAR(bias(k), expected, 1e-5 * std::max(10.0, std::abs(expected))) << "B(" << k << ")";
    }
  }
}

TEST(AutogyroModel, DerivedConstantsMatchModelNotes) {
  const AutogyroModel model{AutogyroParameters{}};
  EXPECT_NEAR(model.total_mass(), 35.94, 0.01);
  EXPECT_NEAR(model.rotor_polar_inertia(), 32.3, 0.05);
  EXPECT_NEAR(model.lock_number(), 4.86, 0.01);
  EXPECT_NEAR(model.flap_inertia(), 7.483, 0.001);
}

TEST(AutogyroModel, SectionPolarIsSmoothAndSymmetric) {
  const AutogyroModel model{AutogyroParameters{}};
  const double degree = std::numbers::pi / 180;
  const SectionCoefficients small = model.section_coefficients(4 * degree);
  EXPECT_NEAR(small.lift, 5.73 * 4 * degree, 1e-4);
  EXPECT_NEAR(small.drag, 0.0087 - 0.0216 * 4 * degree + 0.4 * std::pow(4 * degree, 2), 1e-5);
  EXPECT_NEAR(model.section_coefficients(-4 * degree).lift, -small.lift, 1e-12);
  // Beyond stall the flat plate: at 90 deg no lift and C_D = 0.02 + C_Dmax.
  EXPECT_NEAR(model.section_coefficients(90 * degree).lift, 0.0, 1e-12);
  EXPECT_NEAR(model.section_coefficients(90 * degree).drag, 2.02, 1e-9);
  // Continuous through stall: no jump larger than the slope allows between 0.01 deg steps.
  double previous = model.section_coefficients(0).lift;
  for (double alpha = 0.01 * degree; alpha < 40 * degree; alpha += 0.01 * degree) {
    const double lift = model.section_coefficients(alpha).lift;
    EXPECT_LT(std::abs(lift - previous), 0.02);
    previous = lift;
  }
}

TEST(AutogyroModel, BrakelessRotorTorqueIsDriveInAutorotationFlow) {
  // Sanity of sign conventions: a slow rotor in up-flow through the disc is driven (Q > 0),
  // an over-speeding one is dragged down (Q < 0).
  const AutogyroModel model{AutogyroParameters{}};
  double q[kCoordinateCount] = {}, q_dot[kCoordinateCount] = {};
  q[kPitch] = 10 * std::numbers::pi / 180;
  const double inflow[2] = {0.6, 0.6};
  AerodynamicLoads loads;
  q_dot[azimuth_index(0)] = q_dot[azimuth_index(1)] = 10.0;
  model.aerodynamics(q, q_dot, inflow, Vector3(10, 0, 0), 1.225, loads);
  EXPECT_GT(loads.rotor[0].shaft_torque_nm, 0.0);
  EXPECT_GT(loads.rotor[0].thrust_n, 0.0);
  q_dot[azimuth_index(0)] = q_dot[azimuth_index(1)] = 60.0;
  model.aerodynamics(q, q_dot, inflow, Vector3(10, 0, 0), 1.225, loads);
  EXPECT_LT(loads.rotor[0].shaft_torque_nm, 0.0);
}

}  // namespace
}  // namespace autogyro::core

namespace autogyro::core {
namespace {

// The structured solve (solve_mass_system) against a dense Cholesky of the same mass matrix, at
// states spread over the flight envelope, and its refusal of a matrix that is not positive
// definite. The zero pattern it relies on is checked at the same states.
TEST(MassSystem, TheBlockEliminationEqualsADenseCholeskyAndTheZerosItAssumesAreZero) {
  const AutogyroModel model{AutogyroParameters{}};
  std::uint64_t state = 12345;
  auto uniform = [&](double low, double high) {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return low + (high - low) * static_cast<double>(state >> 11) / 9007199254740992.0;
  };
  for (int trial = 0; trial < 50; ++trial) {
    double q[kCoordinateCount], q_dot[kCoordinateCount];
    for (int k = 0; k < kCoordinateCount; ++k) {
      q[k] = uniform(-1.0, 1.0);
      q_dot[k] = uniform(-3.0, 3.0);
    }
    q[kAltitude] = uniform(100.0, 1000.0);
    MassMatrix mass;
    CoordinateVector bias;
    model.mass_matrix_and_bias(q, q_dot, mass, bias);
    for (int rotor = 0; rotor < kRotorCount; ++rotor) {
      for (int blade = 0; blade < kBladesPerRotor; ++blade) {
        for (int other = 0; other < kBladesPerRotor; ++other) {
          if (other != blade) {
            EXPECT_EQ(mass(flap_index(rotor, blade), flap_index(rotor, other)), 0.0);
          }
        }
        for (int k = 0; k <= kBladesPerRotor; ++k) {
          const int far = k == 0 ? azimuth_index(1 - rotor) : flap_index(1 - rotor, k - 1);
          EXPECT_EQ(mass(flap_index(rotor, blade), far), 0.0);
          EXPECT_EQ(mass(azimuth_index(rotor), far), 0.0);
        }
      }
    }
    CoordinateVector right;
    for (int k = 0; k < kCoordinateCount; ++k) right(k) = uniform(-100.0, 100.0);
    CoordinateVector structured;
    ASSERT_TRUE(solve_mass_system(mass, right, structured));
    const CoordinateVector dense = mass.llt().solve(right);
    EXPECT_LT((structured - dense).norm(), 1e-11 * dense.norm()) << trial;
    EXPECT_LT((mass * structured - right).norm(), 1e-11 * right.norm()) << trial;
  }
  MassMatrix indefinite = MassMatrix::Identity();
  indefinite(flap_index(0, 2), flap_index(0, 2)) = -1.0;
  CoordinateVector out;
  EXPECT_FALSE(solve_mass_system(indefinite, CoordinateVector::Ones(), out));
  MassMatrix frame_singular = MassMatrix::Identity();
  frame_singular(kAltitude, kAltitude) = 0.0;
  EXPECT_FALSE(solve_mass_system(frame_singular, CoordinateVector::Ones(), out));
}

}  // namespace
}  // namespace autogyro::core
