// The turbulent wind field (core/turbulent_wind.h): construction of the model.md 2.8 scenario
// (9000 s, 8 / 10 / 12 m/s, IEC Kaimal, 2 Hz, dt = 0.05 s; Arg 0: u only as in the scenario, Arg 1:
// u and w), and one velocity_m_s() call at times that move like an integrator's (a few ms apart,
// between grid nodes, across the whole record), with and without shear, and without turbulence.
#include <benchmark/benchmark.h>

#include <cstdint>

#include "core/turbulent_wind.h"

namespace {

using autogyro::core::ShearProfile;
using autogyro::core::TurbulenceModel;
using autogyro::core::TurbulentWind;
using autogyro::core::WindSpecification;

WindSpecification scenario(bool vertical, TurbulenceModel model = TurbulenceModel::kIecKaimal) {
  WindSpecification specification;
  specification.turbulence.model = model;
  specification.turbulence.vertical = vertical;
  return specification;
}

void BM_WindConstructScenario(benchmark::State& state) {
  WindSpecification specification = scenario(state.range(0) != 0);
  std::uint64_t seed = 1;
  for (auto _ : state) {
    specification.turbulence.seed = seed++;
    TurbulentWind wind(specification);
    benchmark::DoNotOptimize(wind);
  }
  const TurbulentWind wind(specification);
  state.counters["wavenumbers"] = static_cast<double>(wind.wavenumber_count());
  state.counters["fft_points"] = static_cast<double>(wind.spatial_grid_size());
}
BENCHMARK(BM_WindConstructScenario)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_WindConstructDryden(benchmark::State& state) {
  const WindSpecification specification = scenario(true, TurbulenceModel::kDryden);
  for (auto _ : state) {
    TurbulentWind wind(specification);
    benchmark::DoNotOptimize(wind);
  }
}
BENCHMARK(BM_WindConstructDryden)->Unit(benchmark::kMillisecond);

void evaluate(benchmark::State& state, const TurbulentWind& wind) {
  double t = 0.0;
  for (auto _ : state) {
    const autogyro::core::Vector3 v = wind.velocity_m_s(t, 950.0);
    benchmark::DoNotOptimize(v);
    t += 0.00731;
    if (t > 9000.0) t -= 9000.0;
  }
}

void BM_WindVelocity(benchmark::State& state) {
  const TurbulentWind wind(scenario(true));
  evaluate(state, wind);
}
BENCHMARK(BM_WindVelocity);

void BM_WindVelocityPowerLawShear(benchmark::State& state) {
  WindSpecification specification = scenario(true);
  specification.shear.profile = ShearProfile::kPowerLaw;
  const TurbulentWind wind(specification);
  evaluate(state, wind);
}
BENCHMARK(BM_WindVelocityPowerLawShear);

void BM_WindVelocityNoTurbulence(benchmark::State& state) {
  const TurbulentWind wind(scenario(false, TurbulenceModel::kNone));
  evaluate(state, wind);
}
BENCHMARK(BM_WindVelocityNoTurbulence);

}  // namespace
