#include "core/turbulent_wind.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <tuple>
#include <utility>

namespace autogyro::core {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kFoot = 0.3048;
constexpr std::size_t kMaxSpatialPoints = std::size_t{1} << 22;
constexpr std::size_t kMaxTimePoints = std::size_t{1} << 23;
// Spatial grid spacing <= V_min dt / kSpatialOversampling: with Catmull-Rom, at most 0.4 % power
// loss at the cutoff (2 pi kappa_max dx <= 2 pi f_max dt <= pi / 2).
constexpr double kSpatialOversampling = 1.0;

// Shortest round-trip text; plain digits (1000000, 0.05) between 1e-4 and 1e15.
std::string number(double value) {
  std::array<char, 400> buffer{};
  const double magnitude = std::abs(value);
  const bool plain = std::isfinite(value) && (magnitude == 0.0 || (magnitude >= 1e-4 && magnitude < 1e15));
  const auto result = plain ? std::to_chars(buffer.data(), buffer.data() + buffer.size(), value, std::chars_format::fixed)
                            : std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  return std::string(buffer.data(), result.ptr);
}

[[noreturn]] void fail(const std::string& message) { throw WindSpecificationError(message); }

bool finite(double value) { return std::isfinite(value); }

// ---- Schedule pieces --------------------------------------------------------------------------

// Unit ramp r(s), s in [0, 1].
double unit_ramp(RampShape shape, double s) {
  return shape == RampShape::kLinear ? s : 0.5 * (1.0 - std::cos(kPi * s));
}

// G(tau) = integral_{-inf}^{tau} r(s / d) ds for a ramp of duration d starting at tau = 0.
double ramp_integral(RampShape shape, double duration_s, double tau_s) {
  if (tau_s <= 0.0) return 0.0;
  if (tau_s >= duration_s) return tau_s - 0.5 * duration_s;
  if (shape == RampShape::kLinear) return tau_s * tau_s / (2.0 * duration_s);
  return 0.5 * tau_s - duration_s / (2.0 * kPi) * std::sin(kPi * tau_s / duration_s);
}

// ---- Turbulence laws ----------------------------------------------------------------------------

// MIL-F-8785C high-altitude sigma table (A.9, from JSBSim FGWinds), ft/s, rows 1..7.
constexpr std::array<double, 12> kDrydenTableAltitudeFt = {500,   1750,  3750,  7500,  15000, 25000,
                                                           35000, 45000, 55000, 65000, 75000, 80000};
constexpr std::array<std::array<double, 12>, 7> kDrydenTableSigmaFtS = {{
    {3.2, 2.2, 1.5, 0, 0, 0, 0, 0, 0, 0, 0, 0},
    {4.2, 3.6, 3.3, 1.6, 0, 0, 0, 0, 0, 0, 0, 0},
    {6.6, 6.9, 7.4, 6.7, 4.6, 2.7, 0.4, 0, 0, 0, 0, 0},
    {8.6, 9.6, 10.6, 10.1, 8.0, 6.6, 5.0, 4.2, 2.7, 0, 0, 0},
    {11.8, 13.0, 16.0, 15.1, 11.6, 9.7, 8.1, 8.2, 7.9, 4.9, 3.2, 2.1},
    {15.6, 17.6, 23.0, 23.6, 22.1, 20.0, 16.0, 15.1, 12.1, 7.9, 6.2, 5.1},
    {18.7, 21.5, 28.4, 30.2, 30.7, 31.0, 25.2, 23.1, 17.5, 10.7, 8.4, 7.2},
}};

double dryden_table_sigma_unchecked(int severity_index, double altitude_m) {
  const auto& row = kDrydenTableSigmaFtS[static_cast<std::size_t>(std::clamp(severity_index, 1, 7) - 1)];
  const double altitude_ft = altitude_m / kFoot;
  if (!(altitude_ft > kDrydenTableAltitudeFt.front())) return row.front() * kFoot;
  if (altitude_ft >= kDrydenTableAltitudeFt.back()) return row.back() * kFoot;
  std::size_t k = 1;
  while (kDrydenTableAltitudeFt[k] < altitude_ft) ++k;
  const double weight = (altitude_ft - kDrydenTableAltitudeFt[k - 1]) /
                        (kDrydenTableAltitudeFt[k] - kDrydenTableAltitudeFt[k - 1]);
  return (row[k - 1] + weight * (row[k] - row[k - 1])) * kFoot;
}

// sigma_k(V) = per_speed_k V + offset_k.
struct SigmaLaw {
  double per_speed_u = 0.0;
  double offset_u = 0.0;
  double per_speed_w = 0.0;
  double offset_w = 0.0;
};

double reference_intensity(IecTurbulenceClass iec_class) {
  switch (iec_class) {
    case IecTurbulenceClass::kA:
      return 0.16;
    case IecTurbulenceClass::kB:
      return 0.14;
    case IecTurbulenceClass::kC:
      return 0.12;
    case IecTurbulenceClass::kSpecifiedIntensity:
      break;
  }
  return 0.0;
}

SigmaLaw sigma_law(const TurbulenceSpecification& turbulence) {
  SigmaLaw law;
  switch (turbulence.model) {
    case TurbulenceModel::kNone:
      return law;
    case TurbulenceModel::kIecKaimal:
    case TurbulenceModel::kIecVonKarman: {
      if (turbulence.iec_class == IecTurbulenceClass::kSpecifiedIntensity) {
        law.per_speed_u = turbulence.turbulence_intensity;
      } else {
        const double intensity = reference_intensity(turbulence.iec_class);
        law.per_speed_u = 0.75 * intensity;
        law.offset_u = 5.6 * intensity;
      }
      const double ratio = turbulence.model == TurbulenceModel::kIecKaimal ? 0.5 : 1.0;
      law.per_speed_w = ratio * law.per_speed_u;
      law.offset_w = ratio * law.offset_u;
      return law;
    }
    case TurbulenceModel::kDryden: {
      const double sigma = turbulence.dryden_sigma_m_s > 0.0
                               ? turbulence.dryden_sigma_m_s
                               : dryden_table_sigma_unchecked(turbulence.dryden_severity_index, turbulence.height_m);
      law.offset_u = sigma;
      law.offset_w = sigma;
      return law;
    }
  }
  return law;
}

double iec_scale_parameter(const TurbulenceSpecification& turbulence) {
  if (turbulence.iec_scale_parameter_m > 0.0) return turbulence.iec_scale_parameter_m;
  return turbulence.height_m < 60.0 ? 0.7 * turbulence.height_m : 42.0;
}

std::pair<double, double> length_scales(const TurbulenceSpecification& turbulence) {
  switch (turbulence.model) {
    case TurbulenceModel::kNone:
      break;
    case TurbulenceModel::kIecKaimal: {
      const double lambda = iec_scale_parameter(turbulence);
      return {8.1 * lambda, 0.66 * lambda};
    }
    case TurbulenceModel::kIecVonKarman: {
      const double length = 3.5 * iec_scale_parameter(turbulence);
      return {length, length};
    }
    case TurbulenceModel::kDryden:
      return {kDrydenLengthScaleM, kDrydenLengthScaleM};
  }
  return {0.0, 0.0};
}

// The unit-variance spectrum per unit wavenumber, S~(kappa) [m], kappa in cycles/m, so that
// S(f; V) = sigma^2 S~(f / V) / V.
double unit_spatial_spectrum(TurbulenceModel model, TurbulenceComponent component, double length_m, double kappa) {
  const bool vertical = component == TurbulenceComponent::kVertical;
  switch (model) {
    case TurbulenceModel::kNone:
      return 0.0;
    case TurbulenceModel::kIecKaimal:
      return 4.0 * length_m / std::pow(1.0 + 6.0 * kappa * length_m, 5.0 / 3.0);
    case TurbulenceModel::kIecVonKarman: {
      const double x2 = (kappa * length_m) * (kappa * length_m);
      if (!vertical) return 4.0 * length_m / std::pow(1.0 + 71.0 * x2, 5.0 / 6.0);
      return 2.0 * length_m * (1.0 + 189.0 * x2) / std::pow(1.0 + 71.0 * x2, 11.0 / 6.0);
    }
    case TurbulenceModel::kDryden: {
      const double y = 2.0 * kPi * kappa * length_m;
      const double d = 1.0 + y * y;
      if (!vertical) return 4.0 * length_m / d;
      return 2.0 * length_m * (1.0 + 3.0 * y * y) / (d * d);
    }
  }
  return 0.0;
}

// ---- Grids ----------------------------------------------------------------------------------------

struct GridPlan {
  std::size_t time_steps = 0;       // n
  double record_duration_s = 0.0;   // n dt
  double spatial_period_m = 0.0;    // X
  std::size_t wavenumbers = 0;      // J
  std::size_t spatial_points = 0;   // N, a power of two
};

bool turbulence_active(const TurbulenceSpecification& turbulence) {
  return turbulence.model != TurbulenceModel::kNone && (turbulence.longitudinal || turbulence.vertical);
}

std::size_t time_steps_for(const TurbulenceSpecification& turbulence) {
  const double steps = turbulence.record_duration_s / turbulence.grid_time_step_s;
  // Rounded up, ignoring a last-bit excess (9000 / 0.05 = 180000.00000000003).
  return static_cast<std::size_t>(std::ceil(steps * (1.0 - 1e-12)));
}

// Assumes the fields were validated one by one; checks the sizes.
GridPlan plan_grids(const WindSpecification& specification) {
  const TurbulenceSpecification& turbulence = specification.turbulence;
  GridPlan plan;
  plan.time_steps = std::max<std::size_t>(time_steps_for(turbulence), 1);
  plan.record_duration_s = static_cast<double>(plan.time_steps) * turbulence.grid_time_step_s;
  plan.spatial_period_m = specification.schedule.distance_m(plan.record_duration_s);
  const double slowest = specification.schedule.minimum_speed_m_s();
  const double highest_wavenumber = turbulence.cutoff_frequency_hz / slowest;
  const double wavenumbers = std::floor(highest_wavenumber * plan.spatial_period_m * (1.0 + 1e-12));
  if (!(wavenumbers >= 1.0)) {
    fail("turbulence.cutoff_frequency_hz = " + number(turbulence.cutoff_frequency_hz) +
         " Hz with turbulence.record_duration_s = " + number(turbulence.record_duration_s) +
         " s leaves no frequency in the band [1/T, cutoff]; the record must be longer than 1 / cutoff");
  }
  const double spacing_target_m = slowest * turbulence.grid_time_step_s / kSpatialOversampling;
  const double needed = std::max(plan.spatial_period_m / spacing_target_m, 2.0 * wavenumbers + 2.0);
  if (!(needed <= static_cast<double>(kMaxSpatialPoints))) {
    fail("turbulence grid too large: turbulence.record_duration_s = " + number(turbulence.record_duration_s) +
         " s at turbulence.grid_time_step_s = " + number(turbulence.grid_time_step_s) +
         " s with schedule level speeds from " +
         number(slowest) + " to " + number(specification.schedule.maximum_speed_m_s()) + " m/s needs " +
         number(std::ceil(needed)) + " spatial points; at most " + number(static_cast<double>(kMaxSpatialPoints)) +
         " are allowed (shorten the record, coarsen the step or narrow the speed range)");
  }
  plan.wavenumbers = static_cast<std::size_t>(wavenumbers);
  std::size_t points = 1;
  while (static_cast<double>(points) < needed) points <<= 1;
  plan.spatial_points = points;
  return plan;
}

// ---- FFT ------------------------------------------------------------------------------------------

struct Complex {
  double re;
  double im;
};

// In place z_n = sum_k a_k exp(+2 pi i k n / N), N a power of two (iterative radix-2).
void inverse_fft(std::vector<Complex>& a) {
  const std::size_t n = a.size();
  if (n < 2) return;
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i], a[j]);
  }
  // exp(+2 pi i k / N), k < N/2; the second quarter from the first by a quarter turn.
  std::vector<Complex> twiddle(n / 2);
  const std::size_t quarter = std::max<std::size_t>(n / 4, 1);
  for (std::size_t k = 0; k < quarter && k < n / 2; ++k) {
    const double angle = 2.0 * kPi * static_cast<double>(k) / static_cast<double>(n);
    twiddle[k] = {std::cos(angle), std::sin(angle)};
  }
  for (std::size_t k = quarter; k < n / 2; ++k) twiddle[k] = {-twiddle[k - quarter].im, twiddle[k - quarter].re};
  for (std::size_t length = 2; length <= n; length <<= 1) {
    const std::size_t half = length / 2;
    const std::size_t stride = n / length;
    for (std::size_t start = 0; start < n; start += length) {
      for (std::size_t k = 0; k < half; ++k) {
        const Complex w = twiddle[k * stride];
        Complex& x = a[start + k];
        Complex& y = a[start + k + half];
        const double tr = y.re * w.re - y.im * w.im;
        const double ti = y.re * w.im + y.im * w.re;
        y = {x.re - tr, x.im - ti};
        x = {x.re + tr, x.im + ti};
      }
    }
  }
}

