// Scheduled, sheared and turbulent wind (model.md 2.8; formulas of wind-and-tether.md Appendix A).
//
// The air velocity at time t and altitude z is
//
//   v(t, z) = ( V(t) * shear(z) + u'(t),  0,  w'(t) )     [m/s, inertial frame, X downwind, Z up]
//
// with V(t) the mean-speed schedule at the reference height, shear(z) a multiplicative profile
// (none, power law or log law) and u', w' the longitudinal and vertical turbulence at one point,
// uniform over the vehicle (model.md 2.8: both rotors see the same air; the IEC coherence of A.5
// across the 8 m hub separation is not modelled). There is no lateral component. Shear scales the
// mean only; the turbulence does not depend on z.
//
// Turbulence: frozen turbulence advected by the scheduled mean wind (Taylor's hypothesis).
// ---------------------------------------------------------------------------------------------
// The vehicle hovers, so the turbulence it meets is a spatial field blown past it at the MEAN wind
// speed. At construction a unit-variance spatial process per component, u~(x) and w~(x), is
// synthesized over the distance the mean wind travels during the record,
//   X = integral_0^T V(t) dt,
// by the sum of cosines of A.6 written in wavenumber kappa [cycles/m] instead of frequency:
//   u~(x) = sum_j a_j sqrt(2 S~(kappa_j) dkappa) cos(2 pi kappa_j x + phi_j),  kappa_j = j / X,
// where S~ is the model's spectrum with sigma = 1 expressed per unit wavenumber: the IEC and MIL
// spectra all have the form S(f; V) = sigma^2 S~(f / V) / V with a length scale that does not
// depend on V. The time series is then
//   u'(t) = sigma_u(V(t)) * u~(x(t)),   x(t) = integral_0^t V(s) ds,
// and the same for w'. Why this and not one process at a reference speed scaled by sigma(V(t)):
// at a constant level V the result is exactly the A.6 series with f_j = j / T and the target
// spectrum S(f; V) of that level (both sigma and the time scale L / V are right at every level,
// 8, 10 and 12 m/s alike), the fraction of sigma^2 that the band holds is the same at every
// level, and the series stays continuous through the ramps. A single process at a reference speed
// V_ref would carry the time scale L / V_ref at every level.
//
// Band. Wavenumbers run from 1 / X to kappa_max = f_max / V_min, V_min the smallest level speed
// of the schedule, so at a level of speed V the band in time is [V / X, f_max V / V_min]: it starts
// near 1 / T and reaches at least f_max at every level (at 12 m/s with an 8 m/s level, 1.5 f_max).
// The variance below 1 / X and above kappa_max is missing; in_band_variance_fraction() reports the
// in-band share of sigma^2 (the same at every level). No rescaling to the target sigma is done
// (TurbSim's ScaleIEC = 0).
//
// Amplitudes. kDeterministic (default, A.6 and TurbSim): a_j = 1, phases phi_j = 2 pi U_j. The
// variance over one full record at a constant level is then exactly sigma^2 sum_j S~ dkappa for
// every seed. kRandomGaussian: a_j Rayleigh with E[a_j^2] = 1, i.e. Gaussian Fourier coefficients:
// the process is exactly Gaussian, and record statistics scatter between seeds as for real wind.
// Both use the same phases for the same seed.
//
// Periodicity and grid. u~ is periodic over X and x(T) = X, so the record closes on itself; the
// turbulence is evaluated as periodic over T for every t: u'(t) = u'(t mod T). The series is
// precomputed at construction on a uniform time grid t_i = i dt, i = -1 .. n + 1 with n dt = T
// (the record duration rounded up to a whole number of steps), from u~ tabulated by one inverse
// FFT (own radix-2, both components in one complex transform) on a spatial grid of spacing
// <= V_min dt and Catmull-Rom interpolation onto x(t_i). At evaluation the turbulence is
// interpolated in time (Catmull-Rom cubic by default: C1, exact at the nodes; or linear). The mean
// part always follows the schedule at the true t. Make the record at least as long as the run:
// after a wrap the turbulence is the one synthesized for the start of the record (its sigma and
// time scale belong to the mean speed there), and where the speed at T differs from the speed at 0
// (8 -> 12 m/s in the scenario) sigma steps at the seam.
//
// Random numbers. PortableRandom below: std::mt19937_64 (its output sequence is fixed by the C++
// standard) seeded with the 64-bit seed, turned into uniforms by our own mapping, not by <random>
// distributions (whose algorithms differ between standard libraries). For every wavenumber j in
// increasing order and for u then w, two uniforms are drawn: the phase and the Rayleigh amplitude
// (drawn even when unused). Hence the realisation of u does not depend on whether w is enabled (to
// rounding, ~1e-16 relative: both share one complex FFT), the phases not on the amplitude mode,
// and lowering the cutoff keeps the low wavenumbers' draws. The draws are
// bit-identical on every platform; the series goes through std::cos, std::pow, std::log and an FFT,
// so across different math libraries it may differ in the last bits. With one build, a
// specification and a seed always give bit-identical values.
//
// Thread safety: MeanWindSchedule, WindShear, TurbulenceSpecification and WindSpecification are
// plain values. TurbulentWind is immutable after construction; velocity_m_s() and every other
// member are const, never allocate and may be called from any number of threads. PortableRandom
// is a mutable generator: one per thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <random>
#include <stdexcept>
#include <vector>

