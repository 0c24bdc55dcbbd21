// Long-tier statistics of the model.md 2.8 scenario (8 / 10 / 12 m/s over 9000 s, 60 s cosine ramps)
// for the three turbulence models, u and w, over 64 seeds: at each level the mean, the variance and
// the spectrum (octave bands of a Hann-windowed periodogram) against the analytic references of
// wind-and-tether.md Appendix A at that level's speed, with A.8 sampling tolerances. These check
// that both sigma and the time scale L / V follow the schedule (frozen turbulence advected by the
// scheduled mean), not only at one reference speed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <numbers>
#include <ostream>
#include <string>
#include <vector>

#include "core/turbulent_wind.h"

namespace autogyro::core {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kSeeds = 64;
constexpr double kDt = 0.05;
constexpr double kLevelSpeeds[3] = {8.0, 10.0, 12.0};
constexpr double kLevelCentres[3] = {1500.0, 4500.0, 7500.0};
constexpr double kMomentWindow = 2400.0;          // the middle 2400 s of each 3000 s level
constexpr std::size_t kSpectrumNodes = 32768;     // 1638.4 s per level
using Component = TurbulenceComponent;

// Reference spectra written from Appendix A, one-sided in f, sigma included.
double reference_spectrum(TurbulenceModel model, Component component, double speed, double f) {
  const bool w = component == Component::kVertical;
  switch (model) {
    case TurbulenceModel::kIecKaimal: {
      const double sigma_1 = 0.14 * (0.75 * speed + 5.6);  // class B
      const double sigma = w ? 0.5 * sigma_1 : sigma_1;
      const double length = w ? 0.66 * 42.0 : 8.1 * 42.0;
      return 4.0 * sigma * sigma * (length / speed) / std::pow(1.0 + 6.0 * f * length / speed, 5.0 / 3.0);
    }
    case TurbulenceModel::kIecVonKarman: {
      const double sigma = 0.14 * (0.75 * speed + 5.6);
      const double length = 3.5 * 42.0;
      const double x2 = (f * length / speed) * (f * length / speed);
      if (!w) return 4.0 * sigma * sigma * (length / speed) / std::pow(1.0 + 71.0 * x2, 5.0 / 6.0);
      return 2.0 * sigma * sigma * (length / speed) * (1.0 + 189.0 * x2) / std::pow(1.0 + 71.0 * x2, 11.0 / 6.0);
    }
    case TurbulenceModel::kDryden: {
      const double sigma = (6.9 + (1000.0 / 0.3048 - 1750.0) / 2000.0 * 0.5) * 0.3048;  // light, 1000 m
      const double length = 1750.0 * 0.3048;
      const double lo = length * 2.0 * kPi * f / speed;
      const double phi = w ? sigma * sigma * (length / kPi) * (1.0 + 3.0 * lo * lo) / ((1.0 + lo * lo) * (1.0 + lo * lo))
                           : sigma * sigma * (2.0 * length / kPi) / (1.0 + lo * lo);
      return 2.0 * kPi / speed * phi;
    }
    case TurbulenceModel::kNone:
      break;
  }
  return 0.0;
}

double sigma_squared(TurbulenceModel model, Component component, double speed) {
  const double sigma_1 = 0.14 * (0.75 * speed + 5.6);
  if (model == TurbulenceModel::kIecKaimal) return component == Component::kVertical ? 0.25 * sigma_1 * sigma_1 : sigma_1 * sigma_1;
  if (model == TurbulenceModel::kIecVonKarman) return sigma_1 * sigma_1;
  return std::pow((6.9 + (1000.0 / 0.3048 - 1750.0) / 2000.0 * 0.5) * 0.3048, 2);
}

// T_L = S(0) / (4 sigma^2) (A.8).
double integral_time_scale_s(TurbulenceModel model, Component component, double speed) {
  return reference_spectrum(model, component, speed, 0.0) / (4.0 * sigma_squared(model, component, speed));
}

std::string label(TurbulenceModel model, Component component, double speed) {
  const char* m = model == TurbulenceModel::kIecKaimal ? "Kaimal" : model == TurbulenceModel::kIecVonKarman ? "von Karman" : "Dryden";
  return std::string(m) + (component == Component::kVertical ? " w" : " u") + " at " + std::to_string(speed) + " m/s";
}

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
    const auto t = std::polar(1.0, -2.0 * kPi * static_cast<double>(k) / static_cast<double>(n)) * odd[k];
    a[k] = even[k] + t;
    a[k + n / 2] = even[k] - t;
  }
}