double catmull_rom(double p0, double p1, double p2, double p3, double s) {
  return p1 + 0.5 * s * (p2 - p0 + s * (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3 + s * (3.0 * (p1 - p2) + p3 - p0)));
}

template <typename Enum>
bool in_range(Enum value, Enum last) {
  const auto v = static_cast<int>(value);
  return v >= 0 && v <= static_cast<int>(last);
}

std::string enum_text(int value) { return std::to_string(value); }

}  // namespace

// ---- MeanWindSchedule ---------------------------------------------------------------------------

double MeanWindSchedule::mean_speed(double time_s) const noexcept {
  if (levels.empty() || !finite(time_s)) return kNaN;
  const double half = 0.5 * ramp_duration_s;
  const auto next = std::upper_bound(levels.begin() + 1, levels.end(), time_s,
                                     [half](double t, const WindLevel& level) { return t < level.start_s - half; });
  const auto k = static_cast<std::size_t>(next - levels.begin()) - 1;
  if (k == 0) return levels.front().speed_m_s;
  const double into = time_s - (levels[k].start_s - half);
  if (into >= ramp_duration_s) return levels[k].speed_m_s;
  const double before = levels[k - 1].speed_m_s;
  return before + (levels[k].speed_m_s - before) * unit_ramp(ramp_shape, into / ramp_duration_s);
}