#include "core/wind.h"

namespace autogyro::core {

// Thrown by the validate() functions and the TurbulentWind constructor; what() names the field,
// the value and what is allowed.
class WindSpecificationError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// ---- Mean-speed schedule -----------------------------------------------------------------------

enum class RampShape {
  kCosine,  // V = V_a + (V_b - V_a) (1 - cos(pi s)) / 2, s = 0..1 across the ramp (zero slope at ends)
  kLinear,  // V = V_a + (V_b - V_a) s
};

struct WindLevel {
  double start_s = 0.0;     // time of the change to this level (the middle of its ramp)
  double speed_m_s = 0.0;   // mean horizontal speed at the reference height, >= 0
};

// A piecewise-constant mean speed with ramps between consecutive levels.
//
// Ramps are CENTERED on the level change: the change to level k (k >= 1) runs from
// start_k - ramp/2 to start_k + ramp/2, so at start_k the speed is halfway, and a ramped schedule
// moves the same air distance as the step schedule with the same levels (both shapes are
// symmetric). ramp_duration_s = 0 gives steps (the new level holds from start_k on). The first
// level also holds before its start; the last holds for ever. Consecutive starts must be at least
// ramp_duration_s apart (strictly increasing for steps), so ramps never overlap.
//
// model.md 2.8: {{0, 8}, {3000, 10}, {6000, 12}}, 60 s cosine ramps: 8 m/s up to 2970 s, a ramp
// to 10 m/s over 2970-3030 s, 10 m/s until 5970 s, a ramp to 12 m/s over 5970-6030 s, then 12 m/s.
struct MeanWindSchedule {
  std::vector<WindLevel> levels;
  double ramp_duration_s = 60.0;
  RampShape ramp_shape = RampShape::kCosine;

  // Mean speed at time t [m/s]. Pure; O(log levels); no allocation. Meaningful only for a valid
  // schedule; an empty one gives NaN, as does a non-finite t.
  double mean_speed(double time_s) const noexcept;
  // The distance the mean wind travels from 0 to t, integral_0^t mean_speed [m] (negative for
  // t < 0), in closed form. O(levels).
  double distance_m(double time_s) const noexcept;
  // The smallest and largest level speeds.
  double minimum_speed_m_s() const noexcept;
  double maximum_speed_m_s() const noexcept;

  // @throws WindSpecificationError for no level, a non-finite or negative speed or start, a
  // negative or non-finite ramp duration, an unknown ramp shape, or starts closer than the ramp.
  void validate() const;

