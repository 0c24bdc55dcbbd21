// Seed derivation for Monte Carlo runs: every random part of run i of a job draws from a seed
// that is a pure function of (job seed, run index), never of the thread, rank or clock, so a
// batch gives the same results whatever the thread count or the order runs finish in.
//
// Thread safety: pure functions.
#pragma once

#include <cstdint>

namespace autogyro::batch {

// SplitMix64 finaliser (Steele, Lea, Flood 2014): a bijection on 64-bit words with full avalanche.
constexpr std::uint64_t mix64(std::uint64_t value) {
  value += 0x9E3779B97F4A7C15ULL;
  value = (value ^ (value >> 30)) * 0xBF58476D1CE4E5B9ULL;
  value = (value ^ (value >> 27)) * 0x94D049BB133111EBULL;
  return value ^ (value >> 31);
}

// The seed of run `run_index` of a job seeded with `job_seed`.
constexpr std::uint64_t derive_run_seed(std::uint64_t job_seed, std::uint64_t run_index) {
  return mix64(mix64(job_seed) ^ mix64(run_index + 0x632BE59BD9B4E019ULL));
}

// A sub-stream of a run seed for one random part (wind, sampled parameters, ...), so adding a
// new random part does not shift the draws of the others.
constexpr std::uint64_t derive_stream_seed(std::uint64_t run_seed, std::uint64_t stream) {
  return mix64(run_seed ^ mix64(stream * 0xD1B54A32D192ED03ULL + 1));
}

}  // namespace autogyro::batch