double MeanWindSchedule::distance_m(double time_s) const noexcept {
  if (levels.empty() || !finite(time_s)) return kNaN;
  // F(t) = V_0 t + sum_k (V_k - V_{k-1}) G(t - a_k), a_k the start of ramp k; distance = F(t) - F(0).
  const double half = 0.5 * ramp_duration_s;
  double distance = levels.front().speed_m_s * time_s;
  for (std::size_t k = 1; k < levels.size(); ++k) {
    const double jump = levels[k].speed_m_s - levels[k - 1].speed_m_s;
    const double ramp_start = levels[k].start_s - half;
    distance += jump * (ramp_integral(ramp_shape, ramp_duration_s, time_s - ramp_start) -
                        ramp_integral(ramp_shape, ramp_duration_s, -ramp_start));
  }
  return distance;
}

double MeanWindSchedule::minimum_speed_m_s() const noexcept {
  double slowest = std::numeric_limits<double>::infinity();
  for (const WindLevel& level : levels) slowest = std::min(slowest, level.speed_m_s);
  return levels.empty() ? kNaN : slowest;
}

double MeanWindSchedule::maximum_speed_m_s() const noexcept {
  double fastest = -std::numeric_limits<double>::infinity();
  for (const WindLevel& level : levels) fastest = std::max(fastest, level.speed_m_s);
  return levels.empty() ? kNaN : fastest;
}