  static MeanWindSchedule constant(double speed_m_s);
  // A single change from speed_before to speed_after at change_s (the middle of the ramp), over
  // ramp_duration_s (0: a step). The first level is given the start min(0, change_s - max(ramp, 1 s)).
  static MeanWindSchedule change(double speed_before_m_s, double speed_after_m_s, double change_s,
                                 double ramp_duration_s = 0.0, RampShape shape = RampShape::kCosine);
  // model.md 2.8: 8 / 10 / 12 m/s at 0 / 3000 / 6000 s with 60 s cosine ramps.
  static MeanWindSchedule model_scenario();
};

// ---- Shear --------------------------------------------------------------------------------------

enum class ShearProfile {
  kNone,      // factor 1 at every height (model.md 2.8: the seed has no shear)
  kPowerLaw,  // (z / z_ref)^alpha                     (A.7)
  kLogLaw,    // ln(z / z0) / ln(z_ref / z0)          (A.7)
};

// Multiplicative profile of the mean speed with height. Heights below minimum_height_m (including
// z <= z0 and z <= 0, e.g. the tether anchor) are clamped to it, so the factor is finite and >= 0.
struct WindShear {
  ShearProfile profile = ShearProfile::kNone;
  double power_law_exponent = 0.2;     // alpha; IEC NTM 0.2 (EWM 0.11); allowed [0, 1]
  double roughness_length_m = 0.03;    // z0 of the log law (TurbSim IEC default), > 0
  double reference_height_m = 1000.0;  // z_ref: the height the schedule's speeds refer to
  double minimum_height_m = 1.0;       // clamp; > 0, and > z0 for the log law

  // shear(z) [-]; 1 at z_ref. Pure; no allocation.
  double factor(double altitude_m) const noexcept;

  // @throws WindSpecificationError naming the field (prefixed "shear.").
  void validate() const;
};

// ---- Turbulence ---------------------------------------------------------------------------------

enum class TurbulenceModel {
  kNone,
  // IEC 61400-1 Ed. 3 Kaimal, normal turbulence model (A.1-A.3): sigma_1 from the class or the
  // intensity, sigma_3 = 0.5 sigma_1; L_1 = 8.1 Lambda_1, L_3 = 0.66 Lambda_1;
  // S_k(f) = 4 sigma_k^2 (L_k / V) / (1 + 6 f L_k / V)^(5/3).
  kIecKaimal,
  // IEC 61400-1 Ed. 2 von Karman (A.4): sigma_3 = sigma_1 (from the class or the intensity, as for
  // Kaimal), isotropic L = 3.5 Lambda_1, x = f L / V;
  // S_1 = 4 sigma^2 (L / V) / (1 + 71 x^2)^(5/6), S_3 = 2 sigma^2 (L / V) (1 + 189 x^2) / (1 + 71 x^2)^(11/6).
  // With the rounded constants 71 and 189 these integrate to 0.9984 and 0.9970 sigma^2 (kept as
  // the standard and TurbSim write them).
  kIecVonKarman,
  // Dryden, MIL-F-8785C medium/high altitude (A.9; the height must be >= 2000 ft = 609.6 m):
  // L_u = L_w = 1750 ft = 533.4 m; sigma_u = sigma_w from the exceedance table at the height, or
  // given; spectra Phi(Omega) converted with S(f) = (2 pi / V) Phi(2 pi f / V):
  // S_u = sigma^2 (4 L / V) / (1 + (2 pi f L / V)^2),
  // S_w = sigma^2 (2 L / V) (1 + 3 (2 pi f L / V)^2) / (1 + (2 pi f L / V)^2)^2.
  // sigma does not depend on the mean speed; the low-altitude model is not implemented.
  kDryden,
};

// IEC turbulence category (A.1): I_ref = 0.16 / 0.14 / 0.12, sigma_1 = I_ref (0.75 V + 5.6);
// or kSpecifiedIntensity: sigma_1 = turbulence_intensity * V. V is the scheduled mean at time t.
enum class IecTurbulenceClass { kA, kB, kC, kSpecifiedIntensity };

enum class SpectralAmplitudes { kDeterministic, kRandomGaussian };  // see the file comment
enum class TimeInterpolation { kCubic, kLinear };

enum class TurbulenceComponent { kLongitudinal, kVertical };

// Rows of the MIL-F-8785C high-altitude exceedance table (A.9): index 1..7.
constexpr int kDrydenLight = 3;     // probability of exceedance 1e-2
constexpr int kDrydenModerate = 4;  // 1e-3
constexpr int kDrydenSevere = 6;    // 1e-5
constexpr double kDrydenMinimumHeightM = 609.6;  // 2000 ft
constexpr double kDrydenLengthScaleM = 533.4;    // 1750 ft

struct TurbulenceSpecification {
  TurbulenceModel model = TurbulenceModel::kIecKaimal;
  // IEC models.
  IecTurbulenceClass iec_class = IecTurbulenceClass::kB;
  double turbulence_intensity = 0.14;  // used with kSpecifiedIntensity; (0, 1]
  double iec_scale_parameter_m = 0.0;  // Lambda_1; 0: the Ed. 3 rule 0.7 z (z < 60 m) else 42 m
  // Dryden.
  int dryden_severity_index = kDrydenLight;  // table row 1..7, used when dryden_sigma_m_s == 0
  double dryden_sigma_m_s = 0.0;             // > 0: sigma_u = sigma_w given, the table unused
  // Height the turbulence parameters refer to (IEC hub height for Lambda_1, Dryden table
  // altitude) [m], > 0. The turbulence itself is the same at every altitude.
  double height_m = 1000.0;
  bool longitudinal = true;  // u' along X
  bool vertical = false;     // w' along Z (model.md 2.8 has longitudinal turbulence only)
  std::uint64_t seed = 1;
  SpectralAmplitudes amplitudes = SpectralAmplitudes::kDeterministic;
  // Synthesis.
  double record_duration_s = 9000.0;  // T: set it to the run duration; rounded up to whole steps
  double cutoff_frequency_hz = 2.0;   // f_max at the slowest level; (0, 1 / (4 grid_time_step_s)]
  double grid_time_step_s = 0.05;     // dt of the precomputed series; (0, 1] s
  TimeInterpolation interpolation = TimeInterpolation::kCubic;

