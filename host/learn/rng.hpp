#pragma once
// Every random draw of a learner comes from one std::mt19937_64 it owns, so a run is a pure function
// of its seed, and the generator's state (streamed with << / >>) goes into checkpoints.
#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <string>

#include "common/splitmix64.hpp"
#include "host/config/config_error.hpp"

namespace gaitlab::host {

using Rng = std::mt19937_64;

// Nearby seeds (1, 2, 3...) and stream ids give unrelated generator states.
inline uint64_t mix_seed(uint64_t seed, uint64_t stream = 0) {
  return splitmix64(seed + kSplitMix64Gamma * stream);
}

inline Rng make_rng(uint64_t seed, uint64_t stream = 0) {
  return Rng(mix_seed(seed, stream));
}

inline std::string rng_state(const Rng& rng) {
  std::ostringstream out;
  out << rng;
  return out.str();
}

inline void rng_restore(Rng& rng, const std::string& state) {
  std::istringstream in(state);
  Rng restored;
  in >> restored;
  if (in.fail()) throw ConfigError("checkpoint.rng: state text does not parse as an mt19937_64 state");
  rng = restored;
}

// Uniform in [0, n) without std::uniform_int_distribution, whose algorithm differs between standard
// libraries: checkpoints and seeds must mean the same thing everywhere.
inline int64_t uniform_index(Rng& rng, int64_t n) {
  const uint64_t un = static_cast<uint64_t>(n);
  const uint64_t limit = UINT64_MAX - UINT64_MAX % un;
  uint64_t x = rng();
  while (x >= limit) x = rng();
  return static_cast<int64_t>(x % un);
}

// Uniform in [0, 1) from the top 53 bits, for the same portability reason.
inline double uniform01(Rng& rng) {
  return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
}

// Uniform in [-r, r), from uniform01.
inline double uniform_symmetric(Rng& rng, double r = 1.0) { return (2.0 * uniform01(rng) - 1.0) * r; }

// Standard normal by Box-Muller (portable, unlike std::normal_distribution).
inline double standard_normal(Rng& rng) {
  double u1 = uniform01(rng);
  while (u1 <= 0.0) u1 = uniform01(rng);
  const double u2 = uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

}  // namespace gaitlab::host