void MeanWindSchedule::validate() const {
  if (levels.empty()) fail("schedule.levels is empty; at least one level {start_s, speed_m_s} is required");
  if (!in_range(ramp_shape, RampShape::kLinear)) {
    fail("schedule.ramp_shape = " + enum_text(static_cast<int>(ramp_shape)) + " is not one of cosine, linear");
  }
  if (!finite(ramp_duration_s) || ramp_duration_s < 0.0) {
    fail("schedule.ramp_duration_s = " + number(ramp_duration_s) + " s; must be finite and >= 0 (0: steps)");
  }
  for (std::size_t k = 0; k < levels.size(); ++k) {
    const std::string name = "schedule.levels[" + std::to_string(k) + "]";
    if (!finite(levels[k].speed_m_s) || levels[k].speed_m_s < 0.0) {
      fail(name + ".speed_m_s = " + number(levels[k].speed_m_s) + " m/s; must be finite and >= 0");
    }
    if (!finite(levels[k].start_s)) fail(name + ".start_s = " + number(levels[k].start_s) + " s; must be finite");
    if (k == 0) continue;
    const double gap = levels[k].start_s - levels[k - 1].start_s;
    if (ramp_duration_s > 0.0 ? gap < ramp_duration_s : gap <= 0.0) {
      fail(name + ".start_s = " + number(levels[k].start_s) + " s follows schedule.levels[" + std::to_string(k - 1) +
           "].start_s = " + number(levels[k - 1].start_s) + " s by " + number(gap) +
           " s; level starts must increase by at least schedule.ramp_duration_s = " + number(ramp_duration_s) +
           " s (strictly for steps)");
    }
  }
}

MeanWindSchedule MeanWindSchedule::constant(double speed_m_s) {
  MeanWindSchedule schedule;
  schedule.levels = {{0.0, speed_m_s}};
  schedule.ramp_duration_s = 0.0;
  return schedule;
}

