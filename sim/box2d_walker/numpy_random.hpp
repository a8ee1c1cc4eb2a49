#pragma once
// numpy's default random stream, bit for bit: Generator(PCG64(SeedSequence(seed))), which is what
// Gymnasium's `reset(seed=s)` seeds (gymnasium/utils/seeding.py np_random). Only the draws the
// BipedalWalker reset makes are provided: random(), uniform(lo, hi) and integers(lo, hi).
//
// Sources followed (numpy/random): bit_generator.pyx (SeedSequence: hashmix/mix pool of 4 words,
// generate_state), _pcg64.pyx (seed = state words 0-1, increment = words 2-3 of generate_state(4,
// uint64)), src/pcg64/pcg64.h (srandom, XSL-RR 128/64 output, the 32-bit half buffer),
// _common.pxd uint64_to_double, src/distributions/distributions.c (random_uniform, Lemire's bounded
// 32-bit integers), _bounded_integers.pyx.in (integers' closed range high - 1 - low).
#include <array>
#include <cstdint>
#include <vector>

namespace gaitlab::sim {

__extension__ using NumpyUint128 = unsigned __int128;

// SeedSequence(entropy) with the default pool of 4 words and no spawn key: the entropy is split into
// 32-bit words lowest first (0 is the single word 0), mixed into the pool, and `generate_state`
// draws `n_words` 32-bit words from it.
class NumpySeedSequence {
 public:
  explicit NumpySeedSequence(uint64_t entropy);
  std::vector<uint32_t> generate_state_uint32(int n_words) const;
  // numpy views pairs of 32-bit words as little-endian 64-bit words.
  std::vector<uint64_t> generate_state_uint64(int n_words) const;
  const std::array<uint32_t, 4>& pool() const { return pool_; }

 private:
  std::array<uint32_t, 4> pool_{};
};

// PCG64 (XSL-RR 128/64) with numpy's seeding and its 32-bit buffer: next_uint32 returns the low
// half of a 64-bit draw and keeps the high half for the next next_uint32 call, while next_uint64
// (hence random() and uniform()) never touches that buffer.
class NumpyPcg64 {
 public:
  explicit NumpyPcg64(uint64_t seed);
  uint64_t next_uint64();
  uint32_t next_uint32();
  // [0, 1) with 53 random bits: (next_uint64 >> 11) * 2^-53.
  double random();
  // lo + (hi - lo) * random(), as numpy's Generator.uniform.
  double uniform(double lo, double hi);
  // Generator.integers(lo, hi) for the default int64 dtype, [lo, hi): Lemire's method on 32-bit
  // draws when the range fits 32 bits (the walker needs only that; wider ranges are rejected).
  int64_t integers(int64_t lo, int64_t hi);

  NumpyUint128 state() const { return state_; }
  NumpyUint128 increment() const { return increment_; }

 private:
  void step();
  NumpyUint128 state_ = 0;
  NumpyUint128 increment_ = 0;
  bool has_uint32_ = false;
  uint32_t buffered_uint32_ = 0;
};

}  // namespace gaitlab::sim
