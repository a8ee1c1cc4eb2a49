#pragma once
// SplitMix64 (Steele, Lea & Flood 2014; the seeding generator of xoshiro): one step from x, so that
// nearby seeds and indices (1, 2, 3...) give unrelated 64-bit values. Every derived seed in the
// project (sensor noise, terrain, learner streams) comes from this one function, so a seed means the
// same thing on every standard library and every target.
#include "common/compat.hpp"

namespace gaitlab {

constexpr uint64_t kSplitMix64Gamma = 0x9E3779B97F4A7C15ull;

constexpr uint64_t splitmix64(uint64_t x) {
  uint64_t z = x + kSplitMix64Gamma;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace gaitlab