MeanWindSchedule MeanWindSchedule::change(double speed_before_m_s, double speed_after_m_s, double change_s,
                                          double ramp_duration_s, RampShape shape) {
  MeanWindSchedule schedule;
  schedule.levels = {{std::min(0.0, change_s - std::max(ramp_duration_s, 1.0)), speed_before_m_s},
                     {change_s, speed_after_m_s}};
  schedule.ramp_duration_s = ramp_duration_s;
  schedule.ramp_shape = shape;
  return schedule;
}

MeanWindSchedule MeanWindSchedule::model_scenario() {
  MeanWindSchedule schedule;
  schedule.levels = {{0.0, 8.0}, {3000.0, 10.0}, {6000.0, 12.0}};
  schedule.ramp_duration_s = 60.0;
  schedule.ramp_shape = RampShape::kCosine;
  return schedule;
}

// ---- WindShear ----------------------------------------------------------------------------------

double WindShear::factor(double altitude_m) const noexcept {
  switch (profile) {
    case ShearProfile::kNone:
      return 1.0;
    case ShearProfile::kPowerLaw:
      return std::pow(std::max(altitude_m, minimum_height_m) / reference_height_m, power_law_exponent);
    case ShearProfile::kLogLaw:
      return std::log(std::max(altitude_m, minimum_height_m) / roughness_length_m) /
             std::log(reference_height_m / roughness_length_m);
  }
  return 1.0;
}

void WindShear::validate() const {
  if (!in_range(profile, ShearProfile::kLogLaw)) {
    fail("shear.profile = " + enum_text(static_cast<int>(profile)) + " is not one of none, power_law, log_law");
  }
  if (profile == ShearProfile::kNone) return;
  if (!finite(reference_height_m) || reference_height_m <= 0.0) {
    fail("shear.reference_height_m = " + number(reference_height_m) + " m; must be finite and > 0");
  }
  if (!finite(minimum_height_m) || minimum_height_m <= 0.0) {
    fail("shear.minimum_height_m = " + number(minimum_height_m) + " m; must be finite and > 0");
  }
  if (profile == ShearProfile::kPowerLaw) {
    if (!finite(power_law_exponent) || power_law_exponent < 0.0 || power_law_exponent > 1.0) {
      fail("shear.power_law_exponent = " + number(power_law_exponent) + "; allowed [0, 1] (IEC NTM 0.2)");
    }
    return;
  }
  if (!finite(roughness_length_m) || roughness_length_m <= 0.0) {
    fail("shear.roughness_length_m = " + number(roughness_length_m) + " m; must be finite and > 0");
  }
  if (reference_height_m <= roughness_length_m) {
    fail("shear.reference_height_m = " + number(reference_height_m) + " m must be above shear.roughness_length_m = " +
         number(roughness_length_m) + " m for the log law");
  }
  if (minimum_height_m <= roughness_length_m) {
    fail("shear.minimum_height_m = " + number(minimum_height_m) + " m must be above shear.roughness_length_m = " +
         number(roughness_length_m) + " m for the log law");
  }
}

// ---- Turbulence -----------------------------------------------------------------------------------

