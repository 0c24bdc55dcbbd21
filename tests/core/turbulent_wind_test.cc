// Tests of the scheduled, sheared and turbulent wind (core/turbulent_wind.h) against references
// written here from wind-and-tether.md Appendix A, independently of the code under test: the IEC and
// MIL-F-8785C sigma and length-scale rules, the analytic spectra (A.3, A.4, A.9), their integrals,
// the A.6 band sum, a periodogram by a separate FFT, and the A.8 sampling-error guide.
#include "core/turbulent_wind.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <functional>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

namespace autogyro::core {
namespace {

constexpr double kPi = std::numbers::pi;
using Component = TurbulenceComponent;

// ---- Reference spectra, written from Appendix A (sigma included), one-sided in f [Hz] -------------

double kaimal(double f, double sigma, double length, double speed) {
  return 4.0 * sigma * sigma * (length / speed) / std::pow(1.0 + 6.0 * f * length / speed, 5.0 / 3.0);
}
double von_karman_u(double f, double sigma, double length, double speed) {
  const double x = f * length / speed;
  return 4.0 * sigma * sigma * (length / speed) / std::pow(1.0 + 71.0 * x * x, 5.0 / 6.0);
}
double von_karman_w(double f, double sigma, double length, double speed) {
  const double x = f * length / speed;
  return 2.0 * sigma * sigma * (length / speed) * (1.0 + 189.0 * x * x) / std::pow(1.0 + 71.0 * x * x, 11.0 / 6.0);
}
// MIL-F-8785C Phi(Omega) [Omega in rad/m], converted as S(f) = (2 pi / V) Phi(2 pi f / V).
double dryden_u(double f, double sigma, double length, double speed) {
  const double omega = 2.0 * kPi * f / speed;
  const double phi = sigma * sigma * (2.0 * length / kPi) / (1.0 + (length * omega) * (length * omega));
  return 2.0 * kPi / speed * phi;
}
double dryden_w(double f, double sigma, double length, double speed) {
  const double omega = 2.0 * kPi * f / speed;
  const double lo2 = (length * omega) * (length * omega);
  const double phi = sigma * sigma * (length / kPi) * (1.0 + 3.0 * lo2) / ((1.0 + lo2) * (1.0 + lo2));
  return 2.0 * kPi / speed * phi;
}

// The expected parameters of the default specifications, by the IEC / MIL rules of A.1, A.2, A.9.
struct Expected {
  double sigma;
  double length;
  std::function<double(double, double, double, double)> spectrum;
  // Integral time scale T_L = S(0) / (4 sigma^2) per unit L / V (A.8): 1 for S(0) = 4 sigma^2 L / V.
  double integral_scale_factor;
};

constexpr double kDrydenSigmaLight1000m = (6.9 + (1000.0 / 0.3048 - 1750.0) / 2000.0 * (7.4 - 6.9)) * 0.3048;

Expected expected(TurbulenceModel model, Component component, double speed) {
  const bool w = component == Component::kVertical;
  switch (model) {
    case TurbulenceModel::kIecKaimal: {  // class B, Lambda_1 = 42 m
      const double sigma_1 = 0.14 * (0.75 * speed + 5.6);
      return w ? Expected{0.5 * sigma_1, 0.66 * 42.0, kaimal, 1.0} : Expected{sigma_1, 8.1 * 42.0, kaimal, 1.0};
    }
    case TurbulenceModel::kIecVonKarman: {
      const double sigma_1 = 0.14 * (0.75 * speed + 5.6);
      return w ? Expected{sigma_1, 3.5 * 42.0, von_karman_w, 0.5} : Expected{sigma_1, 3.5 * 42.0, von_karman_u, 1.0};
    }
    case TurbulenceModel::kDryden:
      return w ? Expected{kDrydenSigmaLight1000m, 1750.0 * 0.3048, dryden_w, 0.5}
               : Expected{kDrydenSigmaLight1000m, 1750.0 * 0.3048, dryden_u, 1.0};
    case TurbulenceModel::kNone:
      break;
  }
  return {0.0, 1.0, kaimal, 1.0};
}

double reference_spectrum(TurbulenceModel model, Component component, double speed, double f) {
  const Expected e = expected(model, component, speed);
  return e.spectrum(f, e.sigma, e.length, speed);
}

double integral_time_scale_s(TurbulenceModel model, Component component, double speed) {
  const Expected e = expected(model, component, speed);
  return e.integral_scale_factor * e.length / speed;
}

constexpr TurbulenceModel kModels[] = {TurbulenceModel::kIecKaimal, TurbulenceModel::kIecVonKarman,
                                       TurbulenceModel::kDryden};
constexpr Component kComponents[] = {Component::kLongitudinal, Component::kVertical};

std::string label(TurbulenceModel model, Component component) {
  const char* m = model == TurbulenceModel::kIecKaimal ? "Kaimal" : model == TurbulenceModel::kIecVonKarman ? "von Karman" : "Dryden";
  return std::string(m) + (component == Component::kVertical ? " w" : " u");
}

WindSpecification constant_turbulent(TurbulenceModel model, double speed, double record_s, std::uint64_t seed,
                                     SpectralAmplitudes amplitudes = SpectralAmplitudes::kDeterministic) {
  WindSpecification specification;
  specification.schedule = MeanWindSchedule::constant(speed);
  specification.turbulence.model = model;
  specification.turbulence.vertical = true;
  specification.turbulence.record_duration_s = record_s;
  specification.turbulence.seed = seed;
  specification.turbulence.amplitudes = amplitudes;
  return specification;
}

// Turbulence at the grid nodes t_i = i dt, i = 0 .. n-1.
std::vector<double> node_series(const TurbulentWind& wind, Component component, std::size_t count, std::size_t first = 0) {
  std::vector<double> series(count);
  for (std::size_t i = 0; i < count; ++i) {
    series[i] = wind.turbulence_m_s(component, static_cast<double>(first + i) * wind.grid_time_step_s());
  }
  return series;
}

double mean_square(const std::vector<double>& x) {
  double sum = 0.0;
  for (double v : x) sum += v * v;
  return sum / static_cast<double>(x.size());
}

// Sum_{j=1}^{J} S(f_j) df with f_j = j / T: the variance A.6 puts into the band at a constant speed.
double band_sum(TurbulenceModel model, Component component, double speed, double record_s, std::size_t count) {
  double sum = 0.0;
  for (std::size_t j = 1; j <= count; ++j) sum += reference_spectrum(model, component, speed, static_cast<double>(j) / record_s);
  return sum / record_s;
}

// A plain recursive radix-2 DFT, X_k = sum_n x_n exp(-2 pi i k n / N), separate from the library's.
void reference_fft(std::vector<std::complex<double>>& a) {
  const std::size_t n = a.size();
  if (n == 1) return;
  std::vector<std::complex<double>> even(n / 2), odd(n / 2);
  for (std::size_t i = 0; i < n / 2; ++i) {
    even[i] = a[2 * i];
    odd[i] = a[2 * i + 1];
  }
  reference_fft(even);
  reference_fft(odd);
  for (std::size_t k = 0; k < n / 2; ++k) {
    const std::complex<double> t = std::polar(1.0, -2.0 * kPi * static_cast<double>(k) / static_cast<double>(n)) * odd[k];
    a[k] = even[k] + t;
    a[k + n / 2] = even[k] - t;
  }
}

// One-sided periodogram P_j = 2 |X_j|^2 dt / N at f_j = j / (N dt), j = 0 .. N/2 - 1.
std::vector<double> periodogram(const std::vector<double>& x, double dt) {
  std::vector<std::complex<double>> a(x.begin(), x.end());
  reference_fft(a);
  std::vector<double> p(x.size() / 2);
  for (std::size_t j = 0; j < p.size(); ++j) p[j] = 2.0 * std::norm(a[j]) * dt / static_cast<double>(x.size());
  return p;
}

// ---- Schedule -------------------------------------------------------------------------------------

TEST(WindSchedule, ConstantHoldsEverywhere) {
  const MeanWindSchedule schedule = MeanWindSchedule::constant(9.5);
  EXPECT_NO_THROW(schedule.validate());
  for (double t : {-100.0, 0.0, 1234.5, 1e5}) {
    EXPECT_EQ(schedule.mean_speed(t), 9.5);
    EXPECT_NEAR(schedule.distance_m(t), 9.5 * t, 1e-9 * std::abs(t));
  }
}

TEST(WindSchedule, StepChangesAtItsStart) {
  const MeanWindSchedule schedule = MeanWindSchedule::change(8.0, 12.0, 100.0);
  EXPECT_NO_THROW(schedule.validate());
  EXPECT_EQ(schedule.mean_speed(99.999), 8.0);
  EXPECT_EQ(schedule.mean_speed(100.0), 12.0);
  EXPECT_EQ(schedule.mean_speed(-50.0), 8.0);
  EXPECT_NEAR(schedule.distance_m(200.0), 8.0 * 100.0 + 12.0 * 100.0, 1e-9);
}

TEST(WindSchedule, ScenarioRampsAreCenteredOnTheLevelChanges) {
  const MeanWindSchedule schedule = MeanWindSchedule::model_scenario();
  EXPECT_NO_THROW(schedule.validate());
  EXPECT_EQ(schedule.mean_speed(0.0), 8.0);
  EXPECT_EQ(schedule.mean_speed(2969.9), 8.0);
  EXPECT_EQ(schedule.mean_speed(2970.0), 8.0);
  EXPECT_NEAR(schedule.mean_speed(3000.0), 9.0, 1e-12);
  // A quarter into the cosine ramp: 8 + 2 (1 - cos(pi / 4)) / 2.
  EXPECT_NEAR(schedule.mean_speed(2985.0), 8.0 + (1.0 - std::sqrt(0.5)), 1e-12);
  EXPECT_EQ(schedule.mean_speed(3030.0), 10.0);
  EXPECT_EQ(schedule.mean_speed(4500.0), 10.0);
  EXPECT_NEAR(schedule.mean_speed(6000.0), 11.0, 1e-12);
  EXPECT_EQ(schedule.mean_speed(6030.0), 12.0);
  EXPECT_EQ(schedule.mean_speed(9000.0), 12.0);
  EXPECT_EQ(schedule.mean_speed(1e6), 12.0);
  MeanWindSchedule linear = schedule;
  linear.ramp_shape = RampShape::kLinear;
  EXPECT_NEAR(linear.mean_speed(2985.0), 8.5, 1e-12);
  EXPECT_NEAR(linear.mean_speed(6015.0), 11.5, 1e-12);
  // A centered symmetric ramp moves the same air as the steps.
  MeanWindSchedule steps = schedule;
  steps.ramp_duration_s = 0.0;
  EXPECT_NEAR(schedule.distance_m(9000.0), steps.distance_m(9000.0), 1e-8);
  EXPECT_NEAR(steps.distance_m(9000.0), 8.0 * 3000 + 10.0 * 3000 + 12.0 * 3000, 1e-8);
}

TEST(WindSchedule, RampsAreContinuousAndMonotone) {
  for (RampShape shape : {RampShape::kCosine, RampShape::kLinear}) {
    for (bool rising : {true, false}) {
      MeanWindSchedule schedule;
      schedule.levels = rising ? std::vector<WindLevel>{{0, 8}, {3000, 10}, {6000, 12}}
                               : std::vector<WindLevel>{{0, 12}, {3000, 10}, {6000, 8}};
      schedule.ramp_duration_s = 60.0;
      schedule.ramp_shape = shape;
      // Largest slope: pi dV / (2 d) for the cosine, dV / d for the linear ramp.
      const double max_slope = (shape == RampShape::kCosine ? kPi / 2.0 : 1.0) * 2.0 / 60.0;
      const double dt = 1e-3;
      double previous = schedule.mean_speed(2900.0);
      for (double t = 2900.0 + dt; t < 6100.0; t += dt) {
        const double v = schedule.mean_speed(t);
        EXPECT_LE(std::abs(v - previous), max_slope * dt * (1.0 + 1e-6) + 1e-12) << "t = " << t;
        if (rising) {
          EXPECT_GE(v, previous) << "t = " << t;
        } else {
          EXPECT_LE(v, previous) << "t = " << t;
        }
        previous = v;
      }
    }
  }
}

TEST(WindSchedule, DistanceIsTheIntegralOfTheMean) {
  for (RampShape shape : {RampShape::kCosine, RampShape::kLinear}) {
    MeanWindSchedule schedule = MeanWindSchedule::model_scenario();
    schedule.ramp_shape = shape;
    for (double t_end : {-40.0, 10.0, 2980.0, 3000.0, 3029.0, 4000.0, 6010.0, 9000.0}) {
      // Composite Simpson with nodes on the ramp ends (0.5 s steps; the ends are multiples).
      const int panels = std::max(2, static_cast<int>(std::abs(t_end) / 0.5) / 2 * 2);
      const double h = t_end / panels;
      double sum = schedule.mean_speed(0.0) + schedule.mean_speed(t_end);
      for (int i = 1; i < panels; ++i) sum += (i % 2 ? 4.0 : 2.0) * schedule.mean_speed(i * h);
      EXPECT_NEAR(schedule.distance_m(t_end), sum * h / 3.0, 1e-3) << "t = " << t_end;
    }
  }
}

// ---- Shear ----------------------------------------------------------------------------------------

TEST(WindShear, NoneIsOne) {
  const WindShear shear;
  for (double z : {-5.0, 0.0, 10.0, 950.0, 5000.0}) EXPECT_EQ(shear.factor(z), 1.0);
}

TEST(WindShear, PowerLawMatchesHandValues) {
  WindShear shear;
  shear.profile = ShearProfile::kPowerLaw;
  shear.power_law_exponent = 0.2;
  shear.reference_height_m = 1000.0;
  EXPECT_NO_THROW(shear.validate());
  EXPECT_NEAR(shear.factor(950.0), 0.989793782, 1e-9);  // 0.95^0.2
  EXPECT_EQ(shear.factor(1000.0), 1.0);
  EXPECT_NEAR(shear.factor(0.5), 0.251188643, 1e-9);  // clamped to 1 m: 0.001^0.2
  EXPECT_NEAR(shear.factor(-3.0), 0.251188643, 1e-9);
  shear.power_law_exponent = 0.14;
  EXPECT_NEAR(shear.factor(500.0), 0.907519155, 1e-9);  // 0.5^0.14
}

TEST(WindShear, LogLawMatchesHandValues) {
  WindShear shear;
  shear.profile = ShearProfile::kLogLaw;
  shear.roughness_length_m = 0.03;
  shear.reference_height_m = 1000.0;
  EXPECT_NO_THROW(shear.validate());
  EXPECT_NEAR(shear.factor(950.0), 0.995074731, 1e-9);  // ln(950 / 0.03) / ln(1000 / 0.03)
  EXPECT_NEAR(shear.factor(10.0), 0.557803755, 1e-9);   // ln(10 / 0.03) / ln(1000 / 0.03)
  EXPECT_NEAR(shear.factor(1000.0), 1.0, 1e-15);
  EXPECT_NEAR(shear.factor(0.01), 0.336705632, 1e-9);  // clamped to 1 m
  EXPECT_NEAR(shear.factor(-1.0), 0.336705632, 1e-9);
}

TEST(WindShear, VelocityIsScheduleTimesShearWithoutTurbulence) {
  WindSpecification specification;
  specification.turbulence.model = TurbulenceModel::kNone;
  specification.shear.profile = ShearProfile::kPowerLaw;
  const auto wind = make_wind_field(specification);
  const MeanWindSchedule schedule = MeanWindSchedule::model_scenario();
  for (double t : {0.0, 2990.0, 3000.0, 5000.0, 6010.0, 8999.0}) {
    for (double z : {0.0, 500.0, 950.0}) {
      const Vector3 v = wind->velocity_m_s(t, z);
      EXPECT_EQ(v.x(), schedule.mean_speed(t) * specification.shear.factor(z));
      EXPECT_EQ(v.y(), 0.0);
      EXPECT_EQ(v.z(), 0.0);
      EXPECT_EQ(wind->mean_speed_m_s(t), schedule.mean_speed(t));
    }
  }
}

// ---- Validation -----------------------------------------------------------------------------------

struct InvalidCase {
  std::function<void(WindSpecification&)> change;
  std::vector<std::string> mentions;
};

TEST(WindValidation, MessagesNameTheFieldAndTheValue) {
  const std::vector<InvalidCase> cases = {
      {[](WindSpecification& s) { s.schedule.levels.clear(); }, {"schedule.levels", "empty"}},
      {[](WindSpecification& s) { s.schedule.levels[1].speed_m_s = -1.0; }, {"schedule.levels[1].speed_m_s", "-1"}},
      {[](WindSpecification& s) { s.schedule.levels[2].speed_m_s = std::nan(""); }, {"schedule.levels[2].speed_m_s", "nan"}},
      {[](WindSpecification& s) { s.schedule.levels[2].start_s = 2000.0; }, {"schedule.levels[2].start_s", "2000"}},
      {[](WindSpecification& s) { s.schedule.levels[1].start_s = 30.0; }, {"schedule.levels[1].start_s", "30", "60"}},
      {[](WindSpecification& s) { s.schedule.ramp_duration_s = -5.0; }, {"schedule.ramp_duration_s", "-5"}},
      {[](WindSpecification& s) { s.schedule.ramp_shape = static_cast<RampShape>(7); }, {"schedule.ramp_shape", "7"}},
      {[](WindSpecification& s) {
         s.shear.profile = ShearProfile::kPowerLaw;
         s.shear.power_law_exponent = 1.5;
       },
       {"shear.power_law_exponent", "1.5"}},
      {[](WindSpecification& s) {
         s.shear.profile = ShearProfile::kLogLaw;
         s.shear.roughness_length_m = 0.0;
       },
       {"shear.roughness_length_m", "0"}},
      {[](WindSpecification& s) {
         s.shear.profile = ShearProfile::kLogLaw;
         s.shear.minimum_height_m = 0.01;
       },
       {"shear.minimum_height_m", "0.01"}},
      {[](WindSpecification& s) { s.shear.profile = static_cast<ShearProfile>(4); }, {"shear.profile", "4"}},
      {[](WindSpecification& s) { s.turbulence.model = static_cast<TurbulenceModel>(9); }, {"turbulence.model", "9"}},
      {[](WindSpecification& s) { s.turbulence.iec_class = static_cast<IecTurbulenceClass>(5); }, {"turbulence.iec_class", "5"}},
      {[](WindSpecification& s) {
         s.turbulence.iec_class = IecTurbulenceClass::kSpecifiedIntensity;
         s.turbulence.turbulence_intensity = 0.0;
       },
       {"turbulence.turbulence_intensity", "0", "(0, 1]"}},
      {[](WindSpecification& s) {
         s.turbulence.iec_class = IecTurbulenceClass::kSpecifiedIntensity;
         s.turbulence.turbulence_intensity = 1.5;
       },
       {"turbulence.turbulence_intensity", "1.5"}},
      {[](WindSpecification& s) { s.turbulence.cutoff_frequency_hz = 0.0; }, {"turbulence.cutoff_frequency_hz", "0"}},
      {[](WindSpecification& s) { s.turbulence.cutoff_frequency_hz = 6.0; }, {"turbulence.cutoff_frequency_hz", "6", "5"}},
      {[](WindSpecification& s) { s.turbulence.grid_time_step_s = 0.0; }, {"turbulence.grid_time_step_s", "0"}},
      {[](WindSpecification& s) { s.turbulence.record_duration_s = -1.0; }, {"turbulence.record_duration_s", "-1"}},
      {[](WindSpecification& s) { s.turbulence.record_duration_s = 1e6; }, {"turbulence.record_duration_s", "1000000"}},
      {[](WindSpecification& s) { s.turbulence.record_duration_s = 0.1; }, {"turbulence.record_duration_s", "0.1"}},
      // 0.1 m/s next to 12 m/s: the spatial grid (spacing 0.1 m/s * dt) would exceed 2^22 points.
      {[](WindSpecification& s) { s.schedule.levels[0].speed_m_s = 0.1; },
       {"turbulence grid too large", "turbulence.record_duration_s", "9000", "0.1", "12"}},
      {[](WindSpecification& s) { s.turbulence.height_m = -2.0; }, {"turbulence.height_m", "-2"}},
      {[](WindSpecification& s) { s.turbulence.iec_scale_parameter_m = -1.0; }, {"turbulence.iec_scale_parameter_m", "-1"}},
      {[](WindSpecification& s) {
         s.turbulence.model = TurbulenceModel::kDryden;
         s.turbulence.dryden_severity_index = 8;
       },
       {"turbulence.dryden_severity_index", "8"}},
      {[](WindSpecification& s) {
         s.turbulence.model = TurbulenceModel::kDryden;
         s.turbulence.height_m = 300.0;
       },
       {"turbulence.height_m", "300", "2000 ft"}},
      {[](WindSpecification& s) {
         s.turbulence.model = TurbulenceModel::kDryden;
         s.turbulence.dryden_sigma_m_s = -0.5;
       },
       {"turbulence.dryden_sigma_m_s", "-0.5"}},
      {[](WindSpecification& s) { s.schedule.levels[0].speed_m_s = 0.0; }, {"schedule.levels[0].speed_m_s", "0", "> 0"}},
      {[](WindSpecification& s) { s.turbulence.amplitudes = static_cast<SpectralAmplitudes>(3); }, {"turbulence.amplitudes", "3"}},
      {[](WindSpecification& s) { s.turbulence.interpolation = static_cast<TimeInterpolation>(3); }, {"turbulence.interpolation", "3"}},
  };
  for (std::size_t k = 0; k < cases.size(); ++k) {
    WindSpecification specification;
    cases[k].change(specification);
    try {
      specification.validate();
      ADD_FAILURE() << "case " << k << " did not throw";
    } catch (const std::invalid_argument& error) {  // WindSpecificationError is one
      const std::string message = error.what();
      for (const std::string& mention : cases[k].mentions) {
        EXPECT_NE(message.find(mention), std::string::npos) << "case " << k << ": '" << message << "' lacks '" << mention << "'";
      }
    }
    EXPECT_THROW(TurbulentWind{specification}, WindSpecificationError) << "case " << k;
  }
}

TEST(WindValidation, ValidSpecificationsPass) {
  EXPECT_NO_THROW(WindSpecification{}.validate());
  EXPECT_NO_THROW(constant_wind_specification(10.0).validate());
  EXPECT_NO_THROW(step_wind_specification(8.0, 12.0, 500.0).validate());
  WindSpecification calm = constant_wind_specification(0.0);  // zero mean is fine without turbulence
  EXPECT_NO_THROW(calm.validate());
  WindSpecification dryden;
  dryden.turbulence.model = TurbulenceModel::kDryden;
  EXPECT_NO_THROW(dryden.validate());
  EXPECT_THROW(dryden_table_sigma_m_s(0, 1000.0), WindSpecificationError);
  EXPECT_THROW(dryden_table_sigma_m_s(8, 1000.0), WindSpecificationError);
}

// ---- Turbulence rules and spectra ----------------------------------------------------------------

TEST(WindTurbulenceRules, SigmaAndLengthScalesFollowIecAndMil) {
  TurbulenceSpecification t;  // IEC Kaimal class B at 1000 m
  TurbulenceParameters p = turbulence_parameters(t, 10.0);
  EXPECT_NEAR(p.sigma_u_m_s, 0.14 * 13.1, 1e-12);  // I_ref (0.75 V + 5.6)
  EXPECT_NEAR(p.sigma_w_m_s, 0.5 * 0.14 * 13.1, 1e-12);
  EXPECT_NEAR(p.length_u_m, 340.2, 1e-9);
  EXPECT_NEAR(p.length_w_m, 27.72, 1e-9);
  t.iec_class = IecTurbulenceClass::kA;
  EXPECT_NEAR(turbulence_parameters(t, 8.0).sigma_u_m_s, 0.16 * 11.6, 1e-12);
  t.iec_class = IecTurbulenceClass::kC;
  EXPECT_NEAR(turbulence_parameters(t, 12.0).sigma_u_m_s, 0.12 * 14.6, 1e-12);
  t.iec_class = IecTurbulenceClass::kSpecifiedIntensity;
  t.turbulence_intensity = 0.1;
  EXPECT_NEAR(turbulence_parameters(t, 12.0).sigma_u_m_s, 1.2, 1e-12);
  EXPECT_NEAR(turbulence_parameters(t, 12.0).sigma_w_m_s, 0.6, 1e-12);
  t.height_m = 40.0;  // Lambda_1 = 0.7 z below 60 m
  EXPECT_NEAR(turbulence_parameters(t, 12.0).length_u_m, 8.1 * 28.0, 1e-9);

  TurbulenceSpecification vk;
  vk.model = TurbulenceModel::kIecVonKarman;
  p = turbulence_parameters(vk, 10.0);
  EXPECT_NEAR(p.length_u_m, 147.0, 1e-9);
  EXPECT_NEAR(p.length_w_m, 147.0, 1e-9);
  EXPECT_EQ(p.sigma_u_m_s, p.sigma_w_m_s);
  vk.iec_scale_parameter_m = 21.0;  // the Ed. 2 scale parameter
  EXPECT_NEAR(turbulence_parameters(vk, 10.0).length_u_m, 73.5, 1e-9);

  TurbulenceSpecification dryden;
  dryden.model = TurbulenceModel::kDryden;
  p = turbulence_parameters(dryden, 10.0);
  EXPECT_NEAR(p.length_u_m, 533.4, 1e-9);
  EXPECT_NEAR(p.length_w_m, 533.4, 1e-9);
  // Row 3 (light) at 3280.84 ft, between the 1750 ft (6.9 ft/s) and 3750 ft (7.4 ft/s) columns:
  // 7.28271 ft/s = 2.21977 m/s.
  EXPECT_NEAR(p.sigma_u_m_s, kDrydenSigmaLight1000m, 1e-12);
  EXPECT_NEAR(p.sigma_w_m_s, kDrydenSigmaLight1000m, 1e-12);
  EXPECT_NEAR(p.sigma_u_m_s, 2.21977, 1e-5);
  EXPECT_EQ(turbulence_parameters(dryden, 8.0).sigma_u_m_s, p.sigma_u_m_s);  // no speed dependence
  EXPECT_NEAR(dryden_table_sigma_m_s(kDrydenModerate, 609.6), (9.6 + 250.0 / 2000.0 * 1.0) * 0.3048, 1e-9);
  EXPECT_NEAR(dryden_table_sigma_m_s(kDrydenSevere, 80000.0 * 0.3048 + 1000.0), 5.1 * 0.3048, 1e-12);
  dryden.dryden_sigma_m_s = 1.5;
  EXPECT_EQ(turbulence_parameters(dryden, 10.0).sigma_w_m_s, 1.5);
}

// integral_0^inf S df / sigma^2. Kaimal and Dryden: 1. The IEC von Karman forms of A.4 carry the
// rounded constants 71 and 189, so with y = sqrt(71) x and Beta-function integrals:
//   S_1: (4 / sqrt 71) (sqrt(pi) / 2) Gamma(1/3) / Gamma(5/6)                                 = 0.9984
//   S_3: (2 / sqrt 71) [(sqrt(pi) / 2) Gamma(4/3) + (189 / 71) (1/2) Gamma(3/2) Gamma(1/3)] / Gamma(11/6) = 0.9970
double normalisation(TurbulenceModel model, Component component) {
  if (model != TurbulenceModel::kIecVonKarman) return 1.0;
  const double root_pi = std::sqrt(kPi);
  if (component == Component::kLongitudinal) {
    return 4.0 / std::sqrt(71.0) * 0.5 * root_pi * std::tgamma(1.0 / 3.0) / std::tgamma(5.0 / 6.0);
  }
  return 2.0 / std::sqrt(71.0) *
         (0.5 * root_pi * std::tgamma(4.0 / 3.0) + 189.0 / 71.0 * 0.5 * std::tgamma(1.5) * std::tgamma(1.0 / 3.0)) /
         std::tgamma(11.0 / 6.0);
}

TEST(WindTurbulenceRules, SpectraAreTheAppendixFormulasAndIntegrateToSigmaSquared) {
  EXPECT_NEAR(normalisation(TurbulenceModel::kIecVonKarman, Component::kLongitudinal), 0.9984, 1e-4);
  EXPECT_NEAR(normalisation(TurbulenceModel::kIecVonKarman, Component::kVertical), 0.9970, 1e-4);
  for (TurbulenceModel model : kModels) {
    TurbulenceSpecification t;
    t.model = model;
    for (Component component : kComponents) {
      for (double speed : {8.0, 12.0}) {
        for (double f : {1e-4, 0.01, 0.3, 2.0, 10.0}) {
          const double reference = reference_spectrum(model, component, speed, f);
          EXPECT_NEAR(turbulence_spectrum(t, component, speed, f), reference, 1e-12 * reference)
              << label(model, component) << " f = " << f;
        }
        // integral_0^inf S df with f = e^y, trapezoid in y over [-30, 15].
        double integral = 0.0;
        const double dy = 1e-3;
        for (double y = -30.0; y < 15.0; y += dy) {
          const double f = std::exp(y);
          integral += turbulence_spectrum(t, component, speed, f) * f * dy;
        }
        const double sigma = expected(model, component, speed).sigma;
        const double norm = normalisation(model, component);
        EXPECT_NEAR(integral, norm * sigma * sigma, 1e-4 * sigma * sigma) << label(model, component) << " V = " << speed;
      }
    }
  }
}

// ---- Generator ------------------------------------------------------------------------------------

TEST(WindPortableRandom, IsTheDocumentedGenerator) {
  PortableRandom bits(42);
  // std::mt19937_64 is specified by the standard: these are its first outputs for seed 42.
  EXPECT_EQ(bits.next_bits(), 13930160852258120406ULL);
  EXPECT_EQ(bits.next_bits(), 11788048577503494824ULL);
  PortableRandom uniforms(42);
  EXPECT_EQ(uniforms.uniform(), static_cast<double>(13930160852258120406ULL >> 11) / 9007199254740992.0);
  PortableRandom random(7);
  constexpr int kDraws = 400000;
  double sum = 0.0, sum2 = 0.0, g1 = 0.0, g2 = 0.0, g4 = 0.0;
  for (int i = 0; i < kDraws; ++i) {
    const double u = random.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum2 += u * u;
    const double g = random.gaussian();
    g1 += g;
    g2 += g * g;
    g4 += g * g * g * g;
  }
  const double n = kDraws;
  // 5 standard errors: mean 0.5 (sd 0.289 / sqrt n), E u^2 = 1/3 (sd 0.298 / sqrt n), Gaussian
  // mean 0 (1 / sqrt n), variance 1 (sqrt 2 / sqrt n), fourth moment 3 (sqrt 96 / sqrt n).
  EXPECT_NEAR(sum / n, 0.5, 5 * 0.289 / std::sqrt(n));
  EXPECT_NEAR(sum2 / n, 1.0 / 3.0, 5 * 0.298 / std::sqrt(n));
  EXPECT_NEAR(g1 / n, 0.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(g2 / n, 1.0, 5.0 * std::sqrt(2.0 / n));
  EXPECT_NEAR(g4 / n, 3.0, 5.0 * std::sqrt(96.0 / n));
}

// ---- Synthesis ------------------------------------------------------------------------------------

// Deterministic amplitudes: over one full record at a constant speed the variance is exactly the
// band sum of A.6 (Parseval), whatever the seed; the mean has no DC part.
TEST(WindSynthesis, RecordVarianceEqualsTheBandSum) {
  constexpr double kSpeed = 10.0;
  constexpr double kRecord = 1800.0;
  for (TurbulenceModel model : kModels) {
    const TurbulentWind wind(constant_turbulent(model, kSpeed, kRecord, 3));
    ASSERT_EQ(wind.record_duration_s(), kRecord);
    ASSERT_EQ(wind.wavenumber_count(), static_cast<std::size_t>(2.0 * kRecord));  // f_j = j / T up to 2 Hz
    const auto n = static_cast<std::size_t>(kRecord / wind.grid_time_step_s() + 0.5);
    for (Component component : kComponents) {
      const std::vector<double> x = node_series(wind, component, n);
      double mean = 0.0;
      for (double v : x) mean += v;
      mean /= static_cast<double>(n);
      const double expected_variance = band_sum(model, component, kSpeed, kRecord, wind.wavenumber_count());
      const double sigma = expected(model, component, kSpeed).sigma;
      EXPECT_NEAR(mean, 0.0, 1e-6 * sigma) << label(model, component);
      EXPECT_NEAR(mean_square(x), expected_variance, 2e-3 * expected_variance) << label(model, component);
      EXPECT_NEAR(wind.in_band_variance_fraction(component) * sigma * sigma, expected_variance, 1e-9 * expected_variance);
      EXPECT_NEAR(wind.target_sigma_m_s(component, 100.0), sigma, 1e-12);
    }
  }
}

// The 9000 s scenario's band, [1 / X, f_max / V_min] in wavenumber, holds most of sigma^2 at every
// level; the band sum at a level V is sum_j S(V j / X) V / X.
TEST(WindSynthesis, ScenarioBandHoldsMostOfTheVariance) {
  for (TurbulenceModel model : kModels) {
    WindSpecification specification;
    specification.turbulence.model = model;
    specification.turbulence.vertical = true;
    const TurbulentWind wind(specification);
    const double distance = 8.0 * 3000 + 10.0 * 3000 + 12.0 * 3000;
    EXPECT_NEAR(wind.spatial_period_m(), distance, 1e-6);
    EXPECT_EQ(wind.wavenumber_count(), static_cast<std::size_t>(2.0 / 8.0 * distance));
    for (Component component : kComponents) {
      for (double speed : {8.0, 10.0, 12.0}) {
        const double sigma = expected(model, component, speed).sigma;
        const double fraction = band_sum(model, component, speed, distance / speed, wind.wavenumber_count()) / (sigma * sigma);
        EXPECT_NEAR(wind.in_band_variance_fraction(component), fraction, 1e-9) << label(model, component);
        // Kaimal w loses ~8 % above the cutoff (L_3 = 27.7 m is short); everything else < 5 %.
        const double floor = model == TurbulenceModel::kIecKaimal && component == Component::kVertical ? 0.90 : 0.95;
        EXPECT_GT(fraction, floor) << label(model, component) << " V = " << speed;
        EXPECT_LT(fraction, 1.0);
      }
    }
  }
}

// Random Gaussian amplitudes: the record variance scatters between seeds; its mean over M seeds
// matches the band sum within 4 standard errors of A.8, sqrt(2 T_L / T) / sqrt(M) on sigma^2.
TEST(WindSynthesis, SigmaOverSeedsMatchesTargetWithinSamplingError) {
  constexpr double kSpeed = 10.0;
  constexpr double kRecord = 3000.0;
  constexpr int kSeeds = 64;
  for (TurbulenceModel model : kModels) {
    double sums[2] = {0.0, 0.0};
    std::size_t count = 0;
    for (int seed = 0; seed < kSeeds; ++seed) {
      const TurbulentWind wind(constant_turbulent(model, kSpeed, kRecord, 1000 + seed, SpectralAmplitudes::kRandomGaussian));
      count = wind.wavenumber_count();
      for (int c = 0; c < 2; ++c) sums[c] += mean_square(node_series(wind, kComponents[c], static_cast<std::size_t>(kRecord / 0.05 + 0.5)));
    }
    for (int c = 0; c < 2; ++c) {
      const Component component = kComponents[c];
      const double expected_variance = band_sum(model, component, kSpeed, kRecord, count);
      const double relative_error = std::sqrt(2.0 * integral_time_scale_s(model, component, kSpeed) / kRecord) / std::sqrt(kSeeds);
      EXPECT_NEAR(sums[c] / kSeeds / expected_variance, 1.0, 4.0 * relative_error) << label(model, component);
    }
  }
}

// The periodogram of full records at a constant speed, averaged over seeds and octave bands, against
// the analytic spectrum at the same frequencies. Deterministic amplitudes reproduce S(f_j) at each
// f_j (only the interpolation error remains: 0.5 %); random amplitudes within 4 standard errors of a
// chi-square(2) periodogram averaged over the band's bins and the seeds, 4 / sqrt(bins M).
TEST(WindSynthesis, PeriodogramMatchesSpectrumInOctaveBands) {
  constexpr double kSpeed = 10.0;
  constexpr double kDt = 0.05;
  constexpr std::size_t kNodes = 32768;
  constexpr double kRecord = kNodes * kDt;  // 1638.4 s
  constexpr int kSeeds = 16;
  for (SpectralAmplitudes amplitudes : {SpectralAmplitudes::kDeterministic, SpectralAmplitudes::kRandomGaussian}) {
    const bool random = amplitudes == SpectralAmplitudes::kRandomGaussian;
    for (TurbulenceModel model : kModels) {
      std::vector<double> averages[2] = {std::vector<double>(kNodes / 2, 0.0), std::vector<double>(kNodes / 2, 0.0)};
      std::size_t band_top = 0;
      for (int seed = 0; seed < kSeeds; ++seed) {
        const TurbulentWind wind(constant_turbulent(model, kSpeed, kRecord, 500 + seed, amplitudes));
        band_top = wind.wavenumber_count();
        for (int c = 0; c < 2; ++c) {
          const std::vector<double> p = periodogram(node_series(wind, kComponents[c], kNodes), kDt);
          for (std::size_t j = 0; j < p.size(); ++j) averages[c][j] += p[j] / kSeeds;
        }
      }
      ASSERT_EQ(band_top, static_cast<std::size_t>(2.0 * kRecord));
      for (int c = 0; c < 2; ++c) {
        const Component component = kComponents[c];
        const std::vector<double>& average = averages[c];
        double in_band = 0.0;
        for (std::size_t j_low = 1; j_low <= band_top; j_low *= 2) {
          const std::size_t j_high = std::min(2 * j_low - 1, band_top);
          double estimate = 0.0, reference = 0.0;
          for (std::size_t j = j_low; j <= j_high; ++j) {
            estimate += average[j];
            reference += reference_spectrum(model, component, kSpeed, static_cast<double>(j) / kRecord);
          }
          in_band += estimate;
          const double bins = static_cast<double>(j_high - j_low + 1);
          const double tolerance = random ? 4.0 / std::sqrt(bins * kSeeds) : 0.005;
          EXPECT_NEAR(estimate / reference, 1.0, tolerance)
              << label(model, component) << (random ? " random" : " deterministic") << " band from "
              << static_cast<double>(j_low) / kRecord << " Hz";
        }
        double above = 0.0;
        for (std::size_t j = band_top + 1; j < average.size(); ++j) above += average[j];
        EXPECT_LT(above, 1e-3 * in_band) << label(model, component) << ": power above the cutoff";
        EXPECT_LT(average[0], 1e-12 * in_band) << label(model, component) << ": DC";
      }
    }
  }
}

TEST(WindSynthesis, SameSeedIsBitIdenticalAndDifferentSeedsDiffer) {
  WindSpecification specification;
  specification.turbulence.vertical = true;
  specification.turbulence.seed = 2024;
  const TurbulentWind first(specification);
  const TurbulentWind second(specification);
  const auto through_factory = make_wind_field(specification);
  specification.turbulence.seed = 2025;
  const TurbulentWind other(specification);
  WindSpecification u_only = first.specification();
  u_only.turbulence.vertical = false;
  const TurbulentWind longitudinal_only(u_only);
  int differing = 0;
  constexpr int kSamples = 20000;
  for (int k = 0; k < kSamples; ++k) {
    const double t = 0.4499 * k + 0.0123 * (k % 7);  // nodes and points between them
    const Vector3 a = first.velocity_m_s(t, 950.0);
    const Vector3 b = second.velocity_m_s(t, 950.0);
    const Vector3 c = through_factory->velocity_m_s(t, 950.0);
    ASSERT_EQ(a.x(), b.x());
    ASSERT_EQ(a.z(), b.z());
    ASSERT_EQ(a.x(), c.x());
    ASSERT_EQ(a.z(), c.z());
    // u does not depend on whether w is on (to rounding: one FFT carries both).
    ASSERT_NEAR(a.x(), longitudinal_only.velocity_m_s(t, 950.0).x(), 1e-13);
    ASSERT_EQ(longitudinal_only.velocity_m_s(t, 950.0).z(), 0.0);
    const Vector3 d = other.velocity_m_s(t, 950.0);
    if (d.x() != a.x() && d.z() != a.z()) ++differing;
  }
  EXPECT_GT(differing, kSamples * 99 / 100);
}

// The mean over the middle of each level equals the level speed within 4 standard errors of the
// mean over M seeds: sd of a window mean ~ sigma sqrt(2 T_L / T_w) (A.8 with S(0) = 4 sigma^2 T_L).
TEST(WindSynthesis, ScheduleLevelMeansAreMet) {
  constexpr int kSeeds = 16;
  const double windows[3][2] = {{300.0, 2700.0}, {3300.0, 5700.0}, {6300.0, 8700.0}};
  const double speeds[3] = {8.0, 10.0, 12.0};
  double sums[3] = {0.0, 0.0, 0.0};
  for (int seed = 0; seed < kSeeds; ++seed) {
    WindSpecification specification;  // the model.md 2.8 scenario, Kaimal class B
    specification.turbulence.seed = 77 + seed;
    const TurbulentWind wind(specification);
    for (int level = 0; level < 3; ++level) {
      double sum = 0.0;
      int count = 0;
      for (double t = windows[level][0]; t < windows[level][1]; t += 0.5, ++count) {
        ASSERT_EQ(wind.mean_speed_m_s(t), speeds[level]);
        sum += wind.velocity_m_s(t, 950.0).x();
      }
      sums[level] += sum / count;
    }
  }
  for (int level = 0; level < 3; ++level) {
    const double width = windows[level][1] - windows[level][0];
    const double sigma = expected(TurbulenceModel::kIecKaimal, Component::kLongitudinal, speeds[level]).sigma;
    const double t_l = integral_time_scale_s(TurbulenceModel::kIecKaimal, Component::kLongitudinal, speeds[level]);
    const double standard_error = sigma * std::sqrt(2.0 * t_l / width) / std::sqrt(kSeeds);
    EXPECT_NEAR(sums[level] / kSeeds, speeds[level], 4.0 * standard_error) << "level " << speeds[level];
  }
}

TEST(WindSynthesis, TargetSigmaFollowsTheSchedule) {
  WindSpecification specification;
  specification.turbulence.vertical = true;
  const TurbulentWind wind(specification);
  for (double t : {100.0, 3000.0, 4000.0, 7000.0}) {
    const double v = MeanWindSchedule::model_scenario().mean_speed(t);
    EXPECT_NEAR(wind.target_sigma_m_s(Component::kLongitudinal, t), 0.14 * (0.75 * v + 5.6), 1e-12);
    EXPECT_NEAR(wind.target_sigma_m_s(Component::kVertical, t), 0.07 * (0.75 * v + 5.6), 1e-12);
  }
}

TEST(WindSynthesis, TurbulenceIsPeriodicOverTheRecord) {
  const TurbulentWind wind(constant_turbulent(TurbulenceModel::kIecKaimal, 10.0, 600.0, 9));
  const double period = wind.record_duration_s();
  ASSERT_EQ(period, 600.0);
  for (double t : {0.0, 0.013, 17.4, 311.27, 599.99}) {
    for (Component component : kComponents) {
      const double base = wind.turbulence_m_s(component, t);
      EXPECT_NEAR(wind.turbulence_m_s(component, t + period), base, 1e-9);
      EXPECT_NEAR(wind.turbulence_m_s(component, t + 7 * period), base, 1e-9);
      EXPECT_NEAR(wind.turbulence_m_s(component, t - period), base, 1e-9);
    }
  }
}

TEST(WindSynthesis, InterpolationIsExactAtNodesAndContinuous) {
  WindSpecification cubic_spec = constant_turbulent(TurbulenceModel::kIecKaimal, 10.0, 600.0, 5);
  WindSpecification linear_spec = cubic_spec;
  linear_spec.turbulence.interpolation = TimeInterpolation::kLinear;
  const TurbulentWind cubic(cubic_spec);
  const TurbulentWind linear(linear_spec);
  const double sigma_w = expected(TurbulenceModel::kIecKaimal, Component::kVertical, 10.0).sigma;
  // The largest rate of a band-limited series: ~ 2 pi f_max sigma times a few; a jump would exceed it.
  const double rate_bound = 10.0 * 2.0 * kPi * 2.0 * sigma_w;
  double previous = cubic.turbulence_m_s(Component::kVertical, 100.0);
  for (int i = 1; i <= 20000; ++i) {
    const double t = 100.0 + 1e-3 * i;
    const double v = cubic.turbulence_m_s(Component::kVertical, t);
    ASSERT_LT(std::abs(v - previous), rate_bound * 1e-3) << "t = " << t;
    previous = v;
  }
  for (int i = 0; i < 2000; ++i) {
    const double t = 0.05 * i;
    EXPECT_NEAR(cubic.turbulence_m_s(Component::kVertical, t), linear.turbulence_m_s(Component::kVertical, t), 1e-9 * sigma_w);
  }
}

TEST(WindSynthesis, NoTurbulenceAndNonFiniteTimes) {
  WindSpecification specification;
  specification.turbulence.model = TurbulenceModel::kNone;
  const TurbulentWind calm(specification);
  EXPECT_FALSE(calm.has_turbulence());
  EXPECT_EQ(calm.turbulence_m_s(Component::kLongitudinal, 42.0), 0.0);
  EXPECT_EQ(calm.velocity_m_s(4000.0, 900.0).x(), 10.0);
  const TurbulentWind turbulent(WindSpecification{});
  EXPECT_TRUE(turbulent.has_turbulence());
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    EXPECT_TRUE(std::isnan(turbulent.velocity_m_s(bad, 900.0).x()));
    EXPECT_TRUE(std::isnan(turbulent.velocity_m_s(bad, 900.0).z()));
    EXPECT_TRUE(std::isnan(turbulent.mean_speed_m_s(bad)));
  }
}

}  // namespace
}  // namespace autogyro::core
