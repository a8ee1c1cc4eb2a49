#include "sim/box2d_walker/numpy_random.hpp"

#include <stdexcept>
#include <string>

namespace gaitlab::sim {
namespace {

// SeedSequence's hash constants (numpy/random/bit_generator.pyx).
constexpr uint32_t kInitA = 0x43b0d7e5u;
constexpr uint32_t kMultA = 0x931e8875u;
constexpr uint32_t kInitB = 0x8b51f9ddu;
constexpr uint32_t kMultB = 0x58f38dedu;
constexpr uint32_t kMixMultL = 0xca01f9ddu;
constexpr uint32_t kMixMultR = 0x4973f715u;
constexpr unsigned kXShift = 16;

// The multiplier changes with every call, so later words hash differently from earlier ones.
uint32_t hashmix(uint32_t value, uint32_t& hash_const) {
  value ^= hash_const;
  hash_const *= kMultA;
  value *= hash_const;
  value ^= value >> kXShift;
  return value;
}

uint32_t mix(uint32_t x, uint32_t y) {
  uint32_t result = kMixMultL * x - kMixMultR * y;
  result ^= result >> kXShift;
  return result;
}

std::vector<uint32_t> entropy_words(uint64_t entropy) {
  std::vector<uint32_t> words;
  if (entropy == 0) words.push_back(0);
  for (; entropy > 0; entropy >>= 32) words.push_back(static_cast<uint32_t>(entropy & 0xffffffffu));
  return words;
}

constexpr NumpyUint128 kPcgMultiplier =
    (static_cast<NumpyUint128>(2549297995355413924ULL) << 64) | 4865540595714422341ULL;

}  // namespace

NumpySeedSequence::NumpySeedSequence(uint64_t entropy) {
  const std::vector<uint32_t> words = entropy_words(entropy);
  uint32_t hash_const = kInitA;
  for (size_t i = 0; i < pool_.size(); ++i) {
    pool_[i] = hashmix(i < words.size() ? words[i] : 0u, hash_const);
  }
  for (size_t src = 0; src < pool_.size(); ++src) {
    for (size_t dst = 0; dst < pool_.size(); ++dst) {
      if (src != dst) pool_[dst] = mix(pool_[dst], hashmix(pool_[src], hash_const));
    }
  }
  // A 64-bit entropy has at most 2 words, so nothing is left to fold in beyond the pool.
}

std::vector<uint32_t> NumpySeedSequence::generate_state_uint32(int n_words) const {
  if (n_words < 0) throw std::invalid_argument("NumpySeedSequence: n_words " + std::to_string(n_words) + " < 0");
  std::vector<uint32_t> state(static_cast<size_t>(n_words));
  uint32_t hash_const = kInitB;
  for (size_t i = 0; i < state.size(); ++i) {
    uint32_t value = pool_[i % pool_.size()];
    value ^= hash_const;
    hash_const *= kMultB;
    value *= hash_const;
    value ^= value >> kXShift;
    state[i] = value;
  }
  return state;
}

std::vector<uint64_t> NumpySeedSequence::generate_state_uint64(int n_words) const {
  const std::vector<uint32_t> halves = generate_state_uint32(2 * n_words);
  std::vector<uint64_t> state(static_cast<size_t>(n_words));
  for (size_t i = 0; i < state.size(); ++i) {
    state[i] = static_cast<uint64_t>(halves[2 * i]) | (static_cast<uint64_t>(halves[2 * i + 1]) << 32);
  }
  return state;
}

NumpyPcg64::NumpyPcg64(uint64_t seed) {
  const std::vector<uint64_t> words = NumpySeedSequence(seed).generate_state_uint64(4);
  const NumpyUint128 initstate = (static_cast<NumpyUint128>(words[0]) << 64) | words[1];
  const NumpyUint128 initseq = (static_cast<NumpyUint128>(words[2]) << 64) | words[3];
  // pcg_setseq_128_srandom_r: the stream selector becomes an odd increment.
  state_ = 0;
  increment_ = (initseq << 1u) | 1u;
  step();
  state_ += initstate;
  step();
}

void NumpyPcg64::step() { state_ = state_ * kPcgMultiplier + increment_; }

uint64_t NumpyPcg64::next_uint64() {
  step();
  const uint64_t high = static_cast<uint64_t>(state_ >> 64);
  const uint64_t xored = high ^ static_cast<uint64_t>(state_);
  const unsigned rot = static_cast<unsigned>(state_ >> 122);
  return (xored >> rot) | (xored << ((-rot) & 63u));
}

uint32_t NumpyPcg64::next_uint32() {
  if (has_uint32_) {
    has_uint32_ = false;
    return buffered_uint32_;
  }
  const uint64_t next = next_uint64();
  has_uint32_ = true;
  buffered_uint32_ = static_cast<uint32_t>(next >> 32);
  return static_cast<uint32_t>(next & 0xffffffffu);
}

double NumpyPcg64::random() { return static_cast<double>(next_uint64() >> 11) * (1.0 / 9007199254740992.0); }

double NumpyPcg64::uniform(double lo, double hi) {
  const double range = hi - lo;
  return lo + range * random();
}

int64_t NumpyPcg64::integers(int64_t lo, int64_t hi) {
  if (hi <= lo) {
    throw std::invalid_argument("NumpyPcg64::integers: low " + std::to_string(lo) + " >= high " + std::to_string(hi));
  }
  const uint64_t rng = static_cast<uint64_t>(hi - 1) - static_cast<uint64_t>(lo);  // closed range
  if (rng == 0) return lo;
  // numpy draws a whole 32-bit word for this range, since Lemire's rng + 1 would overflow.
  if (rng == 0xffffffffULL) return lo + static_cast<int64_t>(next_uint32());
  if (rng > 0xffffffffULL) {
    throw std::invalid_argument("NumpyPcg64::integers: range " + std::to_string(rng) +
                                " needs numpy's 64-bit path, which is not implemented");
  }
  // buffered_bounded_lemire_uint32
  const uint32_t rng_excl = static_cast<uint32_t>(rng) + 1u;
  uint64_t m = static_cast<uint64_t>(next_uint32()) * rng_excl;
  uint32_t leftover = static_cast<uint32_t>(m & 0xffffffffu);
  if (leftover < rng_excl) {
    const uint32_t threshold = (UINT32_MAX - static_cast<uint32_t>(rng)) % rng_excl;
    while (leftover < threshold) {
      m = static_cast<uint64_t>(next_uint32()) * rng_excl;
      leftover = static_cast<uint32_t>(m & 0xffffffffu);
    }
  }
  return lo + static_cast<int64_t>(m >> 32);
}

}  // namespace gaitlab::sim