void TurbulenceSpecification::validate() const {
  if (!in_range(model, TurbulenceModel::kDryden)) {
    fail("turbulence.model = " + enum_text(static_cast<int>(model)) +
         " is not one of none, iec_kaimal, iec_von_karman, dryden");
  }
  if (model == TurbulenceModel::kNone) return;
  if (!finite(height_m) || height_m <= 0.0) fail("turbulence.height_m = " + number(height_m) + " m; must be finite and > 0");
  if (model == TurbulenceModel::kIecKaimal || model == TurbulenceModel::kIecVonKarman) {
    if (!in_range(iec_class, IecTurbulenceClass::kSpecifiedIntensity)) {
      fail("turbulence.iec_class = " + enum_text(static_cast<int>(iec_class)) +
           " is not one of A, B, C, specified_intensity");
    }
    if (iec_class == IecTurbulenceClass::kSpecifiedIntensity &&
        (!finite(turbulence_intensity) || turbulence_intensity <= 0.0 || turbulence_intensity > 1.0)) {
      fail("turbulence.turbulence_intensity = " + number(turbulence_intensity) + "; allowed (0, 1]");
    }
    if (!finite(iec_scale_parameter_m) || iec_scale_parameter_m < 0.0) {
      fail("turbulence.iec_scale_parameter_m = " + number(iec_scale_parameter_m) +
           " m; must be finite and >= 0 (0: the IEC Ed. 3 rule)");
    }
  } else {
    if (height_m < kDrydenMinimumHeightM) {
      fail("turbulence.height_m = " + number(height_m) + " m is below " + number(kDrydenMinimumHeightM) +
           " m (2000 ft): the Dryden model here is MIL-F-8785C medium/high altitude only");
    }
    if (!finite(dryden_sigma_m_s) || dryden_sigma_m_s < 0.0) {
      fail("turbulence.dryden_sigma_m_s = " + number(dryden_sigma_m_s) + " m/s; must be finite and >= 0 (0: the table)");
    }
    if (dryden_sigma_m_s == 0.0 && (dryden_severity_index < 1 || dryden_severity_index > 7)) {
      fail("turbulence.dryden_severity_index = " + std::to_string(dryden_severity_index) +
           "; allowed 1..7 (3 light, 4 moderate, 6 severe)");
    }
  }
  if (!in_range(amplitudes, SpectralAmplitudes::kRandomGaussian)) {
    fail("turbulence.amplitudes = " + enum_text(static_cast<int>(amplitudes)) + " is not one of deterministic, random_gaussian");
  }
  if (!in_range(interpolation, TimeInterpolation::kLinear)) {
    fail("turbulence.interpolation = " + enum_text(static_cast<int>(interpolation)) + " is not one of cubic, linear");
  }
  if (!finite(grid_time_step_s) || grid_time_step_s <= 0.0 || grid_time_step_s > 1.0) {
    fail("turbulence.grid_time_step_s = " + number(grid_time_step_s) + " s; allowed (0, 1]");
  }
  if (!finite(record_duration_s) || record_duration_s <= 0.0) {
    fail("turbulence.record_duration_s = " + number(record_duration_s) + " s; must be finite and > 0");
  }
  if (!(static_cast<double>(time_steps_for(*this)) <= static_cast<double>(kMaxTimePoints))) {
    fail("turbulence.record_duration_s = " + number(record_duration_s) + " s at grid_time_step_s = " +
         number(grid_time_step_s) + " s needs more than " + number(static_cast<double>(kMaxTimePoints)) +
         " grid points");
  }
  if (!finite(cutoff_frequency_hz) || cutoff_frequency_hz <= 0.0 ||
      cutoff_frequency_hz > 0.25 / grid_time_step_s * (1.0 + 1e-12)) {
    fail("turbulence.cutoff_frequency_hz = " + number(cutoff_frequency_hz) + " Hz; allowed (0, 1 / (4 grid_time_step_s)] = (0, " +
         number(0.25 / grid_time_step_s) + "] Hz");
  }
}

TurbulenceParameters turbulence_parameters(const TurbulenceSpecification& turbulence, double mean_speed_m_s) noexcept {
  TurbulenceParameters parameters;
  if (turbulence.model == TurbulenceModel::kNone) return parameters;
  const SigmaLaw law = sigma_law(turbulence);
  parameters.sigma_u_m_s = law.per_speed_u * mean_speed_m_s + law.offset_u;
  parameters.sigma_w_m_s = law.per_speed_w * mean_speed_m_s + law.offset_w;
  std::tie(parameters.length_u_m, parameters.length_w_m) = length_scales(turbulence);
  return parameters;
}

double turbulence_spectrum(const TurbulenceSpecification& turbulence, TurbulenceComponent component,
                           double mean_speed_m_s, double frequency_hz) noexcept {
  if (turbulence.model == TurbulenceModel::kNone) return 0.0;
  const TurbulenceParameters p = turbulence_parameters(turbulence, mean_speed_m_s);
  const bool vertical = component == TurbulenceComponent::kVertical;
  const double sigma = vertical ? p.sigma_w_m_s : p.sigma_u_m_s;
  const double length = vertical ? p.length_w_m : p.length_u_m;
  return sigma * sigma *
         unit_spatial_spectrum(turbulence.model, component, length, frequency_hz / mean_speed_m_s) / mean_speed_m_s;
}

double dryden_table_sigma_m_s(int severity_index, double altitude_m) {
  if (severity_index < 1 || severity_index > 7) {
    fail("dryden severity_index = " + std::to_string(severity_index) + "; allowed 1..7");
  }
  return dryden_table_sigma_unchecked(severity_index, altitude_m);
}

// ---- WindSpecification ----------------------------------------------------------------------------

