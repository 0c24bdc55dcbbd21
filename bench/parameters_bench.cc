// Placeholder-free first benchmark: the cost of applying and validating a --set list, which every
// run of a batch pays once when its sampled parameters are applied.
#include <benchmark/benchmark.h>

#include "core/parameters.h"

namespace {

void BM_ApplyAssignments(benchmark::State& state) {
  const std::vector<std::string> assignments = {"chord_m=0.3048", "blade_pitch_deg=3", "tether_length_m=800",
                                                "tether_axial_stiffness_n=1e6"};
  for (auto _ : state) {
    autogyro::core::AutogyroParameters parameters;
    autogyro::core::apply_assignments(parameters, assignments);
    benchmark::DoNotOptimize(parameters);
  }
}
BENCHMARK(BM_ApplyAssignments);

}  // namespace