  // Checks the turbulence fields alone (prefixed "turbulence."); the checks that need the
  // schedule are in WindSpecification::validate().
  // @throws WindSpecificationError.
  void validate() const;
};

// The turbulence parameters at one mean speed.
struct TurbulenceParameters {
  double sigma_u_m_s = 0.0;  // longitudinal standard deviation
  double sigma_w_m_s = 0.0;  // vertical standard deviation
  double length_u_m = 0.0;   // L_1 (Kaimal), L (von Karman), L_u (Dryden)
  double length_w_m = 0.0;   // L_3, L, L_w
};

// sigma and length scales of a (valid) specification at mean speed V; zeros for kNone. Does not
// check the specification.
TurbulenceParameters turbulence_parameters(const TurbulenceSpecification& turbulence, double mean_speed_m_s) noexcept;

// The target one-sided spectrum S(f) [(m/s)^2 / Hz] of a component at mean speed V, sigma included
// (integral over f in (0, inf) = sigma^2; 0.998 sigma^2 for von Karman, see above). 0 for kNone.
double turbulence_spectrum(const TurbulenceSpecification& turbulence, TurbulenceComponent component,
                           double mean_speed_m_s, double frequency_hz) noexcept;

// MIL-F-8785C high-altitude sigma_u = sigma_w [m/s] for a table row 1..7 at an altitude [m],
// interpolated linearly between the table's altitudes (500 ... 80000 ft), constant beyond its ends.
// @throws WindSpecificationError for a row outside 1..7.
double dryden_table_sigma_m_s(int severity_index, double altitude_m);

// ---- The whole specification and the field ------------------------------------------------------

// Defaults: the model.md 2.8 scenario (8 / 10 / 12 m/s, 60 s cosine ramps, no shear, IEC Kaimal
// class B longitudinal turbulence over a 9000 s record, 2 Hz, dt = 0.05 s, seed 1).
struct WindSpecification {
  MeanWindSchedule schedule = MeanWindSchedule::model_scenario();
  WindShear shear;
  TurbulenceSpecification turbulence;

  // Every field and the cross-conditions: with turbulence, every level speed must be > 0 (the
  // turbulence is advected by the mean), at least one wavenumber must lie in the band, and the
  // spatial and time grids must stay under 2^22 and 2^23 points.
  // @throws WindSpecificationError naming the first offending field, its value and what is allowed.
  void validate() const;
};

// Convenience specifications.
WindSpecification constant_wind_specification(double speed_m_s);  // no turbulence, no shear
WindSpecification step_wind_specification(double speed_before_m_s, double speed_after_m_s, double change_s);

// The wind field of a specification. The constructor validates, draws the random numbers and
// precomputes the series (about 10-20 ms for the default 9000 s record); nothing is random or
// allocated afterwards.
class TurbulentWind final : public WindField {
 public:
  // @throws WindSpecificationError as WindSpecification::validate().
  explicit TurbulentWind(const WindSpecification& specification);