void WindSpecification::validate() const {
  schedule.validate();
  shear.validate();
  turbulence.validate();
  if (!turbulence_active(turbulence)) return;
  for (std::size_t k = 0; k < schedule.levels.size(); ++k) {
    if (!(schedule.levels[k].speed_m_s > 0.0)) {
      fail("schedule.levels[" + std::to_string(k) + "].speed_m_s = " + number(schedule.levels[k].speed_m_s) +
           " m/s; with turbulence every level must be > 0 (the turbulence is advected by the mean wind)");
    }
  }
  plan_grids(*this);
}

WindSpecification constant_wind_specification(double speed_m_s) {
  WindSpecification specification;
  specification.schedule = MeanWindSchedule::constant(speed_m_s);
  specification.turbulence.model = TurbulenceModel::kNone;
  return specification;
}

WindSpecification step_wind_specification(double speed_before_m_s, double speed_after_m_s, double change_s) {
  WindSpecification specification;
  specification.schedule = MeanWindSchedule::change(speed_before_m_s, speed_after_m_s, change_s, 0.0);
  specification.turbulence.model = TurbulenceModel::kNone;
  return specification;
}

// ---- TurbulentWind --------------------------------------------------------------------------------

TurbulentWind::TurbulentWind(const WindSpecification& specification) : specification_(specification) {
  specification_.validate();
  const TurbulenceSpecification& turbulence = specification_.turbulence;
  if (!turbulence_active(turbulence)) return;

  // 1. Grids.
  const GridPlan plan = plan_grids(specification_);
  grid_time_step_s_ = turbulence.grid_time_step_s;
  inverse_time_step_ = 1.0 / grid_time_step_s_;
  record_duration_s_ = plan.record_duration_s;
  spatial_period_m_ = plan.spatial_period_m;
  wavenumber_count_ = plan.wavenumbers;
  spatial_grid_size_ = plan.spatial_points;
  grid_point_count_ = plan.time_steps;

  // 2. Spectral coefficients of u~ and w~, packed as C_k = U_k + i W_k (both Hermitian).
  const SigmaLaw law = sigma_law(turbulence);
  const auto [length_u, length_w] = length_scales(turbulence);
  if (turbulence.longitudinal) {
    sigma_u_per_speed_ = law.per_speed_u;
    sigma_u_offset_m_s_ = law.offset_u;
  }
  if (turbulence.vertical) {
    sigma_w_per_speed_ = law.per_speed_w;
    sigma_w_offset_m_s_ = law.offset_w;
  }
  const std::size_t n_space = spatial_grid_size_;
  std::vector<Complex> field(n_space, Complex{0.0, 0.0});
  const double dkappa = 1.0 / spatial_period_m_;
  const bool gaussian = turbulence.amplitudes == SpectralAmplitudes::kRandomGaussian;
  PortableRandom random(turbulence.seed);
  double fraction_u = 0.0;
  double fraction_w = 0.0;
  for (std::size_t j = 1; j <= wavenumber_count_; ++j) {
    const double kappa = static_cast<double>(j) * dkappa;
    std::array<Complex, 2> half_amplitude{};  // (A/2) e^{i phi} for u, w
    for (int c = 0; c < 2; ++c) {
      const double phase_draw = random.uniform();
      const double amplitude_draw = random.uniform();
      const bool enabled = c == 0 ? turbulence.longitudinal : turbulence.vertical;
      if (!enabled) continue;
      const auto component = c == 0 ? TurbulenceComponent::kLongitudinal : TurbulenceComponent::kVertical;
      const double variance = unit_spatial_spectrum(turbulence.model, component, c == 0 ? length_u : length_w, kappa) * dkappa;
      (c == 0 ? fraction_u : fraction_w) += variance;
      // Rayleigh factor with E[rho^2] = 1: rho = sqrt(-ln(1 - U)).
      const double rho = gaussian ? std::sqrt(-std::log1p(-amplitude_draw)) : 1.0;
      const double half = 0.5 * std::sqrt(2.0 * variance) * rho;
      const double phase = 2.0 * kPi * phase_draw;
      half_amplitude[static_cast<std::size_t>(c)] = {half * std::cos(phase), half * std::sin(phase)};
    }
    const Complex& u = half_amplitude[0];
    const Complex& w = half_amplitude[1];
    field[j] = {u.re - w.im, u.im + w.re};               // U + i W
    field[n_space - j] = {u.re + w.im, -u.im + w.re};    // conj(U) + i conj(W)
  }
  in_band_fraction_u_ = fraction_u;
  in_band_fraction_w_ = fraction_w;

  // 3. u~(x_m) = Re z_m, w~(x_m) = Im z_m at x_m = m X / N.
  inverse_fft(field);

  // 4. The time series at t_i = i dt, i = -1 .. n + 1: sigma(V(t_i)) times the spatial field at
  //    x(t_i), by Catmull-Rom on the (periodic) spatial grid.
  const std::size_t mask = n_space - 1;
  const double points_per_metre = static_cast<double>(n_space) / spatial_period_m_;
  const MeanWindSchedule& schedule = specification_.schedule;
  series_.resize(grid_point_count_ + 3);
  for (std::size_t index = 0; index < series_.size(); ++index) {
    const double time_s = (static_cast<double>(index) - 1.0) * grid_time_step_s_;
    const double speed = schedule.mean_speed(time_s);
    const double position = schedule.distance_m(time_s) * points_per_metre;
    const double cell = std::floor(position);
    const double s = position - cell;
    const auto m = static_cast<std::size_t>(static_cast<std::int64_t>(cell));
    const Complex& p0 = field[(m - 1) & mask];
    const Complex& p1 = field[m & mask];
    const Complex& p2 = field[(m + 1) & mask];
    const Complex& p3 = field[(m + 2) & mask];
    const double u_unit = catmull_rom(p0.re, p1.re, p2.re, p3.re, s);
    const double w_unit = catmull_rom(p0.im, p1.im, p2.im, p3.im, s);
    series_[index] = {(sigma_u_per_speed_ * speed + sigma_u_offset_m_s_) * u_unit,
                      (sigma_w_per_speed_ * speed + sigma_w_offset_m_s_) * w_unit};
  }
}

