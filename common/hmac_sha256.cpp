#include "common/hmac_sha256.hpp"

namespace gaitlab {
namespace {

// FIPS 180-4 4.2.2: the first 32 bits of the fractional parts of the cube roots of the first 64
// primes.
const uint32_t kRound[64] = {
    0x428a2f98ul, 0x71374491ul, 0xb5c0fbcful, 0xe9b5dba5ul, 0x3956c25bul, 0x59f111f1ul, 0x923f82a4ul,
    0xab1c5ed5ul, 0xd807aa98ul, 0x12835b01ul, 0x243185beul, 0x550c7dc3ul, 0x72be5d74ul, 0x80deb1feul,
    0x9bdc06a7ul, 0xc19bf174ul, 0xe49b69c1ul, 0xefbe4786ul, 0x0fc19dc6ul, 0x240ca1ccul, 0x2de92c6ful,
    0x4a7484aaul, 0x5cb0a9dcul, 0x76f988daul, 0x983e5152ul, 0xa831c66dul, 0xb00327c8ul, 0xbf597fc7ul,
    0xc6e00bf3ul, 0xd5a79147ul, 0x06ca6351ul, 0x14292967ul, 0x27b70a85ul, 0x2e1b2138ul, 0x4d2c6dfcul,
    0x53380d13ul, 0x650a7354ul, 0x766a0abbul, 0x81c2c92eul, 0x92722c85ul, 0xa2bfe8a1ul, 0xa81a664bul,
    0xc24b8b70ul, 0xc76c51a3ul, 0xd192e819ul, 0xd6990624ul, 0xf40e3585ul, 0x106aa070ul, 0x19a4c116ul,
    0x1e376c08ul, 0x2748774cul, 0x34b0bcb5ul, 0x391c0cb3ul, 0x4ed8aa4aul, 0x5b9cca4ful, 0x682e6ff3ul,
    0x748f82eeul, 0x78a5636ful, 0x84c87814ul, 0x8cc70208ul, 0x90befffaul, 0xa4506cebul, 0xbef9a3f7ul,
    0xc67178f2ul};

inline uint32_t rotr(uint32_t x, unsigned n) { return (x >> n) | (x << (32u - n)); }

// Every shift of a byte goes through uint32_t: on the AVR an int is 16 bits wide.
inline uint32_t load_be32(const uint8_t* p) {
  return (static_cast<uint32_t>(p[0]) << 24) | (static_cast<uint32_t>(p[1]) << 16) |
         (static_cast<uint32_t>(p[2]) << 8) | static_cast<uint32_t>(p[3]);
}

inline void store_be32(uint32_t v, uint8_t* p) {
  p[0] = static_cast<uint8_t>(v >> 24);
  p[1] = static_cast<uint8_t>(v >> 16);
  p[2] = static_cast<uint8_t>(v >> 8);
  p[3] = static_cast<uint8_t>(v);
}

inline void store_le32(uint32_t v, uint8_t* p) {
  p[0] = static_cast<uint8_t>(v);
  p[1] = static_cast<uint8_t>(v >> 8);
  p[2] = static_cast<uint8_t>(v >> 16);
  p[3] = static_cast<uint8_t>(v >> 24);
}

}  // namespace

Sha256::Sha256()
    : state_{0x6a09e667ul, 0xbb67ae85ul, 0x3c6ef372ul, 0xa54ff53aul, 0x510e527ful, 0x9b05688cul,
             0x1f83d9abul, 0x5be0cd19ul},
      block_{},
      block_len_(0),
      total_bytes_(0) {}

void Sha256::compress(const uint8_t block[kSha256BlockSize]) {
  // A 16-word rolling schedule instead of FIPS's 64 words: 192 bytes less stack on the Mega.
  uint32_t w[16];
  for (uint8_t i = 0; i < 16; ++i) w[i] = load_be32(block + 4 * i);
  uint32_t a = state_[0], b = state_[1], c = state_[2], d = state_[3];
  uint32_t e = state_[4], f = state_[5], g = state_[6], h = state_[7];
  for (uint8_t t = 0; t < 64; ++t) {
    if (t >= 16) {
      const uint32_t w15 = w[(t - 15) & 15u];
      const uint32_t w2 = w[(t - 2) & 15u];
      const uint32_t s0 = rotr(w15, 7) ^ rotr(w15, 18) ^ (w15 >> 3);
      const uint32_t s1 = rotr(w2, 17) ^ rotr(w2, 19) ^ (w2 >> 10);
      w[t & 15u] = w[t & 15u] + s0 + w[(t - 7) & 15u] + s1;
    }
    const uint32_t big_s1 = rotr(e, 6) ^ rotr(e, 11) ^ rotr(e, 25);
    const uint32_t ch = (e & f) ^ (~e & g);
    const uint32_t t1 = h + big_s1 + ch + kRound[t] + w[t & 15u];
    const uint32_t big_s0 = rotr(a, 2) ^ rotr(a, 13) ^ rotr(a, 22);
    const uint32_t maj = (a & b) ^ (a & c) ^ (b & c);
    const uint32_t t2 = big_s0 + maj;
    h = g;
    g = f;
    f = e;
    e = d + t1;
    d = c;
    c = b;
    b = a;
    a = t1 + t2;
  }
  state_[0] += a;
  state_[1] += b;
  state_[2] += c;
  state_[3] += d;
  state_[4] += e;
  state_[5] += f;
  state_[6] += g;
  state_[7] += h;
}

void Sha256::update(const uint8_t* data, size_t len) {
  total_bytes_ += len;
  for (size_t i = 0; i < len; ++i) {
    block_[block_len_++] = data[i];
    if (block_len_ == kSha256BlockSize) {
      compress(block_);
      block_len_ = 0;
    }
  }
}

void Sha256::finish(uint8_t out[kSha256Size]) {
  const uint64_t bits = total_bytes_ * 8u;
  // FIPS 180-4 5.1.1: a 1 bit, zeros up to 56 bytes into a block, the length in bits big-endian.
  block_[block_len_++] = 0x80;
  if (block_len_ > kSha256BlockSize - 8) {
    while (block_len_ < kSha256BlockSize) block_[block_len_++] = 0;
    compress(block_);
    block_len_ = 0;
  }
  while (block_len_ < kSha256BlockSize - 8) block_[block_len_++] = 0;
  store_be32(static_cast<uint32_t>(bits >> 32), block_ + 56);
  store_be32(static_cast<uint32_t>(bits), block_ + 60);
  compress(block_);
  for (uint8_t i = 0; i < 8; ++i) store_be32(state_[i], out + 4 * i);
}

void sha256(const uint8_t* msg, size_t msg_len, uint8_t out[kSha256Size]) {
  Sha256 h;
  h.update(msg, msg_len);
  h.finish(out);
}

void hmac_sha256(const uint8_t* key, size_t key_len, const uint8_t* msg, size_t msg_len,
                 uint8_t out[kSha256Size]) {
  // RFC 2104: a key longer than a block is hashed first; a shorter one is padded with zeros.
  uint8_t k[kSha256BlockSize] = {};
  if (key_len > kSha256BlockSize) {
    sha256(key, key_len, k);
  } else {
    for (size_t i = 0; i < key_len; ++i) k[i] = key[i];
  }
  uint8_t pad[kSha256BlockSize];
  for (size_t i = 0; i < kSha256BlockSize; ++i) pad[i] = static_cast<uint8_t>(k[i] ^ 0x36u);
  uint8_t inner[kSha256Size];
  Sha256 ih;
  ih.update(pad, sizeof pad);
  ih.update(msg, msg_len);
  ih.finish(inner);
  for (size_t i = 0; i < kSha256BlockSize; ++i) pad[i] = static_cast<uint8_t>(k[i] ^ 0x5cu);
  Sha256 oh;
  oh.update(pad, sizeof pad);
  oh.update(inner, sizeof inner);
  oh.finish(out);
}

void hello_auth(const uint8_t* secret, size_t len, uint32_t challenge, uint32_t nonce,
                uint8_t out[proto::kHelloAuthSize]) {
  uint8_t msg[8];
  store_le32(challenge, msg);
  store_le32(nonce, msg + 4);
  uint8_t mac[kSha256Size];
  hmac_sha256(secret, len, msg, sizeof msg, mac);
  for (uint8_t i = 0; i < proto::kHelloAuthSize; ++i) out[i] = mac[i];
}

}  // namespace gaitlab