  // (V(t) shear(z) + u'(t), 0, w'(t)); NaN in every component for a non-finite t.
  Vector3 velocity_m_s(double time_s, double altitude_m) const noexcept override;
  // V(t): the schedule at the reference height, without turbulence and shear.
  double mean_speed_m_s(double time_s) const noexcept override;
  // The specification's shear (null for ShearProfile::kNone).
  const WindShear* mean_wind_shear() const noexcept override {
    return specification_.shear.profile == ShearProfile::kNone ? nullptr : &specification_.shear;
  }

  // The turbulence alone: u'(t) or w'(t) [m/s] (0 for a disabled component or no turbulence).
  double turbulence_m_s(TurbulenceComponent component, double time_s) const noexcept;
  // sigma of a component at time t, at the scheduled mean speed V(t) [m/s] (the target, before band
  // limitation).
  double target_sigma_m_s(TurbulenceComponent component, double time_s) const noexcept;

  const WindSpecification& specification() const noexcept { return specification_; }
  bool has_turbulence() const noexcept { return grid_point_count_ > 0; }
  // The record T [s]: the requested duration rounded up to whole grid steps; the period. The
  // grid and band accessors below are 0 without turbulence.
  double record_duration_s() const noexcept { return record_duration_s_; }
  double grid_time_step_s() const noexcept { return grid_time_step_s_; }
  // X = distance the mean wind travels over the record [m].
  double spatial_period_m() const noexcept { return spatial_period_m_; }
  // Wavenumbers kappa_j = j / X for j = 1 .. wavenumber_count() [cycles/m].
  std::size_t wavenumber_count() const noexcept { return wavenumber_count_; }
  std::size_t spatial_grid_size() const noexcept { return spatial_grid_size_; }
  // sum_j S~(kappa_j) dkappa: the share of sigma^2 the synthesized band holds (expected value
  // for kRandomGaussian); 0 for a disabled component.
  double in_band_variance_fraction(TurbulenceComponent component) const noexcept;

 private:
  struct Sample {
    double u;
    double w;
  };
  Sample turbulence_sample(double time_s) const noexcept;

  WindSpecification specification_;
  double record_duration_s_ = 0.0;
  double grid_time_step_s_ = 0.0;
  double inverse_time_step_ = 0.0;
  double spatial_period_m_ = 0.0;
  std::size_t wavenumber_count_ = 0;
  std::size_t spatial_grid_size_ = 0;
  std::size_t grid_point_count_ = 0;  // n (0 without turbulence)
  double in_band_fraction_u_ = 0.0;
  double in_band_fraction_w_ = 0.0;
  // sigma_k(V) = per_speed_k V + offset_k (IEC: I_ref (0.75 V + 5.6) or TI V; Dryden: constant).
  double sigma_u_per_speed_ = 0.0;
  double sigma_u_offset_m_s_ = 0.0;
  double sigma_w_per_speed_ = 0.0;
  double sigma_w_offset_m_s_ = 0.0;
  // (u', w') at t_i = i dt for i = -1 .. n + 1, stored at index i + 1.
  std::vector<Sample> series_;
};

// @throws WindSpecificationError as WindSpecification::validate().
std::unique_ptr<WindField> make_wind_field(const WindSpecification& specification);

// The documented portable generator: std::mt19937_64 seeded with the 64-bit seed;
// uniform() = (bits >> 11) * 2^-53 in [0, 1); gaussian() by Box-Muller from two uniforms
// (u1, u2): sqrt(-2 ln(1 - u1)) cos(2 pi u2). Not thread-safe: one per thread.
class PortableRandom {
 public:
  explicit PortableRandom(std::uint64_t seed) : engine_(seed) {}
  std::uint64_t next_bits() { return engine_(); }
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double gaussian();

 private:
  std::mt19937_64 engine_;
};

}  // namespace autogyro::core