TurbulentWind::Sample TurbulentWind::turbulence_sample(double time_s) const noexcept {
  if (grid_point_count_ == 0) return {0.0, 0.0};
  const double wrapped = time_s - record_duration_s_ * std::floor(time_s / record_duration_s_);
  const double position = std::max(wrapped * inverse_time_step_, 0.0);
  auto i = static_cast<std::size_t>(position);
  if (i >= grid_point_count_) i = grid_point_count_ - 1;
  const double s = position - static_cast<double>(i);
  const Sample* q = series_.data() + i;  // q[1] is t_i
  if (specification_.turbulence.interpolation == TimeInterpolation::kLinear) {
    return {q[1].u + s * (q[2].u - q[1].u), q[1].w + s * (q[2].w - q[1].w)};
  }
  return {catmull_rom(q[0].u, q[1].u, q[2].u, q[3].u, s), catmull_rom(q[0].w, q[1].w, q[2].w, q[3].w, s)};
}

Vector3 TurbulentWind::velocity_m_s(double time_s, double altitude_m) const noexcept {
  if (!finite(time_s)) return Vector3::Constant(kNaN);
  const Sample turbulence = turbulence_sample(time_s);
  const double mean = specification_.schedule.mean_speed(time_s) * specification_.shear.factor(altitude_m);
  return {mean + turbulence.u, 0.0, turbulence.w};
}

double TurbulentWind::mean_speed_m_s(double time_s) const noexcept { return specification_.schedule.mean_speed(time_s); }

double TurbulentWind::turbulence_m_s(TurbulenceComponent component, double time_s) const noexcept {
  if (!finite(time_s)) return kNaN;
  const Sample sample = turbulence_sample(time_s);
  return component == TurbulenceComponent::kVertical ? sample.w : sample.u;
}

double TurbulentWind::target_sigma_m_s(TurbulenceComponent component, double time_s) const noexcept {
  const double speed = specification_.schedule.mean_speed(time_s);
  if (component == TurbulenceComponent::kVertical) return sigma_w_per_speed_ * speed + sigma_w_offset_m_s_;
  return sigma_u_per_speed_ * speed + sigma_u_offset_m_s_;
}

double TurbulentWind::in_band_variance_fraction(TurbulenceComponent component) const noexcept {
  return component == TurbulenceComponent::kVertical ? in_band_fraction_w_ : in_band_fraction_u_;
}

std::unique_ptr<WindField> make_wind_field(const WindSpecification& specification) {
  return std::make_unique<TurbulentWind>(specification);
}

// ---- PortableRandom ---------------------------------------------------------------------------------

double PortableRandom::gaussian() {
  const double u1 = uniform();
  const double u2 = uniform();
  return std::sqrt(-2.0 * std::log1p(-u1)) * std::cos(2.0 * kPi * u2);
}

}  // namespace autogyro::core