struct LevelStatistics {
  double mean_sum = 0.0;        // sum over seeds of the window mean of u (or w)
  double variance_sum = 0.0;    // sum over seeds of the window mean square of the turbulence
  std::vector<double> periodogram = std::vector<double>(kSpectrumNodes / 2, 0.0);  // seed average
};

}  // namespace

void PrintTo(TurbulenceModel model, std::ostream* out) {
  *out << (model == TurbulenceModel::kIecKaimal ? "IEC Kaimal" : model == TurbulenceModel::kIecVonKarman ? "IEC von Karman" : "Dryden");
}

namespace {

class WindScenarioStatistics : public ::testing::TestWithParam<TurbulenceModel> {};

TEST_P(WindScenarioStatistics, LevelMeansVariancesAndSpectraMatchTheReferences) {
  const TurbulenceModel model = GetParam();
  LevelStatistics statistics[2][3];
  double fraction[2] = {0.0, 0.0};
  double spatial_period = 0.0;
  std::size_t wavenumbers = 0;
  // Hann window and its power normalisation.
  std::vector<double> hann(kSpectrumNodes);
  double hann_power = 0.0;
  for (std::size_t i = 0; i < kSpectrumNodes; ++i) {
    hann[i] = 0.5 * (1.0 - std::cos(2.0 * kPi * static_cast<double>(i) / static_cast<double>(kSpectrumNodes)));
    hann_power += hann[i] * hann[i];
  }
  for (int seed = 0; seed < kSeeds; ++seed) {
    WindSpecification specification;  // the scenario
    specification.turbulence.model = model;
    specification.turbulence.vertical = true;
    specification.turbulence.seed = 0x5eed0000ULL + static_cast<std::uint64_t>(seed);
    const TurbulentWind wind(specification);
    spatial_period = wind.spatial_period_m();
    wavenumbers = wind.wavenumber_count();
    for (int c = 0; c < 2; ++c) {
      const Component component = c == 0 ? Component::kLongitudinal : Component::kVertical;
      fraction[c] = wind.in_band_variance_fraction(component);
      for (int level = 0; level < 3; ++level) {
        LevelStatistics& s = statistics[c][level];
        const double start = kLevelCentres[level] - 0.5 * kMomentWindow;
        const auto count = static_cast<std::size_t>(kMomentWindow / kDt);
        double sum = 0.0, sum_squares = 0.0;
        for (std::size_t i = 0; i < count; ++i) {
          const double t = start + static_cast<double>(i) * kDt;
          const Vector3 v = wind.velocity_m_s(t, 950.0);
          const double value = c == 0 ? v.x() : v.z();
          const double turbulence = c == 0 ? value - kLevelSpeeds[level] : value;
          sum += value;
          sum_squares += turbulence * turbulence;
        }
        s.mean_sum += sum / static_cast<double>(count);
        s.variance_sum += sum_squares / static_cast<double>(count);
        // Spectrum window centred on the level.
        std::vector<std::complex<double>> x(kSpectrumNodes);
        const double spectrum_start = kLevelCentres[level] - 0.5 * static_cast<double>(kSpectrumNodes) * kDt;
        for (std::size_t i = 0; i < kSpectrumNodes; ++i) {
          x[i] = hann[i] * wind.turbulence_m_s(component, spectrum_start + static_cast<double>(i) * kDt);
        }
        reference_fft(x);
        for (std::size_t j = 0; j < kSpectrumNodes / 2; ++j) {
          s.periodogram[j] += 2.0 * std::norm(x[j]) * kDt / hann_power / kSeeds;
        }
      }
    }
  }
  ASSERT_EQ(wavenumbers, static_cast<std::size_t>(2.0 / 8.0 * spatial_period));
  const double spectrum_record = static_cast<double>(kSpectrumNodes) * kDt;
  for (int c = 0; c < 2; ++c) {
    const Component component = c == 0 ? Component::kLongitudinal : Component::kVertical;
    for (int level = 0; level < 3; ++level) {
      const double speed = kLevelSpeeds[level];
      const LevelStatistics& s = statistics[c][level];
      // In-band variance at this level: sum_j S(f_j) df, f_j = V j / X, df = V / X.
      double in_band = 0.0;
      for (std::size_t j = 1; j <= wavenumbers; ++j) {
        in_band += reference_spectrum(model, component, speed, speed * static_cast<double>(j) / spatial_period);
      }
      in_band *= speed / spatial_period;
      const double t_l = integral_time_scale_s(model, component, speed);
      const double relative_variance_error = std::sqrt(2.0 * t_l / kMomentWindow) / std::sqrt(kSeeds);
      // Mean: sd of a window mean ~ sigma sqrt(2 T_L / T_w) (S(0) = 4 sigma^2 T_L).
      const double mean_error = std::sqrt(in_band) * std::sqrt(2.0 * t_l / kMomentWindow) / std::sqrt(kSeeds);
      const double expected_mean = c == 0 ? speed : 0.0;
      EXPECT_NEAR(s.mean_sum / kSeeds, expected_mean, 4.0 * mean_error) << label(model, component, speed);
      EXPECT_NEAR(s.variance_sum / kSeeds / in_band, 1.0, 4.0 * relative_variance_error) << label(model, component, speed);
      // The library's in-band share agrees with the one computed here.
      EXPECT_NEAR(fraction[c], in_band / sigma_squared(model, component, speed), 1e-9);
      // Octave bands from 8 bins up to 2 Hz. A Hann periodogram bin is ~ chi-square(2) / 2 and
      // neighbouring bins are correlated, so the band average over B bins and M seeds has relative
      // sd <= sqrt(2 / (B M)); plus 3 % for the window's smoothing of the slope.
      for (std::size_t j_low = 8; j_low < static_cast<std::size_t>(2.0 * spectrum_record); j_low *= 2) {
        const std::size_t j_high = std::min(2 * j_low - 1, static_cast<std::size_t>(2.0 * spectrum_record));
        double estimate = 0.0, reference = 0.0;
        for (std::size_t j = j_low; j <= j_high; ++j) {
          estimate += s.periodogram[j];
          reference += reference_spectrum(model, component, speed, static_cast<double>(j) / spectrum_record);
        }
        const double bins = static_cast<double>(j_high - j_low + 1);
        EXPECT_NEAR(estimate / reference, 1.0, 4.0 * std::sqrt(2.0 / (bins * kSeeds)) + 0.03)
            << label(model, component, speed) << ", band from " << static_cast<double>(j_low) / spectrum_record << " Hz";
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Wind, WindScenarioStatistics,
                         ::testing::Values(TurbulenceModel::kIecKaimal, TurbulenceModel::kIecVonKarman,
                                           TurbulenceModel::kDryden),
                         [](const ::testing::TestParamInfo<TurbulenceModel>& info) {
                           return info.param == TurbulenceModel::kIecKaimal       ? std::string("Kaimal")
                                  : info.param == TurbulenceModel::kIecVonKarman ? std::string("VonKarman")
                                                                                  : std::string("Dryden");
                         });

}  // namespace
}  // namespace autogyro::core
